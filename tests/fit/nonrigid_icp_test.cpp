// nonrigid_icp: a sphere fitted onto a stretched, finer sphere; landmarks pull; bad options throw.
#include <furrow/fit/nonrigid_icp.h>
#include <furrow/geometry/primitives.h>

#include "support/expect.h"

#include <Eigen/QR>
#include <gtest/gtest.h>

namespace furrow {
namespace {

Mesh ellipsoid(Index segments, Index rings, const Eigen::RowVector3f& axes, const Eigen::RowVector3f& shift) {
  Mesh m = make_uv_sphere(segments, rings);
  for (Index v = 0; v < m.vertex_count(); ++v) m.positions.row(v) = m.positions.row(v).cwiseProduct(axes) + shift;
  return m;
}

TEST(FitNonrigidIcp, SphereConvergesOntoAStretchedSphere) {
  const Mesh source = make_uv_sphere(24, 12);
  const Mesh target = ellipsoid(96, 48, {1.3f, 0.8f, 1.1f}, {0.1f, -0.05f, 0.0f});
  const SurfaceQuery q(target);
  NonrigidIcpOptions o;
  o.stiffness = {20, 5, 2, 1};
  o.iterations_per_step = 4;
  o.max_distance = 1.0;
  const NonrigidIcpResult r = nonrigid_icp(source, q, {}, {}, o);
  ASSERT_EQ(r.steps.size(), 4u);
  double before = 0, after = 0, worst = 0;
  for (Index v = 0; v < source.vertex_count(); ++v) {
    before += q.closest_point(source.positions.row(v).transpose()).distance;
    const double d = q.closest_point(r.positions.row(v).transpose()).distance;
    after += d;
    worst = std::max(worst, d);
  }
  before /= source.vertex_count();
  after /= source.vertex_count();
  EXPECT_GT(before, 0.1);
  EXPECT_LT(after, 0.01) << "before " << before;
  EXPECT_LT(worst, 0.03);
  EXPECT_EQ(r.steps.back().correspondences, source.vertex_count());
}

TEST(FitNonrigidIcpStiffness, HighStiffnessKeepsTheShapeAffine) {
  // A translated copy: a very stiff fit moves the sphere as a whole (an affine image of the source)
  // and lands on the target.
  const Mesh source = make_uv_sphere(16, 8);
  const Mesh target = ellipsoid(16, 8, {1, 1, 1}, {0.2f, 0.0f, 0.0f});
  const SurfaceQuery q(target);
  NonrigidIcpOptions o;
  o.stiffness = {1000};
  o.iterations_per_step = 20;
  o.tolerance = 1e-6;
  const NonrigidIcpResult r = nonrigid_icp(source, q, {}, {}, o);
  // Best affine map source -> result by least squares; its residual is the non-affine part.
  Eigen::MatrixXd A(source.vertex_count(), 4);
  A << source.positions.cast<double>(), Eigen::VectorXd::Ones(source.vertex_count());
  const Eigen::MatrixXd M = A.colPivHouseholderQr().solve(r.positions.cast<double>());
  EXPECT_LT((A * M - r.positions.cast<double>()).cwiseAbs().maxCoeff(), 1e-3);
  double mean = 0;
  for (Index v = 0; v < source.vertex_count(); ++v) mean += q.closest_point(r.positions.row(v).transpose()).distance;
  EXPECT_LT(mean / source.vertex_count(), 5e-3);
  EXPECT_NEAR(r.positions.col(0).mean(), 0.2, 0.01);
}

TEST(FitNonrigidIcp, LandmarksPullTheirVertices) {
  const Mesh source = make_grid(10, 10, 2, 2);
  Mesh target = make_grid(20, 20, 4, 4);  // the plane z = 0, larger
  const SurfaceQuery q(target);
  IcpLandmarks lm;
  lm.vertices = {0, 120};  // a corner and the middle
  lm.targets.resize(2, 3);
  lm.targets << -1.5, -1.5, 0, 0.3, 0.2, 0;
  NonrigidIcpOptions o;
  o.stiffness = {10, 2};
  o.landmark_weight_first = o.landmark_weight_last = 20;
  const NonrigidIcpResult r = nonrigid_icp(source, q, lm, {}, o);
  EXPECT_LT((r.positions.row(0).cast<double>() - lm.targets.row(0)).norm(), 0.05);
  EXPECT_LT((r.positions.row(120).cast<double>() - lm.targets.row(1)).norm(), 0.05);
  EXPECT_LT(r.steps.back().landmark_rms, 0.05);
  // Without landmarks the plane stays where it is (already on the target).
  const NonrigidIcpResult still = nonrigid_icp(source, q, {}, {}, o);
  EXPECT_LT((still.positions - source.positions).cwiseAbs().maxCoeff(), 1e-4);
}

TEST(FitNonrigidIcp, BadInputThrows) {
  const Mesh s = make_grid(2, 2, 1, 1);
  const SurfaceQuery q(s);
  NonrigidIcpOptions o;
  o.stiffness = {};
  test::expect_invalid([&] { nonrigid_icp(s, q, {}, {}, o); }, "stiffness schedule is empty");
  o.stiffness = {1, -1};
  test::expect_invalid([&] { nonrigid_icp(s, q, {}, {}, o); }, "stiffness 1 must be finite and > 0");
  IcpLandmarks lm;
  lm.vertices = {100};
  lm.targets = MatrixX3dR::Zero(1, 3);
  test::expect_invalid([&] { nonrigid_icp(s, q, lm); }, "landmark 0 uses vertex 100; the template has 9 vertices");
  test::expect_invalid([&] { nonrigid_icp(s, q, {}, VectorXf::Ones(3)); }, "3 vertex weights for a template of 9");
}

}  // namespace
}  // namespace furrow
