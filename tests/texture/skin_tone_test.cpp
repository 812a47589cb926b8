// Skin tones (texture/skin_tone.h): CIELAB and ITA as defined, and one real scan's albedo (Lee
// Perry-Smith's) carried across the six ITA classes with its detail kept.
#include <furrow/core/color.h>
#include <furrow/core/error.h>
#include <furrow/io/image_io.h>
#include <furrow/texture/skin_tone.h>

#include "support/test_data.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace furrow {
namespace {

TEST(SkinTone, LabAndItaAreTheCieAndChardonDefinitions) {
  const Eigen::Vector3d white = linear_srgb_to_lab(Eigen::Vector3d::Ones());
  EXPECT_NEAR(white.x(), 100, 1e-3);
  EXPECT_NEAR(white.y(), 0, 1e-3);
  EXPECT_NEAR(white.z(), 0, 1e-3);
  // sRGB red's CIELAB (D65) is the published 53.24, 80.09, 67.20.
  const Eigen::Vector3d red = linear_srgb_to_lab(Eigen::Vector3d(1, 0, 0));
  EXPECT_NEAR(red.x(), 53.24, 0.02);
  EXPECT_NEAR(red.y(), 80.09, 0.02);
  EXPECT_NEAR(red.z(), 67.20, 0.02);
  // A skin-like colour round-trips.
  const Eigen::Vector3d rgb(srgb_to_linear(0.8f), srgb_to_linear(0.6f), srgb_to_linear(0.5f));
  EXPECT_LT((lab_to_linear_srgb(linear_srgb_to_lab(rgb)) - rgb).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_NEAR(individual_typology_angle({60, 0, 10}), 45, 1e-9);
  EXPECT_NEAR(individual_typology_angle({40, 0, 10}), -45, 1e-9);
  for (double ita : {-60.0, -50.0, -30.0, 0.0, 10.0, 28.0, 41.0, 55.0, 70.0})
    EXPECT_NEAR(individual_typology_angle(skin_lab_for_ita(ita)), ita, 1e-9) << ita;
  EXPECT_THROW(skin_lab_for_ita(85), InvalidInput);
  EXPECT_THROW(skin_lab_for_ita(std::nan("")), InvalidInput);
}

// High-pass energy of log luminance (contrast at pore and freckle scale): the squared difference of
// each reference texel's log luminance from its 5 x 5 neighbourhood's mean.
double contrast_energy(const ImageF& albedo, const std::vector<float>& weights) {
  const Index w = albedo.width, h = albedo.height;
  std::vector<double> logl(static_cast<std::size_t>(w * h));
  for (Index i = 0; i < w * h; ++i) {
    double l = 0;
    for (Index c = 0; c < 3; ++c) l += (c == 0 ? 0.2126 : c == 1 ? 0.7152 : 0.0722) * srgb_to_linear(albedo.pixels[3 * i + c]);
    logl[static_cast<std::size_t>(i)] = std::log(std::max(l, 1e-4));
  }
  double e = 0;
  for (Index y = 2; y + 2 < h; ++y)
    for (Index x = 2; x + 2 < w; ++x) {
      if (!(weights[static_cast<std::size_t>(y * w + x)] > 0.5f)) continue;
      double m = 0;
      for (Index dy = -2; dy <= 2; ++dy)
        for (Index dx = -2; dx <= 2; ++dx) m += logl[static_cast<std::size_t>((y + dy) * w + x + dx)];
      const double d = logl[static_cast<std::size_t>(y * w + x)] - m / 25;
      e += d * d;
    }
  return e;
}

TEST(SkinTone, OneScanAcrossTheSixItaClassesKeepsItsDetail) {
  const ImageF albedo = read_image(test::data_path("lee-perry-smith/Map-COL.jpg"), ColorSpace::srgb);
  ASSERT_EQ(albedo.channels, 3);
  // The reference: the skin of the texture's face (texels that are neither the atlas' black
  // background nor near-white), away from the atlas' edges.
  std::vector<float> skin(static_cast<std::size_t>(albedo.width * albedo.height), 0.0f);
  for (Index y = albedo.height / 8; y < albedo.height * 7 / 8; ++y)
    for (Index x = albedo.width / 8; x < albedo.width * 7 / 8; ++x) {
      const float r = albedo.at(y, x, 0), g = albedo.at(y, x, 1);
      skin[static_cast<std::size_t>(y * albedo.width + x)] = r > 0.25f && r < 0.95f && r > g ? 1.0f : 0.0f;
    }
  const double source_ita = individual_typology_angle(mean_skin_lab(albedo, skin));
  const double source_energy = contrast_energy(albedo, skin);
  std::printf("[skin tone] Lee Perry-Smith's albedo: mean ITA %.1f deg\n", source_ita);
  std::vector<double> itas;
  for (const double target : {65.0, 48.0, 34.0, 19.0, -10.0, -50.0}) {  // one per class, very light to dark
    const Eigen::Vector3f f = skin_tone_factors(albedo, skin, skin_lab_for_ita(target));
    const ImageF toned = apply_skin_tone(albedo, f);
    const double ita = individual_typology_angle(mean_skin_lab(toned, skin));
    const double kept = contrast_energy(toned, skin) / source_energy;
    std::printf("[skin tone] target ITA %5.1f: mean ITA %5.1f, factors %.3f %.3f %.3f, detail kept %.1f %%\n", target, ita,
                f[0], f[1], f[2], 100 * kept);
    EXPECT_NEAR(ita, target, 1.5);
    EXPECT_GT(kept, 0.8) << "target ITA " << target;
    itas.push_back(ita);
  }
  EXPECT_GT(itas.front(), 55.0) << "very light";
  EXPECT_LT(itas.back(), -30.0) << "dark";
  // The identity: the source's own tone gives factors 1 and the same image.
  const Eigen::Vector3f same = skin_tone_factors(albedo, skin, mean_skin_lab(albedo, skin));
  EXPECT_LT((same - Eigen::Vector3f::Ones()).cwiseAbs().maxCoeff(), 1e-3f);
  EXPECT_THROW(apply_skin_tone(albedo, Eigen::Vector3f(1, -1, 1)), InvalidInput);
  EXPECT_THROW(mean_skin_lab(albedo, std::vector<float>(4, 1.0f)), InvalidInput);
  EXPECT_THROW(mean_skin_lab(albedo, std::vector<float>(skin.size(), 0.0f)), InvalidInput);
}

}  // namespace
}  // namespace furrow
