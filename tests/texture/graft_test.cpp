#include <furrow/core/color.h>
#include <furrow/core/error.h>
#include <furrow/texture/fixtures.h>
#include <furrow/texture/graft.h>

#include <support/expect.h>

#include <gtest/gtest.h>

namespace furrow {
namespace {
using test::expect_invalid;

constexpr Index kGraftSize = 48;

// A fixture identity whose neutral albedo is scaled by `tone` (darker or lighter skin).
WrinkleMaps identity(std::uint64_t seed, float tone) {
  WrinkleMaps m = make_fixture_maps(kGraftSize, kGraftSize, seed);
  for (ImageF* a : {&m.albedo_neutral, &m.albedo_compressed, &m.albedo_expanded}) {
    for (float& v : a->pixels) v = std::clamp(v * tone, 0.0f, 1.0f);
  }
  return m;
}

TEST(Graft, ChoosesTheSourceWithTheClosestNeutralAlbedo) {
  const WrinkleMaps dark = identity(1, 0.45f), mid = identity(2, 0.8f), light = identity(3, 1.15f);
  const std::vector<GraftSource> sources{{"dark", &dark}, {"mid", &mid}, {"light", &light}};
  const WrinkleMaps target = identity(7, 0.75f);
  const GraftChoice c = choose_graft_source(target.albedo_neutral, sources);
  EXPECT_EQ(c.name, "mid");
  EXPECT_EQ(c.source, 1);
  ASSERT_EQ(c.mse_per_source.size(), 3u);
  EXPECT_LT(c.mse_per_source[1], c.mse_per_source[0]);
  EXPECT_LT(c.mse_per_source[1], c.mse_per_source[2]);
  EXPECT_EQ(c.mse, c.mse_per_source[1]);
  EXPECT_EQ(c.region_texels, kGraftSize * kGraftSize);
  // Over a region the choice follows the region: paint the target like "light" in the left half only.
  WrinkleMaps half = target;
  ImageF region(kGraftSize, kGraftSize, 1, ColorSpace::data, 0.0f);
  for (Index y = 0; y < kGraftSize; ++y) {
    for (Index x = 0; x < kGraftSize / 2; ++x) {
      region.at(y, x, 0) = 1.0f;
      for (Index ch = 0; ch < 3; ++ch) half.albedo_neutral.at(y, x, ch) = light.albedo_neutral.at(y, x, ch);
    }
  }
  GraftOptions o;
  o.region = region;
  const GraftChoice r = choose_graft_source(half.albedo_neutral, sources, o);
  EXPECT_EQ(r.name, "light");
  EXPECT_EQ(r.mse, 0.0);
  EXPECT_EQ(r.region_texels, kGraftSize * kGraftSize / 2);
}

TEST(Graft, DeltasTransferExactlyAndAlbedoStaysInRange) {
  const WrinkleMaps src = identity(2, 0.8f);
  const WrinkleMaps target = identity(7, 1.2f);  // light: some deltas push past 1 and are clamped
  const WrinkleMaps g = graft_wrinkle_maps(target.albedo_neutral, target.displacement_neutral, src);
  EXPECT_EQ(g.albedo_neutral.pixels, target.albedo_neutral.pixels);
  EXPECT_EQ(g.displacement_neutral.pixels, target.displacement_neutral.pixels);
  // Displacement: C_t - N_t = C_s - N_s exactly (up to the rounding of one float add).
  for (std::size_t i = 0; i < g.displacement_compressed.pixels.size(); ++i) {
    ASSERT_NEAR(g.displacement_compressed.pixels[i] - target.displacement_neutral.pixels[i],
                src.displacement_compressed.pixels[i] - src.displacement_neutral.pixels[i], 1e-7);
    ASSERT_NEAR(g.displacement_expanded.pixels[i] - target.displacement_neutral.pixels[i],
                src.displacement_expanded.pixels[i] - src.displacement_neutral.pixels[i], 1e-7);
  }
  // Albedo: in linear colour, the delta is the source's where not clamped; always within [0, 1].
  const ImageF tl = to_linear(target.albedo_neutral), gl = to_linear(g.albedo_compressed);
  const ImageF sn = to_linear(src.albedo_neutral), sc = to_linear(src.albedo_compressed);
  std::size_t exact = 0, clamped = 0;
  for (std::size_t i = 0; i < gl.pixels.size(); ++i) {
    ASSERT_GE(g.albedo_compressed.pixels[i], 0.0f);
    ASSERT_LE(g.albedo_compressed.pixels[i], 1.0f);
    ASSERT_GE(g.albedo_expanded.pixels[i], 0.0f);
    ASSERT_LE(g.albedo_expanded.pixels[i], 1.0f);
    const float want = tl.pixels[i] + (sc.pixels[i] - sn.pixels[i]);
    if (want > 1.0f || want < 0.0f) {
      ++clamped;
      EXPECT_NEAR(gl.pixels[i], std::clamp(want, 0.0f, 1.0f), 1e-5f);
    } else {
      ++exact;
      ASSERT_NEAR(gl.pixels[i], want, 2e-6f) << i;
    }
  }
  EXPECT_GT(exact, gl.pixels.size() / 2);
  // The fixture's compressed albedo is darker: nothing is clamped at the top here, but the
  // expanded (paler) maps of a light target are.
  std::size_t clamped_expanded = 0;
  const ImageF se = to_linear(src.albedo_expanded);
  for (std::size_t i = 0; i < tl.pixels.size(); ++i) clamped_expanded += tl.pixels[i] + (se.pixels[i] - sn.pixels[i]) > 1.0f;
  EXPECT_GT(clamped_expanded + clamped, 0u);
}

TEST(Graft, AZeroDeltaKeepsTheTargetsStoredValues) {
  WrinkleMaps src = identity(2, 0.8f);
  src.albedo_compressed = src.albedo_neutral;
  const WrinkleMaps target = identity(5, 0.9f);
  const WrinkleMaps g = graft_wrinkle_maps(target.albedo_neutral, target.displacement_neutral, src);
  EXPECT_EQ(g.albedo_compressed.pixels, target.albedo_neutral.pixels);
}

TEST(Graft, BadInputIsRefused) {
  const WrinkleMaps src = identity(2, 0.8f);
  const WrinkleMaps other = make_fixture_maps(32, 32, 1);
  expect_invalid([&] { choose_graft_source(src.albedo_neutral, {}); }, "at least one source");
  expect_invalid([&] { choose_graft_source(other.albedo_neutral, {{"s", &src}}); },
                 "source s's neutral albedo is 48 x 48 x 3; the target's is 32 x 32 x 3");
  GraftOptions o;
  o.region = ImageF(kGraftSize, kGraftSize, 1, ColorSpace::data, 0.0f);
  expect_invalid([&] { choose_graft_source(src.albedo_neutral, {{"s", &src}}, o); }, "region is empty");
  o.region = ImageF(8, 8, 1, ColorSpace::data, 1.0f);
  expect_invalid([&] { choose_graft_source(src.albedo_neutral, {{"s", &src}}, o); }, "graft region is 8 x 8 x 1");
  expect_invalid([&] { graft_wrinkle_maps(other.albedo_neutral, other.displacement_neutral, src); },
                 "the target's neutral albedo is 32 x 32 x 3; the source's is 48 x 48 x 3");
}

}  // namespace
}  // namespace furrow
