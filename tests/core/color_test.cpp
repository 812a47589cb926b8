#include <furrow/core/color.h>
#include <furrow/core/error.h>

#include <gtest/gtest.h>

namespace furrow {
namespace {

TEST(Color, KnownValuesOfTheSrgbCurve) {
  EXPECT_FLOAT_EQ(srgb_to_linear(0.0f), 0.0f);
  EXPECT_FLOAT_EQ(srgb_to_linear(1.0f), 1.0f);
  EXPECT_NEAR(srgb_to_linear(0.5f), 0.21404114f, 1e-6f);
  EXPECT_NEAR(srgb_to_linear(0.04045f), 0.04045f / 12.92f, 1e-7f);
  EXPECT_NEAR(linear_to_srgb(0.21404114f), 0.5f, 1e-6f);
  EXPECT_FLOAT_EQ(linear_to_srgb(2.0f), 1.0f);
}

TEST(Color, EightBitRoundTripIsExact) {
  const float* table = srgb8_to_linear_table();
  for (int b = 0; b < 256; ++b) {
    EXPECT_EQ(linear_to_srgb8(table[b]), b);
    EXPECT_EQ(static_cast<int>(linear_to_srgb(table[b]) * 255.0f + 0.5f), b);
  }
  EXPECT_EQ(linear_to_srgb8(-1.0f), 0);
  EXPECT_EQ(linear_to_srgb8(5.0f), 255);
}

TEST(Color, SixteenBitRoundTripIsExact) {
  for (int b = 0; b < 65536; b += 7) {
    const float s = b / 65535.0f;
    EXPECT_EQ(static_cast<int>(linear_to_srgb(srgb_to_linear(s)) * 65535.0f + 0.5f), b) << b;
  }
}

TEST(Color, ImagesConvertColourButNotAlphaOrData) {
  ImageF img(1, 2, 4, ColorSpace::srgb);
  img.pixels = {0.5f, 0.5f, 0.5f, 0.5f, 1.0f, 0.0f, 0.25f, 0.75f};
  const ImageF lin = to_linear(img);
  EXPECT_EQ(lin.color_space, ColorSpace::linear);
  EXPECT_NEAR(lin.pixels[0], 0.21404114f, 1e-6f);
  EXPECT_EQ(lin.pixels[3], 0.5f) << "alpha untouched";
  const ImageF back = to_srgb(lin);
  for (std::size_t i = 0; i < img.pixels.size(); ++i) EXPECT_NEAR(back.pixels[i], img.pixels[i], 1e-6f);
  EXPECT_EQ(to_linear(lin).pixels, lin.pixels);
  ImageF data(1, 1, 1, ColorSpace::data);
  EXPECT_THROW(to_linear(data), InvalidInput);
}

}  // namespace
}  // namespace furrow
