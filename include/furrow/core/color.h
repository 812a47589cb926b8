#pragma once
/// \file
/// sRGB <-> linear conversion (IEC 61966-2-1 transfer function, exact formulas).

#include <furrow/core/image.h>

namespace furrow {

/// sRGB-encoded value in [0, 1] -> linear. Values outside [0, 1] are clamped first.
float srgb_to_linear(float s);
/// Linear value -> sRGB-encoded in [0, 1]. Values outside [0, 1] are clamped first.
float linear_to_srgb(float l);

/// A copy with every channel converted to linear (alpha, the 4th channel, is left as it is).
/// Linear images are returned unchanged. \throws InvalidInput for a data image (never converted).
ImageF to_linear(const ImageF& image);
/// A copy with every channel converted to sRGB (alpha left as it is); sRGB images unchanged.
/// \throws InvalidInput for a data image.
ImageF to_srgb(const ImageF& image);

/// 256-entry table: byte b (sRGB) -> its linear value, for 8-bit albedo.
const float* srgb8_to_linear_table();
/// Linear value -> the nearest 8-bit sRGB code (round to nearest, exact: it inverts the table above,
/// so an 8-bit sRGB value decoded and re-encoded is the same byte).
std::uint8_t linear_to_srgb8(float l);

}  // namespace furrow
