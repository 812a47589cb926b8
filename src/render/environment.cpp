#include <furrow/render/environment.h>

#include <furrow/core/error.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

namespace furrow {
namespace {
constexpr double kPi = std::numbers::pi;

float luminance(const Eigen::Vector3f& c) { return 0.2126f * c.x() + 0.7152f * c.y() + 0.0722f * c.z(); }

// Index of the interval [cdf[i], cdf[i+1]) holding x, for a cdf of n+1 entries from 0 to 1.
Index find_interval(const double* cdf, Index n, double x) {
  const double* it = std::upper_bound(cdf, cdf + n + 1, x);
  Index i = static_cast<Index>(it - cdf) - 1;
  return std::clamp<Index>(i, 0, n - 1);
}
}  // namespace

Environment Environment::constant(const Eigen::Vector3f& radiance) {
  require(radiance.allFinite() && radiance.minCoeff() >= 0, "environment: constant radiance must be finite and >= 0");
  Environment e;
  e.constant_ = radiance;
  return e;
}

Environment::Environment(const ImageF& map, float strength, double rotation_deg)
    : width_(map.width), height_(map.height), strength_(strength), rotation_deg_(rotation_deg) {
  require(map.width >= 2 && map.height >= 2, "environment: the map must be at least 2 x 2 pixels, got " +
                                                  std::to_string(map.width) + " x " + std::to_string(map.height));
  require(map.channels == 3 || map.channels == 4,
          "environment: the map must have 3 or 4 channels (RGB[A]), got " + std::to_string(map.channels));
  require(map.pixels.size() == static_cast<std::size_t>(map.width) * map.height * map.channels,
          "environment: pixel buffer size does not match its header");
  require(map.color_space != ColorSpace::data, "environment: the map must be colour (linear RGB), not data");
  require(std::isfinite(strength) && strength >= 0, "environment: strength must be finite and >= 0");
  require(std::isfinite(rotation_deg), "environment: rotation must be finite");
  const double r = rotation_deg * kPi / 180.0;
  cos_rot_ = std::cos(r);
  sin_rot_ = std::sin(r);

  const Index w = width_, h = height_;
  rgb_.resize(static_cast<std::size_t>(w) * h * 3);
  for (Index y = 0; y < h; ++y)
    for (Index x = 0; x < w; ++x)
      for (Index c = 0; c < 3; ++c) {
        float v = map.at(y, x, c);
        if (map.color_space == ColorSpace::srgb)
          v = v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
        require(std::isfinite(v), "environment: pixel (" + std::to_string(x) + ", " + std::to_string(y) +
                                      ") channel " + std::to_string(c) + " is not finite");
        rgb_[(static_cast<std::size_t>(y) * w + x) * 3 + c] = std::max(v, 0.0f) * strength;
      }

  // Pixel weights: luminance x sin(theta) of the pixel's row centre, floored at a small fraction of the
  // mean so that every direction keeps a non-zero density (bilinear lookups spill into dark pixels).
  std::vector<double> weight(static_cast<std::size_t>(w) * h);
  double total = 0;
  for (Index y = 0; y < h; ++y) {
    const double sin_theta = std::sin(kPi * (y + 0.5) / h);
    for (Index x = 0; x < w; ++x) {
      const double l = luminance(texel(y, x));
      weight[static_cast<std::size_t>(y) * w + x] = l * sin_theta;
      total += l * sin_theta;
    }
  }
  const double floor_w = total > 0 ? 1e-3 * total / (static_cast<double>(w) * h) : 1.0;
  for (Index y = 0; y < h; ++y) {
    const double sin_theta = std::sin(kPi * (y + 0.5) / h);
    for (Index x = 0; x < w; ++x) {
      double& v = weight[static_cast<std::size_t>(y) * w + x];
      v = std::max(v, floor_w * sin_theta);
    }
  }
  row_cdf_.assign(h + 1, 0.0);
  col_cdf_.assign(static_cast<std::size_t>(h) * (w + 1), 0.0);
  pixel_prob_.assign(static_cast<std::size_t>(w) * h, 0.0);
  double sum = 0;
  for (Index y = 0; y < h; ++y) {
    double row = 0;
    double* cc = &col_cdf_[static_cast<std::size_t>(y) * (w + 1)];
    cc[0] = 0;
    for (Index x = 0; x < w; ++x) {
      row += weight[static_cast<std::size_t>(y) * w + x];
      cc[x + 1] = row;
    }
    for (Index x = 1; x <= w; ++x) cc[x] /= row;
    cc[w] = 1.0;
    sum += row;
    row_cdf_[y + 1] = sum;
  }
  for (Index y = 0; y < h; ++y) {
    for (Index x = 0; x < w; ++x) pixel_prob_[static_cast<std::size_t>(y) * w + x] = weight[static_cast<std::size_t>(y) * w + x] / sum;
  }
  for (Index y = 1; y <= h; ++y) row_cdf_[y] /= sum;
  row_cdf_[h] = 1.0;
}

Eigen::Vector3f Environment::texel(Index y, Index x) const {
  const float* p = &rgb_[(static_cast<std::size_t>(y) * width_ + x) * 3];
  return {p[0], p[1], p[2]};
}

Eigen::Vector2d Environment::map_coordinates(const Eigen::Vector3d& d_world) const {
  const Eigen::Vector3d d(cos_rot_ * d_world.x() + sin_rot_ * d_world.z(), d_world.y(),
                          -sin_rot_ * d_world.x() + cos_rot_ * d_world.z());
  const double n = d.norm();
  double u = 0.5 + std::atan2(d.z(), d.x()) / (2 * kPi);
  const double v = 0.5 + std::asin(std::clamp(d.y() / n, -1.0, 1.0)) / kPi;
  if (u >= 1.0) u -= 1.0;
  return {u, v};
}

Eigen::Vector3d Environment::direction(double u, double v) const {
  const double phi = (u - 0.5) * 2 * kPi;
  const double lat = (v - 0.5) * kPi;
  const Eigen::Vector3d d(std::cos(lat) * std::cos(phi), std::sin(lat), std::cos(lat) * std::sin(phi));
  // inverse of R_y(rotation)
  return {cos_rot_ * d.x() - sin_rot_ * d.z(), d.y(), sin_rot_ * d.x() + cos_rot_ * d.z()};
}

Eigen::Vector3f Environment::eval(const Eigen::Vector3d& d) const {
  if (is_constant()) return constant_;
  const Eigen::Vector2d uv = map_coordinates(d);
  // pixel centres at (x + 0.5) / W, (H - y - 0.5) / H
  const double fx = uv.x() * width_ - 0.5;
  const double fy = (1.0 - uv.y()) * height_ - 0.5;
  const double x0f = std::floor(fx), y0f = std::floor(fy);
  const float tx = static_cast<float>(fx - x0f), ty = static_cast<float>(fy - y0f);
  Index x0 = static_cast<Index>(x0f), y0 = static_cast<Index>(y0f);
  Index x1 = x0 + 1, y1 = y0 + 1;
  x0 = ((x0 % width_) + width_) % width_;
  x1 = ((x1 % width_) + width_) % width_;
  y0 = std::clamp<Index>(y0, 0, height_ - 1);
  y1 = std::clamp<Index>(y1, 0, height_ - 1);
  return (1 - ty) * ((1 - tx) * texel(y0, x0) + tx * texel(y0, x1)) + ty * ((1 - tx) * texel(y1, x0) + tx * texel(y1, x1));
}

double Environment::pdf(const Eigen::Vector3d& d) const {
  if (is_constant()) return 1.0 / (4 * kPi);
  const Eigen::Vector2d uv = map_coordinates(d);
  const Index x = std::clamp<Index>(static_cast<Index>(uv.x() * width_), 0, width_ - 1);
  const Index y = std::clamp<Index>(static_cast<Index>((1.0 - uv.y()) * height_), 0, height_ - 1);
  const double lat = (uv.y() - 0.5) * kPi;
  const double cos_lat = std::cos(lat);
  if (cos_lat <= 1e-12) return 0.0;
  // density over (u, v) in [0,1]^2 is prob * W * H; dω = 2 pi^2 cos(lat) du dv
  return pixel_prob_[static_cast<std::size_t>(y) * width_ + x] * width_ * height_ / (2 * kPi * kPi * cos_lat);
}

EnvironmentSample Environment::sample(double u1, double u2) const {
  EnvironmentSample s;
  if (is_constant()) {
    const double z = 1 - 2 * u1;
    const double r = std::sqrt(std::max(0.0, 1 - z * z));
    const double phi = 2 * kPi * u2;
    s.direction = {r * std::cos(phi), z, r * std::sin(phi)};
    s.radiance = constant_;
    s.pdf = 1.0 / (4 * kPi);
    return s;
  }
  const Index y = find_interval(row_cdf_.data(), height_, u1);
  const double ry = (u1 - row_cdf_[y]) / std::max(row_cdf_[y + 1] - row_cdf_[y], 1e-300);
  const double* cc = &col_cdf_[static_cast<std::size_t>(y) * (width_ + 1)];
  const Index x = find_interval(cc, width_, u2);
  const double rx = (u2 - cc[x]) / std::max(cc[x + 1] - cc[x], 1e-300);
  const double u = (x + std::clamp(rx, 0.0, 1.0 - 1e-9)) / width_;
  const double v = 1.0 - (y + std::clamp(ry, 0.0, 1.0 - 1e-9)) / height_;
  s.direction = direction(u, v);
  s.radiance = eval(s.direction);
  const double cos_lat = std::cos((v - 0.5) * kPi);
  s.pdf = cos_lat > 1e-12 ? pixel_prob_[static_cast<std::size_t>(y) * width_ + x] * width_ * height_ /
                                (2 * kPi * kPi * cos_lat)
                          : 0.0;
  return s;
}

}  // namespace furrow
