#include <furrow/render/environment.h>

#include "support/expect.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace furrow {
namespace {

ImageF gradient_map(Index w, Index h) {
  ImageF m(h, w, 3, ColorSpace::linear);
  for (Index y = 0; y < h; ++y)
    for (Index x = 0; x < w; ++x) {
      m.at(y, x, 0) = 0.1f + x / float(w);
      m.at(y, x, 1) = 0.2f + y / float(h);
      m.at(y, x, 2) = 0.3f;
      if (x == 3 && y == 2)
        for (Index c = 0; c < 3; ++c) m.at(y, x, c) = 50.0f;  // one bright "sun" pixel
    }
  return m;
}

Eigen::Vector3d uniform_sphere(std::mt19937_64& g) {
  std::uniform_real_distribution<double> u(0, 1);
  const double z = 1 - 2 * u(g), phi = 2 * M_PI * u(g), r = std::sqrt(std::max(0.0, 1 - z * z));
  return {r * std::cos(phi), z, r * std::sin(phi)};
}

TEST(Environment, MappingMatchesTheDocumentedConvention) {
  const Environment e(gradient_map(16, 8));
  // straight up is v = 1, straight down v = 0; +X is u = 0.5, +Z is u = 0.75
  EXPECT_NEAR(e.map_coordinates({0, 1, 0}).y(), 1.0, 1e-12);
  EXPECT_NEAR(e.map_coordinates({0, -1, 0}).y(), 0.0, 1e-12);
  EXPECT_NEAR(e.map_coordinates({1, 0, 0}).x(), 0.5, 1e-12);
  EXPECT_NEAR(e.map_coordinates({0, 0, 1}).x(), 0.75, 1e-12);
  for (double u : {0.05, 0.3, 0.77})
    for (double v : {0.1, 0.5, 0.93}) {
      const Eigen::Vector2d back = e.map_coordinates(e.direction(u, v));
      EXPECT_NEAR(back.x(), u, 1e-12);
      EXPECT_NEAR(back.y(), v, 1e-12);
    }
  // a pixel centre reads back exactly its value (bilinear lookups)
  const ImageF m = gradient_map(16, 8);
  const Eigen::Vector3f c = e.eval(e.direction((5 + 0.5) / 16, 1 - (6 + 0.5) / 8));
  EXPECT_NEAR(c.x(), m.at(6, 5, 0), 1e-5);
  EXPECT_NEAR(c.y(), m.at(6, 5, 1), 1e-5);
}

TEST(Environment, RotationTurnsTheMapAboutY) {
  const ImageF m = gradient_map(16, 8);
  const Environment a(m, 1.0f, 0.0), b(m, 1.0f, 90.0);
  // b looks the map up at R_y(90) d: d = +Z reads what a reads at +X
  const Eigen::Vector3f rb = b.eval({0, 0, 1}), ra = a.eval({1, 0, 0});
  EXPECT_NEAR((rb - ra).norm(), 0, 1e-5);
  EXPECT_NEAR(b.pdf({0, 0, 1}), a.pdf({1, 0, 0}), 1e-9);
}

TEST(Environment, DensityIntegratesToOneAndSamplesFollowIt) {
  const Environment e(gradient_map(32, 16), 2.0f, 30.0);
  std::mt19937_64 g(7);
  const int n = 400000;
  double integral = 0;
  Eigen::Vector3d radiance_uniform = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d d = uniform_sphere(g);
    integral += e.pdf(d) * 4 * M_PI;
    radiance_uniform += e.eval(d).cast<double>() * 4 * M_PI;
  }
  EXPECT_NEAR(integral / n, 1.0, 0.01);
  // E[L / pdf] under importance sampling equals the integral of L over the sphere
  std::uniform_real_distribution<double> u(0, 1);
  Eigen::Vector3d radiance_is = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    const EnvironmentSample s = e.sample(u(g), u(g));
    ASSERT_GT(s.pdf, 0);
    EXPECT_NEAR(s.pdf, e.pdf(s.direction), 1e-6 * s.pdf);
    radiance_is += e.eval(s.direction).cast<double>() / s.pdf;
  }
  radiance_is /= n;
  radiance_uniform /= n;
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(radiance_is[c], radiance_uniform[c], 0.03 * radiance_uniform[c]) << c;
  // the sun pixel, 1/512 of the map's pixels but about a tenth of its sin-weighted luminance, draws
  // about a tenth of the samples
  int near_sun = 0;
  const Eigen::Vector3d sun = e.direction((3 + 0.5) / 32, 1 - (2 + 0.5) / 16);
  for (int i = 0; i < 10000; ++i) near_sun += e.sample(u(g), u(g)).direction.dot(sun) > 0.98;
  EXPECT_GT(near_sun, 700);
}

// A lamp of one bright pixel on a dark map: the samples' L / pdf stays within a small factor of the
// map's integral everywhere, including the dark pixels that the bilinear lookup lights with up to half
// the lamp. A density of whole pixels gives those pixels their own low probability, and their rare
// samples weigh hundreds of times the integral: the fireflies of a studio lamp.
TEST(Environment, SamplesFollowTheBilinearLookupAroundALamp) {
  ImageF map(32, 64, 3, ColorSpace::linear, 0.01f);
  for (Index c = 0; c < 3; ++c) map.at(12, 20, c) = 200.0f;
  const Environment e(map);
  std::mt19937_64 g(3);
  std::uniform_real_distribution<double> u(0, 1);
  const int n = 200000;
  double integral = 0, worst = 0;
  for (int i = 0; i < n; ++i) {
    const EnvironmentSample s = e.sample(u(g), u(g));
    const double l = s.radiance.cast<double>().mean() / s.pdf;
    integral += l;
    worst = std::max(worst, l);
  }
  integral /= n;
  EXPECT_LT(worst, 8 * integral) << "integral " << integral;
  // and the lamp's neighbours are sampled: directions a quarter pixel outside the lamp pixel
  const Eigen::Vector3d beside = e.direction((20 - 0.25) / 64.0, 1 - (12 + 0.5) / 32.0);
  EXPECT_GT(e.eval(beside).x(), 40.0f);
  EXPECT_GT(e.pdf(beside), 0.1 * e.pdf(e.direction((20 + 0.5) / 64.0, 1 - (12 + 0.5) / 32.0)));
}

// with() shares the map's pixels and tables and gives, bit for bit, what a fresh construction at that
// strength and rotation gives: the same radiance, density and samples.
TEST(Environment, WithIsAFreshConstructionAtAnotherStrengthAndRotation) {
  const ImageF m = gradient_map(32, 16);
  const Environment base(m);
  std::mt19937_64 g(5);
  std::uniform_real_distribution<double> u(0, 1);
  for (const auto& [strength, rotation] : {std::pair{1.0f, 0.0}, {0.37f, 123.0}, {2.5f, -40.0}, {0.0f, 10.0}}) {
    const Environment fresh(m, strength, rotation);
    const Environment shared = base.with(strength, rotation);
    EXPECT_EQ(shared.strength(), strength);
    EXPECT_EQ(shared.rotation_deg(), rotation);
    for (int i = 0; i < 200; ++i) {
      const Eigen::Vector3d d = uniform_sphere(g);
      ASSERT_EQ(fresh.eval(d), shared.eval(d));
      ASSERT_EQ(fresh.pdf(d), shared.pdf(d));
      const double u1 = u(g), u2 = u(g);
      const EnvironmentSample a = fresh.sample(u1, u2), b = shared.sample(u1, u2);
      ASSERT_EQ(a.direction, b.direction);
      ASSERT_EQ(a.radiance, b.radiance);
      ASSERT_EQ(a.pdf, b.pdf);
    }
    // the radiance scales with the strength, the density does not
    const Eigen::Vector3d d(0.3, 0.5, -0.81);
    EXPECT_NEAR(fresh.eval(d).x(), strength * Environment(m, 1.0f, rotation).eval(d).x(), 1e-6f * (1 + strength));
    EXPECT_EQ(fresh.pdf(d), Environment(m, 1.0f, rotation).pdf(d));
  }
  test::expect_invalid([&] { (void)base.with(-1.0f, 0.0); }, "strength");
  test::expect_invalid([&] { (void)Environment::constant({1, 1, 1}).with(1.0f, 0.0); }, "needs a map");
}

TEST(Environment, ConstantAndBadMaps) {
  const Environment c = Environment::constant({0.5f, 0.5f, 0.5f});
  EXPECT_NEAR(c.pdf({0, 1, 0}), 1 / (4 * M_PI), 1e-15);
  EXPECT_EQ(c.eval({1, 0, 0}).x(), 0.5f);
  ImageF bad(4, 8, 3, ColorSpace::linear, 1.0f);
  bad.at(1, 2, 1) = -1;
  EXPECT_EQ(Environment(bad).eval(Environment(bad).direction(2.5 / 8, 1 - 1.5 / 4)).y(), 0.0f) << "negative reads 0";
  bad.at(1, 2, 1) = std::nanf("");
  test::expect_invalid([&] { Environment e(bad); }, "pixel (2, 1) channel 1 is not finite");
  test::expect_invalid([&] { Environment e(ImageF(1, 8, 3, ColorSpace::linear)); }, "at least 2 x 2");
  test::expect_invalid([&] { Environment e(ImageF(4, 8, 1, ColorSpace::linear)); }, "3 or 4 channels");
  test::expect_invalid([&] { Environment e(ImageF(4, 8, 3, ColorSpace::linear), -1.0f); }, "strength");
}

}  // namespace
}  // namespace furrow
