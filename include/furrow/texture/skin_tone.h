#pragma once
/// \file
/// Skin tones from few scans (docs/texture.md#skin-tones): one scanned albedo carried to other skin
/// tones, its detail kept.
///
/// A tone is named by its ITA, the individual typology angle of the skin's mean CIELAB colour
/// (Chardon et al. 1991): ITA = atan((L* - 50) / b*) in degrees; above 55 very light, 41 to 55
/// light, 28 to 41 intermediate, 10 to 28 tan, -30 to 10 brown, below -30 dark. The transform is a
/// change of pigment concentration seen as a change of absorbance: every texel's linear RGB is
/// multiplied by one factor per channel, chosen so that the mean colour of the skin (the reference
/// texels) reaches the target. In optical density (-log albedo) that adds the same amount to every
/// texel, so each texel's contrast to its surroundings (pores, freckles, brows, the wrinkle maps'
/// creases) is kept exactly, except where a bright texel would exceed albedo 1: there its colour is
/// scaled down as a whole, keeping its hue.
///
/// The target's CIELAB for an ITA: b* interpolated through b*(65) = 13, b*(35) = 18, b*(0) = 19,
/// b*(-50) = 14 and a* = 11 (estimates shaped after population means of skin colorimetry, which put
/// b* highest for intermediate and tan skin), then L* = 50 + b* tan(ITA), so the ITA is exact.

#include <furrow/core/image.h>
#include <furrow/core/mesh.h>
#include <furrow/geometry/face_regions.h>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace furrow {

/// CIELAB (D65 white, the sRGB primaries) of a linear sRGB colour, and back.
Eigen::Vector3d linear_srgb_to_lab(const Eigen::Vector3d& rgb);
Eigen::Vector3d lab_to_linear_srgb(const Eigen::Vector3d& lab);

/// ITA of a CIELAB colour, degrees: atan2(L* - 50, b*).
double individual_typology_angle(const Eigen::Vector3d& lab);

/// The CIELAB skin colour furrow gives a tone of ITA `ita_deg` (file comment); `ita_deg` in [-70, 80].
/// \throws InvalidInput outside that range.
Eigen::Vector3d skin_lab_for_ita(double ita_deg);

/// The mean CIELAB colour of `albedo` (sRGB-encoded or linear, 3 or 4 channels) over the texels whose
/// `weights` (H*W, row-major) are above 0.5: the mean of their linear RGB, converted.
/// \throws InvalidInput on a size mismatch, fewer than 3 channels or no such texel.
Eigen::Vector3d mean_skin_lab(const ImageF& albedo, const std::vector<float>& weights);

/// Per-channel linear factors that move the mean colour of `albedo` over `weights` to `target_lab`,
/// clipping included: three fixed-point refinements of target / mean. \throws as mean_skin_lab.
Eigen::Vector3f skin_tone_factors(const ImageF& albedo, const std::vector<float>& weights, const Eigen::Vector3d& target_lab);

/// Per texel of a `width` x `height` map in `neutral`'s UV layout (the faces of `materials`; empty =
/// all), the weight of the skin that names a face's tone: the largest weight of the forehead,
/// glabella, crow's feet and nasolabial regions there (forehead and cheeks: no brows, lips, eyes or
/// hair), 0 outside the layout. \throws InvalidInput for regions of another mesh or a bad size.
std::vector<float> skin_reference_weights(const Mesh& neutral, const FaceRegions& regions, Index width, Index height,
                                          const std::vector<std::string>& materials = {});

/// `albedo` (sRGB-encoded or linear, 3 or 4 channels; alpha kept) with its linear RGB multiplied by
/// `factors` (a texel brighter than 1 in some channel scaled down as a whole), in its own colour
/// space. \throws InvalidInput for fewer than 3 channels or non-finite or negative factors.
ImageF apply_skin_tone(const ImageF& albedo, const Eigen::Vector3f& factors);

}  // namespace furrow
