#pragma once
/// \file
/// Scoring a set of predictions against a set of ground truths, image by image, and summarising per
/// subset: what `furrow eval landmarks` prints (the paper's Tables 1 and 2).
///
/// Images are matched by key. Every image that cannot be scored is counted and named, never dropped
/// silently and never a NaN in a mean:
/// - a ground-truth image without a prediction is a *missing prediction*: out of the means, and (by
///   default) a failure in FR@x and an error above every threshold of the CED;
/// - a ground truth whose normaliser is 0 (coincident eye corners, a zero box) is *degenerate*: out of
///   every statistic;
/// - a prediction without ground truth or an eye label is *unmatched* and ignored;
/// - an image labelled closed / wink without a prediction is counted as such.
/// Point-count mismatches and NaN are errors (InvalidInput naming the image), not exclusions.

#include <furrow/eval/metrics.h>

#include <optional>
#include <string>
#include <vector>

namespace furrow {

/// Settings of evaluate_landmarks and summarize_landmarks.
struct LandmarkEvaluationOptions {
  NmeNormalization normalization = NmeNormalization::inter_ocular;
  double threshold = 0.10;            ///< x of FR@x and AUC@x (a fraction of the normaliser)
  double auc_step = 1e-4;             ///< Simpson step of ced_auc
  bool missing_as_failures = true;    ///< count missing predictions as failures in FR@x and AUC@x
};

/// One scored ground-truth image.
struct ImageLandmarkScore {
  std::string image;
  double normalizer = 0;     ///< pixels (inter-ocular, inter-pupil or box diagonal of the ground truth)
  double nme = 0;            ///< fraction of the normaliser
  double eyelid_error = 0;   ///< fraction of the ground truth's box diagonal
};

/// One image with an eye label (closed or wink) and a prediction.
struct EyeOpeningScore {
  std::string image;
  EyeLabel label = EyeLabel::closed;
  double error = 0;  ///< fraction of the predicted box diagonal
};

/// An image with an eye label (for the ones without a prediction).
struct LabelledImage {
  std::string image;
  EyeLabel label = EyeLabel::closed;
};

/// Everything evaluate_landmarks found, per image; lists sorted by image.
struct LandmarkEvaluation {
  std::vector<ImageLandmarkScore> scores;
  std::vector<std::string> missing_predictions;      ///< ground truth, no prediction
  std::vector<std::string> degenerate_ground_truth;  ///< normaliser or box diagonal 0
  std::vector<std::string> unmatched_predictions;    ///< prediction, no ground truth and no label
  std::vector<EyeOpeningScore> eye_opening;
  std::vector<LabelledImage> labels_without_prediction;  ///< closed / wink label, no prediction
  std::vector<std::string> open_labels;                 ///< labelled open (not scored)
};

/// Scores every ground-truth image that has a prediction (NME and eyelid error) and every prediction
/// for an image labelled closed or wink (eye-opening error). Predictions and ground truths may have 68
/// or 70 points (convert WFLW first with wflw98_to_ibug70).
/// \throws InvalidInput naming the image for another point count, NaN, or bad options.
LandmarkEvaluation evaluate_landmarks(const LandmarkTable& predictions, const LandmarkTable& ground_truth,
                                      const EyeLabels& labels = {}, const LandmarkEvaluationOptions& options = {});

/// The statistics of one subset. Optional values are absent when no image contributes.
struct LandmarkSummary {
  std::string subset;                 ///< "all" or the subset's name
  Index ground_truth_images = 0;      ///< scored + missing + degenerate
  Index scored = 0;
  Index missing_predictions = 0;
  Index degenerate = 0;
  Index not_in_data = 0;              ///< subset members with neither ground truth nor an eye label
  std::optional<double> mean_nme;     ///< over scored images
  std::optional<double> median_nme;
  std::optional<double> failure_rate; ///< FR@threshold over scored (+ missing if missing_as_failures)
  std::optional<double> auc;          ///< AUC@threshold over the same images
  std::optional<double> mean_eyelid_error;
  Index closed_images = 0, closed_missing = 0;  ///< labelled closed: scored / without prediction
  Index wink_images = 0, wink_missing = 0;      ///< labelled wink_left or wink_right
  std::optional<double> mean_closed_opening_error;
  std::optional<double> mean_wink_opening_error;
  std::vector<double> ced_errors;     ///< the errors FR and AUC use (+infinity for a missing prediction)
};

/// Summarises the images of `members` (every image when `members` is null) under the name `subset`.
/// \throws InvalidInput for bad options.
LandmarkSummary summarize_landmarks(const LandmarkEvaluation& evaluation, const std::string& subset,
                                    const std::set<std::string>* members = nullptr,
                                    const LandmarkEvaluationOptions& options = {});

}  // namespace furrow
