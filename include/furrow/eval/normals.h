#pragma once
/// \file
/// Surface-normal accuracy (SPEC section 10): per-pixel angular error between a predicted and a
/// ground-truth normal map, over a mask; mean and median angle, the share under 11.25, 22.5 and 30
/// degrees, and the mean cosine similarity.
///
/// Normal maps are ImageF (H x W x C, C >= 3, the first three channels are x, y, z) holding signed
/// components in [-1, 1]; decode_normal_map turns an 8/16-bit file's [0, 1] values into that. Both maps
/// must use the same camera convention; furrow does not flip axes.

#include <furrow/core/image.h>

#include <vector>

namespace furrow {

/// How a normal map's values encode the components.
enum class NormalEncoding {
  signed_unit,    ///< stored as they are, n in [-1, 1] (float files: EXR)
  unsigned_unit,  ///< stored as (n + 1) / 2 in [0, 1] (8- or 16-bit PNG, read as value / max)
};

/// Returns `image` with every value of the first three channels mapped to n = 2 v - 1 (unsigned_unit) or
/// unchanged (signed_unit). \throws InvalidInput for fewer than 3 channels or an inconsistent image.
ImageF decode_normal_map(const ImageF& image, NormalEncoding encoding);

/// Settings of normal_errors.
struct NormalErrorOptions {
  /// A ground-truth normal is surface only if it is finite and its length is within this of 1; others
  /// (background encoded as (0, 0, 0) in a float file, or black = (-1, -1, -1) in a PNG) are excluded and
  /// counted. Predicted normals are normalised; a zero-length or non-finite one is excluded and counted.
  double unit_tolerance = 0.25;
  /// A mask pixel is inside when its first channel is at least this (8-bit value).
  int mask_threshold = 128;
};

/// Per-pixel errors of one image (or several, appended), and what was left out.
struct NormalErrors {
  std::vector<float> angles_deg;  ///< one per scored pixel, in [0, 180]
  std::vector<float> cosines;     ///< one per scored pixel, in [-1, 1]
  Index outside_mask = 0;         ///< pixels the mask excludes
  Index invalid_ground_truth = 0; ///< inside the mask, ground truth not a unit normal
  Index invalid_prediction = 0;   ///< inside, valid ground truth, prediction zero-length or non-finite

  Index scored() const { return static_cast<Index>(angles_deg.size()); }
  /// Appends another image's errors and counts (pooling pixels over a dataset).
  void append(const NormalErrors& other);
};

/// Angular error of every pixel of `prediction` against `ground_truth` (same height and width, >= 3
/// channels, signed components): angle = atan2(|p x g|, p . g), cosine = p . g / (|p| |g|).
/// \throws InvalidInput for different sizes, fewer than 3 channels, an empty or inconsistent image, or a
///   bad option.
NormalErrors normal_errors(const ImageF& prediction, const ImageF& ground_truth, const NormalErrorOptions& options = {});

/// The same over the pixels where `mask` (same height and width, first channel) is at least
/// options.mask_threshold. \throws InvalidInput as above, also for a mask of another size.
NormalErrors normal_errors(const ImageF& prediction, const ImageF& ground_truth, const Image8& mask,
                           const NormalErrorOptions& options = {});

/// Summary statistics of scored pixels.
struct NormalErrorStats {
  Index pixels = 0;
  double mean_deg = 0;
  double median_deg = 0;      ///< the mean of the two middle values for an even count
  double under_11_25 = 0;     ///< share of pixels with angle strictly below 11.25 degrees, in [0, 1]
  double under_22_5 = 0;
  double under_30 = 0;
  double mean_cosine = 0;
};

/// \throws InvalidInput if no pixel was scored (the statistics would be undefined).
NormalErrorStats summarize_normal_errors(const NormalErrors& errors);

}  // namespace furrow
