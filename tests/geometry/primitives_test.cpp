// The primitives rebuild the reference meshes' rest shapes exactly as the reference README describes.
#include <furrow/geometry/primitives.h>
#include <furrow/io/obj.h>

#include "support/test_data.h"

#include <gtest/gtest.h>

namespace furrow {
namespace {

void expect_same_mesh(const Mesh& built, const std::string& reference_obj, float tol) {
  const Mesh ref = read_obj(test::reference_path("mesh-tension/meshes/" + reference_obj));
  ASSERT_EQ(built.vertex_count(), ref.vertex_count());
  EXPECT_EQ(built.face_offsets, ref.face_offsets);
  EXPECT_EQ(built.face_vertices, ref.face_vertices);
  EXPECT_LE((built.positions - ref.positions).cwiseAbs().maxCoeff(), tol);
}

TEST(Primitives, CylinderMatchesReference) { expect_same_mesh(make_cylinder(0.5f, 2.0f, 32, 41), "cyl_bend_rest.obj", 1e-6f); }
TEST(Primitives, SphereMatchesReference) { expect_same_mesh(make_uv_sphere(32, 16), "sphere_scale_rest.obj", 1e-6f); }
TEST(Primitives, Sphere7kMatchesReference) { expect_same_mesh(make_uv_sphere(128, 61), "sphere7k_wave_rest.obj", 1e-6f); }
TEST(Primitives, GridMatchesReference) { expect_same_mesh(make_grid(30, 20, 3.0f, 2.0f), "grid_open_rest.obj", 1e-6f); }

TEST(Primitives, GridHasUvsInUnitSquare) {
  const Mesh g = make_grid(4, 2, 8.0f, 1.0f);
  ASSERT_TRUE(g.has_uvs());
  EXPECT_EQ(g.uvs.minCoeff(), 0.0f);
  EXPECT_EQ(g.uvs.maxCoeff(), 1.0f);
}

}  // namespace
}  // namespace furrow
