#include <furrow/render/environment.h>
#include <furrow/core/detail/constants.h>

#include <furrow/core/color.h>
#include <furrow/core/error.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

namespace furrow {
namespace {
using detail::kPi;

float luminance(const Eigen::Vector3f& c) { return 0.2126f * c.x() + 0.7152f * c.y() + 0.0722f * c.z(); }

// Index of the interval [cdf[i], cdf[i+1]) holding x, for a cdf of n+1 entries from 0 to 1.
template <typename T>
Index find_interval(const T* cdf, Index n, double x) {
  const T* it = std::upper_bound(cdf, cdf + n + 1, x, [](double a, T b) { return a < static_cast<double>(b); });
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
    : width_(map.width), height_(map.height) {
  require(map.width >= 2 && map.height >= 2, "environment: the map must be at least 2 x 2 pixels, got " +
                                                  std::to_string(map.width) + " x " + std::to_string(map.height));
  require(map.channels == 3 || map.channels == 4,
          "environment: the map must have 3 or 4 channels (RGB[A]), got " + std::to_string(map.channels));
  require(map.pixels.size() == static_cast<std::size_t>(map.width) * map.height * map.channels,
          "environment: pixel buffer size does not match its header");
  require(map.color_space != ColorSpace::data, "environment: the map must be colour (linear RGB), not data");
  *this = with_tables(strength, rotation_deg);  // validates strength and rotation before the tables are built

  auto t = std::make_shared<Tables>();
  const Index w = width_, h = height_;
  t->rgb.resize(static_cast<std::size_t>(w) * h * 3);
  for (Index y = 0; y < h; ++y)
    for (Index x = 0; x < w; ++x)
      for (Index c = 0; c < 3; ++c) {
        float v = map.at(y, x, c);
        if (map.color_space == ColorSpace::srgb)
          v = srgb_to_linear(v);
        require(std::isfinite(v), [&] {
          return "environment: pixel (" + std::to_string(x) + ", " + std::to_string(y) + ") channel " +
                 std::to_string(c) + " is not finite";
        });
        t->rgb[(static_cast<std::size_t>(y) * w + x) * 3 + c] = std::max(v, 0.0f);
      }
  const auto texel_at = [&](Index y, Index x) -> Eigen::Vector3f {
    const float* p = &t->rgb[(static_cast<std::size_t>(y) * w + x) * 3];
    return {p[0], p[1], p[2]};
  };

  // Cell weights: the luminance of the bilinear lookup at each half-pixel cell's centre (the cell lies
  // in one bilinear patch, so that is its mean) x sin(theta) of the cell row's centre, floored at a
  // small fraction of the mean so that every direction keeps a non-zero density.
  std::vector<double> lum(static_cast<std::size_t>(w) * h);
  for (Index y = 0; y < h; ++y)
    for (Index x = 0; x < w; ++x) lum[static_cast<std::size_t>(y) * w + x] = luminance(texel_at(y, x));
  t->cells_x = 2 * w;
  t->cells_y = 2 * h;
  const Index cw = t->cells_x, ch = t->cells_y;
  // A cell's centre is a quarter pixel from its pixel's centre, towards the neighbour (xn, yn) on its
  // side: the bilinear weights there are 9/16, 3/16, 3/16 and 1/16.
  const auto lum_at = [&](Index y, Index x) { return lum[static_cast<std::size_t>(y) * w + x]; };
  std::vector<double> weight(static_cast<std::size_t>(cw) * ch);
  double total = 0;
  for (Index cy = 0; cy < ch; ++cy) {
    const Index y = cy / 2, yn = std::clamp<Index>(cy % 2 ? y + 1 : y - 1, 0, h - 1);
    const double sin_theta = std::sin(kPi * (cy + 0.5) / ch);
    for (Index cx = 0; cx < cw; ++cx) {
      const Index x = cx / 2, xn = ((cx % 2 ? x + 1 : x - 1) + w) % w;
      const double l = 0.5625 * lum_at(y, x) + 0.1875 * (lum_at(y, xn) + lum_at(yn, x)) + 0.0625 * lum_at(yn, xn);
      weight[static_cast<std::size_t>(cy) * cw + cx] = l * sin_theta;
      total += l * sin_theta;
    }
  }
  const double floor_w = total > 0 ? 1e-3 * total / (static_cast<double>(cw) * ch) : 1.0;
  for (Index cy = 0; cy < ch; ++cy) {
    const double sin_theta = std::sin(kPi * (cy + 0.5) / ch);
    for (Index cx = 0; cx < cw; ++cx) {
      double& v = weight[static_cast<std::size_t>(cy) * cw + cx];
      v = std::max(v, floor_w * sin_theta);
    }
  }
  t->row_cdf.assign(ch + 1, 0.0);
  t->col_cdf.assign(static_cast<std::size_t>(ch) * (cw + 1), 0.0f);
  t->cell_density.assign(static_cast<std::size_t>(cw) * ch, 0.0f);
  std::vector<double> cdf(cw + 1);
  double sum = 0;
  for (Index cy = 0; cy < ch; ++cy) {
    double row = 0;
    cdf[0] = 0;
    for (Index cx = 0; cx < cw; ++cx) {
      row += weight[static_cast<std::size_t>(cy) * cw + cx];
      cdf[cx + 1] = row;
    }
    float* cc = &t->col_cdf[static_cast<std::size_t>(cy) * (cw + 1)];
    for (Index cx = 0; cx < cw; ++cx) cc[cx] = static_cast<float>(cdf[cx] / row);
    cc[cw] = 1.0f;
    sum += row;
    t->row_cdf[cy + 1] = sum;
  }
  // density over (u, v) in [0,1]^2 is probability x cells, and dω = 2 pi^2 cos(lat) du dv
  const double to_density = static_cast<double>(cw) * ch / (2 * kPi * kPi * sum);
  for (std::size_t k = 0; k < weight.size(); ++k) t->cell_density[k] = static_cast<float>(weight[k] * to_density);
  for (Index cy = 1; cy <= ch; ++cy) t->row_cdf[cy] /= sum;
  t->row_cdf[ch] = 1.0;
  tables_ = std::move(t);
}

Environment Environment::with_tables(float strength, double rotation_deg) const {
  require(std::isfinite(strength) && strength >= 0, "environment: strength must be finite and >= 0");
  require(std::isfinite(rotation_deg), "environment: rotation must be finite");
  Environment e;
  e.width_ = width_;
  e.height_ = height_;
  e.tables_ = tables_;
  e.constant_ = constant_;
  e.strength_ = strength;
  e.rotation_deg_ = rotation_deg;
  const double r = rotation_deg * kPi / 180.0;
  e.cos_rot_ = std::cos(r);
  e.sin_rot_ = std::sin(r);
  return e;
}

Environment Environment::with(float strength, double rotation_deg) const {
  require(!is_constant(), "environment: with() needs a map, not a constant radiance");
  return with_tables(strength, rotation_deg);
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

Eigen::Vector3f Environment::lookup(const Eigen::Vector2d& uv) const {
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
  return strength_ * ((1 - ty) * ((1 - tx) * texel(y0, x0) + tx * texel(y0, x1)) + ty * ((1 - tx) * texel(y1, x0) + tx * texel(y1, x1)));
}

double Environment::density(const Eigen::Vector2d& uv) const {
  const Index nx = tables_->cells_x, ny = tables_->cells_y;
  const Index x = std::clamp<Index>(static_cast<Index>(uv.x() * nx), 0, nx - 1);
  const Index y = std::clamp<Index>(static_cast<Index>((1.0 - uv.y()) * ny), 0, ny - 1);
  const double cos_lat = std::cos((uv.y() - 0.5) * kPi);
  if (cos_lat <= 1e-12) return 0.0;
  return tables_->cell_density[static_cast<std::size_t>(y) * nx + x] / cos_lat;
}

Eigen::Vector3f Environment::eval(const Eigen::Vector3d& d) const {
  if (is_constant()) return constant_;
  return lookup(map_coordinates(d));
}

double Environment::pdf(const Eigen::Vector3d& d) const {
  if (is_constant()) return 1.0 / (4 * kPi);
  return density(map_coordinates(d));
}

Eigen::Vector3f Environment::eval_with_pdf(const Eigen::Vector3d& d, double& pdf) const {
  if (is_constant()) {
    pdf = 1.0 / (4 * kPi);
    return constant_;
  }
  const Eigen::Vector2d uv = map_coordinates(d);
  pdf = density(uv);
  return lookup(uv);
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
  const Tables& t = *tables_;
  const Index nx = t.cells_x, ny = t.cells_y;
  const Index y = find_interval(t.row_cdf.data(), ny, u1);
  const double ry = (u1 - t.row_cdf[y]) / std::max(t.row_cdf[y + 1] - t.row_cdf[y], 1e-300);
  const float* cc = &t.col_cdf[static_cast<std::size_t>(y) * (nx + 1)];
  const Index x = find_interval(cc, nx, u2);
  const double rx = (u2 - cc[x]) / std::max(static_cast<double>(cc[x + 1]) - cc[x], 1e-300);
  const double u = (x + std::clamp(rx, 0.0, 1.0 - 1e-9)) / nx;
  const double v = 1.0 - (y + std::clamp(ry, 0.0, 1.0 - 1e-9)) / ny;
  s.direction = direction(u, v);
  s.radiance = lookup({u, v});
  const double cos_lat = std::cos((v - 0.5) * kPi);
  s.pdf = cos_lat > 1e-12 ? t.cell_density[static_cast<std::size_t>(y) * nx + x] / cos_lat : 0.0;
  return s;
}

}  // namespace furrow
