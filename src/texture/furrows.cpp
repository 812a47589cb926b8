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
// A crease's width at half depth over its profile's standard deviation (2 sqrt(2 ln 2)).
constexpr double kFwhm = 2.3548200450309493;
// Darkening per channel (R, G, B) relative to the profile's: shadowed skin reads slightly redder.
constexpr float kCreaseTint[3] = {0.85f, 1.0f, 1.1f};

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

float smoothstep(float x, float lo, float hi) {
  if (x <= lo) return 0.0f;
  if (x >= hi) return 1.0f;
  const float t = (x - lo) / (hi - lo);
  return t * t * (3 - 2 * t);
}

// A pattern's impulses, generated per cell of a regular grid over the texture.
struct Impulses {
  double cell = 1;  // texels
  Index cols = 0, rows = 0;
  std::vector<Index> offsets;  // cols * rows + 1
  std::vector<float> x, y, phase;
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
        im.phase.push_back(static_cast<float>(2.0 * kPi * unit(s)));
      }
      im.offsets.push_back(static_cast<Index>(im.x.size()));
    }
  }
  return im;
}

// Phasor noise at texel centre (px, py) with wave vector (kx, ky) (Tricard et al. 2019): the phase of
// a sum of windowed complex waves, and its amplitude over the sum's standard deviation.
void phasor(const Impulses& im, float px, float py, float kx, float ky, float a, float elongation, int per_cell,
            float& psi, float& amplitude) {
  const Index cx = static_cast<Index>(px / im.cell), cy = static_cast<Index>(py / im.cell);
  const float pa2 = static_cast<float>(kPi) * a * a;
  const float kn = std::sqrt(kx * kx + ky * ky);
  const float ux = kx / kn, uy = ky / kn;  // across the lines
  const float inv_e2 = 1.0f / (elongation * elongation);
  const float cutoff = static_cast<float>(kWindowAtRadius * kWindowAtRadius) / (a * a);  // (radius across)^2
  float re = 0, im_sum = 0;
  for (Index y = std::max<Index>(cy - 1, 0); y <= std::min<Index>(cy + 1, im.rows - 1); ++y) {
    for (Index x = std::max<Index>(cx - 1, 0); x <= std::min<Index>(cx + 1, im.cols - 1); ++x) {
      const Index c = y * im.cols + x;
      for (Index i = im.offsets[c]; i < im.offsets[c + 1]; ++i) {
        const float dx = px - im.x[i], dy = py - im.y[i];
        const float across = dx * ux + dy * uy, along = dy * ux - dx * uy;
        const float q = across * across + along * along * inv_e2;
        if (q >= cutoff) continue;
        const float g = std::exp(-pa2 * q);
        const float t = kx * dx + ky * dy + im.phase[i];
        re += g * std::cos(t);
        im_sum += g * std::sin(t);
      }
    }
  }
  // E|sum|^2 = density x the window's squared integral, elongation / (2 a^2).
  const float density = static_cast<float>(per_cell / (im.cell * im.cell));
  const float sigma = std::sqrt(density * elongation / (2.0f * a * a));
  psi = std::atan2(im_sum, re);
  amplitude = std::sqrt(re * re + im_sum * im_sum) / sigma;
}

bool is_fold_group(const std::string& region) {
  return region == "nasolabial" || region == "marionette" || region == "upper_lid_creases" ||
         region == "lower_lid_creases" || region == "glabellar_lines";
}

void check_range(const SeverityRange& r, const std::string& what, double lo, double hi, bool lo_open, bool hi_open) {
  for (double v : {r.young, r.deep}) {
    const bool ok = std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
    require(ok, what + " must be in " + (lo_open ? "(" : "[") + std::to_string(lo) + ", " + std::to_string(hi) +
                    (hi_open ? ")" : "]") + " at severity 0 and 1; found " + std::to_string(r.young) + ", " +
                    std::to_string(r.deep));
  }
}

// A profile with its sizes at the options' severity, in texels and mesh units.
struct Layer {
  const FurrowProfile* profile = nullptr;
  Index index = 0;              // in options.profiles
  bool fold = false;
  double spacing_units = 0;     // mesh units
  double sigma_phase = 0;       // the crease profile's standard deviation in phase (radians)
  double sigma_fold_units = 0;  // a fold's profile standard deviation, mesh units
  double depth_units = 0;
  double threshold = 0;         // presence: amplitude above sqrt(-ln coverage)
  double onset = 0, full = 0, darkening = 0;
  double undulation = 0;        // share of the buckling amplitude between the lines
  bool by_stretch = false;      // onset and full are stretches (FurrowDriver::stretch)
  float elongation = 3;
  double cell = 1;              // impulse cell, texels
};

}  // namespace

std::vector<FurrowProfile> default_furrow_profiles() {
  // Sources and which values are estimates: docs/procedural.md#sizes.
  std::vector<FurrowProfile> p;
  auto add = [&](const char* region, bool fold, double spacing, SeverityRange width, SeverityRange depth,
                 SeverityRange coverage, SeverityRange onset, double full, SeverityRange dark, double elongation,
                 double undulation) {
    p.push_back({region, fold, spacing, width, depth, coverage, onset, full, dark, elongation, undulation});
  };
  //   region           fold  spacing  width        depth          coverage      onset          full   darkening     elong. undul.
  add("forehead",      false, 10.0, {1.2, 3.5},  {0.30, 2.0},  {0.45, 0.95}, {0.03, 0.008}, 0.08, {0.25, 0.55}, 3.0, 1.0);
  add("glabella",      false, 8.0,  {1.5, 3.5},  {0.40, 2.5},  {0.50, 0.95}, {0.03, 0.008}, 0.10, {0.30, 0.55}, 2.0, 1.0);
  add("crows_feet",    false, 4.0,  {0.8, 2.2},  {0.20, 1.2},  {0.50, 0.95}, {0.03, 0.008}, 0.10, {0.25, 0.55}, 2.5, 1.0);
  add("bunny_lines",   false, 3.5,  {0.6, 1.5},  {0.15, 0.8},  {0.45, 0.90}, {0.03, 0.01},  0.10, {0.20, 0.50}, 2.5, 1.0);
  add("upper_eyelids", false, 3.0,  {0.5, 1.4},  {0.08, 0.6},  {0.50, 0.95}, {0.03, 0.01},  0.10, {0.20, 0.50}, 3.0, 1.0);
  add("lower_eyelids", false, 3.0,  {0.5, 1.4},  {0.10, 0.7},  {0.50, 0.95}, {0.03, 0.01},  0.10, {0.20, 0.50}, 3.0, 1.0);
  add("nasolabial",    true,  0.0,  {3.0, 7.0},  {0.8, 3.5},   {1.0, 1.0},   {0.02, 0.005}, 0.10, {0.25, 0.50}, 1.0, 0.0);
  add("marionette",    true,  0.0,  {3.0, 6.0},  {0.4, 2.5},   {1.0, 1.0},   {0.02, 0.005}, 0.10, {0.10, 0.30}, 1.0, 0.0);
  add("skin",          false, 5.0,  {0.6, 1.4},  {0.05, 0.35}, {0.30, 0.70}, {0.04, 0.015}, 0.12, {0.10, 0.30}, 2.5, 0.5);
  add("microrelief",   false, 1.2,  {0.2, 0.35}, {0.02, 0.08}, {0.80, 1.0},  {0.02, 0.005}, 0.10, {0.03, 0.08}, 2.0, 0.0);
  // The lid creases, on top of the lids' fine lines (last, so that the other profiles keep their
  // patterns' seeds). The upper one deepens with the stretch of the closing lid (onset and full are
  // stretches), the lower one with the lower lid's compression.
  add("upper_lid_creases", true, 0.0, {0.8, 1.6},  {0.15, 0.6},  {1.0, 1.0},   {0.05, 0.02},  0.30, {0.30, 0.55}, 1.0, 0.0);
  add("lower_lid_creases", true, 0.0, {1.0, 2.0},  {0.20, 0.8},  {1.0, 1.0},   {0.03, 0.01},  0.12, {0.25, 0.50}, 1.0, 0.0);
  // The glabellar ("11") lines, one fold per side on top of the glabella's pattern.
  add("glabellar_lines",   true, 0.0, {1.8, 3.5},  {0.60, 2.0},  {1.0, 1.0},   {0.03, 0.008}, 0.10, {0.45, 0.70}, 1.0, 0.0);
  // The upper lid's fold (the supratarsal crease and the skin hanging over it, a few millimetres
  // across) opens flat when the lid closes: its shadow in a scan's albedo goes with it.
  for (FurrowProfile& q : p) {
    if (q.region == "upper_eyelids") q.unfold_mm = 4.0;
    if (q.region == "upper_lid_creases") q.driver = FurrowDriver::stretch;
    if (q.region == "upper_lid_creases" || q.region == "lower_lid_creases" || q.region == "glabellar_lines")
      q.overlay = true;
  }
  return p;
}

void validate(const FurrowOptions& o) {
  require(std::isfinite(o.units_per_mm) && o.units_per_mm > 0,
          "units per millimetre must be a positive number (0.1 for centimetre meshes); found " +
              std::to_string(o.units_per_mm));
  require(std::isfinite(o.severity) && o.severity >= 0 && o.severity <= 1,
          "furrow severity must be in [0, 1] (0 young skin, 1 deep wrinkles); found " + std::to_string(o.severity));
  require(std::isfinite(o.window_spacings) && o.window_spacings >= 0.5 && o.window_spacings <= 8,
          "the furrow window must be 0.5 to 8 spacings; found " + std::to_string(o.window_spacings));
  require(o.impulses_per_cell >= 1 && o.impulses_per_cell <= 64,
          "impulses per cell must be 1 to 64; found " + std::to_string(o.impulses_per_cell));
  require(std::isfinite(o.neutral_modulation) && o.neutral_modulation >= 0 && o.neutral_modulation <= 1,
          "neutral modulation must be in [0, 1]; found " + std::to_string(o.neutral_modulation));
  require(std::isfinite(o.stretch_full) && o.stretch_full > 0, "the full stretch must be > 0");
  require(std::isfinite(o.stretch_smoothing) && o.stretch_smoothing >= 0 && o.stretch_smoothing <= 1,
          "stretch smoothing must be in [0, 1]; found " + std::to_string(o.stretch_smoothing));
  require(std::isfinite(o.stretch_lightening) && o.stretch_lightening >= 0 && o.stretch_lightening <= 1,
          "stretch lightening must be in [0, 1]; found " + std::to_string(o.stretch_lightening));
  require(std::isfinite(o.stretch_blur_mm) && o.stretch_blur_mm > 0, "the stretch blur must be > 0 mm");
  require(o.texels.gutter >= 0, "the gutter must be >= 0");
  std::vector<double> unfold_scales;
  for (const FurrowProfile& p : o.profiles)
    if (p.unfold_mm > 0 && std::find(unfold_scales.begin(), unfold_scales.end(), p.unfold_mm) == unfold_scales.end())
      unfold_scales.push_back(p.unfold_mm);
  require(unfold_scales.size() <= 4, "furrow profiles use " + std::to_string(unfold_scales.size()) +
                                         " different unfold scales; at most 4");
  for (const FurrowProfile& p : o.profiles) {
    const std::string w = "furrow profile '" + p.region + "': ";
    if (p.region != "skin" && p.region != "microrelief") {
      try {
        (void)face_region_group_members(p.region);
      } catch (const InvalidInput& e) {
        throw InvalidInput(w + e.what());
      }
    }
    require(!p.fold || is_fold_group(p.region),
            w + "only the nasolabial, marionette, lid-crease and glabellar-line regions have a centre line for a fold");
    require(p.driver == FurrowDriver::compression || p.fold,
            w + "only a fold can be driven by stretch (a line pattern runs across the compression)");
    require(!p.overlay || (p.region != "skin" && p.region != "microrelief"),
            w + "the skin and microrelief profiles cannot be overlays");
    if (!p.fold) require(std::isfinite(p.spacing_mm) && p.spacing_mm > 0, w + "spacing must be > 0 mm");
    check_range(p.width_mm, w + "width (mm)", 0, 1e3, true, false);
    check_range(p.depth_mm, w + "depth (mm)", 0, 1e2, false, false);
    check_range(p.coverage, w + "coverage", 0, 1, true, false);
    check_range(p.onset, w + "onset strain", 0, 1, false, true);
    check_range(p.darkening, w + "darkening", 0, 1, false, true);
    require(std::isfinite(p.full_strain) && p.full_strain > std::max(p.onset.young, p.onset.deep) && p.full_strain <= 1,
            w + "full strain must be above the onset and at most 1; found " + std::to_string(p.full_strain));
    require(std::isfinite(p.elongation) && p.elongation >= 1 && p.elongation <= 8, w + "elongation must be 1 to 8");
    require(std::isfinite(p.undulation) && p.undulation >= 0 && p.undulation <= 1,
            w + "undulation must be in [0, 1]; found " + std::to_string(p.undulation));
    require(!p.fold || p.undulation == 0, w + "a fold has no line pattern to undulate (undulation must be 0)");
    require(std::isfinite(p.unfold_mm) && p.unfold_mm >= 0 && p.unfold_mm <= 50,
            w + "unfold scale must be 0 (none) to 50 mm; found " + std::to_string(p.unfold_mm));
  }
}

struct FurrowGenerator::Impl {
  FurrowOptions options;
  Mesh neutral;
  ImageF albedo;         // as given
  ImageF albedo_linear;  // linear RGB(A)
  ImageF albedo_blur;    // linear, blurred over stretch_blur_mm
  ImageF displacement;
  std::vector<float> detail;  // displacement minus its blur over stretch_blur_mm
  TexelMap texels;            // displacement resolution
  // Per texel-map triangle: J^T rows (dX/dx, dX/dy: mesh units per texel).
  std::vector<std::array<float, 6>> jacobian;
  std::vector<float> modulation;  // per displacement texel, 1 + m * detail
  double ppm = 1;                 // texels per millimetre (median over the layout)
  std::vector<Layer> layers;
  // Per vertex and layer: the layer's weight (#V x layers); a fold's centre-line distance (mesh units).
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> weight;
  // #V x profiles: a fold's signed distance to its centre line (FaceRegion::centerline_offset),
  // interpolated per texel and then taken absolute.
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> fold_distance;
  std::vector<char> absolute;     // per layer: its weight is not part of the region partition (microrelief)
  // Per distinct unfold scale: its layers, the albedo's blur and the displacement's detail at it.
  struct Unfold {
    double mm = 0;
    std::vector<Index> layers;
    ImageF albedo_blur;
    std::vector<float> detail;
  };
  std::vector<Unfold> unfolds;

  Impl(const Mesh& mesh, const ImageF& a, const ImageF& d, const FurrowOptions& o)
      : options(o), neutral(mesh), albedo(a), displacement(d), texels(mesh, d.width, d.height, o.texels) {}
};

FurrowGenerator::FurrowGenerator(const Mesh& neutral, const ImageF& albedo, const ImageF& displacement,
                                 const FurrowOptions& options, const FaceRegions* regions) {
  validate(options);
  validate(neutral, "neutral mesh");
  require(neutral.has_uvs(), "the neutral mesh has no UVs; furrows are generated in its UV layout");
  require(!albedo.empty() && (albedo.channels == 3 || albedo.channels == 4) && albedo.color_space != ColorSpace::data,
          "the neutral albedo must be a 3- or 4-channel sRGB or linear image");
  require(!displacement.empty() && displacement.channels == 1, "the neutral displacement must be a 1-channel image");
  for (std::size_t i = 0; i < displacement.pixels.size(); ++i) {
    require(std::isfinite(displacement.pixels[i]),
            [&] { return "the neutral displacement has a non-finite value at texel " + std::to_string(i); });
  }
  if (regions) {
    for (const FaceRegion& r : regions->regions)
      require(static_cast<Index>(r.weight.size()) == neutral.vertex_count(),
              "face region " + r.name + " has " + std::to_string(r.weight.size()) + " vertices; the neutral mesh has " +
                  std::to_string(neutral.vertex_count()));
  }
  impl_ = std::make_unique<Impl>(neutral, albedo, displacement, options);
  Impl& m = *impl_;
  const Index W = displacement.width, H = displacement.height, nv = neutral.vertex_count();

  const Index nt = m.texels.triangle_count();
  m.jacobian.assign(static_cast<std::size_t>(nt), {0, 0, 0, 0, 0, 0});
  std::vector<double> px_per_mm;
  for (Index t = 0; t < nt; ++t) {
    const auto& c = m.texels.triangle_corners(t);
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
      m.jacobian[static_cast<std::size_t>(t)][r] = static_cast<float>(J(r, 0));
      m.jacobian[static_cast<std::size_t>(t)][3 + r] = static_cast<float>(J(r, 1));
    }
    const double area_units = 0.5 * E.col(0).cross(E.col(1)).norm();
    if (area_units > 0) px_per_mm.push_back(std::sqrt(0.5 * std::abs(det) / area_units) * options.units_per_mm);
  }
  require(!px_per_mm.empty(), "the neutral mesh's UV layout covers no texel of a " + std::to_string(W) + " x " +
                                  std::to_string(H) + " map");
  std::nth_element(px_per_mm.begin(), px_per_mm.begin() + px_per_mm.size() / 2, px_per_mm.end());
  m.ppm = px_per_mm[px_per_mm.size() / 2];

  // The layers at this severity, and their weights per vertex.
  const double sev = options.severity;
  const std::size_t np = options.profiles.size();
  m.weight = decltype(m.weight)::Zero(nv, static_cast<Index>(np));
  m.fold_distance = decltype(m.fold_distance)::Constant(nv, static_cast<Index>(np), 1e30f);
  std::vector<Index> skin_layers;
  for (std::size_t k = 0; k < np; ++k) {
    const FurrowProfile& p = options.profiles[k];
    Layer l;
    l.profile = &p;
    l.index = static_cast<Index>(k);
    l.fold = p.fold;
    const double width_units = p.width_mm.at(sev) * options.units_per_mm;
    if (p.fold) {
      l.sigma_fold_units = width_units / kFwhm;
    } else {
      l.spacing_units = p.spacing_mm * options.units_per_mm;
      l.sigma_phase = std::min(0.5 * kPi, 2.0 * kPi * (width_units / kFwhm) / l.spacing_units);
      l.threshold = std::sqrt(-std::log(std::max(p.coverage.at(sev), 1e-6)));
      l.elongation = static_cast<float>(p.elongation);
      const double across_px = options.window_spacings * p.spacing_mm * m.ppm;
      l.cell = std::max(1.0, p.elongation * across_px);
    }
    l.depth_units = p.depth_mm.at(sev) * options.units_per_mm;
    l.onset = p.onset.at(sev);
    l.full = p.full_strain;
    l.darkening = p.darkening.at(sev);
    l.undulation = p.fold ? 0.0 : p.undulation;
    l.by_stretch = p.driver == FurrowDriver::stretch;
    m.layers.push_back(l);
    m.absolute.push_back(p.region == "microrelief" || p.overlay);
    if (p.region == "microrelief") {
      m.weight.col(static_cast<Index>(k)).setOnes();
    } else if (p.region == "skin") {
      skin_layers.push_back(static_cast<Index>(k));
    } else if (regions) {
      const std::vector<float> w = regions->group_weight(p.region);
      if (!w.empty())
        for (Index v = 0; v < nv; ++v) m.weight(v, static_cast<Index>(k)) = w[static_cast<std::size_t>(v)];
      if (p.fold) {
        for (const std::string& name : face_region_group_members(p.region)) {
          const FaceRegion* r = regions->find(name);
          if (!r || !r->is_line()) continue;
          // The member nearest each vertex (the sides of a face are far apart), signed.
          for (Index v = 0; v < nv; ++v) {
            const float o = r->centerline_offset[static_cast<std::size_t>(v)];
            float& best = m.fold_distance(v, static_cast<Index>(k));
            if (std::abs(o) < std::abs(best)) best = o;
          }
        }
      }
    }
  }
  // Region weights form a partition of the skin: where they overlap they are normalised, and the
  // remainder goes to the skin profile(s).
  for (Index v = 0; v < nv; ++v) {
    double sum = 0;
    for (std::size_t k = 0; k < np; ++k)
      if (!m.absolute[k]) sum += m.weight(v, static_cast<Index>(k));
    if (sum > 1.0)
      for (std::size_t k = 0; k < np; ++k)
        if (!m.absolute[k]) m.weight(v, static_cast<Index>(k)) = static_cast<float>(m.weight(v, static_cast<Index>(k)) / sum);
    const float rest = static_cast<float>(std::max(0.0, 1.0 - std::min(sum, 1.0)));
    for (Index k : skin_layers) m.weight(v, k) = rest / static_cast<float>(skin_layers.size());
  }

  const cv::Mat src(static_cast<int>(H), static_cast<int>(W), CV_32F, const_cast<float*>(displacement.pixels.data()));
  // The identity's own detail for the depth: the displacement minus its blur over a forehead
  // spacing's half, in units of three standard deviations, clamped to [-1, 1].
  m.modulation.assign(static_cast<std::size_t>(W) * H, 1.0f);
  if (options.neutral_modulation > 0) {
    cv::Mat blur;
    const double sigma = std::max(1.0, 2.0 * m.ppm);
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
  // Fine detail for the stretch rule: the displacement's, and the albedo's blur (linear colour).
  {
    cv::Mat blur;
    const double sigma = std::max(0.5, options.stretch_blur_mm * m.ppm);
    cv::GaussianBlur(src, blur, cv::Size(0, 0), sigma, sigma, cv::BORDER_REFLECT);
    m.detail.resize(static_cast<std::size_t>(W) * H);
    for (std::size_t i = 0; i < m.detail.size(); ++i) m.detail[i] = displacement.pixels[i] - blur.ptr<float>()[i];
  }
  m.albedo_linear = albedo.color_space == ColorSpace::srgb ? to_linear(albedo) : albedo;
  const double ppm_albedo = m.ppm * static_cast<double>(albedo.width) / static_cast<double>(W);
  const auto blur_albedo = [&](double mm) {
    const double sigma = std::max(0.5, mm * ppm_albedo);
    const int type = albedo.channels == 4 ? CV_32FC4 : CV_32FC3;
    const cv::Mat a(static_cast<int>(albedo.height), static_cast<int>(albedo.width), type,
                    const_cast<float*>(m.albedo_linear.pixels.data()));
    ImageF out(albedo.height, albedo.width, albedo.channels, ColorSpace::linear);
    cv::Mat b(static_cast<int>(albedo.height), static_cast<int>(albedo.width), type, out.pixels.data());
    cv::GaussianBlur(a, b, cv::Size(0, 0), sigma, sigma, cv::BORDER_REFLECT);
    return out;
  };
  m.albedo_blur = blur_albedo(options.stretch_blur_mm);
  for (std::size_t k = 0; k < np; ++k) {
    const double mm = options.profiles[k].unfold_mm;
    if (!(mm > 0)) continue;
    auto it = std::find_if(m.unfolds.begin(), m.unfolds.end(), [&](const Impl::Unfold& u) { return u.mm == mm; });
    if (it == m.unfolds.end()) {
      Impl::Unfold u;
      u.mm = mm;
      u.albedo_blur = blur_albedo(mm);
      cv::Mat blur;
      const double sigma = std::max(0.5, mm * m.ppm);
      cv::GaussianBlur(src, blur, cv::Size(0, 0), sigma, sigma, cv::BORDER_REFLECT);
      u.detail.resize(static_cast<std::size_t>(W) * H);
      for (std::size_t i = 0; i < u.detail.size(); ++i) u.detail[i] = displacement.pixels[i] - blur.ptr<float>()[i];
      m.unfolds.push_back(std::move(u));
      it = m.unfolds.end() - 1;
    }
    it->layers.push_back(static_cast<Index>(k));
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
  const VectorXf stretch = vertex_stretch(m.neutral, strain);
  const Index W = m.displacement.width, H = m.displacement.height;
  const Index nl = static_cast<Index>(m.layers.size());

  FurrowMaps out;
  out.height = ImageF(H, W, 1, ColorSpace::data, 0.0f);
  out.strain = ImageF(H, W, 1, ColorSpace::data, 0.0f);
  out.stretch = ImageF(H, W, 1, ColorSpace::data, 0.0f);
  out.orientation = ImageF(H, W, 2, ColorSpace::data, 0.0f);
  ImageF darkening(H, W, 1, ColorSpace::data, 0.0f);
  // Per unfold scale: the weight of its regions where the skin is stretched.
  std::vector<ImageF> unfold(m.unfolds.size(), ImageF(H, W, 1, ColorSpace::data, 0.0f));

  const std::uint64_t key = splitmix(o.seed ^ splitmix(salt + 0x51ed27ull));
  std::vector<Impulses> impulses(static_cast<std::size_t>(nl));
  double min_onset = 1.0;
  std::vector<Index> stretch_layers;  // the folds that stretch deepens
  for (Index k = 0; k < nl; ++k) {
    const Layer& l = m.layers[static_cast<std::size_t>(k)];
    if (l.by_stretch) {
      if (m.weight.col(k).maxCoeff() > 0) stretch_layers.push_back(k);
      continue;
    }
    min_onset = std::min(min_onset, l.onset);
    if (!l.fold && l.depth_units + l.darkening > 0 && m.weight.col(k).maxCoeff() > 0)
      impulses[static_cast<std::size_t>(k)] =
          make_impulses(W, H, l.cell, o.impulses_per_cell, key ^ splitmix(static_cast<std::uint64_t>(k) + 1));
  }

  const TexelRef* refs = m.texels.texel_data();
  tbb::parallel_for(Index{0}, H, [&](Index y) {
    std::vector<float> w(static_cast<std::size_t>(nl));
    for (Index x = 0; x < W; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * W + x;
      const TexelRef r = refs[i];
      if (r.triangle < 0) continue;
      const auto& v = m.texels.triangle_vertices(r.triangle);
      const float b0 = 1.0f - r.b1 - r.b2;
      out.stretch.pixels[i] = b0 * stretch[v[0]] + r.b1 * stretch[v[1]] + r.b2 * stretch[v[2]];
      if (out.stretch.pixels[i] > 0) {
        for (std::size_t u = 0; u < m.unfolds.size(); ++u) {
          float wu = 0;
          for (const Index k : m.unfolds[u].layers) wu += b0 * m.weight(v[0], k) + r.b1 * m.weight(v[1], k) + r.b2 * m.weight(v[2], k);
          unfold[u].pixels[i] = std::min(1.0f, wu);
        }
      }
      // Folds deepened by stretch: one crease along their line, no orientation needed.
      float h_stretch = 0, dark_stretch = 0;
      for (const Index k : stretch_layers) {
        const Layer& l = m.layers[static_cast<std::size_t>(k)];
        const float s = out.stretch.pixels[i];
        const float wk = b0 * m.weight(v[0], k) + r.b1 * m.weight(v[1], k) + r.b2 * m.weight(v[2], k);
        if (!(wk > 1e-3f) || !(s > l.onset)) continue;
        const float f = std::sqrt(std::min(1.0f, static_cast<float>((s - l.onset) / (l.full - l.onset))));
        const float dist = b0 * m.fold_distance(v[0], k) + r.b1 * m.fold_distance(v[1], k) + r.b2 * m.fold_distance(v[2], k);
        const float z = std::abs(dist) / static_cast<float>(l.sigma_fold_units);
        const float c = wk * std::exp(-0.5f * z * z) * f;
        h_stretch -= c * static_cast<float>(l.depth_units) * m.modulation[i];
        dark_stretch += c * static_cast<float>(l.darkening);
      }
      out.height.pixels[i] = h_stretch;
      darkening.pixels[i] = std::min(dark_stretch, 0.95f);
      float t6[6];
      for (int j = 0; j < 6; ++j) t6[j] = b0 * tensors(v[0], j) + r.b1 * tensors(v[1], j) + r.b2 * tensors(v[2], j);
      Eigen::Vector3f d;
      const float eps = principal_compression(t6, d);
      out.strain.pixels[i] = std::max(0.0f, eps);
      if (!(eps > min_onset)) continue;
      const auto& J = m.jacobian[static_cast<std::size_t>(r.triangle)];
      // J^T d: how fast d . X grows per texel in x and y (mesh units per texel).
      const float gx = J[0] * d.x() + J[1] * d.y() + J[2] * d.z();
      const float gy = J[3] * d.x() + J[4] * d.y() + J[5] * d.z();
      const float g = std::sqrt(gx * gx + gy * gy);
      if (!(g > 0)) continue;
      out.orientation.pixels[2 * i] = -gy / g;  // along the creases: perpendicular to the wave vector
      out.orientation.pixels[2 * i + 1] = gx / g;
      for (Index k = 0; k < nl; ++k)
        w[static_cast<std::size_t>(k)] = b0 * m.weight(v[0], k) + r.b1 * m.weight(v[1], k) + r.b2 * m.weight(v[2], k);
      float h = h_stretch, dark = dark_stretch;
      for (Index k = 0; k < nl; ++k) {
        const float wk = w[static_cast<std::size_t>(k)];
        const Layer& l = m.layers[static_cast<std::size_t>(k)];
        if (l.by_stretch || !(wk > 1e-3f) || !(eps > l.onset)) continue;
        const float f = std::sqrt(std::min(1.0f, static_cast<float>((eps - l.onset) / (l.full - l.onset))));
        float profile = 0, presence = 1, bulge = 0;
        if (l.fold) {
          const float dist = b0 * m.fold_distance(v[0], k) + r.b1 * m.fold_distance(v[1], k) + r.b2 * m.fold_distance(v[2], k);
          const float z = std::abs(dist) / static_cast<float>(l.sigma_fold_units);
          profile = std::exp(-0.5f * z * z);
        } else {
          const float kscale = static_cast<float>(2.0 * kPi / l.spacing_units);
          const float kx = kscale * gx, ky = kscale * gy;
          // The window spans window_spacings spacings across (in this texel's own texels per spacing),
          // capped by the cell along the lines (3 x 3 cells cover a radius of one cell).
          const float spacing_px = static_cast<float>(2.0 * kPi) / (kscale * g);
          const float radius = std::min(static_cast<float>(o.window_spacings) * spacing_px,
                                        static_cast<float>(impulses[static_cast<std::size_t>(k)].cell) / l.elongation);
          const float a = static_cast<float>(kWindowAtRadius) / radius;
          float psi = 0, amplitude = 0;
          phasor(impulses[static_cast<std::size_t>(k)], x + 0.5f, y + 0.5f, kx, ky, a, l.elongation, o.impulses_per_cell,
                 psi, amplitude);
          const float dpsi = static_cast<float>(kPi) - std::abs(psi);  // phase distance to the valley
          const float z = dpsi / static_cast<float>(l.sigma_phase);
          profile = std::exp(-0.5f * z * z);
          const float t = static_cast<float>(l.threshold);
          presence = smoothstep(amplitude, t - 0.25f, t + 0.25f);
          if (l.undulation > 0) {
            // the sinusoid whose extra length takes up the excess strain: crest at psi = 0, valley at pi
            const float excess = std::min(static_cast<float>(l.full), eps) - static_cast<float>(l.onset);
            bulge = static_cast<float>(l.undulation * l.spacing_units / kPi) * std::sqrt(excess) * std::cos(psi);
          }
        }
        const float c = wk * profile * presence * f;
        h += (wk * presence * bulge - c * static_cast<float>(l.depth_units)) * m.modulation[i];
        dark += c * static_cast<float>(l.darkening);
      }
      out.height.pixels[i] = h;
      darkening.pixels[i] = std::min(dark, 0.95f);
    }
  });

  // Displacement: the neutral's, its detail smoothed where stretched, plus the creases.
  out.displacement = m.displacement;
  for (std::size_t i = 0; i < out.displacement.pixels.size(); ++i) {
    const float s = std::min(1.0f, out.stretch.pixels[i] / static_cast<float>(o.stretch_full));
    float detail = m.detail[i];
    for (std::size_t u = 0; u < m.unfolds.size(); ++u) detail += unfold[u].pixels[i] * (m.unfolds[u].detail[i] - detail);
    out.displacement.pixels[i] += out.height.pixels[i] - static_cast<float>(o.stretch_smoothing) * s * detail;
  }

  // Albedo, at its own resolution: lightened where stretched, darkened in the creases; texels neither
  // touches keep their values exactly.
  out.albedo = m.albedo;
  {
    const bool srgb = m.albedo.color_space == ColorSpace::srgb;
    const Index aw = m.albedo.width, ah = m.albedo.height, ac = m.albedo.channels;
    const bool same = aw == W && ah == H;
    tbb::parallel_for(Index{0}, ah, [&](Index y) {
      for (Index x = 0; x < aw; ++x) {
        float dk, st, uf[4] = {0, 0, 0, 0};
        const std::size_t nu = std::min<std::size_t>(m.unfolds.size(), 4);
        if (same) {
          dk = darkening.pixels[static_cast<std::size_t>(y) * W + x];
          st = out.stretch.pixels[static_cast<std::size_t>(y) * W + x];
          for (std::size_t u = 0; u < nu; ++u) uf[u] = unfold[u].pixels[static_cast<std::size_t>(y) * W + x];
        } else {
          const float u = (x + 0.5f) / aw, vv = 1.0f - (y + 0.5f) / ah;
          sample_bilinear(darkening, u, vv, &dk);
          sample_bilinear(out.stretch, u, vv, &st);
          for (std::size_t k = 0; k < nu; ++k) sample_bilinear(unfold[k], u, vv, &uf[k]);
        }
        const float light = static_cast<float>(o.stretch_lightening) * std::min(1.0f, st / static_cast<float>(o.stretch_full));
        if (!(dk > 0) && !(light > 0)) continue;
        const std::size_t p = (static_cast<std::size_t>(y) * aw + x) * static_cast<std::size_t>(ac);
        for (Index c = 0; c < 3; ++c) {
          float lin = m.albedo_linear.pixels[p + c];
          float blur = m.albedo_blur.pixels[p + c];
          for (std::size_t u = 0; u < nu; ++u) blur += uf[u] * (m.unfolds[u].albedo_blur.pixels[p + c] - blur);
          if (blur > lin) lin += light * (blur - lin);
          lin *= 1.0f - std::min(0.95f, dk * kCreaseTint[c]);
          out.albedo.pixels[p + c] = srgb ? linear_to_srgb(lin) : lin;
        }
      }
    });
  }
  return out;
}

}  // namespace furrow
