#pragma once
/// \file
/// The image value type: (H, W, C), row-major, interleaved, the layout of a C-contiguous numpy array.
/// The colour space is a field, never guessed from a file suffix.

#include <furrow/core/types.h>

#include <cstdint>
#include <vector>

namespace furrow {

/// How pixel values are to be read. sRGB values are display-encoded; linear values are scene-linear;
/// data (displacement, weights, masks) is never colour-converted.
enum class ColorSpace { srgb, linear, data };

/// An H x W image of C interleaved channels of type T. Pixel (y, x) channel c is
/// `pixels[(y * width + x) * channels + c]`; row 0 is the top row.
template <typename T>
struct Image {
  Index height = 0;
  Index width = 0;
  Index channels = 0;
  ColorSpace color_space = ColorSpace::srgb;
  std::vector<T> pixels;

  Image() = default;
  Image(Index h, Index w, Index c, ColorSpace space, T fill = T{})
      : height(h), width(w), channels(c), color_space(space),
        pixels(static_cast<std::size_t>(h) * w * c, fill) {}

  T& at(Index y, Index x, Index c) { return pixels[(static_cast<std::size_t>(y) * width + x) * channels + c]; }
  const T& at(Index y, Index x, Index c) const {
    return pixels[(static_cast<std::size_t>(y) * width + x) * channels + c];
  }
  bool empty() const { return pixels.empty(); }
};

using Image8 = Image<std::uint8_t>;
using Image16 = Image<std::uint16_t>;
using ImageF = Image<float>;

}  // namespace furrow
