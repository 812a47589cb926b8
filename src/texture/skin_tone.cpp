#include <furrow/texture/skin_tone.h>

#include <furrow/core/color.h>
#include <furrow/core/error.h>
#include <furrow/texture/texel_map.h>

#include <Eigen/LU>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>

namespace furrow {
namespace {

// sRGB primaries, D65 (IEC 61966-2-1).
const Eigen::Matrix3d kRgbToXyz = (Eigen::Matrix3d() << 0.4124564, 0.3575761, 0.1804375,  //
                                   0.2126729, 0.7151522, 0.0721750,                        //
                                   0.0193339, 0.1191920, 0.9503041)
                                      .finished();
const Eigen::Vector3d kWhite(0.95047, 1.0, 1.08883);

double f_lab(double t) {
  constexpr double d = 6.0 / 29.0;
  return t > d * d * d ? std::cbrt(t) : t / (3 * d * d) + 4.0 / 29.0;
}
double f_lab_inverse(double t) {
  constexpr double d = 6.0 / 29.0;
  return t > d ? t * t * t : 3 * d * d * (t - 4.0 / 29.0);
}

void check_albedo(const ImageF& albedo) {
  require(!albedo.empty() && (albedo.channels == 3 || albedo.channels == 4),
          "skin tone: the albedo needs 3 or 4 channels, has " + std::to_string(albedo.channels));
}

double linear_at(const ImageF& albedo, std::size_t texel, Index c) {
  const float v = albedo.pixels[texel * static_cast<std::size_t>(albedo.channels) + static_cast<std::size_t>(c)];
  return albedo.color_space == ColorSpace::srgb ? srgb_to_linear(v) : v;
}

// Texel `i`'s linear RGB scaled by `factors`; a colour brighter than 1 in some channel is scaled down
// as a whole, so that it keeps its hue (channels clipped one by one turn a bright skin texel cyan).
Eigen::Vector3d toned_linear(const ImageF& albedo, std::size_t i, const Eigen::Vector3d& factors) {
  Eigen::Vector3d v;
  for (Index c = 0; c < 3; ++c) v[c] = std::max(0.0, linear_at(albedo, i, c) * factors[c]);
  const double m = v.maxCoeff();
  return m > 1 ? Eigen::Vector3d(v / m) : v;
}

// The mean linear RGB of `albedo` over the weighted texels, toned by `factors`.
Eigen::Vector3d mean_linear(const ImageF& albedo, const std::vector<float>& weights, const Eigen::Vector3d& factors) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::size_t n = 0;
  for (std::size_t i = 0; i < weights.size(); ++i) {
    if (!(weights[i] > 0.5f)) continue;
    sum += toned_linear(albedo, i, factors);
    ++n;
  }
  require(n > 0, "skin tone: no reference texel (weights above 0.5)");
  return sum / static_cast<double>(n);
}

}  // namespace

Eigen::Vector3d linear_srgb_to_lab(const Eigen::Vector3d& rgb) {
  const Eigen::Vector3d xyz = kRgbToXyz * rgb;
  const double fx = f_lab(xyz.x() / kWhite.x()), fy = f_lab(xyz.y() / kWhite.y()), fz = f_lab(xyz.z() / kWhite.z());
  return {116 * fy - 16, 500 * (fx - fy), 200 * (fy - fz)};
}

Eigen::Vector3d lab_to_linear_srgb(const Eigen::Vector3d& lab) {
  const double fy = (lab.x() + 16) / 116, fx = fy + lab.y() / 500, fz = fy - lab.z() / 200;
  const Eigen::Vector3d xyz(kWhite.x() * f_lab_inverse(fx), kWhite.y() * f_lab_inverse(fy), kWhite.z() * f_lab_inverse(fz));
  return kRgbToXyz.inverse() * xyz;
}

double individual_typology_angle(const Eigen::Vector3d& lab) {
  return std::atan2(lab.x() - 50, lab.z()) * 180 / std::numbers::pi;
}

Eigen::Vector3d skin_lab_for_ita(double ita_deg) {
  require(std::isfinite(ita_deg) && ita_deg >= -70 && ita_deg <= 80,
          "skin tone: ITA " + std::to_string(ita_deg) + " degrees is outside [-70, 80]");
  // b* through the file comment's points, held constant beyond the ends.
  constexpr std::array<std::array<double, 2>, 4> points = {{{-50, 14}, {0, 19}, {35, 18}, {65, 13}}};
  double b = points.front()[1];
  if (ita_deg >= points.back()[0]) {
    b = points.back()[1];
  } else {
    for (std::size_t k = 0; k + 1 < points.size(); ++k)
      if (ita_deg >= points[k][0] && ita_deg <= points[k + 1][0]) {
        const double t = (ita_deg - points[k][0]) / (points[k + 1][0] - points[k][0]);
        b = points[k][1] + t * (points[k + 1][1] - points[k][1]);
      }
  }
  return {50 + b * std::tan(ita_deg * std::numbers::pi / 180), 11.0, b};
}

namespace {

// The albedo's mean linear RGB over the weighted texels, its inputs checked.
Eigen::Vector3d checked_mean_linear(const ImageF& albedo, const std::vector<float>& weights) {
  check_albedo(albedo);
  require(weights.size() == static_cast<std::size_t>(albedo.width * albedo.height),
          "skin tone: " + std::to_string(weights.size()) + " weights for a " + std::to_string(albedo.width) + " x " +
              std::to_string(albedo.height) + " albedo");
  return mean_linear(albedo, weights, Eigen::Vector3d::Ones());
}

}  // namespace

Eigen::Vector3d mean_skin_lab(const ImageF& albedo, const std::vector<float>& weights) {
  return linear_srgb_to_lab(checked_mean_linear(albedo, weights));
}

Eigen::Vector3f skin_tone_factors(const ImageF& albedo, const std::vector<float>& weights, const Eigen::Vector3d& target_lab) {
  const Eigen::Vector3d source = checked_mean_linear(albedo, weights);
  const Eigen::Vector3d target = lab_to_linear_srgb(target_lab).cwiseMax(1e-4);
  Eigen::Vector3d factors = target.cwiseQuotient(source.cwiseMax(1e-4));
  for (int it = 0; it < 3; ++it) {  // clipping lowers the mean of a brightened albedo: correct for it
    const Eigen::Vector3d got = mean_linear(albedo, weights, factors);
    factors = factors.cwiseProduct(target.cwiseQuotient(got.cwiseMax(1e-6)));
  }
  return factors.cast<float>();
}

std::vector<float> skin_reference_weights(const Mesh& neutral, const FaceRegions& regions, Index width, Index height,
                                          const std::vector<std::string>& materials) {
  VectorXf w = VectorXf::Zero(neutral.vertex_count());
  for (const char* group : {"forehead", "glabella", "crows_feet", "nasolabial"}) {
    const std::vector<float> g = regions.group_weight(group);
    require(static_cast<Index>(g.size()) == neutral.vertex_count(),
            "skin tone: face regions of " + std::to_string(g.size()) + " vertices for a mesh of " +
                std::to_string(neutral.vertex_count()));
    for (Index v = 0; v < neutral.vertex_count(); ++v) w[v] = std::max(w[v], g[static_cast<std::size_t>(v)]);
  }
  TexelMapOptions o;
  o.gutter = 0;
  o.materials = materials;
  const TexelMap map(neutral, width, height, o);
  const ImageF baked = map.bake(MatrixXfR(w), 0.0f);
  return baked.pixels;
}

ImageF apply_skin_tone(const ImageF& albedo, const Eigen::Vector3f& factors) {
  check_albedo(albedo);
  require(factors.allFinite() && (factors.array() >= 0).all(), "skin tone: factors must be finite and >= 0");
  ImageF out = albedo;
  const std::size_t n = static_cast<std::size_t>(albedo.width * albedo.height);
  const bool srgb = albedo.color_space == ColorSpace::srgb;
  const Eigen::Vector3d f = factors.cast<double>();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d l = toned_linear(albedo, i, f);
    for (Index c = 0; c < 3; ++c) {
      const float v = static_cast<float>(l[c]);
      out.pixels[i * static_cast<std::size_t>(albedo.channels) + static_cast<std::size_t>(c)] = srgb ? linear_to_srgb(v) : v;
    }
  }
  return out;
}

}  // namespace furrow
