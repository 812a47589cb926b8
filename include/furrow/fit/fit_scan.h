#pragma once
/// \file
/// Fitting a scan into a face model's topology (docs/fitting.md): a similarity from 3D landmarks
/// (furrow/fit/rigid_alignment.h), identity coefficients by regularised least squares on landmarks
/// and closest points (alternating with the similarity), then optimal-step non-rigid ICP of the
/// model's skin onto the scan (furrow/fit/nonrigid_icp.h), with the other parts (eyes, teeth,
/// lashes) carried along by the skin's displacement. Everything happens in the model's frame and
/// units: the scan is mapped into it by the landmark similarity.

#include <furrow/core/mesh.h>
#include <furrow/fit/nonrigid_icp.h>
#include <furrow/geometry/eyelid_collision.h>
#include <furrow/fit/rigid_alignment.h>
#include <furrow/model/face_model.h>

#include <functional>
#include <string>
#include <vector>

namespace furrow {

struct FitOptions {
  /// Materials of the template that are fitted (ICT-FaceKit's skin); the rest follows. Empty = all.
  std::vector<std::string> fit_materials = {"M_Face", "M_BackHead"};
  /// Materials of parts that are not fitted and must keep their shape (ICT-FaceKit's eyeballs and
  /// teeth): each connected part moves by one translation, the mean displacement of the fitted
  /// vertices that touch it (within 10 % of its size; its own closest points' mean where none does),
  /// so an eyeball stays a sphere behind its lids. Other unfitted vertices move by the displacement
  /// of their closest fitted point. Names the template lacks are ignored.
  std::vector<std::string> rigid_materials = {"M_ScleraLeft", "M_ScleraRight", "M_IrisLeft", "M_IrisRight", "M_Teeth"};
  /// Then seat each eyeball behind its lids as the model seats it (geometry/eyelid_collision.h's
  /// EyeballSurfaces): where the mean clearance of the eye's contour landmarks (36-47) to the ball is
  /// smaller than in the model's identity fit, the ball moves back along its axis until it matches. A
  /// ball nearer its lids than the model's shows through, or bulges, a closed lid. Needs 68 landmarks.
  bool seat_eyeballs = true;
  /// Faces [first, last) whose surface the scan-to-fit distance is measured against: ICT-FaceKit's
  /// narrow face area 0:6560 (forehead to chin, ear to ear); both 0 = every face.
  Index report_faces_first = 0, report_faces_last = 6560;
  /// Landmarks (0-based iBUG indices) that define the similarity; empty = 17..67 (all but the jaw
  /// contour, whose points slide along the silhouette).
  std::vector<Index> rigid_landmarks;
  int identity_iterations = 4;          ///< similarity / identity alternations (0 = no identity fit)
  double identity_regularization = 2.0; ///< prior weight: |beta|^2 counts as this times 1 % of the correspondences (standard-normal modes)
  double identity_landmark_weight = 5;  ///< weight of a landmark relative to one closest-point pair
  /// Closest-point correspondences farther than this (model units) are rejected (identity fit and ICP).
  double max_distance = 1.5;
  double max_normal_angle_deg = 60;
  /// Weight of the 17 jaw-contour landmarks (0..16) in the ICP landmark term (the others have 1).
  double contour_landmark_weight = 0.3;
  NonrigidIcpOptions icp;               ///< max_distance, max_normal_angle_deg are taken from above
  bool nonrigid = true;                 ///< false: stop after the identity fit
};

/// Mean and 95th percentile of point-to-surface distances, model units.
struct DistanceStats {
  double mean = 0, p95 = 0, max = 0;
  Index count = 0;
};

/// Mean, 95th percentile (nearest rank) and maximum of non-negative values; all 0 for none.
DistanceStats distance_stats(const std::vector<double>& values);

struct FitResult {
  MatrixX3fR positions;          ///< #V x 3, the fitted template, model frame and units
  MatrixX3fR aligned_mean;       ///< #V x 3, the model's mean before any fitting (the "before")
  MatrixX3fR identity_positions; ///< #V x 3, after the identity fit, before ICP
  Similarity scan_to_model;      ///< maps scan coordinates into the model's frame
  VectorXf identity;             ///< the identity coefficients
  Mesh scan;                     ///< the scan welded by position and mapped into the model frame (UVs kept)
  MatrixX3dR scan_landmarks;     ///< #L x 3, model frame
  DistanceStats distance_before, distance_identity, distance_after;  ///< scan to fit
  DistanceStats landmarks_before, landmarks_identity, landmarks_after;
  std::vector<IcpStep> icp_steps;
  /// Per eye (left, right), how far seating moved the eyeball back along its axis (model units).
  std::vector<double> eyeball_setback;
  Index fitted_vertices = 0;     ///< template vertices in the fitted materials
};

/// Fits `scan` (any polygon mesh; split UV seams are welded by position here) with its landmarks
/// (#L x 3, scan frame) to `model`, whose vertices `landmark_vertices` (#L) correspond to them.
/// \throws InvalidInput if the scan is invalid ("scan: the mesh has no faces"), the landmark count
/// differs from the landmark vertices ("landmarks: expected 68 points, found 12"), a landmark
/// vertex is outside the model, a material is not in the model, or an option is out of range.
FitResult fit_scan(const FaceModel& model, const std::vector<Index>& landmark_vertices, const Mesh& scan,
                   const MatrixX3dR& scan_landmarks, const FitOptions& options = {});

/// The checks fit_scan and fit_expression_scan make of their scan and its landmarks.
/// \throws InvalidInput if the model is empty, the scan is invalid or has no faces, there are fewer
/// than 3 landmark vertices, the landmark count differs from theirs, a landmark vertex is outside the
/// model or a landmark is not finite.
void validate_scan_landmarks(const FaceModel& model, const std::vector<Index>& landmark_vertices, const Mesh& scan,
                             const MatrixX3dR& scan_landmarks);

/// Distances from each of `points` (#N x 3) to the surface of `surface` restricted to its faces
/// [faces_first, faces_last) (both 0 = all), ignoring points whose closest point lies on that
/// region's boundary (they are beyond it: neck, hair, ears, shoulders) and, when `normals` (#N x 3)
/// is not empty, points whose normal differs from the surface's there by more than
/// `max_normal_angle_deg` (the back of a head facing the inside of a face mask), and points
/// `exclude` returns true for (fit_scan: those that show an eye, ScanEyes).
/// \throws InvalidInput on a face range outside the mesh or normals of the wrong size.
DistanceStats surface_distance(PositionsRef points, const Mesh& surface, Index faces_first = 0, Index faces_last = 0,
                               const MatrixX3fR& normals = {}, double max_normal_angle_deg = 60,
                               const std::function<bool(const Eigen::Vector3f&)>& exclude = {});

/// Which points of a scan show an eye rather than skin, given a fit of it (model frame): a point is
/// eye when it lies within 10 % of an eyeball's radius of the fitted eyeball's surface, or inside it
/// (geometry/eyelid_collision.h's EyeballSurfaces), and, seen along that eye's axis, inside the
/// polygon of the scan's six contour landmarks of that eye (iBUG 36-41, 42-47) grown by 60 % about
/// its centre. A closed eye's contour encloses almost nothing, so its lids stay skin. Without eyes
/// in the mesh or without 68 landmarks, no point is eye.
class ScanEyes {
public:
  ScanEyes(const Mesh& mesh, PositionsRef positions, const MatrixX3dR& scan_landmarks);
  bool is_eye(const Eigen::Vector3f& point) const;
  Index eye_count() const { return static_cast<Index>(contours_.size()); }

private:
  EyeballSurfaces eyes_;
  double tolerance_ = 0;
  struct Contour {
    Index eye;
    Eigen::Vector3d centre, u, w;     // the eye's centre and a frame across its axis
    std::vector<Eigen::Vector2d> polygon;
  };
  std::vector<Contour> contours_;
};

/// Distances between corresponding rows of `a` and `b` (#L x 3).
DistanceStats point_distance(const MatrixX3dR& a, const MatrixX3dR& b);

/// The faces flagged in `faces` (#F, 1 = keep) as a mesh over the vertices they use, in order of first
/// use; their UVs and materials come along. `vertices` receives each new vertex's index in `mesh`.
/// \throws InvalidInput if `faces` has another length than the mesh's faces.
Mesh submesh(const Mesh& mesh, const std::vector<std::uint8_t>& faces, std::vector<Index>& vertices);

/// Faces [first, last) of `mesh` (both 0 = all) as a mesh over the vertices they use.
/// \throws InvalidInput on a range outside the mesh.
Mesh submesh_by_faces(const Mesh& mesh, Index first, Index last, std::vector<Index>& vertices);

/// The faces of `mesh` whose material is in `materials` (empty = all), as a mesh over the vertices
/// they use; `vertices` receives each new vertex's index in `mesh`.
/// \throws InvalidInput if a material is not in the mesh or no face is selected.
Mesh submesh_by_materials(const Mesh& mesh, const std::vector<std::string>& materials, std::vector<Index>& vertices);

}  // namespace furrow
