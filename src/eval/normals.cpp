#include <furrow/core/error.h>
#include <furrow/eval/normals.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <string>

namespace furrow {
namespace {

std::string size_of(const ImageF& image) {
  return std::to_string(image.height) + " x " + std::to_string(image.width) + " x " + std::to_string(image.channels);
}

void validate_normal_image(const ImageF& image, const std::string& what) {
  require(image.height > 0 && image.width > 0 && image.channels > 0, what + " is empty");
  require(image.pixels.size() == static_cast<std::size_t>(image.height) * image.width * image.channels,
          what + " has " + std::to_string(image.pixels.size()) + " values for " + size_of(image));
  require(image.channels >= 3, what + " has " + std::to_string(image.channels) +
                                   " channels; a normal map needs 3 (x, y, z)");
}

NormalErrors errors_impl(const ImageF& prediction, const ImageF& ground_truth, const Image8* mask,
                         const NormalErrorOptions& options) {
  validate_normal_image(prediction, "the predicted normal map");
  validate_normal_image(ground_truth, "the ground-truth normal map");
  require(prediction.height == ground_truth.height && prediction.width == ground_truth.width,
          "the predicted normal map is " + std::to_string(prediction.height) + " x " + std::to_string(prediction.width) +
              " pixels; the ground truth is " + std::to_string(ground_truth.height) + " x " +
              std::to_string(ground_truth.width));
  require(std::isfinite(options.unit_tolerance) && options.unit_tolerance > 0 && options.unit_tolerance < 1,
          "unit_tolerance must be in (0, 1); got " + std::to_string(options.unit_tolerance));
  require(options.mask_threshold >= 1 && options.mask_threshold <= 255,
          "mask_threshold must be in 1..255; got " + std::to_string(options.mask_threshold));
  if (mask != nullptr) {
    require(mask->height == ground_truth.height && mask->width == ground_truth.width && mask->channels > 0,
            "the mask is " + std::to_string(mask->height) + " x " + std::to_string(mask->width) +
                " pixels; the normal maps are " + std::to_string(ground_truth.height) + " x " +
                std::to_string(ground_truth.width));
    require(mask->pixels.size() == static_cast<std::size_t>(mask->height) * mask->width * mask->channels,
            "the mask has an inconsistent number of values");
  }
  NormalErrors out;
  for (Index y = 0; y < ground_truth.height; ++y) {
    for (Index x = 0; x < ground_truth.width; ++x) {
      if (mask != nullptr && mask->at(y, x, 0) < options.mask_threshold) {
        ++out.outside_mask;
        continue;
      }
      const Eigen::Vector3d g(ground_truth.at(y, x, 0), ground_truth.at(y, x, 1), ground_truth.at(y, x, 2));
      const double gl = g.norm();
      if (!g.allFinite() || !std::isfinite(gl) || std::abs(gl - 1.0) > options.unit_tolerance) {
        ++out.invalid_ground_truth;
        continue;
      }
      const Eigen::Vector3d p(prediction.at(y, x, 0), prediction.at(y, x, 1), prediction.at(y, x, 2));
      const double pl = p.norm();
      if (!p.allFinite() || !std::isfinite(pl) || pl == 0) {
        ++out.invalid_prediction;
        continue;
      }
      const double cosine = std::clamp(p.dot(g) / (pl * gl), -1.0, 1.0);
      const double angle = std::atan2(p.cross(g).norm(), p.dot(g)) * (180.0 / 3.14159265358979323846);
      out.angles_deg.push_back(static_cast<float>(angle));
      out.cosines.push_back(static_cast<float>(cosine));
    }
  }
  return out;
}

}  // namespace

void NormalErrors::append(const NormalErrors& other) {
  angles_deg.insert(angles_deg.end(), other.angles_deg.begin(), other.angles_deg.end());
  cosines.insert(cosines.end(), other.cosines.begin(), other.cosines.end());
  outside_mask += other.outside_mask;
  invalid_ground_truth += other.invalid_ground_truth;
  invalid_prediction += other.invalid_prediction;
}

ImageF decode_normal_map(const ImageF& image, NormalEncoding encoding) {
  validate_normal_image(image, "the normal map");
  ImageF out = image;
  if (encoding == NormalEncoding::unsigned_unit) {
    for (std::size_t i = 0; i < out.pixels.size(); ++i) {
      if (static_cast<Index>(i % static_cast<std::size_t>(out.channels)) < 3) out.pixels[i] = 2.0f * out.pixels[i] - 1.0f;
    }
  }
  out.color_space = ColorSpace::data;
  return out;
}

NormalErrors normal_errors(const ImageF& prediction, const ImageF& ground_truth, const NormalErrorOptions& options) {
  return errors_impl(prediction, ground_truth, nullptr, options);
}

NormalErrors normal_errors(const ImageF& prediction, const ImageF& ground_truth, const Image8& mask,
                           const NormalErrorOptions& options) {
  return errors_impl(prediction, ground_truth, &mask, options);
}

NormalErrorStats summarize_normal_errors(const NormalErrors& errors) {
  require(!errors.angles_deg.empty(),
          "no pixel was scored (" + std::to_string(errors.outside_mask) + " outside the mask, " +
              std::to_string(errors.invalid_ground_truth) + " without a unit ground-truth normal, " +
              std::to_string(errors.invalid_prediction) + " with an invalid prediction)");
  require(errors.cosines.size() == errors.angles_deg.size(), "angles and cosines differ in count");
  NormalErrorStats s;
  s.pixels = errors.scored();
  double sum = 0, cos_sum = 0;
  Index a = 0, b = 0, c = 0;
  for (std::size_t i = 0; i < errors.angles_deg.size(); ++i) {
    const double e = errors.angles_deg[i];
    sum += e;
    cos_sum += errors.cosines[i];
    a += e < 11.25 ? 1 : 0;
    b += e < 22.5 ? 1 : 0;
    c += e < 30.0 ? 1 : 0;
  }
  const double n = static_cast<double>(s.pixels);
  s.mean_deg = sum / n;
  s.mean_cosine = cos_sum / n;
  s.under_11_25 = a / n;
  s.under_22_5 = b / n;
  s.under_30 = c / n;
  std::vector<float> sorted = errors.angles_deg;
  const std::size_t m = sorted.size() / 2;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(m), sorted.end());
  const double upper = sorted[m];
  if (sorted.size() % 2 == 1) {
    s.median_deg = upper;
  } else {
    const double lower = *std::max_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(m));
    s.median_deg = 0.5 * (lower + upper);
  }
  return s;
}

}  // namespace furrow
