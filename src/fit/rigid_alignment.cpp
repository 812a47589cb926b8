#include <furrow/core/error.h>
#include <furrow/fit/rigid_alignment.h>

#include <Eigen/LU>
#include <Eigen/SVD>

#include <cmath>
#include <string>

namespace furrow {

MatrixX3fR Similarity::apply_float(PositionsRef points) const {
  MatrixX3fR out(points.rows(), 3);
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    out.row(i) = apply(Eigen::Vector3d(points.row(i).cast<double>().transpose())).cast<float>().transpose();
  }
  return out;
}

MatrixX3dR Similarity::apply_double(const MatrixX3dR& points) const {
  MatrixX3dR out(points.rows(), 3);
  for (Eigen::Index i = 0; i < points.rows(); ++i) out.row(i) = apply(Eigen::Vector3d(points.row(i).transpose())).transpose();
  return out;
}

Similarity Similarity::inverse() const {
  Similarity inv;
  inv.scale = 1.0 / scale;
  inv.rotation = rotation.transpose();
  inv.translation = -(inv.scale * (inv.rotation * translation));
  return inv;
}

Similarity align_similarity(const MatrixX3dR& source, const MatrixX3dR& target, const VectorXd& weights,
                            const RigidAlignmentOptions& options) {
  const Eigen::Index n = source.rows();
  require(target.rows() == n, "alignment: " + std::to_string(n) + " source points but " + std::to_string(target.rows()) +
                                  " target points");
  require(weights.size() == 0 || weights.size() == n,
          "alignment: " + std::to_string(weights.size()) + " weights for " + std::to_string(n) + " points");
  require(n >= 3, "alignment: needs at least 3 corresponding points, got " + std::to_string(n));
  VectorXd w = weights.size() == 0 ? VectorXd::Ones(n) : weights;
  Eigen::Index positive = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    require(source.row(i).allFinite(),
            [&] { return "alignment: source point " + std::to_string(i) + " is not finite"; });
    require(target.row(i).allFinite(),
            [&] { return "alignment: target point " + std::to_string(i) + " is not finite"; });
    require(std::isfinite(w[i]) && w[i] >= 0,
            [&] { return "alignment: weight " + std::to_string(i) + " must be finite and >= 0"; });
    positive += w[i] > 0;
  }
  require(positive >= 3, "alignment: needs at least 3 points of positive weight, got " + std::to_string(positive));
  const double wsum = w.sum();
  const Eigen::RowVector3d mx = (w.transpose() * source) / wsum, my = (w.transpose() * target) / wsum;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  double var_x = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d x = (source.row(i) - mx).transpose(), y = (target.row(i) - my).transpose();
    cov += w[i] * y * x.transpose();
    var_x += w[i] * x.squaredNorm();
  }
  cov /= wsum;
  var_x /= wsum;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d sv = svd.singularValues();
  // Rank < 2 (collinear or coincident points): the rotation about the line is not determined.
  require(var_x > 0 && sv[1] > 1e-12 * std::max(1.0, sv[0]),
          "alignment: the points are collinear or coincide, so the rotation is not determined");
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) S(2, 2) = -1;
  Similarity r;
  r.rotation = svd.matrixU() * S * svd.matrixV().transpose();
  r.scale = options.allow_scale ? (sv.asDiagonal() * S).trace() / var_x : 1.0;
  r.translation = my.transpose() - r.scale * (r.rotation * mx.transpose());
  return r;
}

}  // namespace furrow
