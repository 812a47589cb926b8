#include <furrow/dataset/outputs.h>

#include <furrow/core/color.h>
#include <furrow/core/error.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace furrow {

Image8 to_srgb8(const ImageF& color, bool alpha) {
  Image8 out(color.height, color.width, alpha ? 4 : 3, ColorSpace::srgb);
  for (Index y = 0; y < color.height; ++y)
    for (Index x = 0; x < color.width; ++x) {
      // PNG's alpha is straight: a transparent render's colour (the mean over all samples, background
      // ones 0) is divided by its coverage, in linear light, before encoding.
      const float a = alpha ? std::clamp(color.at(y, x, 3), 0.0f, 1.0f) : 1.0f;
      for (Index c = 0; c < 3; ++c) out.at(y, x, c) = a > 0 ? linear_to_srgb8(color.at(y, x, c) / a) : 0;
      if (alpha) out.at(y, x, 3) = static_cast<std::uint8_t>(std::lround(a * 255));
    }
  return out;
}

Image8 normals_to_rgb8(const ImageF& normals, const Image8& segmentation) {
  Image8 n8(normals.height, normals.width, 3, ColorSpace::data);
  for (Index y = 0; y < n8.height; ++y)
    for (Index x = 0; x < n8.width; ++x) {
      const bool hit = segmentation.at(y, x, 0) != 0;
      for (int c = 0; c < 3; ++c) {
        const float v = normals.at(y, x, c);
        n8.at(y, x, c) = hit ? static_cast<std::uint8_t>(std::lround(std::clamp(0.5f * v + 0.5f, 0.0f, 1.0f) * 255)) : 0;
      }
    }
  return n8;
}

}  // namespace furrow
