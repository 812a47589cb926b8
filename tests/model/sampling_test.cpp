// Sampling: platform-stable random numbers, same seed -> same faces, the statistics of 10,000
// samples against the documented prior (docs/model.md), and the ARKit -> ICT-FaceKit mapping.
#include <furrow/model/sampling.h>

#include "support/expect.h"
#include "support/test_data.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <map>

namespace furrow {
namespace {

std::vector<std::string> ict_names() {
  std::ifstream in(test::data_path("ict-facekit/FaceXModel/vertex_indices.json"));
  const auto j = nlohmann::json::parse(in);
  std::vector<std::string> n;
  for (const auto& x : j.at("expressions")) n.push_back(x.get<std::string>());
  return n;
}

std::vector<std::string> facecap_names() {
  std::ifstream in(test::data_path("facecap/derived/facecap_animation.json"));
  const auto j = nlohmann::json::parse(in);
  std::vector<std::string> n;
  for (const auto& x : j.at("target_names")) n.push_back(x.get<std::string>());
  return n;
}

TEST(Rng, IsTheStandardMersenneTwisterWithPortableDistributions) {
  Rng r(5489);  // the C++ standard fixes mt19937_64's 10000th output for the default seed
  std::uint64_t x = 0;
  for (int i = 0; i < 10000; ++i) x = r.next();
  EXPECT_EQ(x, 9981545732273789042ull);
  // portable_log against the C library's log.
  for (double v : {1e-300, 1e-9, 0.001, 0.3, 0.7071, 0.99999, 1.0, 1.5, 2.0, 10.0, 12345.678, 1e300}) {
    EXPECT_NEAR(portable_log(v), std::log(v), 4e-16 * std::max(1.0, std::abs(std::log(v)))) << v;
  }
  EXPECT_EQ(portable_log(1.0), 0.0);
  test::expect_invalid([] { portable_log(0.0); }, "x > 0");
  // Golden values: the same bits on every platform (these were printed once and fixed here).
  Rng g(1);
  EXPECT_EQ(g.uniform(), 0.13387664401253263);
  EXPECT_EQ(g.normal(), -1.1030423944312993);
  EXPECT_EQ(g.normal(), -0.14800074439856134);
}

TEST(Rng, NormalAndTruncatedNormalHaveTheirMoments) {
  Rng r(99);
  const int n = 200000;
  double s = 0, s2 = 0, t2 = 0, tmax = 0;
  for (int i = 0; i < n; ++i) {
    const double z = r.normal();
    s += z;
    s2 += z * z;
    const double t = r.truncated_normal(2.0, 3.0);
    t2 += t * t;
    tmax = std::max(tmax, std::abs(t));
  }
  EXPECT_NEAR(s / n, 0.0, 0.01);
  EXPECT_NEAR(s2 / n, 1.0, 0.012);
  // N(0, 2^2) truncated at 1.5 sigma: variance 4 * (1 - 2 * 1.5 phi(1.5) / (2 Phi(1.5) - 1)) = 4 * 0.55241.
  EXPECT_NEAR(t2 / n, 4 * 0.552411, 0.02);
  EXPECT_LE(tmax, 3.0);
}

TEST(FaceSampler, SameSeedAndIndexGiveTheSameFace) {
  const FaceSampler s(ict_names(), 20);
  const FaceSample a = s.sample(7, 3), b = s.sample(7, 3), c = s.sample(7, 4), d = s.sample(8, 3);
  EXPECT_EQ(a.identity, b.identity);
  EXPECT_EQ(a.expression, b.expression);
  EXPECT_EQ(a.pose.yaw_deg, b.pose.yaw_deg);
  EXPECT_NE(a.identity, c.identity);
  EXPECT_NE(a.identity, d.identity);
  EXPECT_EQ(a.identity.size(), 20);
  // Golden: sample 0 of seed 42 on a one-shape, two-mode model (fixed on every platform).
  const FaceSample g = FaceSampler(std::vector<std::string>{"jawOpen"}, 2).sample(42, 0);
  EXPECT_EQ(g.identity[0], 2.4687562f);
  EXPECT_EQ(g.identity[1], 0.232046619f);
  EXPECT_EQ(g.pose.yaw_deg, 8.0710528318644528);
  EXPECT_EQ(a.expression.size(), 53);
  // A sample does not depend on which others were drawn, or in what order.
  const FaceSampler t(ict_names(), 20);
  t.sample(7, 0);
  EXPECT_EQ(t.sample(7, 3).expression, a.expression);
  // Turning a part off leaves the other parts' streams alone.
  SamplingOptions o;
  o.sample_identity = false;
  const FaceSample e = FaceSampler(ict_names(), 20, o).sample(7, 3);
  EXPECT_TRUE(e.identity.isZero());
  EXPECT_EQ(e.expression, a.expression);
  EXPECT_EQ(e.pose.roll_deg, a.pose.roll_deg);
}

// Documented moments of one member's weight (docs/model.md, "Expression prior").
struct Moments {
  double rate, mean, second;
};
double ea(const IntensityPrior& i) { return i.p_full + (1 - i.p_full) * (i.low + i.high) / 2; }
double ea2(const IntensityPrior& i) {
  return i.p_full + (1 - i.p_full) * (i.low * i.low + i.low * i.high + i.high * i.high) / 3;
}
Moments member_moments(const ResolvedGroup& g) {
  const ExpressionGroupPrior& p = g.prior;
  if (p.kind == GroupKind::pair && g.members.size() == 2) {
    const double q = p.one_sided, s = p.asymmetry;
    return {p.rate * (1 - q / 2), p.rate * ((1 - q) * (1 - s / 2) + q / 2) * ea(p.intensity),
            p.rate * ((1 - q) * (1 - s + s * s / 3) + q / 2) * ea2(p.intensity)};
  }
  return {p.rate, p.rate * ea(p.intensity), p.rate * ea2(p.intensity)};
}

TEST(FaceSampler, TenThousandSamplesMatchTheDocumentedPrior) {
  const std::vector<std::string> names = ict_names();
  const FaceSampler sampler(names, 20);
  const int n = 10000;
  const Index ne = 53;
  Eigen::MatrixXd w(n, ne);
  Eigen::MatrixXd id(n, 20);
  Eigen::MatrixXd pose(n, 3);
  for (int i = 0; i < n; ++i) {
    const FaceSample s = sampler.sample(2026, i);
    w.row(i) = s.expression.cast<double>().transpose();
    id.row(i) = s.identity.cast<double>().transpose();
    pose.row(i) << s.pose.yaw_deg, s.pose.pitch_deg, s.pose.roll_deg;
  }
  // Identity: N(0, 1) truncated at 3: mean 0, variance 1 - 6 phi(3) / (2 Phi(3) - 1) = 0.973336.
  EXPECT_LE(id.cwiseAbs().maxCoeff(), 3.0);
  for (int k = 0; k < 20; ++k) {
    EXPECT_NEAR(id.col(k).mean(), 0.0, 0.045) << k;
    EXPECT_NEAR(id.col(k).squaredNorm() / n, 0.973336, 0.06) << k;
  }
  // Pose: every angle's prior is truncated at 3 sigma too.
  const double sig[3] = {20, 10, 5};
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(pose.col(a).mean() / sig[a], 0.0, 0.045) << a;
    EXPECT_NEAR(pose.col(a).squaredNorm() / n / (sig[a] * sig[a]), 0.973336, 0.06) << a;
    EXPECT_LE(pose.col(a).cwiseAbs().maxCoeff(), 3 * sig[a] + 1e-9);
  }
  // Every shape is in exactly one group; weights in [0, 1].
  EXPECT_GE(w.minCoeff(), 0.0);
  EXPECT_LE(w.maxCoeff(), 1.0);
  std::vector<int> seen(ne, 0);
  double expected_active = 0;
  for (const ResolvedGroup& g : sampler.groups()) {
    const Moments m = member_moments(g);
    for (Index k : g.members) {
      ++seen[k];
      expected_active += m.rate;
      const double rate = (w.col(k).array() > 0).cast<double>().mean();
      const double mean = w.col(k).mean(), second = w.col(k).squaredNorm() / n;
      const double rate_se = std::sqrt(m.rate * (1 - m.rate) / n);
      const double mean_se = std::sqrt((m.second - m.mean * m.mean) / n);
      EXPECT_NEAR(rate, m.rate, 4.5 * rate_se + 1e-9) << names[k];
      EXPECT_NEAR(mean, m.mean, 4.5 * mean_se + 1e-9) << names[k];
      EXPECT_NEAR(second, m.second, 4.5 * std::sqrt(m.second / n) + 1e-9) << names[k];
    }
    if (g.prior.kind == GroupKind::pair && g.members.size() == 2) {
      // Left/right correlation: E[w_L w_R] = r (1 - q) (1 - s/2)^2 E[a^2].
      const ExpressionGroupPrior& p = g.prior;
      const double cross = p.rate * (1 - p.one_sided) * std::pow(1 - p.asymmetry / 2, 2) * ea2(p.intensity);
      const double want = (cross - m.mean * m.mean) / (m.second - m.mean * m.mean);
      const auto& l = w.col(g.members[0]);
      const auto& r = w.col(g.members[1]);
      const double cov = (l.array() * r.array()).mean() - l.mean() * r.mean();
      const double got = cov / std::sqrt((l.array().square().mean() - l.mean() * l.mean()) *
                                         (r.array().square().mean() - r.mean() * r.mean()));
      EXPECT_NEAR(got, want, 0.06) << g.prior.name;
      EXPECT_GT(got, 0.5) << g.prior.name << ": the two sides must move together";
    }
    if (g.prior.kind == GroupKind::coupled) {
      for (Index k : g.members) EXPECT_EQ(w.col(k), w.col(g.members[0])) << names[k];
    }
  }
  for (Index k = 0; k < ne; ++k) EXPECT_EQ(seen[k], 1) << names[k];
  // Sparse: the documented mean number of active shapes per face.
  const double active = (w.array() > 0).cast<double>().sum() / n;
  EXPECT_NEAR(active, expected_active, 0.1);
  EXPECT_LT(active, 10.0);
  // Blinks, the paper's focus: a quarter of the faces or more have an eye at least half closed,
  // winks happen, and an eye is never both blinking and wide open.
  const Index bl = 10, br = 11, wl = 22;
  ASSERT_EQ(names[bl], "eyeBlink_L");
  ASSERT_EQ(names[br], "eyeBlink_R");
  ASSERT_EQ(names[wl], "eyeWide_L");
  const double half_closed = ((w.col(bl).array() >= 0.5) || (w.col(br).array() >= 0.5)).cast<double>().mean();
  EXPECT_GT(half_closed, 0.25);
  const double winks = ((w.col(bl).array() > 0) != (w.col(br).array() > 0)).cast<double>().mean();
  EXPECT_NEAR(winks, 0.30 * 0.30, 4.5 * std::sqrt(0.09 * 0.91 / n));
  EXPECT_EQ(((w.col(bl).array() > 0) && (w.col(wl).array() > 0)).count(), 0);
  const Index smile = 45, frown = 31;
  ASSERT_EQ(names[smile], "mouthSmile_L");
  ASSERT_EQ(names[frown], "mouthFrown_L");
  EXPECT_EQ(((w.col(smile).array() > 0) && (w.col(frown).array() > 0)).count(), 0);
}

TEST(FaceSampler, InconsistentPriorsAreRejected) {
  const std::vector<std::string> names = ict_names();
  SamplingOptions o;
  o.expression.groups[0].rate = 1.5;
  test::expect_invalid([&] { FaceSampler(names, 6, o); }, "expression group 'eyeBlink' rate must be in [0, 1]; got 1.5");
  o = {};
  o.expression.groups[1].rate = 0.9;  // eyeWide with eyeBlink's 0.3
  test::expect_invalid([&] { FaceSampler(names, 6, o); }, "rates of exclusive set 0 sum to 1.2");
  o = {};
  o.expression.exclusive.push_back({"sneeze"});
  test::expect_invalid([&] { FaceSampler(names, 6, o); }, "unknown expression group 'sneeze'");
  o = {};
  o.identity.mode_scales = {1, 1};
  test::expect_invalid([&] { FaceSampler(names, 6, o); }, "got 2 identity mode scales; the model has 6");
  o = {};
  o.expression.groups.push_back(o.expression.groups[0]);
  test::expect_invalid([&] { FaceSampler(names, 6, o); }, "listed twice");
}

TEST(FaceSampler, UnlistedShapesGetTheDefaultGroups) {
  const FaceSampler s({"anger", "happiness", "wink_L", "wink_R"}, 3);
  ASSERT_EQ(s.groups().size(), 3u);
  EXPECT_EQ(s.groups()[2].prior.name, "wink");
  EXPECT_EQ(s.groups()[2].members, (std::vector<Index>{2, 3}));
  EXPECT_EQ(s.groups()[0].prior.kind, GroupKind::single);
}

TEST(ExpressionMapping, ArkitCaptureOntoIctFaceKit) {
  const std::vector<std::string> arkit = facecap_names(), ict = ict_names();
  ASSERT_EQ(arkit.size(), 52u);
  const ExpressionMapping m = map_expressions(arkit, ict);
  EXPECT_EQ(m.unmapped_source, (std::vector<std::string>{"tongueOut"}));
  EXPECT_TRUE(m.undriven_target.empty());
  VectorXf w = VectorXf::Zero(52);
  w[0] = 0.6f;   // browInnerUp
  w[13] = 0.9f;  // eyeBlink_L
  w[19] = 0.3f;  // cheekPuff
  const VectorXf t = m.apply(w);
  std::map<std::string, float> by;
  for (std::size_t k = 0; k < ict.size(); ++k) by[ict[k]] = t[static_cast<Index>(k)];
  EXPECT_EQ(by["browInnerUp_L"], 0.6f);
  EXPECT_EQ(by["browInnerUp_R"], 0.6f);
  EXPECT_EQ(by["eyeBlink_L"], 0.9f);
  EXPECT_EQ(by["eyeBlink_R"], 0.0f);
  EXPECT_EQ(by["cheekPuff_L"], 0.3f);
  EXPECT_EQ(by["cheekPuff_R"], 0.3f);
  EXPECT_NEAR(t.sum(), 0.6 * 2 + 0.9 + 0.3 * 2, 1e-6);
  // And back: ICT's split shapes drive facecap's unsplit ones with half each.
  const ExpressionMapping back = map_expressions(ict, arkit);
  EXPECT_EQ(back.undriven_target, (std::vector<std::string>{"tongueOut"}));
  EXPECT_NEAR(back.apply(t)[0], 0.6f, 1e-6);
  test::expect_invalid([&] { m.apply(VectorXf::Zero(3)); }, "got 3 captured weights; the mapping has 52");
}

}  // namespace
}  // namespace furrow
