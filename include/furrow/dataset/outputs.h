#pragma once
/// \file
/// Views of rendered ground truth shared by `furrow render` and `furrow dataset`: 8-bit sRGB of linear
/// colour and of normals (their `.npy` arrays are written by furrow/io/npy.h).
#include <furrow/core/image.h>

namespace furrow {

/// Linear RGB(A) to 8-bit sRGB, with alpha (0..1 to 0..255) when `alpha`. `color` is premultiplied
/// (a render's mean over its samples); the result is straight, as PNG stores it: RGB / alpha, and 0
/// where alpha is 0.
Image8 to_srgb8(const ImageF& color, bool alpha);

/// Camera-space normals (H x W x 3 in [-1, 1]) as 8-bit 0.5 n + 0.5; pixels with segmentation 0 are black.
Image8 normals_to_rgb8(const ImageF& normals, const Image8& segmentation);

}  // namespace furrow
