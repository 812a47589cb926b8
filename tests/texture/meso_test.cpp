// Meso detail from the albedo (texture/meso.h): a flat albedo has none; a dark dot on grey skin
// becomes a recess of depth x its relative darkening, clamped, with nothing far from it; the albedo's
// colour space is honoured; bad inputs are refused naming the option.
#include "support/expect.h"

#include <furrow/core/color.h>
#include <furrow/texture/meso.h>

#include <gtest/gtest.h>

#include <algorithm>

namespace furrow {
namespace {

TEST(Meso, AFlatAlbedoHasNone) {
  const ImageF flat(32, 32, 3, ColorSpace::srgb, 0.6f);
  const ImageF h = meso_displacement(flat, 32, 32, 2.0);
  ASSERT_EQ(h.width, 32);
  ASSERT_EQ(h.channels, 1);
  EXPECT_EQ(h.color_space, ColorSpace::data);
  for (float v : h.pixels) EXPECT_NEAR(v, 0.0f, 1e-7f);
}

TEST(Meso, ADarkDotIsARecessAndTheRestStaysFlat) {
  ImageF a(64, 64, 3, ColorSpace::linear, 0.5f);
  for (int c = 0; c < 3; ++c) a.pixels[(32 * 64 + 32) * 3 + c] = 0.25f;  // half as bright: contrast about -0.5
  MesoOptions o;
  o.depth_mm = 0.2;
  o.units_per_mm = 0.1;
  o.sigma_mm = 1.0;
  const ImageF h = meso_displacement(a, 64, 64, 2.0, o);  // sigma 2 texels
  const float at = h.at(32, 32, 0);
  EXPECT_LT(at, -0.3f * 0.02f) << "a recess of about half the full depth (0.02 mesh units)";
  EXPECT_GT(at, -0.02f) << "within the clamp";
  EXPECT_NEAR(h.at(5, 5, 0), 0.0f, 1e-6f) << "far from the dot";
  EXPECT_EQ(*std::min_element(h.pixels.begin(), h.pixels.end()), at) << "deepest at the dot";
  // the same picture in sRGB bytes gives the same heights
  ImageF s = a;
  for (float& v : s.pixels) v = linear_to_srgb(v);
  s.color_space = ColorSpace::srgb;
  EXPECT_NEAR(meso_displacement(s, 64, 64, 2.0, o).at(32, 32, 0), at, 1e-5f);
  // depth 0: none; downsampled output: the dot is averaged in
  o.depth_mm = 0;
  for (float v : meso_displacement(a, 64, 64, 2.0, o).pixels) EXPECT_EQ(v, 0.0f);
  EXPECT_EQ(meso_displacement(a, 32, 16, 1.0).width, 32);
}

TEST(Meso, BadInputIsRefused) {
  const ImageF a(8, 8, 3, ColorSpace::linear, 0.5f);
  MesoOptions o;
  o.sigma_mm = 0;
  test::expect_invalid([&] { (void)meso_displacement(a, 8, 8, 1.0, o); }, "meso: sigma");
  o = {};
  o.depth_mm = -1;
  test::expect_invalid([&] { (void)meso_displacement(a, 8, 8, 1.0, o); }, "meso: depth");
  test::expect_invalid([&] { (void)meso_displacement(a, 8, 8, 0.0); }, "texels per millimetre");
  test::expect_invalid([&] { (void)meso_displacement(ImageF(8, 8, 1, ColorSpace::data, 0.5f), 8, 8, 1.0); }, "3- or 4-channel");
  ImageF data = a;
  data.color_space = ColorSpace::data;
  test::expect_invalid([&] { (void)meso_displacement(data, 8, 8, 1.0); }, "declared data");
}

}  // namespace
}  // namespace furrow
