#pragma once
/// \file
/// Meso-scale skin detail from the albedo (docs/texture.md#meso): pores, fine lines and blemishes,
/// darker than the skin around them in a scan's albedo, become small recesses, as the meso-displacement
/// map of Wood et al. 2021 ("Fake it till you make it: face analysis in the wild using synthetic data
/// alone", ICCV), made there by high-pass filtering the albedo. GENERATED from the albedo, not scanned.
///
/// h = depth x clamp((L - blur(L)) / blur(L), -1, 1) (negative: a recess), with L the albedo's linear luminance (Rec. 709)
/// box-resampled to the output size and blur a Gaussian of `sigma_mm` (BORDER_REFLECT); heights in
/// mesh units. Below the subdivided geometry's resolution, so the renderer uses it for shading only:
/// it is added to the bump map, not to the displaced geometry (render/face_render.h).

#include <furrow/core/image.h>

namespace furrow {

struct MesoOptions {
  /// The renderer adds it to the bump (FaceRendererOptions::meso). Off by default: on 1024-px maps it
  /// changes a 512 px render by less than its own noise and raises that noise (docs/texture.md#meso).
  bool enabled = false;
  double sigma_mm = 0.5;      ///< the high-pass scale: detail finer than this on the skin, mm (> 0)
  double depth_mm = 0.2;      ///< recess at a relative darkening of 1 (the clamp), mm (>= 0)
  double units_per_mm = 0.1;  ///< mesh units per millimetre (ICT-FaceKit: 0.1, centimetres; > 0)
};

/// \throws InvalidInput naming the option that is not finite or out of range.
void validate(const MesoOptions& options);

/// The meso heights (`height` x `width` x 1, data, mesh units, <= 0 where darker than around) of
/// `albedo` (sRGB or linear, 3 or 4 channels) on a layout of `texels_per_mm` output texels per
/// millimetre of skin (the median over the layout; geometry/subdivision.h's AutoLevel gives texels
/// and mesh units per face side).
/// \throws InvalidInput for an empty or data albedo, a non-positive size or density, or bad options.
ImageF meso_displacement(const ImageF& albedo, Index width, Index height, double texels_per_mm,
                         const MesoOptions& options = {});

}  // namespace furrow
