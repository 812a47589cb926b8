// SurfaceQuery: closest points and ray hits on simple meshes, boundary flags, normals.
#include <furrow/fit/surface_query.h>
#include <furrow/geometry/primitives.h>

#include "support/expect.h"

#include <gtest/gtest.h>

namespace furrow {
namespace {

TEST(FitSurfaceQuery, ClosestPointOnAGridIsTheProjectionAndFlagsTheBoundary) {
  const Mesh grid = make_grid(4, 4, 2.0f, 2.0f);  // z = 0, x and y in [-1, 1]
  const SurfaceQuery q(grid);
  EXPECT_EQ(q.triangle_count(), 32);
  const SurfacePoint a = q.closest_point({0.3f, -0.2f, 0.5f});
  ASSERT_TRUE(a.found);
  EXPECT_NEAR(a.distance, 0.5f, 1e-6f);
  EXPECT_NEAR(a.point.x(), 0.3f, 1e-6f);
  EXPECT_NEAR(a.point.y(), -0.2f, 1e-6f);
  EXPECT_FALSE(a.on_boundary);
  // The barycentric weights reproduce the point.
  const auto& t = q.triangle_vertices(a.triangle);
  const Eigen::Vector3f p = (1 - a.b1 - a.b2) * grid.positions.row(t[0]).transpose() +
                            a.b1 * grid.positions.row(t[1]).transpose() + a.b2 * grid.positions.row(t[2]).transpose();
  EXPECT_LT((p - a.point).norm(), 1e-6f);
  // Beyond the edge x = 1 the closest point is on the boundary.
  const SurfacePoint b = q.closest_point({1.5f, 0.1f, 0.0f});
  ASSERT_TRUE(b.found);
  EXPECT_TRUE(b.on_boundary);
  EXPECT_NEAR(b.point.x(), 1.0f, 1e-6f);
  // A radius that excludes the surface finds nothing.
  EXPECT_FALSE(q.closest_point({0, 0, 2}, 1.0f).found);
  EXPECT_NEAR(q.normal_at(a).z(), 1.0f, 1e-6f);
}

TEST(FitSurfaceQuery, RaysHitTheSphereAtItsRadius) {
  const Mesh sphere = make_uv_sphere(64, 32);
  const SurfaceQuery q(sphere);
  const SurfacePoint h = q.intersect({0.1f, 0.2f, 5.0f}, {0, 0, -1});
  ASSERT_TRUE(h.found);
  EXPECT_NEAR(h.point.norm(), 1.0f, 5e-3f);
  EXPECT_GT(h.point.z(), 0.9f);
  EXPECT_NEAR(h.distance, 5.0f - h.point.z(), 1e-5f);
  EXPECT_FALSE(q.intersect({3, 3, 5}, {0, 0, -1}).found);
  // A closed mesh has no boundary.
  EXPECT_FALSE(q.closest_point({0, 0, 3}).on_boundary);
  // Vertex normals of a sphere point outwards.
  const MatrixX3fR& n = q.vertex_normals();
  for (Index v = 0; v < sphere.vertex_count(); v += 97) {
    EXPECT_GT(n.row(v).dot(sphere.positions.row(v).normalized()), 0.99f);
  }
}

TEST(FitSurfaceQuery, InvalidMeshThrows) {
  Mesh m = make_grid(1, 1, 1, 1);
  m.positions(0, 0) = std::nanf("");
  test::expect_invalid([&] { SurfaceQuery q(m); }, "surface query mesh");
}

}  // namespace
}  // namespace furrow
