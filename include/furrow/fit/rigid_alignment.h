#pragma once
/// \file
/// Similarity alignment of corresponding point sets (Umeyama 1991, "Least-squares estimation of
/// transformation parameters between two point patterns"): the scale, rotation and translation
/// that minimise the (weighted) sum of squared distances `|s R x_i + t - y_i|^2`.

#include <furrow/core/types.h>

#include <Eigen/Core>

namespace furrow {

/// y = scale * rotation * x + translation.
struct Similarity {
  double scale = 1.0;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< proper rotation (det +1)
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Eigen::Vector3d apply(const Eigen::Vector3d& x) const { return scale * (rotation * x) + translation; }
  /// Every row of `points` (#N x 3) mapped.
  MatrixX3fR apply_float(PositionsRef points) const;
  MatrixX3dR apply_double(const MatrixX3dR& points) const;  ///< the same in double
  /// The inverse similarity (x from y).
  Similarity inverse() const;
};

struct RigidAlignmentOptions {
  bool allow_scale = true;  ///< false: a rigid motion (scale 1)
};

/// The similarity taking `source` (#N x 3) onto `target` (#N x 3) in the least-squares sense, with
/// optional per-point weights (#N, >= 0; empty = all 1). Recovers an exact similarity exactly (up to
/// rounding); never returns a reflection.
/// \throws InvalidInput if the sets differ in size, have fewer than 3 points (or fewer than 3 of
/// positive weight), hold a non-finite value or negative weight, or are degenerate (all points
/// collinear, so the rotation is not determined).
Similarity align_similarity(const MatrixX3dR& source, const MatrixX3dR& target, const VectorXd& weights = {},
                            const RigidAlignmentOptions& options = {});

}  // namespace furrow
