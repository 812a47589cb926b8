// align_similarity: Umeyama recovers a known similarity, never a reflection, and refuses bad input.
#include <furrow/fit/rigid_alignment.h>

#include "support/expect.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <random>

namespace furrow {
namespace {

MatrixX3dR random_points(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 10.0);
  MatrixX3dR p(n, 3);
  for (int i = 0; i < n; ++i) p.row(i) << g(rng), g(rng), g(rng);
  return p;
}

TEST(FitAlignSimilarity, RecoversAKnownSimilarityExactly) {
  const MatrixX3dR x = random_points(68, 3);
  Similarity truth;
  truth.scale = 0.1037;
  truth.rotation = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, -0.5).normalized()).toRotationMatrix();
  truth.translation = Eigen::Vector3d(3.5, -20, 7);
  const MatrixX3dR y = truth.apply_double(x);
  const Similarity s = align_similarity(x, y);
  EXPECT_NEAR(s.scale, truth.scale, 1e-12);
  EXPECT_LT((s.rotation - truth.rotation).norm(), 1e-12);
  EXPECT_LT((s.translation - truth.translation).norm(), 1e-10);
  EXPECT_LT((s.apply_double(x) - y).norm(), 1e-9);
  // The inverse maps back.
  EXPECT_LT((s.inverse().apply_double(y) - x).norm(), 1e-9);
}

TEST(FitAlignSimilarity, RigidModeKeepsScaleOneAndWeightsIgnoreZeroWeightedOutliers) {
  const MatrixX3dR x = random_points(20, 5);
  Similarity truth;
  truth.rotation = Eigen::AngleAxisd(-1.2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  truth.translation = Eigen::Vector3d(1, 2, 3);
  MatrixX3dR y = truth.apply_double(x);
  y.row(4) += Eigen::RowVector3d(100, 0, 0);  // an outlier
  VectorXd w = VectorXd::Ones(20);
  w[4] = 0;
  const Similarity s = align_similarity(x, y, w, {false});
  EXPECT_EQ(s.scale, 1.0);
  EXPECT_LT((s.rotation - truth.rotation).norm(), 1e-12);
  const Similarity unweighted = align_similarity(x, y, {}, {false});
  EXPECT_GT((unweighted.rotation - truth.rotation).norm(), 1e-3);
}

TEST(FitAlignSimilarity, MirroredTargetGivesARotationNotAReflection) {
  const MatrixX3dR x = random_points(30, 9);
  MatrixX3dR y = x;
  y.col(0) *= -1.0;
  const Similarity s = align_similarity(x, y);
  EXPECT_NEAR(s.rotation.determinant(), 1.0, 1e-12);
}

TEST(FitAlignSimilarity, BadInputThrows) {
  const MatrixX3dR x = random_points(10, 1);
  test::expect_invalid([&] { align_similarity(x, x.topRows(9)); }, "10 source points but 9 target points");
  test::expect_invalid([&] { align_similarity(x.topRows(2), x.topRows(2)); }, "at least 3");
  MatrixX3dR line(5, 3);
  for (int i = 0; i < 5; ++i) line.row(i) << i, 2 * i, 3 * i;
  test::expect_invalid([&] { align_similarity(line, line); }, "collinear");
  MatrixX3dR nan = x;
  nan(3, 1) = std::nan("");
  test::expect_invalid([&] { align_similarity(nan, x); }, "source point 3 is not finite");
  test::expect_invalid([&] { align_similarity(x, x, VectorXd::Zero(10)); }, "positive weight");
}

}  // namespace
}  // namespace furrow
