#pragma once
/// \file
/// Writers of rendered ground truth shared by `furrow render` and `furrow dataset`: 8-bit sRGB views of
/// linear colour and of normals, and float32 `.npy` arrays.
#include <furrow/core/atomic_file.h>
#include <furrow/core/image.h>

#include <filesystem>
#include <vector>

namespace furrow {

/// Linear RGB(A) to 8-bit sRGB, with alpha (0..1 to 0..255) when `alpha`. `color` is premultiplied
/// (a render's mean over its samples); the result is straight, as PNG stores it: RGB / alpha, and 0
/// where alpha is 0.
Image8 to_srgb8(const ImageF& color, bool alpha);

/// Camera-space normals (H x W x 3 in [-1, 1]) as 8-bit 0.5 n + 0.5; pixels with segmentation 0 are black.
Image8 normals_to_rgb8(const ImageF& normals, const Image8& segmentation);

/// A float32 C-order rows x cols `.npy` (version 1.0), written through a temporary file.
/// \throws IoError; InvalidInput if data.size() != rows * cols.
void write_npy(const std::filesystem::path& path, const std::vector<float>& data, std::size_t rows, std::size_t cols,
               Overwrite overwrite = Overwrite::forbid);

}  // namespace furrow
