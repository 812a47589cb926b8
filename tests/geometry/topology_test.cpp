#include <furrow/core/error.h>
#include <furrow/geometry/primitives.h>
#include <furrow/geometry/topology.h>

#include "support/expect.h"

#include <gtest/gtest.h>

#include <cmath>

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
      if (k > t.offsets[v]) {
        EXPECT_LT(t.neighbors[k - 1], t.neighbors[k]);
      }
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

// Shortest edge paths on a 4 x 3 grid of unit quads (vertex (i, j) = j * 5 + i): distances are grid
// distances (i + j) from the corner, the path runs along edges, a blocked column detours, each vertex
// knows its nearest source.
TEST(EdgeDistances, GridDistancesPathsAndBlockedVertices) {
  const Mesh m = make_grid(4, 3, 4.0f, 3.0f);
  const EdgeTopology t = build_edge_topology(m);
  const auto id = [](int i, int j) { return static_cast<Index>(j * 5 + i); };
  std::vector<Index> source;
  const std::vector<double> d = edge_distances(m.positions, t, {id(0, 0), id(4, 3)}, {}, nullptr, &source);
  for (int j = 0; j <= 3; ++j)
    for (int i = 0; i <= 4; ++i) {
      const double to_first = i + j, to_second = (4 - i) + (3 - j);
      EXPECT_NEAR(d[static_cast<std::size_t>(id(i, j))], std::min(to_first, to_second), 1e-6) << i << ", " << j;
      if (to_first != to_second) {
        EXPECT_EQ(source[static_cast<std::size_t>(id(i, j))], to_first < to_second ? id(0, 0) : id(4, 3));
      }
    }
  const std::vector<Index> path = edge_path(m.positions, t, id(0, 0), id(4, 0));
  ASSERT_EQ(path.size(), 5u);
  EXPECT_EQ(path.front(), id(0, 0));
  EXPECT_EQ(path.back(), id(4, 0));
  // column 2 blocked except its top vertex: the way along the bottom row goes over the top
  std::vector<char> allowed(static_cast<std::size_t>(m.vertex_count()), 1);
  for (int j = 0; j < 3; ++j) allowed[static_cast<std::size_t>(id(2, j))] = 0;
  EXPECT_NEAR(edge_distances(m.positions, t, {id(0, 0)}, allowed)[static_cast<std::size_t>(id(4, 0))], 4 + 2 * 3, 1e-6);
  EXPECT_EQ(edge_path(m.positions, t, id(0, 0), id(4, 0), allowed).size(), 11u);
  // a bounded search leaves the vertices beyond its limit unreached
  const std::vector<double> near = edge_distances(m.positions, t, {id(0, 0)}, {}, nullptr, nullptr, 2.0);
  EXPECT_NEAR(near[static_cast<std::size_t>(id(1, 1))], 2.0, 1e-6);
  EXPECT_TRUE(std::isinf(near[static_cast<std::size_t>(id(2, 1))]));
  allowed[static_cast<std::size_t>(id(2, 3))] = 0;  // now cut off
  EXPECT_TRUE(std::isinf(edge_distances(m.positions, t, {id(0, 0)}, allowed)[static_cast<std::size_t>(id(4, 0))]));
  EXPECT_EQ(edge_path(m.positions, t, id(0, 0), id(4, 0), allowed), std::vector<Index>{id(0, 0)});
  // through waypoints: the legs joined without repeating the waypoints; empty when a leg is cut off
  const std::vector<Index> through = edge_path_through(m.positions, t, {id(0, 0), id(2, 0), id(2, 2)});
  ASSERT_EQ(through.size(), 5u);
  EXPECT_EQ(through.front(), id(0, 0));
  EXPECT_EQ(through[2], id(2, 0));
  EXPECT_EQ(through.back(), id(2, 2));
  EXPECT_TRUE(edge_path_through(m.positions, t, {id(0, 0), id(4, 0)}, allowed).empty());
  std::vector<char> none(static_cast<std::size_t>(m.vertex_count()), 0);
  EXPECT_EQ(edge_path_through(m.positions, t, {id(0, 0), id(1, 0)}, none).size(), 2u) << "the waypoints themselves are allowed";
  test::expect_invalid([&] { edge_distances(m.positions, t, {99}); }, "source vertex 99");
  test::expect_invalid([&] { edge_distances(m.positions, t, {0}, std::vector<char>(3, 1)); }, "allowed flags have 3 entries");
  test::expect_invalid([&] { edge_distances(m.positions.topRows(4), t, {0}); }, "4 positions for a topology of 20");
}

}  // namespace
}  // namespace furrow
