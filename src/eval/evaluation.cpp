#include <furrow/core/error.h>
#include <furrow/eval/evaluation.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace furrow {
namespace {

void validate_options(const LandmarkEvaluationOptions& o) {
  require(std::isfinite(o.threshold) && o.threshold > 0,
          "the failure threshold must be finite and positive; got " + std::to_string(o.threshold));
  require(std::isfinite(o.auc_step) && o.auc_step > 0 && o.auc_step <= o.threshold / 2,
          "the AUC step must be positive and at most half the threshold; got " + std::to_string(o.auc_step));
}

bool member(const std::set<std::string>* members, const std::string& image) {
  return members == nullptr || members->count(image) > 0;
}

std::optional<double> mean_of(const std::vector<double>& v) {
  if (v.empty()) return std::nullopt;
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

std::optional<double> median_of(std::vector<double> v) {
  if (v.empty()) return std::nullopt;
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 == 1 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

}  // namespace

LandmarkEvaluation evaluate_landmarks(const LandmarkTable& predictions, const LandmarkTable& ground_truth,
                                      const EyeLabels& labels, const LandmarkEvaluationOptions& options) {
  validate_options(options);
  LandmarkEvaluation result;
  for (const auto& [image, gt] : ground_truth) {
    const std::string gt_name = "the ground truth of '" + image + "'";
    (void)ibug68_points(gt, gt_name);
    for (Eigen::Index i = 0; i < gt.rows(); ++i) {
      require(std::isfinite(gt(i, 0)) && std::isfinite(gt(i, 1)),
              [&] { return gt_name + ": point " + std::to_string(i) + " has a non-finite coordinate"; });
    }
    const auto p = predictions.find(image);
    if (p != predictions.end()) {
      const std::string pred_name = "the prediction for '" + image + "'";
      (void)ibug68_points(p->second, pred_name);
      for (Eigen::Index i = 0; i < p->second.rows(); ++i) {
        require(std::isfinite(p->second(i, 0)) && std::isfinite(p->second(i, 1)),
                [&] { return pred_name + ": point " + std::to_string(i) + " has a non-finite coordinate"; });
      }
    }
    // A zero normaliser or box is a property of the ground truth: excluded from everything, counted.
    double normalizer = 0;
    try {
      normalizer = nme_normalizer(gt, options.normalization);
    } catch (const InvalidInput&) {
      normalizer = 0;
    }
    if (normalizer <= 0 || ibug_box_diagonal(gt) <= 0) {
      result.degenerate_ground_truth.push_back(image);
      continue;
    }
    if (p == predictions.end()) {
      result.missing_predictions.push_back(image);
      continue;
    }
    ImageLandmarkScore s;
    s.image = image;
    s.normalizer = normalizer;
    s.nme = normalized_mean_error(ibug68_points(p->second), gt.topRows(kIbug68), normalizer);
    s.eyelid_error = eyelid_error(p->second, gt);
    result.scores.push_back(std::move(s));
  }
  for (const auto& [image, label] : labels) {
    if (label == EyeLabel::open) {
      result.open_labels.push_back(image);
      continue;
    }
    const auto p = predictions.find(image);
    if (p == predictions.end()) {
      result.labels_without_prediction.push_back({image, label});
      continue;
    }
    const std::string pred_name = "the prediction for '" + image + "'";
    (void)ibug68_points(p->second, pred_name);
    double diagonal = 0;
    try {
      diagonal = ibug_box_diagonal(p->second);
    } catch (const InvalidInput& e) {
      throw InvalidInput(pred_name + ": " + e.what());
    }
    require(diagonal > 0, pred_name + ": all 68 points coincide (zero box diagonal); the eye-opening error is undefined");
    result.eye_opening.push_back({image, label, eye_opening_error(p->second, label)});
  }
  for (const auto& [image, pred] : predictions) {
    if (!ground_truth.count(image) && !labels.count(image)) result.unmatched_predictions.push_back(image);
  }
  return result;
}

LandmarkSummary summarize_landmarks(const LandmarkEvaluation& evaluation, const std::string& subset,
                                    const std::set<std::string>* members, const LandmarkEvaluationOptions& options) {
  validate_options(options);
  LandmarkSummary s;
  s.subset = subset;
  std::vector<double> nmes, eyelids;
  for (const auto& score : evaluation.scores) {
    if (!member(members, score.image)) continue;
    ++s.scored;
    nmes.push_back(score.nme);
    eyelids.push_back(score.eyelid_error);
  }
  for (const auto& image : evaluation.missing_predictions) s.missing_predictions += member(members, image) ? 1 : 0;
  for (const auto& image : evaluation.degenerate_ground_truth) s.degenerate += member(members, image) ? 1 : 0;
  s.ground_truth_images = s.scored + s.missing_predictions + s.degenerate;

  s.ced_errors = nmes;
  if (options.missing_as_failures) {
    s.ced_errors.insert(s.ced_errors.end(), static_cast<std::size_t>(s.missing_predictions),
                        std::numeric_limits<double>::infinity());
  }
  s.mean_nme = mean_of(nmes);
  s.median_nme = median_of(nmes);
  s.mean_eyelid_error = mean_of(eyelids);
  if (!s.ced_errors.empty()) {
    s.failure_rate = failure_rate(s.ced_errors, options.threshold);
    s.auc = ced_auc(s.ced_errors, options.threshold, options.auc_step);
  }

  std::vector<double> closed, wink;
  for (const auto& e : evaluation.eye_opening) {
    if (!member(members, e.image)) continue;
    (e.label == EyeLabel::closed ? closed : wink).push_back(e.error);
  }
  s.closed_images = static_cast<Index>(closed.size());
  s.wink_images = static_cast<Index>(wink.size());
  s.mean_closed_opening_error = mean_of(closed);
  s.mean_wink_opening_error = mean_of(wink);
  for (const auto& x : evaluation.labels_without_prediction) {
    if (!member(members, x.image)) continue;
    ++(x.label == EyeLabel::closed ? s.closed_missing : s.wink_missing);
  }

  if (members != nullptr) {
    std::set<std::string> known;
    for (const auto& x : evaluation.scores) known.insert(x.image);
    for (const auto& x : evaluation.missing_predictions) known.insert(x);
    for (const auto& x : evaluation.degenerate_ground_truth) known.insert(x);
    for (const auto& x : evaluation.eye_opening) known.insert(x.image);
    for (const auto& x : evaluation.labels_without_prediction) known.insert(x.image);
    for (const auto& x : evaluation.open_labels) known.insert(x);
    for (const auto& image : *members) s.not_in_data += known.count(image) ? 0 : 1;
  }
  return s;
}

}  // namespace furrow
