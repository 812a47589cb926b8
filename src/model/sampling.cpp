#include <furrow/model/sampling.h>

#include <furrow/core/error.h>
#include <furrow/core/hash.h>

#include <Eigen/Geometry>

#include <cmath>
#include <map>

namespace furrow {
namespace {


std::string fmt(double x) { return std::to_string(x); }

void check_unit(double x, const std::string& what) {
  require(std::isfinite(x) && x >= 0.0 && x <= 1.0, what + " must be in [0, 1]; got " + fmt(x));
}

void check_group(const ExpressionGroupPrior& g) {
  const std::string w = "expression group '" + g.name + "'";
  check_unit(g.rate, w + " rate");
  check_unit(g.one_sided, w + " one_sided");
  check_unit(g.asymmetry, w + " asymmetry");
  check_unit(g.intensity.low, w + " intensity low");
  check_unit(g.intensity.high, w + " intensity high");
  check_unit(g.intensity.p_full, w + " intensity p_full");
  require(g.intensity.low <= g.intensity.high, w + ": intensity low " + fmt(g.intensity.low) + " is above high " +
                                                   fmt(g.intensity.high));
}

ExpressionGroupPrior pair(const std::string& name, double rate, double one_sided, double asymmetry, double low,
                          double high, double p_full = 0.0) {
  ExpressionGroupPrior g;
  g.name = name;
  g.kind = GroupKind::pair;
  g.rate = rate;
  g.one_sided = one_sided;
  g.asymmetry = asymmetry;
  g.intensity = {low, high, p_full};
  return g;
}

ExpressionGroupPrior single(const std::string& name, double rate, double low, double high) {
  ExpressionGroupPrior g;
  g.name = name;
  g.kind = GroupKind::single;
  g.rate = rate;
  g.intensity = {low, high, 0.0};
  return g;
}

ExpressionGroupPrior coupled(const std::string& name, std::vector<std::string> members, double rate, double low,
                             double high) {
  ExpressionGroupPrior g = single(name, rate, low, high);
  g.kind = GroupKind::coupled;
  g.members = std::move(members);
  return g;
}

}  // namespace

// --- random numbers ---

Rng Rng::for_stream(std::uint64_t seed, std::uint64_t a, std::uint64_t b) {
  std::uint64_t h = splitmix64(seed);
  h = splitmix64(h ^ splitmix64(a + 0x632BE59BD9B4E019ull));
  h = splitmix64(h ^ splitmix64(b + 0x85157AF5ull));
  return Rng(h);
}

double Rng::uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

double Rng::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u, v, s;
  do {
    u = 2.0 * uniform() - 1.0;
    v = 2.0 * uniform() - 1.0;
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  const double f = std::sqrt(-2.0 * portable_log(s) / s);
  spare_ = v * f;
  has_spare_ = true;
  return u * f;
}

double Rng::truncated_normal(double sigma, double limit) {
  require(std::isfinite(sigma) && sigma >= 0.0, "a normal's standard deviation must be >= 0; got " + fmt(sigma));
  require(std::isfinite(limit) && limit > 0.0, "a truncation limit must be > 0; got " + fmt(limit));
  if (sigma == 0.0) return 0.0;
  for (;;) {
    const double x = sigma * normal();
    if (std::abs(x) <= limit) return x;
  }
}

double portable_log(double x) {
  require(std::isfinite(x) && x > 0.0, "portable_log needs a finite x > 0; got " + fmt(x));
  int e = 0;
  double m = std::frexp(x, &e);  // x = m 2^e, m in [0.5, 1): exact
  if (m < 0.70710678118654752440) {
    m *= 2.0;
    --e;
  }
  // ln m = 2 atanh(s) = 2 (s + s^3/3 + s^5/5 + ...), |s| <= 0.1716: 13 terms reach double precision.
  const double s = (m - 1.0) / (m + 1.0), s2 = s * s;
  double p = 1.0 / 25.0;
  for (int k = 23; k >= 1; k -= 2) p = p * s2 + 1.0 / k;
  constexpr double kLn2Hi = 6.93147180369123816490e-01, kLn2Lo = 1.90821492927058770002e-10;
  const double de = static_cast<double>(e);
  return de * kLn2Hi + (2.0 * s * p + de * kLn2Lo);
}

HeadPose draw_head_pose(const PosePrior& prior, Rng& rng) {
  HeadPose p;
  p.yaw_deg = rng.truncated_normal(prior.yaw.sigma_deg, prior.yaw.limit_deg);
  p.pitch_deg = rng.truncated_normal(prior.pitch.sigma_deg, prior.pitch.limit_deg);
  p.roll_deg = rng.truncated_normal(prior.roll.sigma_deg, prior.roll.limit_deg);
  return p;
}

Eigen::Matrix3d rotation_matrix(const HeadPose& pose) {
  const double d = 3.14159265358979323846 / 180.0;
  const Eigen::Matrix3d ry = Eigen::AngleAxisd(pose.yaw_deg * d, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d rx = Eigen::AngleAxisd(pose.pitch_deg * d, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Matrix3d rz = Eigen::AngleAxisd(pose.roll_deg * d, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return ry * rx * rz;
}

// --- the default prior ---

ExpressionPrior ExpressionPrior::arkit_defaults() {
  ExpressionPrior p;
  // Eyes: the paper's focus. Blinks (half of them fully closed, 30 % winks), squints, wide eyes.
  p.groups.push_back(pair("eyeBlink", 0.30, 0.30, 0.10, 0.3, 1.0, 0.5));
  p.groups.push_back(pair("eyeWide", 0.08, 0.10, 0.15, 0.2, 1.0));
  p.groups.push_back(pair("eyeSquint", 0.30, 0.15, 0.20, 0.2, 1.0));
  p.groups.push_back(pair("cheekSquint", 0.20, 0.15, 0.20, 0.2, 1.0));
  // Gaze: both eyes turn together (looking to the subject's left = left eye out, right eye in).
  p.groups.push_back(coupled("gazeLeft", {"eyeLookOut_L", "eyeLookIn_R"}, 0.20, 0.1, 0.8));
  p.groups.push_back(coupled("gazeRight", {"eyeLookIn_L", "eyeLookOut_R"}, 0.20, 0.1, 0.8));
  p.groups.push_back(coupled("gazeUp", {"eyeLookUp_L", "eyeLookUp_R"}, 0.12, 0.1, 0.8));
  p.groups.push_back(coupled("gazeDown", {"eyeLookDown_L", "eyeLookDown_R"}, 0.20, 0.1, 0.8));
  // Brows and nose.
  p.groups.push_back(pair("browDown", 0.15, 0.15, 0.20, 0.2, 1.0));
  p.groups.push_back(pair("browInnerUp", 0.15, 0.05, 0.10, 0.2, 1.0));
  p.groups.push_back(pair("browOuterUp", 0.12, 0.20, 0.20, 0.2, 1.0));
  p.groups.push_back(pair("noseSneer", 0.10, 0.20, 0.20, 0.2, 1.0));
  p.groups.push_back(pair("cheekPuff", 0.04, 0.10, 0.10, 0.2, 1.0));
  // Jaw.
  p.groups.push_back(single("jawOpen", 0.35, 0.1, 1.0));
  p.groups.push_back(single("jawForward", 0.05, 0.1, 0.6));
  p.groups.push_back(single("jawLeft", 0.04, 0.1, 0.6));
  p.groups.push_back(single("jawRight", 0.04, 0.1, 0.6));
  // Mouth.
  p.groups.push_back(pair("mouthSmile", 0.30, 0.15, 0.20, 0.2, 1.0));
  p.groups.push_back(pair("mouthFrown", 0.12, 0.20, 0.20, 0.2, 1.0));
  p.groups.push_back(pair("mouthDimple", 0.10, 0.20, 0.20, 0.2, 1.0));
  p.groups.push_back(pair("mouthUpperUp", 0.10, 0.20, 0.20, 0.2, 1.0));
  p.groups.push_back(pair("mouthLowerDown", 0.10, 0.20, 0.20, 0.2, 1.0));
  p.groups.push_back(pair("mouthPress", 0.10, 0.20, 0.20, 0.2, 1.0));
  p.groups.push_back(pair("mouthStretch", 0.10, 0.20, 0.20, 0.2, 1.0));
  p.groups.push_back(single("mouthClose", 0.03, 0.1, 0.5));
  p.groups.push_back(single("mouthFunnel", 0.06, 0.2, 1.0));
  p.groups.push_back(single("mouthPucker", 0.08, 0.2, 1.0));
  p.groups.push_back(single("mouthLeft", 0.05, 0.1, 0.8));
  p.groups.push_back(single("mouthRight", 0.05, 0.1, 0.8));
  p.groups.push_back(single("mouthRollUpper", 0.04, 0.2, 1.0));
  p.groups.push_back(single("mouthRollLower", 0.04, 0.2, 1.0));
  p.groups.push_back(single("mouthShrugUpper", 0.06, 0.2, 1.0));
  p.groups.push_back(single("mouthShrugLower", 0.06, 0.2, 1.0));
  p.groups.push_back(single("tongueOut", 0.02, 0.2, 1.0));
  p.exclusive = {{"eyeBlink", "eyeWide"}, {"gazeLeft", "gazeRight"}, {"gazeUp", "gazeDown"},
                 {"jawLeft", "jawRight"}, {"mouthLeft", "mouthRight"}, {"mouthSmile", "mouthFrown"}};
  p.default_pair = pair("(default pair)", 0.10, 0.20, 0.20, 0.2, 1.0);
  p.default_single = single("(default single)", 0.10, 0.2, 1.0);
  return p;
}

// --- the sampler ---

FaceSampler::FaceSampler(const FaceModel& model, const SamplingOptions& options)
    : FaceSampler(model.expression_names(), model.identity_count(), options) {}

FaceSampler::FaceSampler(const std::vector<std::string>& names, Index identity_count, const SamplingOptions& options)
    : options_(options), identity_count_(identity_count), expression_count_(static_cast<Index>(names.size())) {
  const IdentityPrior& ip = options_.identity;
  require(std::isfinite(ip.scale) && ip.scale >= 0, "identity scale must be >= 0; got " + fmt(ip.scale));
  require(std::isfinite(ip.truncation) && ip.truncation > 0, "identity truncation must be > 0; got " + fmt(ip.truncation));
  require(ip.mode_scales.empty() || static_cast<Index>(ip.mode_scales.size()) == identity_count,
          "got " + std::to_string(ip.mode_scales.size()) + " identity mode scales; the model has " +
              std::to_string(identity_count) + " identity modes");
  for (double s : ip.mode_scales) require(std::isfinite(s) && s >= 0, "identity mode scales must be >= 0");
  for (const AnglePrior* a : {&options_.pose.yaw, &options_.pose.pitch, &options_.pose.roll}) {
    require(std::isfinite(a->sigma_deg) && a->sigma_deg >= 0 && std::isfinite(a->limit_deg) && a->limit_deg > 0,
            "pose priors need sigma >= 0 and limit > 0 degrees");
  }

  const ExpressionPrior& p = options_.expression;
  std::map<std::string, Index> index;
  for (Index k = 0; k < expression_count_; ++k) index[names[k]] = k;
  std::vector<std::string> claimed_by(names.size());
  auto claim = [&](ResolvedGroup g) {
    for (Index m : g.members) {
      require(claimed_by[m].empty(), "expression shape '" + names[m] + "' is in two groups of the prior ('" +
                                         claimed_by[m] + "' and '" + g.prior.name + "')");
      claimed_by[m] = g.prior.name;
    }
    groups_.push_back(std::move(g));
  };
  auto has = [&](const std::string& n) { return index.count(n) > 0; };
  std::map<std::string, Index> set_of;
  for (std::size_t s = 0; s < p.exclusive.size(); ++s) {
    for (const std::string& n : p.exclusive[s]) {
      require(!set_of.count(n), "expression group '" + n + "' is in two exclusive sets");
      set_of[n] = static_cast<Index>(s);
    }
  }
  std::map<std::string, const ExpressionGroupPrior*> by_name;
  for (const ExpressionGroupPrior& g : p.groups) {
    check_group(g);
    require(!by_name.count(g.name), "expression group '" + g.name + "' is listed twice");
    by_name[g.name] = &g;
    ResolvedGroup r;
    r.prior = g;
    r.exclusive_set = set_of.count(g.name) ? set_of[g.name] : -1;
    if (g.kind == GroupKind::pair) {
      const std::string l = g.name + "_L", rr = g.name + "_R";
      if (has(l) && has(rr)) {
        r.members = {index[l], index[rr]};
      } else if (has(g.name)) {
        r.members = {index[g.name]};
      } else if (has(l) || has(rr)) {
        r.members = {index[has(l) ? l : rr]};
      }
    } else if (g.kind == GroupKind::single) {
      if (has(g.name)) r.members = {index[g.name]};
    } else {
      for (const std::string& m : g.members) {
        if (has(m)) r.members.push_back(index[m]);
      }
    }
    if (!r.members.empty()) claim(std::move(r));
  }
  for (std::size_t s = 0; s < p.exclusive.size(); ++s) {
    double sum = 0;
    for (const std::string& n : p.exclusive[s]) {
      require(by_name.count(n), "exclusive set " + std::to_string(s) + " names unknown expression group '" + n + "'");
      sum += by_name[n]->rate;
    }
    require(sum <= 1.0 + 1e-12, "the rates of exclusive set " + std::to_string(s) + " sum to " + fmt(sum) + " > 1");
  }
  check_group(p.default_pair);
  check_group(p.default_single);
  // Shapes no group names: L/R partners become a default pair, the rest default singles.
  for (Index k = 0; k < expression_count_; ++k) {
    if (!claimed_by[k].empty()) continue;
    const std::string& n = names[k];
    const bool sided = n.size() > 2 && (n.compare(n.size() - 2, 2, "_L") == 0 || n.compare(n.size() - 2, 2, "_R") == 0);
    const std::string base = sided ? n.substr(0, n.size() - 2) : n;
    ResolvedGroup r;
    if (sided && has(base + "_L") && has(base + "_R") && claimed_by[index[base + "_L"]].empty() &&
        claimed_by[index[base + "_R"]].empty()) {
      r.prior = p.default_pair;
      r.prior.name = base;
      r.members = {index[base + "_L"], index[base + "_R"]};
    } else {
      r.prior = p.default_single;
      r.prior.name = n;
      r.prior.kind = GroupKind::single;
      r.members = {k};
    }
    claim(std::move(r));
  }
}

void FaceSampler::draw_expression(Rng& rng, VectorXf& w) const {
  const ExpressionPrior& p = options_.expression;
  // One categorical draw per exclusive set, in set order; a group the model lacks keeps its mass as "none".
  std::vector<std::string> chosen(p.exclusive.size());
  std::map<std::string, double> rate;
  for (const ExpressionGroupPrior& g : p.groups) rate[g.name] = g.rate;
  for (std::size_t s = 0; s < p.exclusive.size(); ++s) {
    const double u = rng.uniform();
    double c = 0;
    for (const std::string& n : p.exclusive[s]) {
      c += rate[n];
      if (u < c) {
        chosen[s] = n;
        break;
      }
    }
  }
  for (const ResolvedGroup& g : groups_) {
    const bool active =
        g.exclusive_set >= 0 ? chosen[g.exclusive_set] == g.prior.name : rng.bernoulli(g.prior.rate);
    if (!active) continue;
    const IntensityPrior& ip = g.prior.intensity;
    double a = ip.p_full > 0 && rng.uniform() < ip.p_full ? 1.0 : rng.uniform(ip.low, ip.high);
    if (g.prior.kind == GroupKind::pair && g.members.size() == 2) {
      if (rng.uniform() < g.prior.one_sided) {
        w[g.members[rng.uniform() < 0.5 ? 0 : 1]] = static_cast<float>(a);
      } else {
        for (Index m : g.members) w[m] = static_cast<float>(a * (1.0 - g.prior.asymmetry * rng.uniform()));
      }
    } else {
      for (Index m : g.members) w[m] = static_cast<float>(a);
    }
  }
}

FaceSample FaceSampler::sample(std::uint64_t seed, std::int64_t index) const {
  FaceSample s;
  s.seed = seed;
  s.index = index;
  s.identity = VectorXf::Zero(identity_count_);
  s.expression = VectorXf::Zero(expression_count_);
  const std::uint64_t i = static_cast<std::uint64_t>(index);
  if (options_.sample_identity) {
    Rng rng = Rng::for_stream(seed, i, 1);
    const IdentityPrior& ip = options_.identity;
    for (Index k = 0; k < identity_count_; ++k) {
      const double z = rng.truncated_normal(1.0, ip.truncation);
      const double m = ip.mode_scales.empty() ? 1.0 : ip.mode_scales[k];
      s.identity[k] = static_cast<float>(ip.scale * m * z);
    }
  }
  if (options_.sample_expression) {
    Rng rng = Rng::for_stream(seed, i, 2);
    draw_expression(rng, s.expression);
  }
  if (options_.sample_pose) {
    Rng rng = Rng::for_stream(seed, i, 3);
    s.pose = draw_head_pose(options_.pose, rng);
  }
  return s;
}

// --- replay ---

VectorXf ExpressionMapping::apply(CoefficientsRef w) const {
  require(w.size() == static_cast<Eigen::Index>(source.size()),
          "got " + std::to_string(w.size()) + " captured weights; the mapping has " + std::to_string(source.size()) +
              " source names");
  return matrix * w;
}

ExpressionMapping map_expressions(const std::vector<std::string>& source, const std::vector<std::string>& target) {
  ExpressionMapping m;
  m.source = source;
  m.target = target;
  m.matrix = Eigen::MatrixXf::Zero(static_cast<Eigen::Index>(target.size()), static_cast<Eigen::Index>(source.size()));
  std::map<std::string, Index> t;
  for (Index k = 0; k < static_cast<Index>(target.size()); ++k) t[target[k]] = k;
  std::map<std::string, Index> s;
  for (Index k = 0; k < static_cast<Index>(source.size()); ++k) s[source[k]] = k;
  for (Index j = 0; j < static_cast<Index>(source.size()); ++j) {
    const std::string& n = source[j];
    bool used = false;
    if (t.count(n)) {
      m.matrix(t[n], j) = 1.0f;
      used = true;
    } else if (t.count(n + "_L") && t.count(n + "_R")) {
      m.matrix(t[n + "_L"], j) = 1.0f;
      m.matrix(t[n + "_R"], j) = 1.0f;
      used = true;
    } else if (n.size() > 2 && (n.compare(n.size() - 2, 2, "_L") == 0 || n.compare(n.size() - 2, 2, "_R") == 0)) {
      const std::string base = n.substr(0, n.size() - 2);
      if (t.count(base)) {
        m.matrix(t[base], j) = 0.5f;
        used = true;
      }
    }
    if (!used) m.unmapped_source.push_back(n);
  }
  for (Index k = 0; k < static_cast<Index>(target.size()); ++k) {
    if (m.matrix.row(k).cwiseAbs().sum() == 0.0f) m.undriven_target.push_back(target[k]);
  }
  return m;
}

}  // namespace furrow
