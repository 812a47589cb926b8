#pragma once
/// \file
/// TEST FIXTURES, not skin: generated wrinkle maps whose compressed and expanded versions differ
/// visibly from the neutral, so that tests, benchmarks and pictures can see the blend. Public face
/// data has no per-expression maps (see ../shared/data/README.md); real maps come from `build-maps`.
///
/// make_fixture_maps(W, H, seed):
/// - neutral albedo (sRGB): a warm skin tone with smooth low-frequency blotches and fine noise;
/// - compressed albedo: the neutral darkened (x 0.72) with dark horizontal furrow lines every 24
///   texels (raised cosine, 40 % darker at their centre);
/// - expanded albedo: the neutral blended halfway towards a pale pink with a fine 8-texel dot grid;
/// - neutral displacement: fine noise of amplitude 0.002 (scene units);
/// - compressed displacement: the neutral minus furrows 0.05 deep on the same 24-texel lines;
/// - expanded displacement: a quarter of the neutral (stretched skin is smoother).
/// Deterministic for a seed (a counter-based hash, no global state).

#include <furrow/texture/wrinkle_synthesis.h>

#include <array>
#include <cstdint>
#include <string>

namespace furrow {

/// \throws InvalidInput for a size outside [1, 32768].
WrinkleMaps make_fixture_maps(Index width, Index height, std::uint64_t seed = 1);

/// A fixture "expression scan" texture pair, for testing aggregation (build-maps) end to end.
struct FixtureExpressionTextures {
  ImageF albedo;        ///< the neutral's size and colour space
  ImageF displacement;  ///< the neutral displacement's size, heights
  std::array<float, 3> tint;  ///< the expression's colour (sRGB), for tests that look for it
};

/// TEST FIXTURE: expression `index`'s textures over a neutral: the neutral albedo blended 45 % towards a
/// distinct tint (hues spread by the golden angle), with `label` (upper-case letters, digits, _) tiled
/// over it in dark 5 x 7 glyphs every 64 texels, so a picture says which expression a texel came from;
/// the displacement is the neutral's plus ridges 0.02 high every 16 texels at an angle of 37 degrees x
/// index. \throws InvalidInput for empty or mismatched neutral maps.
FixtureExpressionTextures make_fixture_expression(const ImageF& neutral_albedo, const ImageF& neutral_displacement,
                                                  Index index, const std::string& label);

}  // namespace furrow
