#include <furrow/core/color.h>
#include <furrow/core/error.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace furrow {

float srgb_to_linear(float s) {
  const double x = std::clamp(double(s), 0.0, 1.0);
  return static_cast<float>(x <= 0.04045 ? x / 12.92 : std::pow((x + 0.055) / 1.055, 2.4));
}

float linear_to_srgb(float l) {
  const double x = std::clamp(double(l), 0.0, 1.0);
  return static_cast<float>(x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055);
}

namespace {

ImageF convert(const ImageF& image, ColorSpace target, float (*f)(float)) {
  require(image.color_space != ColorSpace::data, "cannot colour-convert a data image (displacement, weights, masks)");
  if (image.color_space == target) return image;
  ImageF out = image;
  out.color_space = target;
  const Index colour_channels = image.channels == 4 ? 3 : image.channels == 2 ? 1 : image.channels;
  const std::size_t n = static_cast<std::size_t>(image.height) * image.width;
  for (std::size_t p = 0; p < n; ++p) {
    for (Index c = 0; c < colour_channels; ++c) {
      float& v = out.pixels[p * image.channels + c];
      v = f(v);
    }
  }
  return out;
}

struct Tables {
  std::array<float, 256> to_linear;
  std::array<float, 255> thresholds;  // linear midpoints between consecutive codes
  Tables() {
    for (int b = 0; b < 256; ++b) to_linear[b] = srgb_to_linear(b / 255.0f);
    for (int b = 0; b < 255; ++b) thresholds[b] = 0.5f * (to_linear[b] + to_linear[b + 1]);
  }
};

const Tables& tables() {
  static const Tables t;
  return t;
}

}  // namespace

ImageF to_linear(const ImageF& image) { return convert(image, ColorSpace::linear, srgb_to_linear); }
ImageF to_srgb(const ImageF& image) { return convert(image, ColorSpace::srgb, linear_to_srgb); }

const float* srgb8_to_linear_table() { return tables().to_linear.data(); }

std::uint8_t linear_to_srgb8(float l) {
  // The code whose linear value is nearest: a binary search over the midpoints. Exact inverse of the
  // decoding table, so 8-bit sRGB albedo survives decode -> blend with weight 0 -> encode bit for bit.
  const auto& th = tables().thresholds;
  if (!(l > th[0])) return 0;  // also NaN -> 0
  const auto it = std::upper_bound(th.begin(), th.end(), l);
  return static_cast<std::uint8_t>(it - th.begin());
}

}  // namespace furrow
