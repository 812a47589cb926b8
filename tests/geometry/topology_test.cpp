#include <furrow/core/error.h>
#include <furrow/geometry/primitives.h>
#include <furrow/geometry/topology.h>

#include <gtest/gtest.h>

namespace furrow {
namespace {

Mesh cube() {
  Mesh m;
  m.positions.resize(8, 3);
  m.positions << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1;
  m.face_vertices = {0, 3, 2, 1, 4, 5, 6, 7, 0, 1, 5, 4, 1, 2, 6, 5, 2, 3, 7, 6, 3, 0, 4, 7};
  m.face_offsets = {0, 4, 8, 12, 16, 20, 24};
  return m;
}

TEST(Topology, CubeHasTwelveEdgesAndDegreeThree) {
  const EdgeTopology t = build_edge_topology(cube());
  EXPECT_EQ(t.edge_count(), 12);
  for (Index v = 0; v < 8; ++v) EXPECT_EQ(t.degree(v), 3);
  for (const auto& e : t.edges) EXPECT_LT(e[0], e[1]);
}

TEST(Topology, CsrRowsAreSortedAndPointAtTheirEdges) {
  const Mesh m = make_uv_sphere(16, 8);
  const EdgeTopology t = build_edge_topology(m);
  for (Index v = 0; v < m.vertex_count(); ++v) {
    for (Index k = t.offsets[v]; k < t.offsets[v + 1]; ++k) {
      if (k > t.offsets[v]) EXPECT_LT(t.neighbors[k - 1], t.neighbors[k]);
      const auto e = t.edges[t.incident_edges[k]];
      EXPECT_TRUE((e[0] == v && e[1] == t.neighbors[k]) || (e[1] == v && e[0] == t.neighbors[k]));
    }
  }
  // Euler: V - E + F = 2 for a closed sphere.
  EXPECT_EQ(m.vertex_count() - t.edge_count() + m.face_count(), 2);
}

TEST(Topology, IsolatedVertexAndDegenerateSide) {
  Mesh m;
  m.positions = MatrixX3fR::Zero(5, 3);
  m.face_vertices = {0, 1, 1, 2};  // a side from 1 to 1 is not an edge
  m.face_offsets = {0, 4};
  const EdgeTopology t = build_edge_topology(m);
  EXPECT_EQ(t.edge_count(), 3);
  EXPECT_EQ(t.degree(3), 0);
  EXPECT_EQ(t.degree(4), 0);
}

TEST(Topology, OutOfRangeVertexThrows) {
  Mesh m = cube();
  m.face_vertices[5] = 99;
  EXPECT_THROW(build_edge_topology(m), InvalidInput);
}

}  // namespace
}  // namespace furrow
