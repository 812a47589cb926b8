#include <furrow/core/error.h>
#include <furrow/geometry/primitives.h>
#include <furrow/texture/texel_map.h>

#include <gtest/gtest.h>

#include <random>

namespace furrow {
namespace {

// The texel centre of (x, y) in UV (docs/texture.md).
Eigen::Vector2f centre(Index x, Index y, Index w, Index h) { return {(x + 0.5f) / w, 1.0f - (y + 0.5f) / h}; }

TEST(TexelMap, GridCoversTheWholeSquare) {
  const Mesh g = make_grid(6, 4, 3.0f, 2.0f);
  const TexelMap map(g, 64, 32);
  EXPECT_EQ(map.covered_texel_count(), 64 * 32);
}

TEST(TexelMap, LinearFieldBakesExactlyWithVUp) {
  const Mesh g = make_grid(5, 3, 1.0f, 1.0f);
  MatrixXfR values(g.vertex_count(), 1);
  for (Index v = 0; v < g.vertex_count(); ++v) values(v, 0) = 3.0f * g.uvs(v, 0) + 2.0f * g.uvs(v, 1) + 1.0f;
  const TexelMap map(g, 40, 30);
  const ImageF img = map.bake(values);
  for (Index y = 0; y < 30; ++y) {
    for (Index x = 0; x < 40; ++x) {
      const auto c = centre(x, y, 40, 30);
      ASSERT_NEAR(img.at(y, x, 0), 3 * c.x() + 2 * c.y() + 1, 2e-5f) << x << "," << y;
    }
  }
  // Row 0 is the top (v = 1): the largest values of a field increasing with v.
  EXPECT_GT(img.at(0, 0, 0), img.at(29, 0, 0));
}

TEST(TexelMap, BakeThenSampleReturnsTheVertexValues) {
  const Mesh g = make_grid(8, 8, 1.0f, 1.0f);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0, 1);
  MatrixXfR values(g.vertex_count(), 2);
  for (Index v = 0; v < g.vertex_count(); ++v) values.row(v) << u(rng), 10.0f * g.uvs(v, 0) - 4.0f * g.uvs(v, 1);
  const TexelMap map(g, 512, 512, {4});
  const ImageF img = map.bake(values);
  for (Index v = 0; v < g.vertex_count(); ++v) {
    float s[2];
    sample_bilinear(img, g.uvs(v, 0), g.uvs(v, 1), s);
    // A field linear per triangle, sampled within a texel of the vertex: error <= gradient x texel.
    EXPECT_NEAR(s[0], values(v, 0), 0.02f) << v;
    EXPECT_NEAR(s[1], values(v, 1), 0.03f) << v;
  }
}

// Two quads sharing an edge in 3D, laid out as two separate UV islands with a gap between them.
Mesh two_islands() {
  Mesh m;
  m.positions.resize(6, 3);
  m.positions << 0, 0, 0, 1, 0, 0, 2, 0, 0, 0, 1, 0, 1, 1, 0, 2, 1, 0;
  m.face_vertices = {0, 1, 4, 3, 1, 2, 5, 4};
  m.face_offsets = {0, 4, 8};
  m.uvs.resize(8, 2);
  m.uvs << 0.05f, 0.1f, 0.35f, 0.1f, 0.35f, 0.9f, 0.05f, 0.9f,  // island A
      0.65f, 0.1f, 0.95f, 0.1f, 0.95f, 0.9f, 0.65f, 0.9f;         // island B
  m.face_uvs = {0, 1, 2, 3, 4, 5, 6, 7};
  return m;
}

TEST(TexelMap, ConstantFieldIsConstantInIslandsAndGutter) {
  const Mesh m = two_islands();
  const TexelMap map(m, 100, 50, {3});
  const ImageF img = map.bake(MatrixXfR::Constant(6, 1, 0.7f), -1.0f);
  int inside = 0, gutter = 0, empty = 0;
  for (std::size_t i = 0; i < img.pixels.size(); ++i) {
    switch (map.coverage()[i]) {
      case TexelMap::inside: ++inside; EXPECT_FLOAT_EQ(img.pixels[i], 0.7f); break;
      case TexelMap::gutter: ++gutter; EXPECT_FLOAT_EQ(img.pixels[i], 0.7f); break;
      default: ++empty; EXPECT_EQ(img.pixels[i], -1.0f); break;
    }
  }
  EXPECT_GT(inside, 0);
  EXPECT_GT(gutter, 0);
  EXPECT_GT(empty, 0) << "the gap between islands is wider than the gutter";
}

TEST(TexelMap, SeamsAreRealAndTheGutterCopiesTheNearestIsland) {
  // Vertex values differ per island only through UVs: bake u-of-island via a per-corner-free field:
  // vertex x position (0, 1, 2). The shared vertices 1 and 4 have x = 1 in both islands.
  const Mesh m = two_islands();
  MatrixXfR values(6, 1);
  for (Index v = 0; v < 6; ++v) values(v, 0) = m.positions(v, 0);
  const TexelMap map(m, 100, 50, {2});
  const ImageF img = map.bake(values, -1.0f);
  // Island A spans x in [0, 1], island B x in [1, 2]: at their right/left borders both show ~1.
  const Index y = 25;
  EXPECT_NEAR(img.at(y, 5, 0), 0.0f, 0.05f);   // left edge of A
  EXPECT_NEAR(img.at(y, 34, 0), 1.0f, 0.05f);  // right edge of A
  EXPECT_NEAR(img.at(y, 65, 0), 1.0f, 0.05f);  // left edge of B
  // Gutter texels take the value of the island next to them.
  EXPECT_EQ(map.coverage()[y * 100 + 36], TexelMap::gutter);
  EXPECT_NEAR(img.at(y, 36, 0), img.at(y, 34, 0), 1e-6f);
  EXPECT_EQ(map.coverage()[y * 100 + 50], TexelMap::empty);
}

TEST(TexelMap, GutterWidthIsRespected) {
  const Mesh m = two_islands();
  for (Index g : {0, 1, 5}) {
    const TexelMap map(m, 200, 100, {g});
    // Island A ends at u = 0.35 -> x = 70; texels 70 .. 70 + g - 1 are gutter on row 50.
    const Index y = 50;
    for (Index k = 0; k < g; ++k) EXPECT_EQ(map.coverage()[y * 200 + 70 + k], TexelMap::gutter) << g << " " << k;
    EXPECT_EQ(map.coverage()[y * 200 + 70 + g], TexelMap::empty) << g;
  }
}

TEST(TexelMap, MaterialsSelectFaces) {
  Mesh m = two_islands();
  m.material_names = {"skin", "eye"};
  m.face_materials = {0, 1};
  const TexelMap skin(m, 100, 50, {0, {"skin"}});
  const TexelMap both(m, 100, 50, {0});
  EXPECT_LT(skin.covered_texel_count(), both.covered_texel_count());
  EXPECT_EQ(skin.coverage()[25 * 100 + 80], TexelMap::empty);
  EXPECT_THROW(TexelMap(m, 100, 50, {0, {"teeth"}}), InvalidInput);
}

TEST(TexelMap, ErrorsAndDeterminism) {
  const Mesh s = make_uv_sphere(8, 4);
  EXPECT_THROW(TexelMap(s, 16, 16), InvalidInput) << "no UVs";
  const Mesh g = make_grid(3, 3, 1, 1);
  EXPECT_THROW(TexelMap(g, 0, 16), InvalidInput);
  EXPECT_THROW(TexelMap(g, 16, 16, {-1}), InvalidInput);
  const TexelMap a(g, 33, 17), b(g, 33, 17);
  for (std::size_t i = 0; i < 33u * 17u; ++i) {
    EXPECT_EQ(a.triangle(i), b.triangle(i));
    EXPECT_EQ(a.b1(i), b.b1(i));
  }
  EXPECT_THROW(a.bake(MatrixXfR::Zero(3, 1)), InvalidInput);
}

}  // namespace
}  // namespace furrow
