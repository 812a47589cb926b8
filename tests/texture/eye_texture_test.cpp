// The procedural iris and sclera (texture/eye_texture.h): melanin takes the iris from blue to dark
// brown, the pupil is black, the limbal ring and crypts are darker, the pattern is the seed's, and the
// parameters are checked.
#include <furrow/texture/eye_texture.h>

#include "support/expect.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace furrow {
namespace {

// The iris' mean albedo over a ring of radii [r0, r1].
Eigen::Vector3d ring_mean(const EyeTextureParameters& p, double r0, double r1) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (int i = 0; i < 40; ++i)
    for (int k = 0; k < 720; ++k) {
      sum += iris_albedo(r0 + (r1 - r0) * (i + 0.5) / 40, 2 * std::numbers::pi * k / 720, p).cast<double>();
      ++n;
    }
  return sum / n;
}

double luminance(const Eigen::Vector3d& c) { return 0.2126 * c.x() + 0.7152 * c.y() + 0.0722 * c.z(); }

TEST(EyeTexture, MelaninTakesTheIrisFromBlueToDarkBrown) {
  EyeTextureParameters p;
  double last = 1e9;
  for (const double m : {0.0, 0.15, 0.3, 0.5, 0.7, 1.0}) {
    p.iris_melanin = m;
    const Eigen::Vector3d c = ring_mean(p, 0.45, 0.8);
    std::printf("[eye texture] melanin %.2f: ciliary zone mean (%.3f, %.3f, %.3f)\n", m, c.x(), c.y(), c.z());
    EXPECT_LT(luminance(c), last) << "darker with more melanin";
    last = luminance(c);
    if (m == 0.0) EXPECT_GT(c.z(), 1.3 * c.x()) << "blue";
    if (m == 1.0) {
      EXPECT_GT(c.x(), 2.0 * c.z()) << "brown";
      EXPECT_LT(luminance(c), 0.06);
    }
  }
}

TEST(EyeTexture, PupilRingsAndCrypts) {
  EyeTextureParameters p;
  p.pupil = 0.35;
  for (int k = 0; k < 36; ++k) {
    const double t = 2 * std::numbers::pi * k / 36;
    EXPECT_LT(iris_albedo(0.34, t, p).maxCoeff(), 0.01f) << "the pupil is black";
  }
  const double mid = luminance(ring_mean(p, 0.6, 0.75)), limbus = luminance(ring_mean(p, 0.95, 1.0));
  EXPECT_LT(limbus, 0.7 * mid) << "the limbal ring is darker";
  p.limbal_ring = 0;
  EXPECT_NEAR(luminance(ring_mean(p, 0.95, 1.0)), mid, 0.35 * mid) << "without it, not";
  // the ciliary zone varies along theta (fibres and crypts), by more than a few percent
  p = EyeTextureParameters{};
  double lo = 1e9, hi = 0;
  for (int k = 0; k < 720; ++k) {
    const double l = luminance(iris_albedo(0.7, 2 * std::numbers::pi * k / 720, p).cast<double>());
    lo = std::min(lo, l);
    hi = std::max(hi, l);
  }
  EXPECT_GT(hi / lo, 1.5) << "fibres and crypts";
}

TEST(EyeTexture, TheSeedDrawsThePattern) {
  EyeTextureParameters a, b;
  b.seed = 7;
  int differ = 0;
  for (int k = 0; k < 360; ++k) {
    const double t = 2 * std::numbers::pi * k / 360;
    EXPECT_EQ(iris_albedo(0.7, t, a), iris_albedo(0.7, t, a)) << "deterministic";
    differ += (iris_albedo(0.7, t, a) - iris_albedo(0.7, t, b)).norm() > 1e-3f;
  }
  EXPECT_GT(differ, 180) << "another seed, another iris";
}

TEST(EyeTexture, ScleraIsWhiteWithVesselsTowardsTheCorners) {
  EyeTextureParameters p;
  double red = 0, at_limbus = 0;
  for (int k = 0; k < 3600; ++k) {
    const double t = 2 * std::numbers::pi * k / 3600;
    const Eigen::Vector3f c = sclera_albedo(0.8, t, p), l = sclera_albedo(0.2, t, p);
    EXPECT_GT(c.minCoeff(), 0.05f);
    EXPECT_LE(c.maxCoeff(), 1.0f);
    red = std::max(red, static_cast<double>(c.x() - c.z()));
    at_limbus = std::max(at_limbus, static_cast<double>(l.x() - l.z()));
  }
  EXPECT_GT(red, 0.15) << "vessels near the corners";
  EXPECT_LT(at_limbus, red) << "fainter near the limbus";
  p.vessels = 0;
  for (int k = 0; k < 360; ++k)
    EXPECT_LT(sclera_albedo(0.8, 2 * std::numbers::pi * k / 360, p).x() - sclera_albedo(0.8, 0, p).x(), 1e-6f)
        << "no vessels";
}

TEST(EyeTexture, BadParametersAreNamed) {
  EyeTextureParameters p;
  p.iris_melanin = 1.5;
  test::expect_invalid([&] { validate(p); }, "iris_melanin must be in [0");
  p = EyeTextureParameters{};
  p.pupil = 0.05;
  test::expect_invalid([&] { validate(p); }, "pupil must be in [0.1");
  p = EyeTextureParameters{};
  p.iris_angle_deg = std::nan("");
  test::expect_invalid([&] { validate(p); }, "iris_angle_deg");
}

}  // namespace
}  // namespace furrow
