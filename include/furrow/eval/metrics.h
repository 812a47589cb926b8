#pragma once
/// \file
/// The landmark metrics of the paper's evaluation (SPEC section 10): normalised mean error with three
/// normalisers, failure rate, the area under the cumulative error distribution, eyelid and eye-opening
/// errors; plus mmpose's keypoint AUC, which is a different quantity (see keypoint_pck_auc).
///
/// Per-face functions take one prediction and one ground truth (#L x 2, pixels). Functions on sets of
/// faces take one error per face. Every input is validated: a NaN never reaches a mean.

#include <furrow/eval/landmarks.h>

#include <span>
#include <vector>

namespace furrow {

/// What the point-to-point error is divided by. All are computed from the ground truth.
enum class NmeNormalization {
  inter_ocular,   ///< distance of the outer eye corners, points 36 and 45
  inter_pupil,    ///< distance of the pupils: points 68 and 69 of a 70-point set, else the centroids of
                  ///< 36..41 and 42..47
  bbox_diagonal,  ///< diagonal of the axis-aligned box around the 68 iBUG points
};

/// "inter_ocular", "inter_pupil", "bbox_diagonal".
std::string_view to_string(NmeNormalization normalization);

/// Parses the names of to_string. \throws InvalidInput for any other name.
NmeNormalization parse_nme_normalization(std::string_view name);

/// The normaliser of `ground_truth` (a 68- or 70-point iBUG set) in pixels.
/// \throws InvalidInput for another point count, a non-finite coordinate, or a normaliser of 0 (the two
///   points coincide or the box is a point), naming the points.
double nme_normalizer(const Landmarks& ground_truth, NmeNormalization normalization);

/// Diagonal of the axis-aligned box around the first 68 points of a 68- or 70-point set, in pixels.
/// \throws InvalidInput for another count or a non-finite coordinate (a zero box is returned as 0).
double ibug_box_diagonal(const Landmarks& landmarks);

/// The generic normalised mean error: the mean over the points with `mask[i]` true (all points if `mask`
/// is empty) of |prediction_i - ground_truth_i| / normalizer. With normalizer 1 it is the mean
/// end-point error (mmpose's keypoint_nme / keypoint_epe for one instance).
/// \throws InvalidInput for different point counts, a mask of another size, no point selected, a
///   non-finite selected coordinate, or a normaliser that is not finite and positive.
double normalized_mean_error(const Landmarks& prediction, const Landmarks& ground_truth, double normalizer,
                             const std::vector<bool>& mask = {});

/// NME of one face over the 68 iBUG points (pupils of 70-point sets are used only by inter_pupil), the
/// normaliser taken from the ground truth. Prediction and ground truth may be 68 or 70 points each.
/// \throws InvalidInput as ibug68_points, nme_normalizer and normalized_mean_error.
double nme(const Landmarks& prediction, const Landmarks& ground_truth,
           NmeNormalization normalization = NmeNormalization::inter_ocular);

/// The four eyelids, each a polyline of four iBUG points (left and right are the subject's):
/// right upper 36-37-38-39, right lower 39-40-41-36, left upper 42-43-44-45, left lower 45-46-47-42.
const std::array<std::array<Index, 4>, 4>& eyelid_polylines();

/// Distance (pixels) from `point` to the polyline through `vertices` (>= 1 point; a zero-length segment
/// is a point). \throws InvalidInput if `vertices` is empty.
double point_to_polyline_distance(const Eigen::Vector2d& point, const std::vector<Eigen::Vector2d>& vertices);

/// Eyelid error of one face: for each of the four eyelids, the distance of each of its four predicted
/// points to the ground truth's polyline of the same lid; the mean of these 16 distances over the
/// diagonal of the ground truth's box (ibug_box_diagonal). A prediction that slides points along the lids
/// scores 0. \throws InvalidInput for point counts other than 68/70, NaN, or a zero box diagonal.
double eyelid_error(const Landmarks& prediction, const Landmarks& ground_truth);

/// Which eye: the subject's right (36..41) or left (42..47).
enum class Eye { right, left };

/// Aperture of one eye in pixels: the mean distance of its facing lid points, (37, 41) and (38, 40) for
/// the right eye, (43, 47) and (44, 46) for the left. A closed eye has aperture 0.
/// \throws InvalidInput for point counts other than 68/70 or NaN in those points.
double eye_aperture(const Landmarks& landmarks, Eye eye);

/// Eye-opening error of a prediction for an image labelled closed or wink, where no ground-truth
/// landmarks exist and the true aperture is 0: the mean aperture of both eyes (closed) or the closed eye's
/// aperture (wink_left: the left eye, wink_right: the right), over the diagonal of the *predicted* 68
/// points' box. \throws InvalidInput for EyeLabel::open, bad point counts, NaN, or a zero box diagonal.
double eye_opening_error(const Landmarks& prediction, EyeLabel label);

// ---- sets of faces ----------------------------------------------------------------------------------

/// FR@x: the share of `errors` strictly above `threshold` (+infinity counts as a failure).
/// \throws InvalidInput for no errors, a NaN or negative error, or a threshold that is not finite and
///   positive.
double failure_rate(std::span<const double> errors, double threshold);

/// The cumulative error distribution at `t`: the share of `errors` <= t (so CED(x) = 1 - FR@x).
/// \throws InvalidInput as failure_rate (t may be 0).
double cumulative_error_distribution(std::span<const double> errors, double t);

/// AUC@x: the area under the CED from 0 to `threshold`, divided by `threshold` (so it lies in [0, 1]),
/// by the composite Simpson rule on the grid t_k = k * threshold / n, n = round(threshold / step)
/// (the step is adjusted to divide the range exactly; n >= 2; when n is odd, the last three intervals use
/// Simpson's 3/8 rule). The CED is a step function, so the rule's error is about step / threshold per
/// distinct error value. \throws InvalidInput as failure_rate, or for a step that is not finite, positive
/// and at most threshold / 2.
double ced_auc(std::span<const double> errors, double threshold, double step = 1e-4);

/// mmpose's `keypoint_auc` (a different quantity from ced_auc): the mean, over the thresholds
/// t_i = i / num_thresholds for i = 0 .. num_thresholds-1, of the PCK at t_i: for each keypoint, the share
/// of instances whose distance / norm_factor is strictly below t_i, averaged over the keypoints visible in
/// at least one instance. A left Riemann sum on [0, 1) that never uses t = 1.
/// predictions[n], ground_truths[n]: K x 2 each; masks: empty (all visible) or one K-vector per instance.
/// \throws InvalidInput for mismatched sizes, no visible keypoint, NaN, or a norm_factor / num_thresholds
///   that is not positive.
double keypoint_pck_auc(const std::vector<Landmarks>& predictions, const std::vector<Landmarks>& ground_truths,
                        const std::vector<std::vector<bool>>& masks, double norm_factor, int num_thresholds = 20);

}  // namespace furrow
