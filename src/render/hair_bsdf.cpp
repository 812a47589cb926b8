#include <furrow/render/hair_bsdf.h>

#include <furrow/core/detail/constants.h>
#include <furrow/core/error.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <string>

namespace furrow {
namespace {
// The helpers live in their own namespace: CMake's unity builds compile this file in one translation
// unit with other render sources, whose anonymous namespaces would otherwise share these names.
namespace hair_math {
using detail::kPi;

std::string hair_number(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

double safe_sqrt(double x) { return std::sqrt(std::max(0.0, x)); }
double safe_asin(double x) { return std::asin(std::clamp(x, -1.0, 1.0)); }

// log I0(x) for x >= 0, I0 the modified Bessel function of the first kind of order 0: its power
// series sum_k (x^2 / 4)^k / (k!)^2 up to x = 20 (at most ~40 terms to full precision), beyond it the
// asymptotic expansion I0(x) ~ e^x / sqrt(2 pi x) sum_k ((2k - 1)!!)^2 / (k! 8^k x^k) through k = 5
// (relative error below 1e-8 there).
double log_bessel_i0(double x) {
  if (x <= 20) {
    const double q = 0.25 * x * x;
    double term = 1, sum = 1;
    for (int k = 1; k < 100; ++k) {
      term *= q / (static_cast<double>(k) * k);
      sum += term;
      if (term <= 1e-17 * sum) break;
    }
    return std::log(sum);
  }
  const double r = 1 / x;
  const double series =
      1 + r * (0.125 + r * (0.0703125 + r * (0.0732421875 + r * (0.112152099609375 + r * 0.227108001708984375))));
  return x - 0.5 * std::log(2 * kPi * x) + std::log(series);
}

// d'Eon et al. 2011's longitudinal lobe exp(-b) I0(a) / (2 v sinh(1/v)), a = cos_i cos_o / v,
// b = sin_i sin_o / v, in log form: log(2 v sinh(1/v)) = log v + 1/v + log(1 - e^{-2/v}).
double longitudinal(double cos_i, double cos_o, double sin_i, double sin_o, double v) {
  const double a = cos_i * cos_o / v;
  const double b = sin_i * sin_o / v;
  return std::exp(log_bessel_i0(a) - b - 1 / v - std::log(v) - std::log(-std::expm1(-2 / v)));
}

// Unpolarised Fresnel reflectance of a dielectric of relative index eta > 1 entered from outside,
// cos_i in [0, 1] the cosine of the angle of incidence.
double hair_fresnel(double cos_i, double eta) {
  cos_i = std::clamp(cos_i, 0.0, 1.0);
  const double sin_t = safe_sqrt(1 - cos_i * cos_i) / eta;
  const double cos_t = safe_sqrt(1 - sin_t * sin_t);
  const double parallel = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
  const double perpendicular = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
  return 0.5 * (parallel * parallel + perpendicular * perpendicular);
}

double logistic(double x, double s) {
  const double e = std::exp(-std::abs(x) / s);
  return e / (s * (1 + e) * (1 + e));
}

double logistic_cdf(double x, double s) { return 1 / (1 + std::exp(-x / s)); }

// Phi_p: the azimuth of lobe p's centre.
double lobe_azimuth(int p, double gamma_o, double gamma_t) { return 2 * p * gamma_t - 2 * gamma_o + p * kPi; }

// The wrapped difference in [-pi, pi].
double wrap_angle(double x) { return std::remainder(x, 2 * kPi); }

}  // namespace hair_math
}  // namespace

Eigen::Vector3d hair_absorption_from_melanin(double eumelanin, double pheomelanin) {
  using namespace hair_math;
  require(std::isfinite(eumelanin) && eumelanin >= 0,
          [&] { return "hair absorption: eumelanin must be finite and >= 0, got " + hair_number(eumelanin); });
  require(std::isfinite(pheomelanin) && pheomelanin >= 0,
          [&] { return "hair absorption: pheomelanin must be finite and >= 0, got " + hair_number(pheomelanin); });
  return eumelanin * Eigen::Vector3d(0.419, 0.697, 1.37) + pheomelanin * Eigen::Vector3d(0.187, 0.4, 1.05);
}

void validate(const HairBsdfParameters& p) {
  using namespace hair_math;
  require(p.sigma_a.allFinite() && p.sigma_a.minCoeff() >= 0, [&] {
    return "hair BSDF: sigma_a must be finite and >= 0, got (" + hair_number(p.sigma_a.x()) + ", " +
           hair_number(p.sigma_a.y()) + ", " + hair_number(p.sigma_a.z()) + ")";
  });
  require(std::isfinite(p.beta_m) && p.beta_m > 0 && p.beta_m <= 1,
          [&] { return "hair BSDF: beta_m must be in (0, 1], got " + hair_number(p.beta_m); });
  require(std::isfinite(p.beta_n) && p.beta_n > 0 && p.beta_n <= 1,
          [&] { return "hair BSDF: beta_n must be in (0, 1], got " + hair_number(p.beta_n); });
  require(std::isfinite(p.alpha_deg) && p.alpha_deg >= -30 && p.alpha_deg <= 30,
          [&] { return "hair BSDF: alpha_deg must be in [-30, 30], got " + hair_number(p.alpha_deg); });
  require(std::isfinite(p.eta) && p.eta > 1,
          [&] { return "hair BSDF: eta must be finite and > 1, got " + hair_number(p.eta); });
}

struct HairBsdf::Outgoing {
  bool valid = false;
  double sin_o = 0, cos_o = 1, phi_o = 0;
  std::array<double, 4> sin_op{}, cos_op{};  // theta_o rotated by each lobe's tilt (p = 3: none)
  double gamma_t = 0;
  std::array<Eigen::Vector3d, 4> ap;         // A_p
  std::array<double, 4> ap_pdf{};            // the lobes' sampling probabilities
};

HairBsdf::HairBsdf(const HairBsdfParameters& p, double h) : params_(p), h_(h) {
  using namespace hair_math;
  validate(p);
  require(std::isfinite(h) && h >= -1 && h <= 1,
          [&] { return "hair BSDF: h must be in [-1, 1], got " + hair_number(h); });
  gamma_o_ = std::asin(h);
  const double bm = p.beta_m, bn = p.beta_n;
  const double sqrt_v0 = 0.726 * bm + 0.812 * bm * bm + 3.7 * std::pow(bm, 20);
  v_[0] = sqrt_v0 * sqrt_v0;
  v_[1] = 0.25 * v_[0];
  v_[2] = 4 * v_[0];
  v_[3] = v_[2];
  s_ = std::sqrt(kPi / 8) * (0.265 * bn + 1.194 * bn * bn + 5.372 * std::pow(bn, 22));
  trim_norm_ = logistic_cdf(kPi, s_) - logistic_cdf(-kPi, s_);
  const double alpha = p.alpha_deg * kPi / 180;
  for (int k = 0; k < 3; ++k) {
    sin2k_alpha_[k] = std::sin(alpha * (1 << k));
    cos2k_alpha_[k] = std::cos(alpha * (1 << k));
  }
}

HairBsdf::Outgoing HairBsdf::outgoing(const Eigen::Vector3d& wo) const {
  using namespace hair_math;
  Outgoing o;
  if (!wo.allFinite()) return o;
  o.sin_o = std::clamp(wo.x(), -1.0, 1.0);
  o.cos_o = safe_sqrt(1 - o.sin_o * o.sin_o);
  o.phi_o = std::atan2(wo.z(), wo.y());

  // The tilt: R by -2 alpha, TT by +alpha, TRT by +4 alpha (sin and cos of theta_o + angle).
  const double so = o.sin_o, co = o.cos_o;
  o.sin_op[0] = so * cos2k_alpha_[1] - co * sin2k_alpha_[1];
  o.cos_op[0] = co * cos2k_alpha_[1] + so * sin2k_alpha_[1];
  o.sin_op[1] = so * cos2k_alpha_[0] + co * sin2k_alpha_[0];
  o.cos_op[1] = co * cos2k_alpha_[0] - so * sin2k_alpha_[0];
  o.sin_op[2] = so * cos2k_alpha_[2] + co * sin2k_alpha_[2];
  o.cos_op[2] = co * cos2k_alpha_[2] - so * sin2k_alpha_[2];
  o.sin_op[3] = so;
  o.cos_op[3] = co;
  // A rotation past the pole: the same cone about the fibre (M_p depends on |cos|).
  for (double& c : o.cos_op) c = std::abs(c);

  // The refracted ray: theta_t from Snell's law along the fibre, gamma_t in the normal plane with the
  // modified index eta' = sqrt(eta^2 - sin^2 theta_o) / cos theta_o, as sin gamma_t = h / eta' (finite
  // at cos theta_o = 0, where eta' is not).
  const double eta = params_.eta;
  const double sin_t = so / eta;
  const double cos_t = safe_sqrt(1 - sin_t * sin_t);
  const double sin_gamma_t = h_ * co / std::sqrt(eta * eta - so * so);
  const double cos_gamma_t = safe_sqrt(1 - sin_gamma_t * sin_gamma_t);
  o.gamma_t = safe_asin(sin_gamma_t);
  const Eigen::Vector3d T = (-params_.sigma_a * (2 * cos_gamma_t / cos_t)).array().exp().matrix();

  const double f = hair_fresnel(co * safe_sqrt(1 - h_ * h_), eta);
  o.ap[0] = Eigen::Vector3d::Constant(f);
  o.ap[1] = (1 - f) * (1 - f) * T;
  o.ap[2] = f * o.ap[1].cwiseProduct(T);
  for (int c = 0; c < 3; ++c) {
    const double denom = 1 - T[c] * f;  // >= 1 - f > 0 unless f = 1, where A_2 = 0
    o.ap[3][c] = denom > 0 ? o.ap[2][c] * T[c] * f / denom : 0;
  }
  double sum = 0;
  for (int p = 0; p < 4; ++p) sum += (o.ap_pdf[p] = o.ap[p].mean());
  if (!(sum > 0) || !std::isfinite(sum)) return o;
  for (double& q : o.ap_pdf) q /= sum;
  o.valid = true;
  return o;
}

void HairBsdf::evaluate(const Outgoing& o, const Eigen::Vector3d& wi, Eigen::Vector3d* value, double* density) const {
  using namespace hair_math;
  *value = Eigen::Vector3d::Zero();
  *density = 0;
  if (!o.valid || !wi.allFinite()) return;
  const double sin_i = std::clamp(wi.x(), -1.0, 1.0);
  const double cos_i = safe_sqrt(1 - sin_i * sin_i);
  const double phi = std::atan2(wi.z(), wi.y()) - o.phi_o;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double pdf = 0;
  for (int p = 0; p < 3; ++p) {
    const double m = longitudinal(cos_i, o.cos_op[p], sin_i, o.sin_op[p], v_[p]);
    const double n = logistic(wrap_angle(phi - lobe_azimuth(p, gamma_o_, o.gamma_t)), s_) / trim_norm_;
    sum += (m * n) * o.ap[p];
    pdf += m * n * o.ap_pdf[p];
  }
  const double m3 = longitudinal(cos_i, o.cos_op[3], sin_i, o.sin_op[3], v_[3]) / (2 * kPi);
  sum += m3 * o.ap[3];
  pdf += m3 * o.ap_pdf[3];
  *value = sum;
  *density = pdf;
}

Eigen::Vector3d HairBsdf::eval(const Eigen::Vector3d& wo, const Eigen::Vector3d& wi) const {
  Eigen::Vector3d value;
  double density;
  evaluate(outgoing(wo), wi, &value, &density);
  return value;
}

double HairBsdf::pdf(const Eigen::Vector3d& wo, const Eigen::Vector3d& wi) const {
  Eigen::Vector3d value;
  double density;
  evaluate(outgoing(wo), wi, &value, &density);
  return density;
}

void HairBsdf::eval_pdf(const Eigen::Vector3d& wo, const Eigen::Vector3d& wi, Eigen::Vector3d& value,
                        double& density) const {
  evaluate(outgoing(wo), wi, &value, &density);
}

HairBsdf::Sample HairBsdf::sample(const Eigen::Vector3d& wo, double u0, double u1, double u2, double u3) const {
  using namespace hair_math;
  Sample out;
  const Outgoing o = outgoing(wo);
  if (!o.valid) return out;
  u0 = std::clamp(u0, 0.0, 1.0);
  u1 = std::clamp(u1, 0.0, 1.0);
  u3 = std::clamp(u3, 0.0, 1.0);

  // The lobe.
  int p = 0;
  for (; p < 3; ++p) {
    if (u0 < o.ap_pdf[p]) break;
    u0 -= o.ap_pdf[p];
  }

  // theta_i from M_p: the angle from the lobe's axis (the mirror of theta_o,p) has
  // cos = 1 + v log(u1 + (1 - u1) e^{-2/v}), about it a uniform azimuth (d'Eon et al. 2013).
  const double v = v_[p];
  const double x = u1 + (1 - u1) * std::exp(-2 / v);
  const double one_minus_cos = x > 0 ? std::min(2.0, -v * std::log(x)) : 2.0;
  const double cos_cone = 1 - one_minus_cos;
  const double sin_cone = safe_sqrt(one_minus_cos * (2 - one_minus_cos));
  const double sin_i = std::clamp(-cos_cone * o.sin_op[p] + sin_cone * std::cos(2 * kPi * u2) * o.cos_op[p], -1.0, 1.0);
  const double cos_i = safe_sqrt(1 - sin_i * sin_i);

  // phi from N_p: the trimmed logistic's inverse CDF about Phi_p; uniform for p = 3.
  double dphi;
  if (p < 3) {
    const double c = logistic_cdf(-kPi, s_);
    const double y = u3 * trim_norm_ + c;
    const double t = y <= 0 ? -kPi : (y >= 1 ? kPi : std::clamp(s_ * std::log(y / (1 - y)), -kPi, kPi));
    dphi = lobe_azimuth(p, gamma_o_, o.gamma_t) + t;
  } else {
    dphi = 2 * kPi * u3;
  }
  const double phi_i = o.phi_o + dphi;
  out.wi = Eigen::Vector3d(sin_i, cos_i * std::cos(phi_i), cos_i * std::sin(phi_i));

  Eigen::Vector3d value;
  double density;
  evaluate(o, out.wi, &value, &density);
  if (!(density > 0) || !std::isfinite(density) || !value.allFinite()) return out;
  out.pdf = density;
  out.weight = value / density;
  out.valid = true;
  return out;
}

}  // namespace furrow
