#include <furrow/texture/eye_texture.h>

#include <furrow/core/error.h>
#include <furrow/core/hash.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

namespace furrow {
namespace {

constexpr double kEyeTwoPi = 2 * std::numbers::pi;

// A uniform number in [0, 1) from a seed and two integers.
double eye_hash(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0) {
  return static_cast<double>(splitmix64(seed ^ splitmix64(a * 0x9E37u + splitmix64(b))) >> 11) * 0x1.0p-53;
}

double eye_smoothstep(double lo, double hi, double x) {
  const double t = std::clamp((x - lo) / (hi - lo), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

// Value noise of period `cycles` over theta in [0, 2 pi): smooth (cubic) between `cycles` random
// knots, in [0, 1].
double eye_noise(double theta, int cycles, std::uint64_t seed, std::uint64_t channel) {
  const double x = theta / kEyeTwoPi * cycles;
  const double f = std::floor(x);
  const double t = x - f;
  const auto knot = [&](double k) {
    const auto i = static_cast<std::int64_t>(k);
    const auto wrapped = static_cast<std::uint64_t>(((i % cycles) + cycles) % cycles);
    return eye_hash(seed, channel, wrapped);
  };
  const double s = t * t * (3 - 2 * t);
  return knot(f) * (1 - s) + knot(f + 1) * s;
}

// The shortest signed difference of two angles, in (-pi, pi].
double eye_angle_diff(double a, double b) {
  double d = std::fmod(a - b, kEyeTwoPi);
  if (d > std::numbers::pi) d -= kEyeTwoPi;
  if (d <= -std::numbers::pi) d += kEyeTwoPi;
  return d;
}

Eigen::Vector3d eye_stroma(double melanin) {
  static const Eigen::Vector3d S(0.30, 0.40, 0.55), k(1.0, 1.43, 2.57);
  return S.cwiseProduct((-1.6 * std::clamp(melanin, 0.0, 1.5) * k).array().exp().matrix());
}

void eye_check(double v, double lo, double hi, bool open_hi, const char* name) {
  require(std::isfinite(v) && v >= lo && (open_hi ? v < hi : v <= hi),
          std::string("eye texture: ") + name + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) +
              (open_hi ? ")" : "]") + "; found " + std::to_string(v));
}

}  // namespace

void validate(const EyeTextureParameters& p) {
  eye_check(p.iris_melanin, 0, 1, false, "iris_melanin");
  eye_check(p.pupil, 0.1, 0.7, false, "pupil");
  eye_check(p.iris_angle_deg, 20, 40, false, "iris_angle_deg");
  eye_check(p.central_pigment, 0, 1, false, "central_pigment");
  eye_check(p.limbal_ring, 0, 1, true, "limbal_ring");
  eye_check(p.sclera_tint, 0, 1, false, "sclera_tint");
  eye_check(p.vessels, 0, 1, false, "vessels");
}

Eigen::Vector3f iris_albedo(double r, double theta, const EyeTextureParameters& p) {
  if (r < p.pupil) return Eigen::Vector3f::Constant(0.004f);
  const std::uint64_t seed = splitmix64(p.seed ^ 0x1815u);
  const double s = std::clamp((r - p.pupil) / std::max(1 - p.pupil, 1e-6), 0.0, 1.0);  // pupil 0 .. limbus 1
  // the collarette: a zig-zag ring about a third of the way out
  const double collarette = 0.30 + 0.07 * (eye_noise(theta, 9, seed, 1) - 0.5) + 0.04 * (eye_noise(theta, 23, seed, 2) - 0.5);
  const double inner = 1 - eye_smoothstep(collarette - 0.03, collarette + 0.03, s);  // 1 in the pupillary zone
  double melanin = p.iris_melanin + inner * 0.35 * (1 - p.iris_melanin) * p.central_pigment;
  // crypts: irregular, radially elongated pits in the ciliary zone and along the collarette, darker
  double crypt = 0;
  const int crypts = 6 + static_cast<int>(eye_hash(seed, 3) * 11);
  for (int k = 0; k < crypts; ++k) {
    const double ks = collarette + 0.02 + eye_hash(seed, 4, k) * (0.85 - collarette);
    const double kt = eye_hash(seed, 5, k) * kEyeTwoPi;
    const double len = 0.03 + eye_hash(seed, 6, k) * 0.10, width = 0.015 + eye_hash(seed, 7, k) * 0.04;
    const double depth = 0.4 + 0.6 * eye_hash(seed, 11, k);
    const double ds = (s - ks) / len, dt = eye_angle_diff(theta, kt) * std::max(r, 0.2) / width;
    crypt = std::max(crypt, depth * std::exp(-(ds * ds + dt * dt)));
  }
  Eigen::Vector3d a = eye_stroma(melanin + 0.2 * crypt);
  // radial fibres: ridges along r (|noise - 1/2| at 40 to 180 cycles), their phase drifting outwards
  const double drift = s;
  const auto ridge = [&](int cycles, double phase, std::uint64_t channel) {
    return 1 - 2 * std::abs(eye_noise(theta + phase, cycles, seed, channel) - 0.5);
  };
  const double fibres = 0.45 * ridge(40, 0.04 * drift, 8) + 0.35 * ridge(90, -0.025 * drift, 9) + 0.2 * ridge(180, 0.015 * drift, 10);
  double shade = 1 + 0.8 * (fibres - 0.5);
  shade *= 1 - 0.35 * crypt;
  // the collarette's ridge, lighter
  shade *= 1 + 0.15 * std::exp(-std::pow((s - collarette) / 0.03, 2));
  // the pupillary ruff and the limbal ring, darker
  shade *= 1 - 0.7 * (1 - eye_smoothstep(0.0, 0.03 / std::max(1 - p.pupil, 1e-6), s));
  shade *= 1 - p.limbal_ring * eye_smoothstep(0.8, 1.0, s);
  a *= std::max(shade, 0.0);
  return a.cwiseMin(1.0).cast<float>();
}

Eigen::Vector3f sclera_albedo(double a_in, double theta, const EyeTextureParameters& p) {
  const double a = std::clamp(a_in, 0.0, 1.0);
  const std::uint64_t seed = splitmix64(p.seed ^ 0x5c1e7u);
  const Eigen::Vector3d white(0.66, 0.62, 0.58), tinted(0.56, 0.45, 0.40), vessel(0.45, 0.10, 0.08);
  Eigen::Vector3d c = white + (tinted - white) * (std::pow(a, 1.5) * p.sclera_tint);
  const int count = 8 + static_cast<int>(eye_hash(seed, 1) * 7);
  double v = 0;
  for (int k = 0; k < count; ++k) {
    const double start = 0.15 + eye_hash(seed, 2, k) * 0.5;  // where it ends towards the limbus
    if (a < start) continue;
    // the vessel's azimuth wanders with a (two sine waves of random phase)
    const double t0 = eye_hash(seed, 3, k) * kEyeTwoPi;
    const double wander = 0.12 * std::sin(7.0 * a + kEyeTwoPi * eye_hash(seed, 4, k)) + 0.05 * std::sin(17.0 * a + kEyeTwoPi * eye_hash(seed, 5, k));
    const double half_width = 0.004 + eye_hash(seed, 6, k) * 0.005;
    // theta distances shrink towards the axis: measure them along the sphere at the eye's angle
    const double along = eye_angle_diff(theta, t0 + wander) * std::sin(0.7 + 0.87 * a);
    v = std::max(v, std::exp(-std::pow(along / half_width, 2)) * eye_smoothstep(start, start + 0.1, a));
  }
  c += (vessel - c) * (p.vessels * a * v);
  // the limbus: the iris' edge fades into the sclera over a few degrees
  c *= 1 - 0.35 * p.limbal_ring * (1 - eye_smoothstep(0.0, 0.08, a));
  return c.cast<float>();
}

}  // namespace furrow
