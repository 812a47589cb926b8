// Surface strain: principal stretches and compression directions per triangle, and the per-vertex
// compression tensors they average into (geometry/strain.h).
#include "support/expect.h"

#include <furrow/geometry/primitives.h>
#include <furrow/geometry/strain.h>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>

namespace furrow {
namespace {

Mesh grid() { return make_grid(6, 5, 2.0f, 1.5f); }

MatrixX3fR scaled(const Mesh& m, float sx, float sy) {
  MatrixX3fR p = m.positions;
  p.col(0) *= sx;
  p.col(1) *= sy;
  return p;
}

TEST(SurfaceStrain, RigidMotionHasNoStrain) {
  const Mesh m = grid();
  const Eigen::Matrix3f R = Eigen::AngleAxisf(0.7f, Eigen::Vector3f(1, 2, 3).normalized()).toRotationMatrix();
  MatrixX3fR p = (m.positions * R.transpose()).rowwise() + Eigen::RowVector3f(3, -1, 2);
  const SurfaceStrain s = surface_strain(m, p);
  ASSERT_EQ(s.triangle_count(), 2 * 6 * 5);
  for (Index t = 0; t < s.triangle_count(); ++t) {
    EXPECT_NEAR(s.stretch_min[t], 1.0f, 1e-5f);
    EXPECT_NEAR(s.stretch_max[t], 1.0f, 1e-5f);
    EXPECT_EQ(s.compressive_strain(t) < 1e-5f, true);
  }
}

TEST(SurfaceStrain, UniaxialAndBiaxialScalingGiveTheirStretchesAndDirections) {
  const Mesh m = grid();
  const SurfaceStrain u = surface_strain(m, scaled(m, 0.8f, 1.0f));
  const SurfaceStrain b = surface_strain(m, scaled(m, 1.1f, 0.9f));
  for (Index t = 0; t < u.triangle_count(); ++t) {
    EXPECT_NEAR(u.stretch_min[t], 0.8f, 1e-5f);
    EXPECT_NEAR(u.stretch_max[t], 1.0f, 1e-5f);
    EXPECT_NEAR(u.compressive_strain(t), 0.2f, 1e-5f);
    EXPECT_NEAR(std::abs(u.compress_direction(t, 0)), 1.0f, 1e-5f) << "compression along x";
    EXPECT_NEAR(b.stretch_min[t], 0.9f, 1e-5f);
    EXPECT_NEAR(b.stretch_max[t], 1.1f, 1e-5f);
    EXPECT_NEAR(std::abs(b.compress_direction(t, 1)), 1.0f, 1e-5f) << "compression along y";
    EXPECT_GT(u.rest_area[t], 0.0f);
  }
  // Stretch only: no compression.
  const SurfaceStrain st = surface_strain(m, scaled(m, 1.3f, 1.1f));
  for (Index t = 0; t < st.triangle_count(); ++t) EXPECT_EQ(st.compressive_strain(t), 0.0f);
}

TEST(SurfaceStrain, VertexTensorsAverageAndGiveThePrincipalCompression) {
  const Mesh m = grid();
  const SurfaceStrain u = surface_strain(m, scaled(m, 0.8f, 1.0f));
  const MatrixXfR T = vertex_compression_tensors(m, u);
  ASSERT_EQ(T.rows(), m.vertex_count());
  ASSERT_EQ(T.cols(), 6);
  for (Index v = 0; v < m.vertex_count(); ++v) {
    Eigen::Vector3f d;
    const float eps = principal_compression(T.row(v).data(), d);
    EXPECT_NEAR(eps, 0.2f, 1e-5f);
    EXPECT_NEAR(std::abs(d.x()), 1.0f, 1e-4f);
  }
  // A zero tensor: no compression, no direction.
  const float zero[6] = {0, 0, 0, 0, 0, 0};
  Eigen::Vector3f d(1, 1, 1);
  EXPECT_EQ(principal_compression(zero, d), 0.0f);
  EXPECT_EQ(d, Eigen::Vector3f::Zero());
}

TEST(SurfaceStrain, BadInputIsRefused) {
  const Mesh m = grid();
  test::expect_invalid([&] { surface_strain(m, MatrixX3fR::Zero(3, 3)); }, "deformed positions");
  MatrixX3fR p = m.positions;
  p(2, 1) = std::nanf("");
  test::expect_invalid([&] { surface_strain(m, p); }, "non-finite");
}

}  // namespace
}  // namespace furrow
