#include <furrow/core/error.h>
#include <furrow/geometry/primitives.h>
#include <furrow/geometry/tension.h>
#include <furrow/geometry/weld.h>

#include <gtest/gtest.h>

namespace furrow {
namespace {

// A grid split along its middle column, as UV seams split scans: the seam vertices are duplicated.
Mesh split_grid(Index& duplicates) {
  const Mesh g = make_grid(6, 4, 3.0f, 2.0f);
  Mesh m = g;
  const Index row = 7;
  duplicates = 0;
  std::vector<Index> copy_of(g.vertex_count(), -1);
  for (Index r = 0; r <= 4; ++r) {
    const Index v = r * row + 3;
    copy_of[v] = m.vertex_count();
    m.positions.conservativeResize(m.positions.rows() + 1, 3);
    m.positions.row(m.positions.rows() - 1) = g.positions.row(v);
    ++duplicates;
  }
  // Faces right of the seam use the copies.
  for (Index f = 0; f < m.face_count(); ++f) {
    const Index i = f % 6;
    if (i < 3) continue;
    for (Index c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c) {
      if (copy_of[m.face_vertices[c]] >= 0) m.face_vertices[c] = copy_of[m.face_vertices[c]];
    }
  }
  return m;
}

TEST(Weld, MergesSeamDuplicatesAndMapsBack) {
  Index dup = 0;
  const Mesh split = split_grid(dup);
  const WeldResult w = weld_by_position(split);
  EXPECT_EQ(w.mesh.vertex_count(), split.vertex_count() - dup);
  EXPECT_EQ(w.original_vertex_count(), split.vertex_count());
  for (Index v = 0; v < split.vertex_count(); ++v) {
    EXPECT_EQ(w.mesh.positions.row(w.to_welded[v]), split.positions.row(v));
    EXPECT_LE(w.representative[w.to_welded[v]], v);
  }
  EXPECT_EQ(w.mesh.face_uvs, split.face_uvs) << "UV corners (seams) are unchanged";
}

TEST(Weld, TensionOnWeldedSplitMeshEqualsTheConnectedMesh) {
  Index dup = 0;
  const Mesh split = split_grid(dup);
  const Mesh whole = make_grid(6, 4, 3.0f, 2.0f);
  auto deform = [](const MatrixX3fR& p) {
    MatrixX3fR q = p;
    q.col(0) = p.col(0).array() * (1.0f + 0.2f * p.col(1).array());
    return q;
  };
  const TensionResult expected = TensionEvaluator(whole).evaluate(deform(whole.positions));
  const WeldResult w = weld_by_position(split);
  const TensionResult welded = TensionEvaluator(w.mesh).evaluate(weld_positions(w, deform(split.positions)));
  const TensionResult back = unweld_tension(w, welded);
  ASSERT_EQ(back.vertex_count(), split.vertex_count());
  for (Index v = 0; v < whole.vertex_count(); ++v) EXPECT_NEAR(back.tension[v], expected.tension[v], 1e-12) << v;
  for (Index v = whole.vertex_count(); v < split.vertex_count(); ++v) {
    EXPECT_EQ(back.tension[v], back.tension[w.representative[w.to_welded[v]]]);
  }
  // Without welding the seam vertices see only half their edges and differ.
  const TensionResult raw = TensionEvaluator(split).evaluate(deform(split.positions));
  double diff = 0;
  for (Index v = 0; v < whole.vertex_count(); ++v) diff = std::max(diff, std::abs(raw.tension[v] - expected.tension[v]));
  EXPECT_GT(diff, 1e-3);
}

TEST(Weld, ToleranceMergesNearbyVertices) {
  Mesh m = make_grid(2, 1, 2.0f, 1.0f);
  m.positions.conservativeResize(7, 3);
  m.positions.row(6) = m.positions.row(1) + Eigen::RowVector3f(1e-5f, 0, 0);
  m.face_vertices[1] = 6;
  EXPECT_EQ(weld_by_position(m).mesh.vertex_count(), 7);
  const WeldResult w = weld_by_position(m, 1e-4f);
  EXPECT_EQ(w.mesh.vertex_count(), 6);
  EXPECT_EQ(w.to_welded[6], w.to_welded[1]);
  EXPECT_THROW(weld_by_position(m, -1.0f), InvalidInput);
}

TEST(Weld, MaskAndValueMapsCheckSizes) {
  Index dup = 0;
  const WeldResult w = weld_by_position(split_grid(dup));
  EXPECT_THROW(unweld_values(w, VectorXd(VectorXd::Zero(3))), InvalidInput);
  EXPECT_THROW(weld_positions(w, MatrixX3fR::Zero(2, 3)), InvalidInput);
  EXPECT_THROW(weld_vertex_mask(w, {1000}), InvalidInput);
  const auto mask = weld_vertex_mask(w, {3, 35});
  EXPECT_EQ(mask.size(), 1u) << "a seam vertex and its copy are one welded vertex";
}

}  // namespace
}  // namespace furrow
