#pragma once
/// \file
/// The hair fibre BSDF of Chiang et al. 2016, "A practical and controllable hair and fur model for
/// production path tracing" (the model of pbrt-v3/v4's HairBSDF and Cycles' Principled Hair BSDF):
/// evaluation, density and importance sampling, as pure math on directions in the fibre's frame.
///
/// The fibre is a rough dielectric cylinder with an absorbing interior. Light leaving along wo after
/// p internal segments (p = 0 R, 1 TT, 2 TRT, 3 all longer paths together) gives
///
///     S(wo, wi) = sum_{p=0..2} M_p(theta_i, theta_o,p) A_p N_p(phi)  +  M_3(theta_i, theta_o) A_3 / (2 pi)
///
/// with theta the longitudinal angle (sin theta = w.x), phi = phi_i - phi_o the azimuth difference
/// (phi = atan2(w.z, w.y)), and
///
/// - M_p: d'Eon et al. 2011's longitudinal lobe ("An energy-conserving hair reflectance model"),
///     M_p = exp(-sin theta_i sin theta_o / v) I0(cos theta_i cos theta_o / v) / (2 v sinh(1 / v)),
///   a density in theta_i with the measure cos theta_i dtheta_i, evaluated in log form (no overflow
///   for small v). Variances (Chiang eq. 7): v_0 = (0.726 b_m + 0.812 b_m^2 + 3.7 b_m^20)^2,
///   v_1 = v_0 / 4, v_2 = v_3 = 4 v_0. The cuticle scales' tilt alpha rotates theta_o per lobe
///   (Chiang sec. 4.3, pbrt-v4): theta_o,0 = theta_o - 2 alpha, theta_o,1 = theta_o + alpha,
///   theta_o,2 = theta_o + 4 alpha.
/// - A_p: attenuation (Chiang eqs. 3-6). With gamma_o = asin(h), the refracted ray's
///   sin theta_t = sin theta_o / eta, the modified index eta' = sqrt(eta^2 - sin^2 theta_o) / cos theta_o
///   and sin gamma_t = h / eta': f = the exact unpolarised dielectric Fresnel reflectance at
///   cos theta_o cos gamma_o, T = exp(-sigma_a 2 cos gamma_t / cos theta_t), A_0 = f, A_1 = (1 - f)^2 T,
///   A_2 = A_1 T f, A_3 = A_2 T f / (1 - T f).
/// - N_p: azimuthal lobe (Chiang eqs. 8-11), the logistic of scale
///   s = sqrt(pi / 8) (0.265 b_n + 1.194 b_n^2 + 5.372 b_n^22) trimmed to [-pi, pi], centred on
///   Phi_p = 2 p gamma_t - 2 gamma_o + p pi (differences wrapped to [-pi, pi]).
///
/// Sampling (d'Eon et al. 2013, "Importance sampling for physically-based hair fiber models"; Chiang
/// sec. 4.4): a lobe p with probability A_p / sum A (channel means), theta_i by the exact inversion of
/// M_p, phi by the inverse CDF of the trimmed logistic (uniform for p = 3). The density is the mixture
/// of the four lobes' densities, so sample(), pdf() and eval() agree to rounding.

#include <Eigen/Core>

namespace furrow {

/// The absorption coefficient of a hair fibre's interior, per unit of the fibre's radius (the
/// Chiang et al. 2016 / pbrt-v3 normalisation), from eumelanin and pheomelanin concentrations
/// (the coefficients of pbrt-v3's SigmaAFromConcentration and Cycles' melanin mode):
/// sigma_a = eumelanin * (0.419, 0.697, 1.37) + pheomelanin * (0.187, 0.4, 1.05)  (linear RGB).
/// Eumelanin 0 (white) ... ~0.3 blond ... 1.3 brown ... 8 black.
/// \throws InvalidInput for negative or non-finite values.
Eigen::Vector3d hair_absorption_from_melanin(double eumelanin, double pheomelanin);

/// The material of a fibre (the Principled Hair BSDF's inputs, Cycles names in brackets).
struct HairBsdfParameters {
  Eigen::Vector3d sigma_a = Eigen::Vector3d::Zero(); ///< absorption per unit radius (linear RGB), finite, >= 0
  double beta_m = 0.3;     ///< longitudinal roughness, (0, 1] (Cycles' Roughness)
  double beta_n = 0.3;     ///< azimuthal roughness, (0, 1] (Cycles' Radial Roughness)
  double alpha_deg = 2.0;  ///< cuticle scale tilt, degrees (Cycles' Offset), in [-30, 30]
  double eta = 1.55;       ///< index of refraction of the fibre, finite, > 1
};

/// Checks every field's range (see HairBsdfParameters).
/// \throws InvalidInput naming the bad field.
void validate(const HairBsdfParameters& p);

/// The BSDF at one point of a fibre. Directions are unit vectors in the fibre's local frame:
/// x along the fibre (root to tip), z towards the side the ray came from (perpendicular to x), y = z cross x;
/// h in [-1, 1] is the offset across the fibre's width where the ray hit it (pbrt-v3's h = -1 + 2v),
/// measured along y.
///
/// Degenerate directions: a non-finite wo or wi gives S = 0, pdf 0 and an invalid sample; wo along
/// the fibre (cos theta_o = 0) is finite (the Fresnel factor is 1 there, so only R remains).
/// Evaluation is thread-safe (const, no state).
class HairBsdf {
public:
  /// \throws InvalidInput for invalid parameters (validate()) or h outside [-1, 1] or not finite.
  HairBsdf(const HairBsdfParameters& p, double h);

  /// The scattering function S(wo, wi) (linear RGB, per steradian): outgoing radiance along wo =
  /// integral over the sphere of S(wo, wi) L(wi) dwi. (This is pbrt-v3's f(wo, wi) * |cos theta_i|,
  /// i.e. its `fsum` before the division by AbsCosTheta(wi): the caller does NOT multiply by a
  /// cosine.) R, TT, TRT lobes (p = 0, 1, 2) with the tilt, and the residual p = 3 lobe with a
  /// uniform azimuth. With sigma_a = 0 it integrates to 1 over wi (white furnace).
  Eigen::Vector3d eval(const Eigen::Vector3d& wo, const Eigen::Vector3d& wi) const;

  /// The density (per steradian) with which sample() draws wi; integrates to 1 over the sphere.
  double pdf(const Eigen::Vector3d& wo, const Eigen::Vector3d& wi) const;

  /// eval() and pdf() at once (one pass over the lobes: what a light sample needs).
  void eval_pdf(const Eigen::Vector3d& wo, const Eigen::Vector3d& wi, Eigen::Vector3d& value, double& density) const;

  struct Sample {
    Eigen::Vector3d wi = Eigen::Vector3d::Zero();      ///< unit, the fibre's frame
    Eigen::Vector3d weight = Eigen::Vector3d::Zero();  ///< eval(wo, wi) / pdf(wo, wi)
    double pdf = 0;                                    ///< pdf(wo, wi), per steradian
    bool valid = false;  ///< false: no direction (non-finite wo, or a zero density); weight 0
  };
  /// Draws wi from four uniforms in [0, 1): u0 the lobe p by the attenuations' share (channel means
  /// of A_p, as pbrt-v4's ApPDF), u1 and u2 theta_i from M_p (the exact inversion of d'Eon et al.
  /// 2013), u3 phi from N_p's trimmed logistic (uniform for p = 3). weight = eval(wo, wi) / pdf(wo, wi),
  /// both computed at the returned wi in one pass.
  Sample sample(const Eigen::Vector3d& wo, double u0, double u1, double u2, double u3) const;

  double h() const { return h_; }                          ///< the offset across the width
  const HairBsdfParameters& parameters() const { return params_; }

private:
  struct Outgoing;  // per-wo terms (angles, gamma_t, A_p, lobe probabilities), defined in the source
  Outgoing outgoing(const Eigen::Vector3d& wo) const;
  // S and the density at wi for the terms of one wo.
  void evaluate(const Outgoing& o, const Eigen::Vector3d& wi, Eigen::Vector3d* value, double* density) const;

  HairBsdfParameters params_;
  double h_ = 0;
  double gamma_o_ = 0;          // asin(h)
  double v_[4] = {};            // longitudinal variances of p = 0..3
  double s_ = 0;                // logistic scale
  double trim_norm_ = 1;        // logistic CDF(pi) - CDF(-pi)
  double sin2k_alpha_[3] = {};  // sin(2^k alpha), k = 0, 1, 2
  double cos2k_alpha_[3] = {};
};

}  // namespace furrow
