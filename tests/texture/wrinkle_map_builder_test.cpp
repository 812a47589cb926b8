#include <furrow/core/color.h>
#include <furrow/core/error.h>
#include <furrow/geometry/primitives.h>
#include <furrow/texture/fixtures.h>
#include <furrow/texture/wrinkle_map_builder.h>

#include <support/expect.h>

#include <gtest/gtest.h>

#include <cmath>

namespace furrow {
namespace {
using test::expect_invalid;

constexpr Index kSize = 64;

ImageF constant(Index channels, std::array<float, 3> rgb, ColorSpace space) {
  ImageF m(kSize, kSize, channels, space);
  for (std::size_t p = 0; p < m.pixels.size() / channels; ++p) {
    for (Index c = 0; c < channels; ++c) m.pixels[p * channels + c] = rgb[static_cast<std::size_t>(c)];
  }
  return m;
}

// Three expressions of a 2 x 2 grid: the left half squeezed hard, everything squeezed a little, and the
// right half stretched.
struct Scans {
  Mesh grid = make_grid(16, 16, 2.0f, 2.0f);
  std::vector<std::string> names{"squeeze_left", "squeeze_all", "stretch_right"};
  std::vector<MatrixX3fR> meshes;
  std::vector<std::array<float, 3>> colours{{0.8f, 0.1f, 0.1f}, {0.1f, 0.8f, 0.1f}, {0.1f, 0.1f, 0.8f}};
  std::array<float, 3> neutral_colour{0.5f, 0.5f, 0.5f};

  Scans() {
    for (int j = 0; j < 3; ++j) {
      MatrixX3fR p = grid.positions;
      for (Index v = 0; v < grid.vertex_count(); ++v) {
        const float x = grid.positions(v, 0);
        if (j == 0 && x < 0) p(v, 0) = x * 0.8f;
        if (j == 1) p(v, 0) = x * 0.93f;
        if (j == 2 && x > 0) p(v, 0) = x * 1.25f;
      }
      meshes.push_back(p);
    }
  }
  ImageF albedo(int j) const { return constant(3, colours[static_cast<std::size_t>(j)], ColorSpace::linear); }
  ImageF displacement(int j) const { return constant(1, {float(j + 1), 0, 0}, ColorSpace::data); }
  WrinkleMapBuilder builder(const WrinkleMapOptions& o) const {
    return WrinkleMapBuilder(grid, constant(3, neutral_colour, ColorSpace::linear), constant(1, {0, 0, 0}, ColorSpace::data), o);
  }
};

// Per texel, per expression: the baked compression (or expansion) weight, computed independently of the
// builder from the tension and the texel map.
std::vector<ImageF> baked_weights(const Scans& s, const WrinkleMapOptions& o, bool compress) {
  const TensionEvaluator ev(s.grid, o.tension);
  const TexelMap tm(s.grid, kSize, kSize, o.texels);
  std::vector<ImageF> out;
  for (const auto& m : s.meshes) {
    const TensionResult t = ev.evaluate(m);
    MatrixXfR w = compress ? MatrixXfR(t.w_compress) : MatrixXfR(t.w_stretch);
    out.push_back(tm.bake(w));
  }
  return out;
}

// The documented mixture at one texel, in double: weights c exp(c / T), the neutral's s exp(s / T).
double hand_mixture(const std::vector<double>& w, const std::vector<double>& x, double neutral, double T, double s) {
  double z = s > 0 ? s * std::exp(s / T) : 0.0, acc = z * neutral;
  for (std::size_t j = 0; j < w.size(); ++j) {
    if (w[j] <= 0) continue;
    const double e = w[j] * std::exp(w[j] / T);
    z += e;
    acc += e * x[j];
  }
  return z > 0 ? acc / z : neutral;
}

TEST(WrinkleMapBuilder, ConstantTexturesGiveTheSoftmaxMixtureComputedByHand) {
  const Scans s;
  WrinkleMapOptions o;
  o.temperature = 0.03;
  o.neutral_score = 0.01;
  WrinkleMapBuilder b = s.builder(o);
  for (int j = 0; j < 3; ++j) b.add(s.names[j], s.meshes[j], s.albedo(j), s.displacement(j));
  const WrinkleMaps m = b.finish();
  for (bool compress : {true, false}) {
    const std::vector<ImageF> w = baked_weights(s, o, compress);
    const ImageF& albedo = compress ? m.albedo_compressed : m.albedo_expanded;
    const ImageF& disp = compress ? m.displacement_compressed : m.displacement_expanded;
    int mixed = 0;
    for (Index y = 2; y < kSize; y += 5) {
      for (Index x = 1; x < kSize; x += 3) {
        std::vector<double> wt;
        int active = 0;
        for (const ImageF& img : w) {
          wt.push_back(img.at(y, x, 0));
          active += img.at(y, x, 0) > 0;
        }
        mixed += active >= 2;
        for (Index c = 0; c < 3; ++c) {
          std::vector<double> xs;
          for (const auto& col : s.colours) xs.push_back(col[static_cast<std::size_t>(c)]);
          EXPECT_NEAR(albedo.at(y, x, c), hand_mixture(wt, xs, 0.5, o.temperature, o.neutral_score), 2e-5)
              << (compress ? "compressed" : "expanded") << " texel (" << x << ", " << y << ") channel " << c;
        }
        EXPECT_NEAR(disp.at(y, x, 0), hand_mixture(wt, {1, 2, 3}, 0.0, o.temperature, o.neutral_score), 5e-5)
            << (compress ? "compressed" : "expanded") << " texel (" << x << ", " << y << ")";
      }
    }
    if (compress) {
      EXPECT_GT(mixed, 20) << "the chosen texels must include ones where two expressions compete";
    }
  }
}

TEST(WrinkleMapBuilder, ZeroTemperaturePicksTheMostCompressedExpression) {
  const Scans s;
  WrinkleMapOptions o;
  o.temperature = 1e-5;
  o.neutral_score = 0.005;
  WrinkleMapBuilder b = s.builder(o);
  for (int j = 0; j < 3; ++j) b.add(s.names[j], s.meshes[j], s.albedo(j), s.displacement(j));
  const WrinkleMaps m = b.finish();
  const std::vector<ImageF> w = baked_weights(s, o, true);
  int checked = 0, picked_left = 0, picked_all = 0;
  for (std::size_t i = 0; i < w[0].pixels.size(); ++i) {
    std::array<float, 3> c{w[0].pixels[i], w[1].pixels[i], w[2].pixels[i]};
    std::array<float, 3> sorted = c;
    std::sort(sorted.begin(), sorted.end());
    if (sorted[2] - std::max(sorted[1], float(o.neutral_score)) < 1e-3f) continue;  // near-ties blend
    const int best = static_cast<int>(std::max_element(c.begin(), c.end()) - c.begin());
    for (Index ch = 0; ch < 3; ++ch) {
      ASSERT_NEAR(m.albedo_compressed.pixels[3 * i + ch], s.colours[best][ch], 1e-4) << "texel " << i;
    }
    ASSERT_NEAR(m.displacement_compressed.pixels[i], best + 1, 1e-4) << "texel " << i;
    ++checked;
    picked_left += best == 0;
    picked_all += best == 1;
  }
  EXPECT_GT(picked_left, 200);
  EXPECT_GT(picked_all, 200);
  EXPECT_GT(checked, 1000);
}

TEST(WrinkleMapBuilder, TexelsNoExpressionCompressesStayNeutralBitForBit) {
  // sRGB 8-bit-valued fixture maps: the neutral's stored values must come back unchanged.
  const Scans s;
  const WrinkleMaps fx = make_fixture_maps(kSize, kSize, 3);
  const WrinkleMaps other = make_fixture_maps(kSize, kSize, 9);
  WrinkleMapBuilder b(s.grid, fx.albedo_neutral, fx.displacement_neutral);
  b.add("stretch_right", s.meshes[2], other.albedo_compressed, other.displacement_compressed);
  const WrinkleMaps m = b.finish();
  // Nothing compresses anywhere: the compressed maps are the neutral's.
  EXPECT_EQ(m.albedo_compressed.pixels, fx.albedo_neutral.pixels);
  EXPECT_EQ(m.displacement_compressed.pixels, fx.displacement_neutral.pixels);
  EXPECT_EQ(m.albedo_compressed.color_space, ColorSpace::srgb);
  // The expanded maps changed on the stretched right half and nowhere on the far left.
  std::size_t changed_right = 0, changed_left = 0;
  for (Index y = 0; y < kSize; ++y) {
    for (Index x = 0; x < kSize; ++x) {
      const bool diff = m.albedo_expanded.at(y, x, 0) != fx.albedo_neutral.at(y, x, 0);
      if (x > kSize * 3 / 4) changed_right += diff;
      if (x < kSize / 4) changed_left += diff;
    }
  }
  EXPECT_GT(changed_right, static_cast<std::size_t>(kSize * kSize / 8));
  EXPECT_EQ(changed_left, 0u);
}

TEST(WrinkleMapBuilder, AnExpressionWithZeroTensionChangesNothing) {
  const Scans s;
  const WrinkleMapOptions o;
  WrinkleMapBuilder a = s.builder(o), b = s.builder(o);
  for (int j = 0; j < 3; ++j) {
    a.add(s.names[j], s.meshes[j], s.albedo(j), s.displacement(j));
    b.add(s.names[j], s.meshes[j], s.albedo(j), s.displacement(j));
    if (j == 1) b.add("rigid", s.grid.positions, constant(3, {1, 1, 0}, ColorSpace::linear), constant(1, {9, 0, 0}, ColorSpace::data));
  }
  const WrinkleMaps ma = a.finish(), mb = b.finish();
  EXPECT_EQ(ma.albedo_compressed.pixels, mb.albedo_compressed.pixels);
  EXPECT_EQ(ma.albedo_expanded.pixels, mb.albedo_expanded.pixels);
  EXPECT_EQ(ma.displacement_compressed.pixels, mb.displacement_compressed.pixels);
  EXPECT_EQ(ma.displacement_expanded.pixels, mb.displacement_expanded.pixels);
  for (float w : b.weight_maps(2).compress.pixels) ASSERT_EQ(w, 0.0f);
}

TEST(WrinkleMapBuilder, WeightMapsAndTheNeutralSumToOne) {
  const Scans s;
  WrinkleMapBuilder b = s.builder({});
  for (int j = 0; j < 3; ++j) b.add(s.names[j], s.meshes[j], s.albedo(j), s.displacement(j));
  b.finish();
  const ExpressionWeightMaps n = b.neutral_weight_maps();
  std::vector<ExpressionWeightMaps> w;
  for (Index j = 0; j < 3; ++j) w.push_back(b.weight_maps(j));
  EXPECT_EQ(w[1].name, "squeeze_all");
  float max_left = 0;
  for (std::size_t i = 0; i < n.compress.pixels.size(); ++i) {
    float sc = n.compress.pixels[i], se = n.expand.pixels[i];
    for (const auto& e : w) {
      sc += e.compress.pixels[i];
      se += e.expand.pixels[i];
    }
    ASSERT_NEAR(sc, 1.0f, 1e-5f) << i;
    ASSERT_NEAR(se, 1.0f, 1e-5f) << i;
    max_left = std::max(max_left, w[0].compress.pixels[i]);
  }
  EXPECT_GT(max_left, 0.9f);
}

TEST(WrinkleMapBuilder, NeutralScoreZeroUsesTheOnlyCompressingExpressionFully) {
  const Scans s;
  WrinkleMapOptions o;
  o.neutral_score = 0;
  WrinkleMapBuilder b = s.builder(o);
  b.add(s.names[0], s.meshes[0], s.albedo(0), s.displacement(0));
  const WrinkleMaps m = b.finish();
  const std::vector<ImageF> w = baked_weights(s, o, true);
  for (std::size_t i = 0; i < w[0].pixels.size(); ++i) {
    const float expected = w[0].pixels[i] > 0 ? s.colours[0][0] : 0.5f;
    ASSERT_EQ(m.albedo_compressed.pixels[3 * i], expected) << i;
  }
}

TEST(WrinkleMapBuilder, SrgbAlbedoIsBlendedInLinearColour) {
  const Scans s;
  WrinkleMapOptions o;
  o.neutral_score = 0;
  ImageF black = constant(3, {0, 0, 0}, ColorSpace::srgb), white = constant(3, {1, 1, 1}, ColorSpace::srgb);
  WrinkleMapBuilder b(s.grid, black, constant(1, {0, 0, 0}, ColorSpace::data), o);
  b.add("a", s.meshes[1], white, {});
  b.add("b", s.meshes[1], black, {});  // same tension: half and half
  const WrinkleMaps m = b.finish();
  EXPECT_NEAR(m.albedo_compressed.at(kSize / 2, kSize / 2, 0), linear_to_srgb(0.5f), 1e-5);
  EXPECT_EQ(m.albedo_compressed.color_space, ColorSpace::srgb);
  // An empty displacement means "the neutral's".
  for (float d : m.displacement_compressed.pixels) ASSERT_EQ(d, 0.0f);
}

// The paper's section 4.3 as written (WrinkleAggregation::paper): per texel exp(c_j / T) over every
// expression, no neutral; at T = 1 the weights are close to uniform, so the maps are nearly the
// expressions' mean even where no expression compresses the skin.
TEST(WrinkleMapBuilder, ThePapersSoftmaxIsTheLiteralFormula) {
  const Scans s;
  WrinkleMapOptions o;
  o.aggregation = WrinkleAggregation::paper;
  WrinkleMapBuilder b = s.builder(o);
  for (int j = 0; j < 3; ++j) b.add(s.names[j], s.meshes[j], s.albedo(j), s.displacement(j));
  const WrinkleMaps m = b.finish();
  const TexelMap tm(s.grid, kSize, kSize, o.texels);
  for (bool compress : {true, false}) {
    const std::vector<ImageF> w = baked_weights(s, o, compress);
    const ImageF& albedo = compress ? m.albedo_compressed : m.albedo_expanded;
    const ImageF& disp = compress ? m.displacement_compressed : m.displacement_expanded;
    for (Index y = 2; y < kSize; y += 5)
      for (Index x = 1; x < kSize; x += 3) {
        if (tm.coverage()[static_cast<std::size_t>(y * kSize + x)] == TexelMap::empty) continue;
        double z = 0, acc = 0, d = 0;
        for (std::size_t j = 0; j < 3; ++j) {
          const double e = std::exp(w[j].at(y, x, 0) / o.paper_temperature);
          z += e;
          acc += e * s.colours[j][0];
          d += e * static_cast<double>(j + 1);
        }
        EXPECT_NEAR(albedo.at(y, x, 0), acc / z, 2e-5) << (compress ? "compressed" : "expanded") << " (" << x << ", " << y << ")";
        EXPECT_NEAR(disp.at(y, x, 0), d / z, 5e-5) << (compress ? "compressed" : "expanded") << " (" << x << ", " << y << ")";
      }
  }
  // no neutral candidate: its weights are 0; the expressions' sum to 1 at every covered texel
  const ExpressionWeightMaps n = b.neutral_weight_maps();
  std::vector<ExpressionWeightMaps> wm;
  for (Index j = 0; j < 3; ++j) wm.push_back(b.weight_maps(j));
  for (std::size_t i = 0; i < n.compress.pixels.size(); ++i) {
    if (tm.coverage()[i] == TexelMap::empty) continue;
    EXPECT_EQ(n.compress.pixels[i], 0.0f);
    float sc = 0;
    for (const auto& e : wm) sc += e.compress.pixels[i];
    ASSERT_NEAR(sc, 1.0f, 1e-5f) << i;
  }
  o.paper_temperature = 0;
  test::expect_invalid([&] { validate(o); }, "paper temperature");
}

TEST(WrinkleMapBuilder, BadInputIsRefusedWithAClearMessage) {
  const Scans s;
  WrinkleMapOptions bad;
  bad.temperature = 0;
  expect_invalid([&] { s.builder(bad); }, "temperature");
  bad = {};
  bad.neutral_score = -1;
  expect_invalid([&] { s.builder(bad); }, "neutral score");
  WrinkleMapBuilder b = s.builder({});
  expect_invalid([&] { b.finish(); }, "at least one expression");
  expect_invalid([&] { b.add("x", MatrixX3fR::Zero(5, 3), {}, {}); }, "has 5 vertices; the neutral has 289");
  ImageF small(32, 32, 3, ColorSpace::linear);
  expect_invalid([&] { b.add("x", s.meshes[0], small, {}); }, "albedo is 32 x 32 x 3; the neutral albedo is 64 x 64 x 3");
  expect_invalid([&] { b.add("x", s.meshes[0], constant(3, {0, 0, 0}, ColorSpace::srgb), {}); }, "colour space");
  expect_invalid([&] { b.add("x", s.meshes[0], {}, constant(3, {0, 0, 0}, ColorSpace::data)); },
                 "displacement is 64 x 64 x 3");
  ImageF nan = s.albedo(0);
  nan.at(3, 4, 1) = std::nanf("");
  expect_invalid([&] { b.add("x", s.meshes[0], nan, {}); }, "non-finite value at texel (4, 3)");
  b.add("x", s.meshes[0], {}, {});
  expect_invalid([&] { b.add("x", s.meshes[1], {}, {}); }, "listed twice");
  expect_invalid([&] { b.weight_maps(0); }, "after the wrinkle maps are finished");
  b.finish();
  expect_invalid([&] { b.weight_maps(3); }, "out of range");
  expect_invalid([&] { b.add("y", s.meshes[1], {}, {}); }, "after the wrinkle maps were finished");
  Mesh no_uv = s.grid;
  no_uv.uvs.resize(0, 2);
  no_uv.face_uvs.clear();
  expect_invalid([&] { WrinkleMapBuilder(no_uv, s.albedo(0), s.displacement(0)); }, "no texture coordinates");
}

}  // namespace
}  // namespace furrow
