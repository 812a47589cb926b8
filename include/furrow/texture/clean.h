#pragma once
/// \file
/// Cleaning raw expression textures (SPEC section 5, docs/clean.md): two masks decide, texel by texel,
/// whether a raw expression texture keeps its own value or takes the artist-cleaned neutral's.
///
/// - The **coarse mask** is identity-agnostic, in UV space: 1 = keep (face and neck, where expression
///   wrinkles occur), 0 = replace. It comes from an image (white = keep) or from a list of mesh vertices
///   baked into the UV layout.
/// - The **fine mask** is identity-specific: Zivkovic's Gaussian-mixture background subtraction
///   (OpenCV's `BackgroundSubtractorMOG2`) learns the clean neutral as the background and classifies
///   the raw neutral as the frame: 1 = foreground = what the artist removed (hair, dirt, sensor
///   blotches), 0 = background.
/// - A texel takes the clean neutral's value where it is outside the coarse mask or inside the fine
///   mask; everywhere else the raw expression texture is kept, wrinkles included.
///
/// Masks are H x W x 1 ColorSpace::data images with values in [0, 1].

#include <furrow/core/image.h>
#include <furrow/texture/texel_map.h>

#include <vector>

namespace furrow {

/// Settings of the fine mask. The MOG2 defaults are OpenCV's; the morphology defaults keep strands
/// one or two texels wide (docs/clean.md has the reasoning and the measured IoU).
struct CleanOptions {
  /// MOG2 `varThreshold`: a raw texel is background when its squared distance to the learned mean
  /// (summed over channels, 8-bit units) is below var_threshold * variance. OpenCV's default, 16.
  double var_threshold = 16.0;
  /// MOG2 `varInit`: the variance (8-bit units squared) of the Gaussian learned from the one clean
  /// frame. OpenCV's default, 15. With the defaults a raw texel is foreground once its RGB distance to
  /// the clean neutral exceeds sqrt(16 * 15) = 15.5 levels of 255.
  double var_init = 15.0;
  /// MOG2 shadow detection. Off: the mask is learned on two neutrals lit alike (the clean one is the
  /// raw one painted over), so a raw texel darker than the clean one is not a cast shadow but hair,
  /// stubble or dirt, which must be removed. With it on, MOG2 labels a darker, same-hue texel a
  /// "shadow" (and such texels are kept, not masked): dark hair on skin would stay in the textures.
  bool detect_shadows = false;
  /// MOG2 `shadowThreshold` (tau) when detect_shadows: a texel up to 1/tau times darker may be a
  /// shadow. OpenCV's default, 0.5.
  double shadow_threshold = 0.5;
  /// Morphological opening of the foreground (removes specks smaller than the disc), disc radius in
  /// texels; 0 = none. Off by default: opening with any disc erases strands as thin as the disc, and
  /// thin strands are what hair looks like at 1K.
  int open_radius = 0;
  /// Morphological closing (fills holes and gaps up to the disc inside an artefact), disc radius in
  /// texels; 0 = none. Default 1 (OpenCV's 3 x 3 elliptic element): fills single texels inside blotches
  /// whose noise happened to match the skin.
  int close_radius = 1;
  /// Dilation after opening and closing, disc radius in texels; 0 = none. Grows the mask over faint,
  /// soft artefact edges that fall under the threshold (at the cost of replacing that many clean
  /// texels around each artefact). Default 0.
  int dilate_radius = 0;
  /// How data values (displacement) meet MOG2's 8 bits, as displacement maps read them elsewhere
  /// (height = (value - mid_level) x scale): a value becomes the level 127.5 + 255 x height, clamped to
  /// [0, 255], so heights in [-0.5, 0.5] span the range and a signed map keeps its sign. The
  /// defaults (0.5, 1) give the level 255 x value, values in [0, 1]. For heights in mesh units around
  /// 0 (furrow's displacement maps) use mid_level 0 and a scale of 0.5 / the largest |height| (e.g.
  /// 10 for +-0.05 cm). Colour images ignore them.
  double mid_level = 0.5;
  double scale = 1.0;
};

/// The fine mask: `raw_neutral` as a frame against a MOG2 background learned from `clean_neutral`
/// (learning rate 0 on the raw frame, so the raw neutral never enters the model), then opening,
/// closing and dilation per `options`. Both images: H x W x C with C = 1 (data, e.g. displacement),
/// 3 (colour) or 4 (colour + alpha, alpha ignored), the same size, channels and colour space. Values
/// are converted to 8 bits for MOG2: sRGB values as v * 255, linear values through the sRGB curve (so
/// thresholds are in display levels), data values through options.mid_level and options.scale.
/// \returns H x W x 1 data image, 1 = foreground (raw differs from clean: remove), 0 = background.
/// \throws InvalidInput for an empty image, different sizes / channels / colour spaces, unsupported
/// channel counts, a non-finite value, or options out of range.
ImageF fine_mask(const ImageF& clean_neutral, const ImageF& raw_neutral, const CleanOptions& options = {});

/// A coarse mask from an image in the UV layout: white = keep. A texel is kept (1) where its grey
/// value (channel 0 for 1 or 2 channels, the mean of R, G, B for 3 or 4) is > `threshold`, else 0.
/// \throws InvalidInput for an empty image, a non-finite value or a threshold outside [0, 1].
ImageF coarse_mask_from_image(const ImageF& image, float threshold = 0.5f);

/// A coarse mask baked from mesh regions: each listed vertex has membership 1, every other 0; the
/// membership is interpolated over each triangle of `texels` and a texel is kept (1) where it is
/// > 0.5. Texels no triangle covers (outside the islands and their gutter) are 0. Duplicates are fine.
/// \throws InvalidInput if a vertex index is outside the texel map's mesh.
ImageF coarse_mask_from_vertices(const TexelMap& texels, const std::vector<Index>& keep_vertices);

/// The mask actually applied: 1 where a texel takes the clean neutral's value, i.e.
/// 1 - coarse * (1 - fine) (for binary masks: outside the coarse mask or inside the fine mask).
/// \throws InvalidInput unless both are H x W x 1 of the same size with values in [0, 1].
ImageF combined_mask(const ImageF& coarse, const ImageF& fine);

/// The cleaned texture: per texel, with m = combined_mask(coarse, fine),
/// out = (1 - m) * raw + m * clean_neutral (exactly raw where m = 0, exactly the clean neutral where
/// m = 1). Works for any channel count (albedo, displacement). The result has raw's colour space.
/// \throws InvalidInput if raw and clean_neutral differ in size, channels or colour space, the masks
/// are not H x W x 1 of that size with values in [0, 1], or a value is not finite.
ImageF clean_texture(const ImageF& raw, const ImageF& clean_neutral, const ImageF& coarse, const ImageF& fine);

/// A stand-in background for a raw texture that has no artist-cleaned version: a median filter of
/// the given radius (window 2 * radius + 1, per channel, on the 8-bit values as fine_mask sees them,
/// borders replicated; data through `options`' mid-level and scale, and back), returned in the input's
/// colour space and layout (an alpha channel is copied). Thin, dark or bright details narrower
/// than the window (hair, stubble, specular highlights) are replaced by their surroundings.
/// \throws InvalidInput for an empty image, unsupported channels or a radius outside [1, 127].
ImageF median_background(const ImageF& raw, int radius, const CleanOptions& options = {});

}  // namespace furrow
