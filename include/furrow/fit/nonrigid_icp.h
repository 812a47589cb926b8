#pragma once
/// \file
/// Optimal-step non-rigid ICP (Amberg, Romdhani and Vetter, CVPR 2007): a 3 x 4 affine transform
/// per template vertex, found by minimising, for a decreasing stiffness `alpha`,
///
///     alpha^2 |(M (x) G) X|^2  +  |W (D X - U)|^2  +  beta^2 |D_L X - U_L|^2
///
/// (M the edge-vertex incidence matrix, G = diag(1, 1, 1, gamma), D the template's homogeneous
/// coordinates, U the closest target points, W the correspondence weights, D_L and U_L the landmark
/// rows), one sparse linear solve (Eigen's SimplicialLDLT) per iteration. Correspondences are the
/// closest points on the target (Embree), rejected when farther than `max_distance`, when the
/// normals disagree by more than `max_normal_angle_deg`, or when the closest point is on the
/// target's boundary.

#include <furrow/core/mesh.h>
#include <furrow/fit/surface_query.h>

#include <limits>
#include <vector>

namespace furrow {

struct NonrigidIcpOptions {
  /// Stiffness per step, largest first (Amberg et al. decrease it until the fit is close).
  std::vector<double> stiffness = {50, 20, 10, 5, 2.5, 1.5};
  int iterations_per_step = 3;   ///< at most; a step ends early when no vertex moves more than `tolerance`
  double tolerance = 1e-3;       ///< template units
  /// Landmark weight beta at the first and the last step (geometric in between). Amberg et al.
  /// lower it with the stiffness: landmarks guide the start, the data term decides the end.
  double landmark_weight_first = 10.0, landmark_weight_last = 1.0;
  double gamma = 1.0;            ///< weight of the translation part in the stiffness term
  double max_distance = std::numeric_limits<double>::infinity();  ///< template units
  double max_normal_angle_deg = 60.0;
  bool reject_boundary = true;
};

/// Template vertices with 3D target positions (#L x 3) and optional weights (#L; empty = 1).
struct IcpLandmarks {
  std::vector<Index> vertices;
  MatrixX3dR targets;
  VectorXd weights;
};

/// What each step did.
struct IcpStep {
  double stiffness = 0, landmark_weight = 0;
  int iterations = 0;
  Index correspondences = 0;      ///< accepted in the last iteration
  double mean_distance = 0;       ///< of the accepted correspondences, last iteration
  double landmark_rms = 0;        ///< after the step
};

struct NonrigidIcpResult {
  MatrixX3fR positions;           ///< #V x 3, the deformed template
  std::vector<IcpStep> steps;
};

/// Deforms `source` (its positions are the start) onto the surface of `target`.
/// `vertex_weights` (#V, in [0, 1]; empty = all 1) scales each vertex's data term: 0 leaves the
/// vertex to the stiffness term (regions the target does not show).
/// \throws InvalidInput if the source is invalid, a landmark vertex is out of range or its target
/// is not finite, the weights have the wrong length or values outside [0, 1], or an option is out
/// of range (empty or non-positive stiffness, iterations < 1, negative weights or distances).
NonrigidIcpResult nonrigid_icp(const Mesh& source, const SurfaceQuery& target, const IcpLandmarks& landmarks = {},
                               const VectorXf& vertex_weights = {}, const NonrigidIcpOptions& options = {});

}  // namespace furrow
