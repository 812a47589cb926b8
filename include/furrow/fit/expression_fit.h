#pragma once
/// \file
/// Fitting an expression scan of an identity whose neutral is already fitted (docs/fitting.md#expressions).
/// The identity stays fixed: the fit is `neutral + X w` (X the model's expression deltas, w in [0, 1])
/// and a non-rigid residual along the normals, so every template vertex keeps to the skin point it
/// shows in the neutral fit and the expression's tension (geometry/tension.h) is measured between
/// corresponding points.
///
/// 1. Pose: a rigid motion (the neutral fit's scale kept when given) from the landmarks that
///    expressions move least (the nose and the eye corners) to start.
/// 2. Expression coefficients and pose together: per iteration one box-constrained least-squares
///    step (0 <= w_j <= 1, a small ridge) in the weights and a small rotation and translation of the
///    scan, on the landmarks alone for the first `landmark_iterations`, then on landmarks and robustly
///    weighted point-to-plane closest points of the skin. The neutral fit's own misfit of its scan
///    (`neutral_offsets`) and of its landmarks (`neutral_scan_landmarks`) is held out.
/// 3. Residual: one offset per skin vertex along its normal, found by least squares on point-to-plane
///    distances with a membrane term over the mesh's edges. An offset along the normal cannot move a
///    vertex across the skin, so the residual changes no correspondence: tangential sliding is ruled
///    out, not merely penalised. (What the residual cannot see is the tangential part of a motion
///    outside the model's basis: geometry alone does not show where skin slid; docs/fitting.md.)
///
/// Everything happens in the model's frame and units; the scan is mapped into it by the pose.

#include <furrow/core/mesh.h>
#include <furrow/fit/fit_scan.h>
#include <furrow/fit/rigid_alignment.h>
#include <furrow/model/face_model.h>

#include <string>
#include <vector>

namespace furrow {

struct ExpressionFitOptions {
  /// Materials of the template that are fitted (the skin); the others move with the expression
  /// model only. Empty = all.
  std::vector<std::string> fit_materials = {"M_Face", "M_BackHead"};
  /// Materials that never get a residual (eyeballs, teeth): they keep the expression model's shape.
  std::vector<std::string> rigid_materials = {"M_ScleraLeft", "M_ScleraRight", "M_IrisLeft", "M_IrisRight", "M_Teeth"};
  /// The model's expression shapes that are fitted, by name; the others stay 0. Empty = every shape
  /// except gaze (names starting "eyeLook": they turn the eyeballs, and a scan looks ahead; fitted,
  /// they explain the eye region's scan noise with lid motion).
  std::vector<std::string> expressions;
  /// Faces [first, last) that distances and the tension's sensitivity are reported over
  /// (ICT-FaceKit's face area 0:6560); both 0 = every face.
  Index report_faces_first = 0, report_faces_last = 6560;
  /// Landmarks (0-based iBUG indices) of the starting pose; empty = the nose (27-35) and the four
  /// eye corners (36, 39, 42, 45), which expressions move least.
  std::vector<Index> rigid_landmarks;
  /// Scan-to-model scale (the neutral fit's FitResult::scan_to_model.scale: the same person on the
  /// same scanner); 0 = estimate it from the landmarks.
  double scale = 0;
  int iterations = 10;           ///< pose / coefficient alternations in all (>= 1)
  int landmark_iterations = 2;   ///< of which the first ones use landmarks only (<= iterations)
  /// Weight of one landmark relative to one closest-point row (dense iterations); landmark-only
  /// iterations weigh landmarks alone.
  double landmark_weight = 2.0;
  /// Ridge on the coefficients: |w|^2 counts as this times 1 % of the rows (keeps a weight that no
  /// point sees at 0).
  double regularization = 1e-4;
  /// Closest points farther than this (model units), or whose normals differ by more than the angle,
  /// or on the scan's boundary, or showing an eye (ScanEyes) are not correspondences.
  double max_distance = 1.0;
  double max_normal_angle_deg = 60;
  /// Closest points weigh 1 / (1 + (d / c)^2) in the coefficient solve, d the point-to-plane distance
  /// and c this many robust standard deviations (1.4826 x the median d) of the iteration's pairs:
  /// pairs the model cannot reach (skin a fold hid in the neutral scan) pull little. 0 = all weigh 1.
  double robust_scale = 1.5;
  bool residual = true;          ///< false: stop after the coefficients
  int residual_iterations = 3;   ///< correspondence updates of the residual (>= 1)
  /// Membrane weight of the residual: sum over edges of (h_a - h_b)^2 counts this much against one
  /// point-to-plane row. Larger is smoother: sensor noise averaged over more of the skin (an offset
  /// h over a surface of curvature k changes edge lengths, hence tension, by about k h).
  double residual_smoothness = 20.0;
  /// The same for neutral_scan_offsets(): small, so the offsets keep the neutral scan's detail.
  double neutral_smoothness = 0.5;
  /// Residual offsets larger than this (model units) are clamped: a residual corrects the model, it
  /// does not replace it.
  double max_residual = 0.5;
  /// Per template vertex (#V, or empty = none), the offset along the normals that takes the neutral
  /// fit onto its own scan (neutral_scan_offsets()): the scan's detail that the neutral fit leaves
  /// out. Every expression scan shows it too, carried by the skin; the fit matches the scan with it
  /// and returns the expression without it, so it is not mistaken for expression (shapes that explain
  /// it) or for tension (a static offset over a curved surface changes edge lengths).
  VectorXf neutral_offsets;
  /// The neutral scan's landmarks in the model's frame (#L x 3, FitResult::scan_landmarks; empty =
  /// none). Where the neutral fit does not meet them, the difference is the landmarks' convention,
  /// not expression (menpo's jaw contour sits lower than ICT-FaceKit's, its lid points higher): each
  /// expression scan's landmark l is matched after subtracting (neutral scan landmark l - the
  /// neutral's landmark vertex l). Without it, fitting James's neutral scan as an expression gave
  /// mouthLowerDown 0.85 and jawOpen 0.26.
  MatrixX3dR neutral_scan_landmarks;
  /// Weight of the 17 jaw-contour landmarks (0..16) relative to the others: their 2D detections
  /// slide along the silhouette (FitOptions::contour_landmark_weight).
  double contour_landmark_weight = 0.3;
};

/// \throws InvalidInput naming the first option out of range.
void validate(const ExpressionFitOptions& options);

/// How much a quantity differs between two fits, over the reported vertices (mean, 95th
/// percentile, maximum of the absolute differences).
using ChangeStats = DistanceStats;

struct ExpressionFitResult {
  MatrixX3fR positions;               ///< #V x 3, the fitted expression (coefficients and residual), model frame
  MatrixX3fR coefficient_positions;   ///< #V x 3, neutral + X w, before the residual
  VectorXf expression;                ///< #expressions, the fitted weights in [0, 1]
  Similarity scan_to_model;           ///< maps scan coordinates into the model's frame
  Mesh scan;                          ///< the scan welded by position and mapped into the model frame (UVs kept)
  MatrixX3dR scan_landmarks;          ///< #L x 3, model frame
  DistanceStats distance_neutral;     ///< scan to the neutral (with its offsets) at the final pose: how far the expression is
  /// Scan to the fit, before and after the residual (each with the neutral offsets: what was matched).
  DistanceStats distance_coefficients, distance_after;
  DistanceStats landmarks_coefficients, landmarks_after;  ///< with the landmarks' convention (neutral_scan_landmarks)
  ChangeStats residual;               ///< |residual offset| over the fitted skin vertices, model units
  /// |t(positions) - t(coefficient_positions)| of the tension against the neutral (add-on defaults)
  /// over the reported skin vertices: how much the residual changes what the wrinkles see.
  ChangeStats tension_sensitivity;
  Index correspondences = 0;          ///< dense pairs in the last coefficient iteration
  Index fitted_vertices = 0;
};

/// Fits `scan` (any polygon mesh, split UV seams welded by position here) with its landmarks (#L x 3,
/// scan frame) as an expression of the identity whose fitted neutral is `neutral` (#V x 3, the model's
/// topology and frame, FitResult::positions). `landmark_vertices` (#L) are the model vertices the
/// landmarks correspond to.
/// \throws InvalidInput if the model has no expressions, the neutral has another vertex count or a
/// non-finite coordinate, the scan is invalid or empty, the landmark count differs from the landmark
/// vertices, a landmark vertex is outside the model, a material is not in the model, or an option
/// is out of range.
ExpressionFitResult fit_expression_scan(const FaceModel& model, PositionsRef neutral,
                                        const std::vector<Index>& landmark_vertices, const Mesh& scan,
                                        const MatrixX3dR& scan_landmarks, const ExpressionFitOptions& options = {});

/// The neutral fit's own residual against its scan: per template vertex, the offset along the fit's
/// normals (`neutral`, #V x 3) that the residual solve of fit_expression_scan finds on `scan` (the
/// neutral scan welded and mapped into the model's frame, with its landmarks there, #L x 3), 0 off
/// the skin; for ExpressionFitOptions::neutral_offsets (uses neutral_smoothness).
/// \throws InvalidInput if the neutral has another vertex count, the scan is invalid or empty, or an
/// option is out of range.
VectorXf neutral_scan_offsets(const FaceModel& model, PositionsRef neutral, const Mesh& scan, const MatrixX3dR& scan_landmarks,
                              const ExpressionFitOptions& options = {});
/// The same from a FitResult (its positions, scan and scan_landmarks).
VectorXf neutral_scan_offsets(const FaceModel& model, const FitResult& neutral_fit, const ExpressionFitOptions& options = {});

/// Minimises 1/2 w^T H w - g^T w over lower <= w <= upper, per entry (#n each; infinite bounds for
/// free entries; H symmetric positive definite, #n x #n), from `w` (clamped first): rounds of projected
/// Gauss-Seidel, each followed by an exact solve on the entries inside their bounds, accepted when it
/// stays inside and the KKT conditions hold. The coefficient solve above, exposed for testing.
/// Stops after `max_sweeps` or when no entry moves more than `tolerance`. Returns the sweeps run.
/// \throws InvalidInput on mismatched sizes, a non-positive diagonal, or a lower bound above its upper one.
int solve_box_qp(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lower,
                 const Eigen::VectorXd& upper, Eigen::VectorXd& w, int max_sweeps = 500, double tolerance = 1e-9);

}  // namespace furrow
