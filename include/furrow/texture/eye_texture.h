#pragma once
/// \file
/// Iris and sclera albedo made from parameters (docs/render.md#eyes): furrow's own procedural model,
/// evaluated on the eye's own coordinates, so any eye mesh with an iris and a sclera gets it.
///
/// **Iris.** Coordinates: r, the distance from the eye's axis in iris radii (0 at the pupil's
/// centre, 1 at the limbus), and theta, the angle about the axis (radians). From the inside out:
/// - the pupil, r < `pupil` (black, albedo 0.004), and the pupillary ruff just outside it (a dark
///   rim 0.03 iris radii wide);
/// - the pupillary zone up to the collarette, a zig-zag ring at about a third of the way from the
///   pupil to the limbus, more pigmented (melanin + 0.35 (1 - melanin) x `central_pigment`) and
///   lighter at the collarette's ridge;
/// - the ciliary zone: radial fibres (ridged periodic noise in theta, at 40 to 180 cycles, whose
///   phase drifts with r), and crypts, 6 to 16 radially elongated pits of random size and depth that
///   are darker (the stroma is thinner there);
/// - the limbal ring, a darkening towards r = 1 (`limbal_ring` of the albedo at the limbus).
/// The colour is the stroma's scattering seen through melanin: albedo = S exp(-1.6 m k), S = (0.30,
/// 0.40, 0.55) the bluish scattering of a stroma without pigment, m the local melanin and
/// k = (1, 1.43, 2.57) eumelanin's absorption at 610, 550 and 465 nm relative to 610 nm (its
/// lambda^-3.48 slope, Jacques 2013, "Optical properties of biological tissues: a review"):
/// m = 0 is blue (0.30, 0.40, 0.55), 0.15 grey-blue (0.24, 0.28, 0.30), 0.3 green-grey (0.19, 0.20,
/// 0.16), 0.5 hazel (0.13, 0.13, 0.07), 0.7 light brown (0.10, 0.08, 0.03), 1 dark brown (0.06, 0.04,
/// 0.009). S and 1.6 are estimates chosen so that the range spans blue to dark brown eyes.
///
/// **Sclera.** Coordinates: a, the angle from the limbus towards the eye's equator in [0, 1] (0 at
/// the limbus, 1 a quarter circle from the axis), and theta as above. White (0.66, 0.62, 0.58),
/// tinted and darker towards (0.56, 0.45, 0.40) with a^1.5 x `sclera_tint` (the eye's corners, which
/// the lids shade and the tear meniscus wets), greyer within 0.08 of the limbus, and 8 to 14
/// conjunctival vessels: wandering lines from the equator towards the limbus, red (0.45, 0.10, 0.08)
/// with an opacity `vessels` x a, half-width 0.004 to 0.009 radians (about 0.05 to 0.1 mm on a 12 mm
/// eye). The whites are estimates (a sclera reflects about 60 % of the light).
///
/// The pattern (fibres' phases, crypts, collarette, vessels) is drawn from `seed`: every identity
/// has its own iris.

#include <Eigen/Core>

#include <cstdint>

namespace furrow {

struct EyeTextureParameters {
  double iris_melanin = 0.5;      ///< 0 blue to 1 dark brown, [0, 1]
  double pupil = 0.3;             ///< pupil radius over the iris radius, [0.1, 0.7]
  /// The iris' angular radius about the eyeball's centre, degrees, [20, 40]: 30 gives ICT-FaceKit's
  /// eye (its iris plane 1 cm in front of the ball's centre) an iris 11.7 mm across, the mean
  /// horizontal visible iris (white-to-white) diameter of adults (11.71 +- 0.42 mm, Ruefer et al.
  /// 2005, "White-to-white corneal diameter: normal values in healthy humans").
  double iris_angle_deg = 30;
  double central_pigment = 0.5;   ///< extra melanin of the pupillary zone (central heterochromia), [0, 1]
  double limbal_ring = 0.6;       ///< darkening at the limbus, [0, 1)
  double sclera_tint = 0.5;       ///< yellow-pink tint of the sclera towards the equator, [0, 1]
  double vessels = 0.5;           ///< opacity of the conjunctival vessels at the equator, [0, 1]
  std::uint64_t seed = 0;         ///< the pattern
};

/// \throws InvalidInput naming the parameter outside its range (or not finite).
void validate(const EyeTextureParameters& p);

/// The iris' linear RGB albedo at (r, theta); r in iris radii (values above 1 give the limbus').
Eigen::Vector3f iris_albedo(double r, double theta, const EyeTextureParameters& p);

/// The sclera's linear RGB albedo at (a, theta); a in [0, 1] (clamped).
Eigen::Vector3f sclera_albedo(double a, double theta, const EyeTextureParameters& p);

}  // namespace furrow
