#include <furrow/core/detail/constants.h>
#include <furrow/render/hair_bsdf.h>

#include "support/expect.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <vector>

namespace furrow {
namespace {
// Own namespace: CMake's unity builds compile this file together with the other render tests.
namespace hair_bsdf_test {
using detail::kPi;

struct Random {
  std::mt19937_64 engine;
  std::uniform_real_distribution<double> unit{0.0, 1.0};
  explicit Random(std::uint64_t seed) : engine(seed) {}
  double operator()() { return unit(engine); }
};

// The point of the unit sphere at (u1, u2) in [0, 1)^2, uniformly distributed (density 1 / (4 pi)).
Eigen::Vector3d uniform_sphere(double u1, double u2) {
  const double z = 1 - 2 * u1, r = std::sqrt(std::max(0.0, 1 - z * z)), phi = 2 * kPi * u2;
  return {r * std::cos(phi), r * std::sin(phi), z};
}

HairBsdfParameters parameters(double beta_m, double beta_n, const Eigen::Vector3d& sigma_a = Eigen::Vector3d::Zero()) {
  HairBsdfParameters p;
  p.beta_m = beta_m;
  p.beta_n = beta_n;
  p.sigma_a = sigma_a;
  return p;
}

// Uniform sphere Monte Carlo of the integral of g(wi) over the sphere, stratified: one jittered
// uniform sample in each cell of a rows x cols grid over (z, azimuth).
Eigen::Vector3d sphere_integral(const std::function<Eigen::Vector3d(const Eigen::Vector3d&)>& g, int rows, int cols,
                                Random& random) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) sum += g(uniform_sphere((i + random()) / rows, (j + random()) / cols));
  return sum * (4 * kPi / (static_cast<double>(rows) * cols));
}

// A smooth incident radiance: a constant, a term along the fibre and an exponential lobe.
Eigen::Vector3d radiance(const Eigen::Vector3d& wi) {
  const Eigen::Vector3d d = Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
  return Eigen::Vector3d(1.0, 0.8, 0.6) * (1 + 2 * wi.x() * wi.x()) +
         Eigen::Vector3d(2.0, 1.5, 1.0) * std::exp(4 * (wi.dot(d) - 1));
}

// White furnace (sigma_a = 0): S(wo, .) integrates to 1 over the sphere. Each (wo, h) is drawn at
// random (wo uniform on the sphere, h uniform in [-1, 1]) and integrated with 25,000 stratified
// uniform directions: 200,000 evaluations per roughness pair.
TEST(HairBsdf, WhiteFurnaceIntegratesToOne) {
  Random random(1);
  for (double beta_m : {0.2, 0.5, 0.8})
    for (double beta_n : {0.2, 0.5, 0.8}) {
      double mean = 0;
      for (int k = 0; k < 8; ++k) {
        const HairBsdf bsdf(parameters(beta_m, beta_n), -1 + 2 * random());
        const Eigen::Vector3d wo = uniform_sphere(random(), random());
        const Eigen::Vector3d e =
            sphere_integral([&](const Eigen::Vector3d& wi) { return bsdf.eval(wo, wi); }, 125, 200, random);
        EXPECT_NEAR(e.x(), e.z(), 1e-12);
        EXPECT_NEAR(e.y(), 1.0, 0.05) << "beta_m " << beta_m << " beta_n " << beta_n << " h " << bsdf.h() << " wo "
                                      << wo.transpose();
        mean += e.y() / 8;
      }
      EXPECT_NEAR(mean, 1.0, 0.02) << "beta_m " << beta_m << " beta_n " << beta_n;
    }
}

// pbrt-v3's SamplingWeights test: without absorption eval / pdf = sum_p A_p = 1 in every channel.
TEST(HairBsdf, SampleWeightsAreOneWithoutAbsorption) {
  Random random(2);
  int valid = 0, total = 0;
  for (double beta_m = 0.2; beta_m <= 1.0001; beta_m += 0.2)
    for (double beta_n = 0.2; beta_n <= 1.0001; beta_n += 0.2) {
      HairBsdfParameters p = parameters(beta_m, beta_n);
      for (int i = 0; i < 2000; ++i) {
        p.alpha_deg = -10 + 20 * random();
        const HairBsdf bsdf(p, -1 + 2 * random());
        const Eigen::Vector3d wo = uniform_sphere(random(), random());
        const HairBsdf::Sample s = bsdf.sample(wo, random(), random(), random(), random());
        ++total;
        if (!s.valid) continue;
        ++valid;
        ASSERT_NEAR(s.wi.norm(), 1.0, 1e-12);
        for (int c = 0; c < 3; ++c) ASSERT_NEAR(s.weight[c], 1.0, 1e-3) << "beta_m " << beta_m << " beta_n " << beta_n;
      }
    }
  EXPECT_GE(valid, total * 99 / 100);
}

// The sample's density is pdf(wo, wi) and its weight eval / pdf; the density integrates to 1.
TEST(HairBsdf, SamplePdfMatchesPdfAndIntegratesToOne) {
  Random random(3);
  const Eigen::Vector3d brown = hair_absorption_from_melanin(1.3, 0.2);
  for (double beta : {0.2, 0.3, 0.7}) {
    const HairBsdfParameters p = parameters(beta, beta, brown);
    for (int i = 0; i < 3000; ++i) {
      const HairBsdf bsdf(p, -1 + 2 * random());
      const Eigen::Vector3d wo = uniform_sphere(random(), random());
      const HairBsdf::Sample s = bsdf.sample(wo, random(), random(), random(), random());
      if (!s.valid) continue;
      const double pdf = bsdf.pdf(wo, s.wi);
      ASSERT_NEAR(s.pdf, pdf, 1e-6 * pdf);
      const Eigen::Vector3d f = bsdf.eval(wo, s.wi);
      for (int c = 0; c < 3; ++c) ASSERT_NEAR(s.weight[c], f[c] / pdf, 1e-6 * f[c] / pdf + 1e-300);
    }
  }
  for (double beta_m : {0.2, 0.5})
    for (double beta_n : {0.3, 0.8}) {
      const HairBsdfParameters p = parameters(beta_m, beta_n, brown);
      for (int k = 0; k < 4; ++k) {
        const HairBsdf bsdf(p, -1 + 2 * random());
        const Eigen::Vector3d wo = uniform_sphere(random(), random());
        const auto density = [&](const Eigen::Vector3d& wi) { return Eigen::Vector3d::Constant(bsdf.pdf(wo, wi)); };
        const double integral = sphere_integral(density, 125, 200, random)[0];
        EXPECT_NEAR(integral, 1.0, 0.03) << "beta_m " << beta_m << " beta_n " << beta_n << " h " << bsdf.h();
      }
    }
}

// Importance sampling and uniform sampling estimate the same reflected radiance for brown hair.
TEST(HairBsdf, ImportanceAndUniformEstimatesAgree) {
  Random random(4);
  const Eigen::Vector3d brown = hair_absorption_from_melanin(1.3, 0);
  for (const auto& [beta_m, beta_n] : {std::pair{0.3, 0.3}, std::pair{0.5, 0.7}}) {
    HairBsdfParameters p = parameters(beta_m, beta_n, brown);
    p.alpha_deg = 3;
    for (int k = 0; k < 4; ++k) {
      const HairBsdf bsdf(p, -1 + 2 * random());
      const Eigen::Vector3d wo = uniform_sphere(random(), random());
      const Eigen::Vector3d uniform = sphere_integral(
          [&](const Eigen::Vector3d& wi) { return Eigen::Vector3d(bsdf.eval(wo, wi).cwiseProduct(radiance(wi))); }, 125,
          200, random);
      Eigen::Vector3d importance = Eigen::Vector3d::Zero();
      const int n = 40000;
      for (int i = 0; i < n; ++i) {
        const HairBsdf::Sample s = bsdf.sample(wo, random(), random(), random(), random());
        if (s.valid) importance += s.weight.cwiseProduct(radiance(s.wi));
      }
      importance /= n;
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(importance[c], uniform[c], 0.03 * uniform[c])
            << "channel " << c << " beta_m " << beta_m << " beta_n " << beta_n << " h " << bsdf.h() << " wo "
            << wo.transpose();
    }
  }
}

// Melanin absorbs: black hair keeps little more than the R lobe, more eumelanin is darker, and brown
// hair absorbs blue more than red. Uniform sphere estimates over random (wo, h, wi), the same random
// numbers for every concentration (S decreases with sigma_a sample by sample).
TEST(HairBsdf, MelaninDarkensTheFibre) {
  const auto albedo = [](const Eigen::Vector3d& sigma_a) {
    Random random(5);
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    const int n = 60000;
    for (int i = 0; i < n; ++i) {
      const HairBsdf bsdf(parameters(0.3, 0.3, sigma_a), -1 + 2 * random());
      const Eigen::Vector3d wo = uniform_sphere(random(), random());
      sum += bsdf.eval(wo, uniform_sphere(random(), random()));
    }
    return Eigen::Vector3d(sum * (4 * kPi / n));
  };
  const Eigen::Vector3d black = albedo(hair_absorption_from_melanin(8, 0));
  EXPECT_LT(black.maxCoeff(), 0.2) << black.transpose();
  EXPECT_GT(black.minCoeff(), 0.02) << black.transpose();
  double previous = std::numeric_limits<double>::infinity();
  for (double eumelanin : {0.0, 0.3, 1.3, 3.0, 8.0}) {
    const Eigen::Vector3d a = albedo(hair_absorption_from_melanin(eumelanin, 0));
    EXPECT_LT(a.mean(), previous) << "eumelanin " << eumelanin;
    previous = a.mean();
  }
  const Eigen::Vector3d brown = albedo(hair_absorption_from_melanin(1.3, 0));
  EXPECT_LT(brown.z(), brown.y());
  EXPECT_LT(brown.y(), brown.x());
  EXPECT_LT(brown.x(), 0.6);
}

TEST(HairBsdf, AbsorptionFromMelaninIsLinear) {
  const Eigen::Vector3d a = hair_absorption_from_melanin(1.3, 0.5);
  EXPECT_NEAR(a.x(), 1.3 * 0.419 + 0.5 * 0.187, 1e-12);
  EXPECT_NEAR(a.y(), 1.3 * 0.697 + 0.5 * 0.4, 1e-12);
  EXPECT_NEAR(a.z(), 1.3 * 1.37 + 0.5 * 1.05, 1e-12);
  EXPECT_EQ(hair_absorption_from_melanin(0, 0), Eigen::Vector3d::Zero());
}

// The tilt moves the R lobe's peak to theta_i = -theta_o + 2 alpha (theta_o rotated by -2 alpha).
TEST(HairBsdf, CuticleTiltShiftsTheReflectionLobe) {
  HairBsdfParameters p = parameters(0.1, 0.3, hair_absorption_from_melanin(8, 0));
  p.alpha_deg = 10;
  const HairBsdf bsdf(p, 0);
  const Eigen::Vector3d wo(0, 1, 0);  // theta_o = 0, phi_o = 0; R's azimuth is Phi_0 = -2 gamma_o = 0
  double best = -1, best_theta = 0;
  for (int i = -900; i <= 900; ++i) {
    const double theta = i * kPi / 3600;
    const double value = bsdf.eval(wo, Eigen::Vector3d(std::sin(theta), std::cos(theta), 0)).mean();
    if (value > best) best = value, best_theta = theta;
  }
  EXPECT_NEAR(best_theta * 180 / kPi, 20.0, 1.0);
}

TEST(HairBsdf, DegenerateDirectionsGiveFiniteValues) {
  Random random(6);
  const HairBsdfParameters p = parameters(0.3, 0.3, hair_absorption_from_melanin(1.3, 0));
  for (double h : {-1.0, 0.0, 1.0}) {
    const HairBsdf bsdf(p, h);
    for (const Eigen::Vector3d& wo : {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d(0, 0, 1)}) {
      for (int i = 0; i < 200; ++i) {
        const Eigen::Vector3d wi = i == 0 ? Eigen::Vector3d(1, 0, 0) : uniform_sphere(random(), random());
        EXPECT_TRUE(bsdf.eval(wo, wi).allFinite());
        EXPECT_GE(bsdf.eval(wo, wi).minCoeff(), 0);
        EXPECT_TRUE(std::isfinite(bsdf.pdf(wo, wi)));
        const double u_max = std::nextafter(1.0, 0.0);
        const double u = i % 3 == 0 ? 0.0 : (i % 3 == 1 ? u_max : random());
        const HairBsdf::Sample s = bsdf.sample(wo, u, u, u, u);
        EXPECT_TRUE(s.wi.allFinite());
        EXPECT_TRUE(s.weight.allFinite());
        if (s.valid) {
          EXPECT_GT(s.pdf, 0);
        }
      }
    }
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const Eigen::Vector3d bad(nan, 0, 1);
    EXPECT_EQ(bsdf.eval(bad, Eigen::Vector3d(0, 0, 1)), Eigen::Vector3d::Zero());
    EXPECT_EQ(bsdf.eval(Eigen::Vector3d(0, 0, 1), bad), Eigen::Vector3d::Zero());
    EXPECT_EQ(bsdf.pdf(bad, Eigen::Vector3d(0, 0, 1)), 0);
    EXPECT_FALSE(bsdf.sample(bad, 0.5, 0.5, 0.5, 0.5).valid);
  }
}

TEST(HairBsdf, InvalidParametersThrowNamingTheField) {
  test::expect_invalid([] { hair_absorption_from_melanin(-1, 0); }, "eumelanin");
  test::expect_invalid([] { hair_absorption_from_melanin(1, std::nan("")); }, "pheomelanin");
  HairBsdfParameters p;
  p.beta_m = 0;
  test::expect_invalid([&] { HairBsdf(p, 0); }, "beta_m");
  p = {};
  p.beta_n = 1.5;
  test::expect_invalid([&] { validate(p); }, "beta_n");
  p = {};
  p.eta = 1;
  test::expect_invalid([&] { HairBsdf(p, 0); }, "eta");
  p = {};
  p.alpha_deg = 31;
  test::expect_invalid([&] { validate(p); }, "alpha_deg");
  p = {};
  p.sigma_a = Eigen::Vector3d(0.1, -0.1, 0.2);
  test::expect_invalid([&] { validate(p); }, "sigma_a");
  p = {};
  test::expect_invalid([&] { HairBsdf(p, 1.5); }, "h must be in [-1, 1]");
  test::expect_invalid([&] { HairBsdf(p, std::nan("")); }, "h must be in [-1, 1]");
  EXPECT_NO_THROW(validate(HairBsdfParameters{}));
  EXPECT_NO_THROW(HairBsdf(HairBsdfParameters{}, -1));
}

}  // namespace hair_bsdf_test
}  // namespace
}  // namespace furrow
