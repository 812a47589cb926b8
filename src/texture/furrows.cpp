#include <furrow/core/color.h>
#include <furrow/core/detail/constants.h>
#include <furrow/core/error.h>
#include <furrow/geometry/strain.h>
#include <furrow/texture/furrows.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

namespace furrow {
namespace {

using detail::kPi;
// exp(-pi a^2 r^2) = 0.01 at r = sqrt(ln 100 / pi) / a: the window's radius.
const double kWindowAtRadius = std::sqrt(std::log(100.0) / kPi);

std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}
double unit(std::uint64_t& state) {  // [0, 1)
  state = splitmix(state);
  return static_cast<double>(state >> 11) * 0x1.0p-53;
}

void check_layer(const FurrowLayer& l, const char* name) {
  require(std::isfinite(l.wavelength_mm) && l.wavelength_mm > 0,
          std::string("the ") + name + " furrow wavelength must be a positive number of millimetres; found " +
              std::to_string(l.wavelength_mm));
  require(std::isfinite(l.onset) && l.onset >= 0 && l.onset < 1,
          std::string("the ") + name + " furrow onset must be a strain in [0, 1); found " + std::to_string(l.onset));
  require(std::isfinite(l.gain) && l.gain >= 0,
          std::string("the ") + name + " furrow gain must be >= 0; found " + std::to_string(l.gain));
}

// A layer's impulses, generated per cell of a regular grid over the texture.
struct Impulses {
  double cell = 1;  // texels
  Index cols = 0, rows = 0;
  std::vector<Index> offsets;  // cols * rows + 1
  std::vector<float> x, y, weight, phase;
};

Impulses make_impulses(Index width, Index height, double cell, int per_cell, std::uint64_t key) {
  Impulses im;
  im.cell = cell;
  im.cols = static_cast<Index>(std::ceil(width / cell)) + 1;
  im.rows = static_cast<Index>(std::ceil(height / cell)) + 1;
  im.offsets.reserve(static_cast<std::size_t>(im.cols) * im.rows + 1);
  im.offsets.push_back(0);
  for (Index cy = 0; cy < im.rows; ++cy) {
    for (Index cx = 0; cx < im.cols; ++cx) {
      std::uint64_t s = splitmix(key ^ splitmix((static_cast<std::uint64_t>(cy) << 32) | static_cast<std::uint32_t>(cx)));
      for (int i = 0; i < per_cell; ++i) {
        im.x.push_back(static_cast<float>((cx + unit(s)) * cell));
        im.y.push_back(static_cast<float>((cy + unit(s)) * cell));
        im.weight.push_back(static_cast<float>(2.0 * unit(s) - 1.0));
        im.phase.push_back(static_cast<float>(2.0 * kPi * unit(s)));
      }
      im.offsets.push_back(static_cast<Index>(im.x.size()));
    }
  }
  return im;
}

// Unit-variance anisotropic Gabor noise at texel centre (px, py) with wave vector (kx, ky): a window
// exp(-pi a^2 (across^2 + (along / elongation)^2)), longer along the furrow than across it, over the
// impulses of the 3 x 3 cells around the texel (a window's radius along the furrow is at most a cell).
float gabor(const Impulses& im, float px, float py, float kx, float ky, float a, float elongation, int per_cell) {
  const Index cx = static_cast<Index>(px / im.cell), cy = static_cast<Index>(py / im.cell);
  const float pa2 = static_cast<float>(kPi) * a * a;
  const float kn = std::sqrt(kx * kx + ky * ky);
  const float ux = kx / kn, uy = ky / kn;  // across the furrow
  const float inv_e2 = 1.0f / (elongation * elongation);
  const float cutoff = static_cast<float>(kWindowAtRadius * kWindowAtRadius) / (a * a);  // (radius across)^2
  float sum = 0;
  for (Index y = std::max<Index>(cy - 1, 0); y <= std::min<Index>(cy + 1, im.rows - 1); ++y) {
    for (Index x = std::max<Index>(cx - 1, 0); x <= std::min<Index>(cx + 1, im.cols - 1); ++x) {
      const Index c = y * im.cols + x;
      for (Index i = im.offsets[c]; i < im.offsets[c + 1]; ++i) {
        const float dx = px - im.x[i], dy = py - im.y[i];
        const float across = dx * ux + dy * uy, along = dy * ux - dx * uy;
        const float q = across * across + along * along * inv_e2;
        if (q >= cutoff) continue;
        sum += im.weight[i] * std::exp(-pa2 * q) * std::cos(kx * dx + ky * dy + im.phase[i]);
      }
    }
  }
  // Var = density E[w^2] elongation / (4 a^2) (the window's squared integral; cos^2 averages 1/2).
  const float density = static_cast<float>(per_cell / (im.cell * im.cell));
  const float sigma = std::sqrt(density / 3.0f * elongation / (4.0f * a * a));
  return sum / sigma;
}

}  // namespace

void validate(const FurrowOptions& o) {
  require(std::isfinite(o.units_per_mm) && o.units_per_mm > 0,
          "units per millimetre must be a positive number (0.1 for centimetre meshes); found " +
              std::to_string(o.units_per_mm));
  check_layer(o.fine, "fine");
  check_layer(o.deep, "deep");
  require(std::isfinite(o.window_wavelengths) && o.window_wavelengths >= 0.5 && o.window_wavelengths <= 8,
          "the Gabor window must be 0.5 to 8 wavelengths; found " + std::to_string(o.window_wavelengths));
  require(std::isfinite(o.elongation) && o.elongation >= 1 && o.elongation <= 8,
          "the furrow elongation must be 1 to 8; found " + std::to_string(o.elongation));
  require(o.impulses_per_cell >= 1 && o.impulses_per_cell <= 64,
          "impulses per cell must be 1 to 64; found " + std::to_string(o.impulses_per_cell));
  require(std::isfinite(o.albedo_darkening) && o.albedo_darkening >= 0 && o.albedo_darkening <= 1,
          "albedo darkening must be in [0, 1]; found " + std::to_string(o.albedo_darkening));
  require(std::isfinite(o.neutral_modulation) && o.neutral_modulation >= 0 && o.neutral_modulation <= 1,
          "neutral modulation must be in [0, 1]; found " + std::to_string(o.neutral_modulation));
  require(o.texels.gutter >= 0, "the gutter must be >= 0");
}

struct FurrowGenerator::Impl {
  FurrowOptions options;
  Mesh neutral;
  ImageF albedo, displacement;
  TexelMap texels;  // displacement resolution
  // Per texel-map triangle: J^T rows (dX/dx, dX/dy: mesh units per texel) and the strain triangle.
  std::vector<std::array<float, 6>> jacobian;
  std::vector<Index> strain_triangle;
  std::vector<float> modulation;  // per displacement texel, 1 + m * detail
  double fine_cell = 1, deep_cell = 1;  // texels

  Impl(const Mesh& mesh, const ImageF& a, const ImageF& d, const FurrowOptions& o)
      : options(o), neutral(mesh), albedo(a), displacement(d), texels(mesh, d.width, d.height, o.texels) {}
};

FurrowGenerator::FurrowGenerator(const Mesh& neutral, const ImageF& albedo, const ImageF& displacement,
                                 const FurrowOptions& options) {
  validate(options);
  validate(neutral, "neutral mesh");
  require(neutral.has_uvs(), "the neutral mesh has no UVs; furrows are generated in its UV layout");
  require(!albedo.empty() && (albedo.channels == 3 || albedo.channels == 4) && albedo.color_space != ColorSpace::data,
          "the neutral albedo must be a 3- or 4-channel sRGB or linear image");
  require(!displacement.empty() && displacement.channels == 1, "the neutral displacement must be a 1-channel image");
  for (std::size_t i = 0; i < displacement.pixels.size(); ++i) {
    require(std::isfinite(displacement.pixels[i]), "the neutral displacement has a non-finite value at texel " +
                                                       std::to_string(i));
  }
  impl_ = std::make_unique<Impl>(neutral, albedo, displacement, options);
  Impl& m = *impl_;
  const Index W = displacement.width, H = displacement.height;

  // Strain triangles are numbered over all faces; texel-map triangles over the selected ones.
  std::vector<Index> first(static_cast<std::size_t>(neutral.face_count()) + 1, 0);
  for (Index f = 0; f < neutral.face_count(); ++f) first[f + 1] = first[f] + neutral.face_size(f) - 2;
  const Index nt = m.texels.triangle_count();
  m.jacobian.assign(nt, {0, 0, 0, 0, 0, 0});
  m.strain_triangle.assign(nt, -1);
  std::vector<double> px_per_mm;
  for (Index t = 0; t < nt; ++t) {
    const auto& c = m.texels.triangle_corners(t);
    const Index f = m.texels.triangle_face(t);
    m.strain_triangle[t] = first[f] + (c[1] - neutral.face_offsets[f]) - 1;
    Eigen::Vector2d q[3];
    Eigen::Vector3d X[3];
    for (int k = 0; k < 3; ++k) {
      const Index uv = neutral.face_uvs[c[k]];
      q[k] = {double(neutral.uvs(uv, 0)) * W, (1.0 - double(neutral.uvs(uv, 1))) * H};
      X[k] = neutral.positions.row(neutral.face_vertices[c[k]]).cast<double>().transpose();
    }
    Eigen::Matrix2d Dq;
    Dq.col(0) = q[1] - q[0];
    Dq.col(1) = q[2] - q[0];
    const double det = Dq.determinant();
    if (!(std::abs(det) > 1e-12)) continue;
    Eigen::Matrix<double, 3, 2> E;
    E.col(0) = X[1] - X[0];
    E.col(1) = X[2] - X[0];
    const Eigen::Matrix<double, 3, 2> J = E * Dq.inverse();  // mesh units per texel
    for (int r = 0; r < 3; ++r) {
      m.jacobian[t][r] = static_cast<float>(J(r, 0));
      m.jacobian[t][3 + r] = static_cast<float>(J(r, 1));
    }
    // Texels per millimetre on this triangle (the root of the area ratio).
    const double area_units = 0.5 * E.col(0).cross(E.col(1)).norm();
    if (area_units > 0) px_per_mm.push_back(std::sqrt(0.5 * std::abs(det) / area_units) * options.units_per_mm);
  }
  require(!px_per_mm.empty(), "the neutral mesh's UV layout covers no texel of a " + std::to_string(W) + " x " +
                                  std::to_string(H) + " map");
  std::nth_element(px_per_mm.begin(), px_per_mm.begin() + px_per_mm.size() / 2, px_per_mm.end());
  const double ppm = px_per_mm[px_per_mm.size() / 2];
  m.fine_cell = std::max(1.0, options.elongation * options.window_wavelengths * options.fine.wavelength_mm * ppm);
  m.deep_cell = std::max(1.0, options.elongation * options.window_wavelengths * options.deep.wavelength_mm * ppm);

  // The identity's own detail: the neutral displacement minus its blur over about a deep wavelength,
  // in units of three standard deviations, clamped to [-1, 1].
  m.modulation.assign(static_cast<std::size_t>(W) * H, 1.0f);
  if (options.neutral_modulation > 0) {
    cv::Mat src(static_cast<int>(H), static_cast<int>(W), CV_32F, const_cast<float*>(displacement.pixels.data()));
    cv::Mat blur;
    const double sigma = std::max(1.0, options.deep.wavelength_mm * ppm / 2.0);
    cv::GaussianBlur(src, blur, cv::Size(0, 0), sigma, sigma, cv::BORDER_REFLECT);
    double sum2 = 0;
    std::size_t n = 0;
    const auto& cov = m.texels.coverage();
    for (std::size_t i = 0; i < m.modulation.size(); ++i) {
      if (cov[i] != TexelMap::inside) continue;
      const double hp = displacement.pixels[i] - blur.ptr<float>()[i];
      sum2 += hp * hp;
      ++n;
    }
    const double scale = n > 0 && sum2 > 0 ? 3.0 * std::sqrt(sum2 / n) : 0.0;
    if (scale > 0) {
      for (std::size_t i = 0; i < m.modulation.size(); ++i) {
        const double hp = (displacement.pixels[i] - blur.ptr<float>()[i]) / scale;
        m.modulation[i] = static_cast<float>(1.0 + options.neutral_modulation * std::clamp(hp, -1.0, 1.0));
      }
    }
  }
}

FurrowGenerator::~FurrowGenerator() = default;
FurrowGenerator::FurrowGenerator(FurrowGenerator&&) noexcept = default;
FurrowGenerator& FurrowGenerator::operator=(FurrowGenerator&&) noexcept = default;
const FurrowOptions& FurrowGenerator::options() const { return impl_->options; }

FurrowMaps FurrowGenerator::generate(PositionsRef positions, std::uint64_t salt) const {
  const Impl& m = *impl_;
  const FurrowOptions& o = m.options;
  const SurfaceStrain strain = surface_strain(m.neutral, positions);
  const MatrixXfR tensors = vertex_compression_tensors(m.neutral, strain);
  const Index W = m.displacement.width, H = m.displacement.height;

  FurrowMaps out;
  out.height = ImageF(H, W, 1, ColorSpace::data, 0.0f);
  out.strain = ImageF(H, W, 1, ColorSpace::data, 0.0f);
  out.orientation = ImageF(H, W, 2, ColorSpace::data, 0.0f);

  const std::uint64_t key = splitmix(o.seed ^ splitmix(salt + 0x51ed27ull));
  struct Layer {
    const FurrowLayer* spec;
    Impulses impulses;
  };
  std::vector<Layer> layers;
  if (o.fine.gain > 0) layers.push_back({&o.fine, make_impulses(W, H, m.fine_cell, o.impulses_per_cell, key ^ 1)});
  if (o.deep.gain > 0) layers.push_back({&o.deep, make_impulses(W, H, m.deep_cell, o.impulses_per_cell, key ^ 2)});
  double min_onset = 1.0;
  for (const auto& l : layers) min_onset = std::min(min_onset, l.spec->onset);

  const TexelRef* refs = m.texels.texel_data();
  tbb::parallel_for(Index{0}, H, [&](Index y) {
    for (Index x = 0; x < W; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * W + x;
      const TexelRef r = refs[i];
      if (r.triangle < 0) continue;
      const auto& v = m.texels.triangle_vertices(r.triangle);
      const float b0 = 1.0f - r.b1 - r.b2;
      float t6[6];
      for (int j = 0; j < 6; ++j) t6[j] = b0 * tensors(v[0], j) + r.b1 * tensors(v[1], j) + r.b2 * tensors(v[2], j);
      Eigen::Vector3f d;
      const float eps = principal_compression(t6, d);
      out.strain.pixels[i] = std::max(0.0f, eps);
      if (!(eps > min_onset)) continue;
      const auto& J = m.jacobian[r.triangle];
      // J^T d: how fast d . X grows per texel in x and y (mesh units per texel).
      const float gx = J[0] * d.x() + J[1] * d.y() + J[2] * d.z();
      const float gy = J[3] * d.x() + J[4] * d.y() + J[5] * d.z();
      const float g = std::sqrt(gx * gx + gy * gy);
      if (!(g > 0)) continue;
      out.orientation.pixels[2 * i] = -gy / g;  // along the furrow: perpendicular to the wave vector
      out.orientation.pixels[2 * i + 1] = gx / g;
      float h = 0;
      for (const Layer& l : layers) {
        if (!(eps > l.spec->onset)) continue;
        const double lambda_units = l.spec->wavelength_mm * o.units_per_mm;
        const float kscale = static_cast<float>(2.0 * kPi / lambda_units);
        const float kx = kscale * gx, ky = kscale * gy;
        // The window spans window_wavelengths wavelengths of this texel's local wavelength, capped
        // by the cell (3 x 3 cells cover a radius of one cell).
        const float lambda_px = static_cast<float>(2.0 * kPi) / (kscale * g);
        const float elongation = static_cast<float>(o.elongation);
        const float radius = std::min(static_cast<float>(o.window_wavelengths) * lambda_px,
                                      static_cast<float>(l.impulses.cell) / elongation);
        const float a = static_cast<float>(kWindowAtRadius) / radius;
        const float noise = gabor(l.impulses, x + 0.5f, y + 0.5f, kx, ky, a, elongation, o.impulses_per_cell);
        const double amplitude_mm = l.spec->gain * (l.spec->wavelength_mm / kPi) * std::sqrt(eps - l.spec->onset);
        h += static_cast<float>(amplitude_mm * o.units_per_mm) * noise;
      }
      out.height.pixels[i] = h * m.modulation[i];
    }
  });

  out.displacement = m.displacement;
  for (std::size_t i = 0; i < out.displacement.pixels.size(); ++i) out.displacement.pixels[i] += out.height.pixels[i];

  // Albedo: darker in the valleys, in linear colour, at the albedo's own resolution.
  const FurrowLayer& ref = o.deep.gain > 0 ? o.deep : o.fine;
  const double a_ref = std::max(ref.gain, 1e-9) * (ref.wavelength_mm / kPi) * std::sqrt(0.1) * o.units_per_mm;
  out.albedo = m.albedo;
  if (o.albedo_darkening > 0 && !layers.empty()) {
    const bool srgb = m.albedo.color_space == ColorSpace::srgb;
    const Index aw = m.albedo.width, ah = m.albedo.height, ac = m.albedo.channels;
    const bool same = aw == W && ah == H;
    tbb::parallel_for(Index{0}, ah, [&](Index y) {
      for (Index x = 0; x < aw; ++x) {
        float h;
        if (same) {
          h = out.height.pixels[static_cast<std::size_t>(y) * W + x];
        } else {
          sample_bilinear(out.height, (x + 0.5f) / aw, 1.0f - (y + 0.5f) / ah, &h);
        }
        if (!(h < 0)) continue;
        const float f = 1.0f - static_cast<float>(o.albedo_darkening * std::clamp(-h / a_ref, 0.0, 1.0));
        float* p = &out.albedo.pixels[(static_cast<std::size_t>(y) * aw + x) * ac];
        for (int c = 0; c < 3; ++c) p[c] = srgb ? linear_to_srgb(srgb_to_linear(p[c]) * f) : p[c] * f;
      }
    });
  }
  return out;
}

}  // namespace furrow
