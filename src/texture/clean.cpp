#include <furrow/core/color.h>
#include <furrow/core/error.h>
#include <furrow/texture/clean.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/background_segm.hpp>

#include <algorithm>
#include <cmath>
#include <string>

namespace furrow {
namespace {

std::string size_of(const ImageF& image) {
  return std::to_string(image.width) + " x " + std::to_string(image.height) + " x " + std::to_string(image.channels);
}

const char* space_name(ColorSpace s) {
  switch (s) {
    case ColorSpace::srgb: return "sRGB";
    case ColorSpace::linear: return "linear";
    case ColorSpace::data: return "data";
  }
  return "?";
}

void require_consistent(const ImageF& image, const std::string& what) {
  require(!image.empty() && image.width > 0 && image.height > 0 && image.channels > 0,
          "the " + what + " is empty");
  require(image.pixels.size() == static_cast<std::size_t>(image.width) * image.height * image.channels,
          "the " + what + " has " + std::to_string(image.pixels.size()) + " values; " + size_of(image) + " needs " +
              std::to_string(static_cast<std::size_t>(image.width) * image.height * image.channels));
}

void require_finite(const ImageF& image, const std::string& what) {
  for (std::size_t i = 0; i < image.pixels.size(); ++i) {
    if (!std::isfinite(image.pixels[i])) {
      const std::size_t p = i / image.channels;
      throw InvalidInput("the " + what + " has a non-finite value at texel (x " + std::to_string(p % image.width) +
                         ", y " + std::to_string(p / image.width) + ") channel " + std::to_string(i % image.channels));
    }
  }
}

void require_same_layout(const ImageF& a, const std::string& a_name, const ImageF& b, const std::string& b_name) {
  require(a.width == b.width && a.height == b.height,
          "the " + a_name + " is " + std::to_string(a.width) + " x " + std::to_string(a.height) + " texels; the " +
              b_name + " is " + std::to_string(b.width) + " x " + std::to_string(b.height));
  require(a.channels == b.channels, "the " + a_name + " has " + std::to_string(a.channels) + " channels; the " +
                                        b_name + " has " + std::to_string(b.channels));
  require(a.color_space == b.color_space, "the " + a_name + " is " + space_name(a.color_space) + "; the " + b_name +
                                              " is " + space_name(b.color_space));
}

void require_mask(const ImageF& mask, const std::string& what, Index width, Index height) {
  require_consistent(mask, what);
  require(mask.channels == 1, "the " + what + " has " + std::to_string(mask.channels) + " channels; a mask has 1");
  require(mask.width == width && mask.height == height,
          "the " + what + " is " + std::to_string(mask.width) + " x " + std::to_string(mask.height) +
              " texels; the textures are " + std::to_string(width) + " x " + std::to_string(height));
  for (std::size_t i = 0; i < mask.pixels.size(); ++i) {
    const float v = mask.pixels[i];
    if (!(v >= 0.0f && v <= 1.0f)) {
      throw InvalidInput("the " + what + " has value " + std::to_string(v) + " at texel (x " +
                         std::to_string(i % mask.width) + ", y " + std::to_string(i / mask.width) +
                         "); mask values are in [0, 1]");
    }
  }
}

/// How many channels MOG2 sees: 1 for 1- or 2-channel images (grey, grey + alpha), 3 for 3 or 4.
int mog_channels(const ImageF& image, const std::string& what) {
  require(image.channels >= 1 && image.channels <= 4,
          "the " + what + " has " + std::to_string(image.channels) + " channels; expected 1 to 4");
  return image.channels <= 2 ? 1 : 3;
}

// 8-bit levels: sRGB as v * 255, linear through the sRGB curve, data as 127.5 + 255 (v - mid) scale.
struct ByteMapping {
  double mid = 0.5, scale = 1.0;
  std::uint8_t to_byte(float v, ColorSpace space) const {
    if (space == ColorSpace::linear) return linear_to_srgb8(v);
    // 255 s v + (127.5 - 255 s mid): exactly 255 v at the defaults, as colour
    const float level = space == ColorSpace::data
                            ? static_cast<float>(255.0 * scale) * v + static_cast<float>(127.5 - 255.0 * scale * mid)
                            : 255.0f * v;
    return static_cast<std::uint8_t>(std::clamp(level, 0.0f, 255.0f) + 0.5f);
  }
  float from_byte(std::uint8_t b, ColorSpace space) const {
    if (space == ColorSpace::data) return static_cast<float>(mid + (b - 127.5) / (255.0 * scale));
    return b / 255.0f;
  }
};

ByteMapping byte_mapping(const CleanOptions& o) {
  require(std::isfinite(o.mid_level), "mid_level must be finite; got " + std::to_string(o.mid_level));
  require(std::isfinite(o.scale) && o.scale > 0, "scale must be > 0; got " + std::to_string(o.scale));
  return {o.mid_level, o.scale};
}

/// The first 1 or 3 channels as an 8-bit cv::Mat (channel order as stored: MOG2 treats channels alike).
cv::Mat to_mat8(const ImageF& image, int channels, const ByteMapping& bytes) {
  cv::Mat m(static_cast<int>(image.height), static_cast<int>(image.width), CV_8UC(channels));
  for (Index y = 0; y < image.height; ++y) {
    std::uint8_t* row = m.ptr<std::uint8_t>(static_cast<int>(y));
    for (Index x = 0; x < image.width; ++x) {
      for (int c = 0; c < channels; ++c) row[x * channels + c] = bytes.to_byte(image.at(y, x, c), image.color_space);
    }
  }
  return m;
}

cv::Mat disc(int radius) {
  return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * radius + 1, 2 * radius + 1));
}

ImageF mask_from_mat(const cv::Mat& m) {
  ImageF out(m.rows, m.cols, 1, ColorSpace::data);
  for (int y = 0; y < m.rows; ++y) {
    const std::uint8_t* row = m.ptr<std::uint8_t>(y);
    for (int x = 0; x < m.cols; ++x) out.pixels[static_cast<std::size_t>(y) * m.cols + x] = row[x] == 255 ? 1.0f : 0.0f;
  }
  return out;
}

}  // namespace

ImageF fine_mask(const ImageF& clean_neutral, const ImageF& raw_neutral, const CleanOptions& options) {
  require_consistent(clean_neutral, "clean neutral");
  require_consistent(raw_neutral, "raw neutral");
  require_same_layout(raw_neutral, "raw neutral", clean_neutral, "clean neutral");
  const int channels = mog_channels(clean_neutral, "clean neutral");
  require(std::isfinite(options.var_threshold) && options.var_threshold > 0,
          "var_threshold must be > 0; got " + std::to_string(options.var_threshold));
  require(std::isfinite(options.var_init) && options.var_init > 0,
          "var_init must be > 0; got " + std::to_string(options.var_init));
  require(options.shadow_threshold > 0 && options.shadow_threshold < 1,
          "shadow_threshold must be in (0, 1); got " + std::to_string(options.shadow_threshold));
  for (const auto& [r, name] : {std::pair{options.open_radius, "open_radius"}, std::pair{options.close_radius, "close_radius"},
                                std::pair{options.dilate_radius, "dilate_radius"}}) {
    require(r >= 0 && r <= 64, std::string(name) + " must be 0 to 64 texels; got " + std::to_string(r));
  }
  require_finite(clean_neutral, "clean neutral");
  require_finite(raw_neutral, "raw neutral");

  const ByteMapping bytes = byte_mapping(options);
  const cv::Mat background = to_mat8(clean_neutral, channels, bytes);
  const cv::Mat frame = to_mat8(raw_neutral, channels, bytes);

  // history 2, so the first frame is learned with weight 1 and variance var_init (OpenCV starts an
  // empty texel's model with a single Gaussian at the frame's value).
  cv::Ptr<cv::BackgroundSubtractorMOG2> mog =
      cv::createBackgroundSubtractorMOG2(/*history=*/2, options.var_threshold, options.detect_shadows);
  mog->setVarInit(options.var_init);
  // Keep the learned variance as set, whatever it is (the clamp applies when a mode is updated).
  mog->setVarMin(std::min(4.0, options.var_init));
  mog->setVarMax(std::max(75.0, options.var_init));
  mog->setShadowThreshold(options.shadow_threshold);
  mog->setShadowValue(127);
  cv::Mat fg;
  mog->apply(background, fg, -1.0);  // learn: the first frame initialises the model
  mog->apply(frame, fg, 0.0);        // classify: learning rate 0, the model does not change
  // Foreground is 255; shadows (127, only with detect_shadows) count as background: kept.
  cv::Mat mask;
  cv::compare(fg, 255, mask, cv::CMP_EQ);

  if (options.open_radius > 0) cv::morphologyEx(mask, mask, cv::MORPH_OPEN, disc(options.open_radius));
  if (options.close_radius > 0) {
    cv::morphologyEx(mask, mask, cv::MORPH_CLOSE, disc(options.close_radius), cv::Point(-1, -1), 1,
                     cv::BORDER_CONSTANT, cv::Scalar(0));
  }
  if (options.dilate_radius > 0) cv::dilate(mask, mask, disc(options.dilate_radius));
  return mask_from_mat(mask);
}

ImageF coarse_mask_from_image(const ImageF& image, float threshold) {
  require_consistent(image, "coarse mask image");
  require(threshold >= 0.0f && threshold <= 1.0f, "the coarse mask threshold must be in [0, 1]; got " +
                                                      std::to_string(threshold));
  require_finite(image, "coarse mask image");
  ImageF out(image.height, image.width, 1, ColorSpace::data);
  const Index C = image.channels;
  for (std::size_t p = 0; p < out.pixels.size(); ++p) {
    const float* v = image.pixels.data() + p * C;
    const float grey = C >= 3 ? (v[0] + v[1] + v[2]) / 3.0f : v[0];
    out.pixels[p] = grey > threshold ? 1.0f : 0.0f;
  }
  return out;
}

ImageF coarse_mask_from_vertices(const TexelMap& texels, const std::vector<Index>& keep_vertices) {
  MatrixXfR membership = MatrixXfR::Zero(texels.vertex_count(), 1);
  for (std::size_t k = 0; k < keep_vertices.size(); ++k) {
    const Index v = keep_vertices[k];
    if (v < 0 || v >= texels.vertex_count()) {
      throw InvalidInput("region vertex " + std::to_string(k) + " is " + std::to_string(v) + "; the mesh has " +
                         std::to_string(texels.vertex_count()) + " vertices");
    }
    membership(v, 0) = 1.0f;
  }
  ImageF baked = texels.bake(membership, 0.0f);
  for (float& m : baked.pixels) m = m > 0.5f ? 1.0f : 0.0f;
  return baked;
}

ImageF combined_mask(const ImageF& coarse, const ImageF& fine) {
  require_consistent(coarse, "coarse mask");
  require_mask(coarse, "coarse mask", coarse.width, coarse.height);
  require_mask(fine, "fine mask", coarse.width, coarse.height);
  ImageF out(coarse.height, coarse.width, 1, ColorSpace::data);
  for (std::size_t i = 0; i < out.pixels.size(); ++i) out.pixels[i] = 1.0f - coarse.pixels[i] * (1.0f - fine.pixels[i]);
  return out;
}

ImageF clean_texture(const ImageF& raw, const ImageF& clean_neutral, const ImageF& coarse, const ImageF& fine) {
  require_consistent(raw, "raw texture");
  require_consistent(clean_neutral, "clean neutral");
  require_same_layout(raw, "raw texture", clean_neutral, "clean neutral");
  require_mask(coarse, "coarse mask", raw.width, raw.height);
  require_mask(fine, "fine mask", raw.width, raw.height);
  require_finite(raw, "raw texture");
  require_finite(clean_neutral, "clean neutral");
  ImageF out = raw;
  const Index C = raw.channels;
  for (std::size_t p = 0; p < coarse.pixels.size(); ++p) {
    const float m = 1.0f - coarse.pixels[p] * (1.0f - fine.pixels[p]);
    if (m == 0.0f) continue;
    float* o = out.pixels.data() + p * C;
    const float* c = clean_neutral.pixels.data() + p * C;
    if (m == 1.0f) {
      std::copy(c, c + C, o);
    } else {
      for (Index k = 0; k < C; ++k) o[k] = (1.0f - m) * o[k] + m * c[k];
    }
  }
  return out;
}

ImageF median_background(const ImageF& raw, int radius, const CleanOptions& options) {
  require_consistent(raw, "raw texture");
  require(radius >= 1 && radius <= 127, "the median radius must be 1 to 127 texels; got " + std::to_string(radius));
  const int channels = mog_channels(raw, "raw texture");
  require_finite(raw, "raw texture");
  const ByteMapping bytes = byte_mapping(options);
  const cv::Mat m = to_mat8(raw, channels, bytes);
  cv::Mat med;
  cv::medianBlur(m, med, 2 * radius + 1);
  ImageF out = raw;  // alpha (a 2nd or 4th channel) stays as it is
  const float* to_linear = srgb8_to_linear_table();
  for (Index y = 0; y < raw.height; ++y) {
    const std::uint8_t* row = med.ptr<std::uint8_t>(static_cast<int>(y));
    for (Index x = 0; x < raw.width; ++x) {
      for (int c = 0; c < channels; ++c) {
        const std::uint8_t b = row[x * channels + c];
        out.at(y, x, c) = raw.color_space == ColorSpace::linear ? to_linear[b] : bytes.from_byte(b, raw.color_space);
      }
    }
  }
  return out;
}

}  // namespace furrow
