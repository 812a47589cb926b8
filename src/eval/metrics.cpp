#include <furrow/core/error.h>
#include <furrow/eval/metrics.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace furrow {
namespace {

Eigen::Vector2d pt(const Landmarks& l, Index i) { return l.row(i).transpose(); }

void require_finite_points(const Landmarks& l, const std::string& what, Index first, Index last) {
  for (Index i = first; i < last; ++i) {
    if (!std::isfinite(l(i, 0)) || !std::isfinite(l(i, 1))) {
      throw InvalidInput(what + ": point " + std::to_string(i) + " has a non-finite coordinate");
    }
  }
}

// A 68- or 70-point set whose first 68 points are finite.
void require_ibug(const Landmarks& l, const std::string& what) {
  (void)ibug68_points(l, what);
  require_finite_points(l, what, 0, static_cast<Index>(l.rows()));
}

void require_errors(std::span<const double> errors) {
  require(!errors.empty(), "no errors to summarise (no image was scored)");
  for (std::size_t i = 0; i < errors.size(); ++i) {
    if (std::isnan(errors[i]) || errors[i] < 0) {
      throw InvalidInput("error " + std::to_string(i) + " is " + std::to_string(errors[i]) +
                         "; errors must be non-negative numbers (+infinity for a missing prediction)");
    }
  }
}

void require_threshold(double threshold) {
  require(std::isfinite(threshold) && threshold > 0,
          "the threshold must be finite and positive; got " + std::to_string(threshold));
}

}  // namespace

std::string_view to_string(NmeNormalization normalization) {
  switch (normalization) {
    case NmeNormalization::inter_ocular: return "inter_ocular";
    case NmeNormalization::inter_pupil: return "inter_pupil";
    case NmeNormalization::bbox_diagonal: return "bbox_diagonal";
  }
  return "?";
}

NmeNormalization parse_nme_normalization(std::string_view name) {
  if (name == "inter_ocular") return NmeNormalization::inter_ocular;
  if (name == "inter_pupil") return NmeNormalization::inter_pupil;
  if (name == "bbox_diagonal") return NmeNormalization::bbox_diagonal;
  throw InvalidInput("unknown normalisation '" + std::string(name) +
                     "'; expected inter_ocular, inter_pupil or bbox_diagonal");
}

double ibug_box_diagonal(const Landmarks& landmarks) {
  require_ibug(landmarks, "landmarks");
  const auto p = landmarks.topRows(kIbug68);
  const Eigen::Vector2d lo = p.colwise().minCoeff().transpose(), hi = p.colwise().maxCoeff().transpose();
  return (hi - lo).norm();
}

double nme_normalizer(const Landmarks& ground_truth, NmeNormalization normalization) {
  require_ibug(ground_truth, "ground truth");
  double d = 0;
  std::string what;
  switch (normalization) {
    case NmeNormalization::inter_ocular:
      d = (pt(ground_truth, 36) - pt(ground_truth, 45)).norm();
      what = "inter-ocular distance (points 36 and 45 coincide)";
      break;
    case NmeNormalization::inter_pupil:
      if (ground_truth.rows() == kIbug70) {
        d = (pt(ground_truth, 68) - pt(ground_truth, 69)).norm();
        what = "inter-pupil distance (pupils 68 and 69 coincide)";
      } else {
        const Eigen::Vector2d r = ground_truth.middleRows(36, 6).colwise().mean().transpose();
        const Eigen::Vector2d l = ground_truth.middleRows(42, 6).colwise().mean().transpose();
        d = (r - l).norm();
        what = "inter-pupil distance (the centroids of 36..41 and 42..47 coincide)";
      }
      break;
    case NmeNormalization::bbox_diagonal:
      d = ibug_box_diagonal(ground_truth);
      what = "box diagonal (all 68 points coincide)";
      break;
  }
  require(std::isfinite(d) && d > 0, "the ground truth's " + what + ": the normaliser is 0");
  return d;
}

double normalized_mean_error(const Landmarks& prediction, const Landmarks& ground_truth, double normalizer,
                             const std::vector<bool>& mask) {
  require(prediction.rows() == ground_truth.rows(),
          "the prediction has " + std::to_string(prediction.rows()) + " points; the ground truth has " +
              std::to_string(ground_truth.rows()));
  require(mask.empty() || mask.size() == static_cast<std::size_t>(ground_truth.rows()),
          "the mask has " + std::to_string(mask.size()) + " entries for " + std::to_string(ground_truth.rows()) + " points");
  require(std::isfinite(normalizer) && normalizer > 0,
          "the normaliser must be finite and positive; got " + std::to_string(normalizer));
  double sum = 0;
  Index count = 0;
  for (Index i = 0; i < static_cast<Index>(ground_truth.rows()); ++i) {
    if (!mask.empty() && !mask[static_cast<std::size_t>(i)]) continue;
    if (!std::isfinite(prediction(i, 0)) || !std::isfinite(prediction(i, 1))) {
      throw InvalidInput("prediction point " + std::to_string(i) + " has a non-finite coordinate");
    }
    if (!std::isfinite(ground_truth(i, 0)) || !std::isfinite(ground_truth(i, 1))) {
      throw InvalidInput("ground-truth point " + std::to_string(i) + " has a non-finite coordinate");
    }
    sum += (pt(prediction, i) - pt(ground_truth, i)).norm();
    ++count;
  }
  require(count > 0, "no point to compare: the mask excludes every point");
  return sum / static_cast<double>(count) / normalizer;
}

double nme(const Landmarks& prediction, const Landmarks& ground_truth, NmeNormalization normalization) {
  const Landmarks p = ibug68_points(prediction, "the prediction");
  require_finite_points(prediction, "the prediction", 0, static_cast<Index>(prediction.rows()));
  const double n = nme_normalizer(ground_truth, normalization);
  return normalized_mean_error(p, ground_truth.topRows(kIbug68), n);
}

const std::array<std::array<Index, 4>, 4>& eyelid_polylines() {
  static const std::array<std::array<Index, 4>, 4> lids = {{
      {36, 37, 38, 39},  // right upper
      {39, 40, 41, 36},  // right lower
      {42, 43, 44, 45},  // left upper
      {45, 46, 47, 42},  // left lower
  }};
  return lids;
}

double point_to_polyline_distance(const Eigen::Vector2d& point, const std::vector<Eigen::Vector2d>& vertices) {
  require(!vertices.empty(), "a polyline needs at least one point");
  double best = (point - vertices[0]).norm();
  for (std::size_t i = 0; i + 1 < vertices.size(); ++i) {
    const Eigen::Vector2d a = vertices[i], b = vertices[i + 1];
    const Eigen::Vector2d ab = b - a;
    const double len2 = ab.squaredNorm();
    double t = 0;
    if (len2 > 0) t = std::clamp((point - a).dot(ab) / len2, 0.0, 1.0);
    best = std::min(best, (point - (a + t * ab)).norm());
  }
  return best;
}

double eyelid_error(const Landmarks& prediction, const Landmarks& ground_truth) {
  require_ibug(prediction, "the prediction");
  require_ibug(ground_truth, "the ground truth");
  const double diagonal = ibug_box_diagonal(ground_truth);
  require(diagonal > 0, "the ground truth's box diagonal is 0 (all 68 points coincide)");
  double sum = 0;
  int count = 0;
  for (const auto& lid : eyelid_polylines()) {
    std::vector<Eigen::Vector2d> polyline;
    for (Index i : lid) polyline.push_back(pt(ground_truth, i));
    for (Index i : lid) {
      sum += point_to_polyline_distance(pt(prediction, i), polyline);
      ++count;
    }
  }
  return sum / count / diagonal;
}

double eye_aperture(const Landmarks& landmarks, Eye eye) {
  require_ibug(landmarks, "landmarks");
  const Index o = eye == Eye::right ? 36 : 42;
  return 0.5 * ((pt(landmarks, o + 1) - pt(landmarks, o + 5)).norm() + (pt(landmarks, o + 2) - pt(landmarks, o + 4)).norm());
}

double eye_opening_error(const Landmarks& prediction, EyeLabel label) {
  require(label != EyeLabel::open, "an image labelled open has no eye-opening error (its true aperture is unknown)");
  const double diagonal = ibug_box_diagonal(prediction);
  require(diagonal > 0, "the prediction's box diagonal is 0 (all 68 points coincide)");
  double aperture = 0;
  switch (label) {
    case EyeLabel::closed: aperture = 0.5 * (eye_aperture(prediction, Eye::right) + eye_aperture(prediction, Eye::left)); break;
    case EyeLabel::wink_left: aperture = eye_aperture(prediction, Eye::left); break;
    case EyeLabel::wink_right: aperture = eye_aperture(prediction, Eye::right); break;
    case EyeLabel::open: break;
  }
  return aperture / diagonal;
}

double failure_rate(std::span<const double> errors, double threshold) {
  require_errors(errors);
  require_threshold(threshold);
  const auto failures = std::count_if(errors.begin(), errors.end(), [&](double e) { return e > threshold; });
  return static_cast<double>(failures) / static_cast<double>(errors.size());
}

double cumulative_error_distribution(std::span<const double> errors, double t) {
  require_errors(errors);
  require(std::isfinite(t) && t >= 0, "the CED is defined for finite t >= 0; got " + std::to_string(t));
  const auto below = std::count_if(errors.begin(), errors.end(), [&](double e) { return e <= t; });
  return static_cast<double>(below) / static_cast<double>(errors.size());
}

double ced_auc(std::span<const double> errors, double threshold, double step) {
  require_errors(errors);
  require_threshold(threshold);
  require(std::isfinite(step) && step > 0 && step <= threshold / 2,
          "the AUC step must be finite, positive and at most half the threshold; got " + std::to_string(step));
  const long long n = std::max(2LL, std::llround(threshold / step));
  require(n <= 100000000LL, "the AUC step is too small for the threshold (more than 1e8 intervals)");
  const double h = threshold / static_cast<double>(n);
  std::vector<double> sorted(errors.begin(), errors.end());
  std::sort(sorted.begin(), sorted.end());
  const double count = static_cast<double>(sorted.size());
  // CED at the grid points t_k = k h, by a sweep over the sorted errors.
  std::vector<double> ced(static_cast<std::size_t>(n) + 1);
  std::size_t below = 0;
  for (long long k = 0; k <= n; ++k) {
    const double t = k == n ? threshold : static_cast<double>(k) * h;
    while (below < sorted.size() && sorted[below] <= t) ++below;
    ced[static_cast<std::size_t>(k)] = static_cast<double>(below) / count;
  }
  const long long simpson_end = n % 2 == 0 ? n : n - 3;
  double area = 0;
  for (long long k = 0; k + 2 <= simpson_end; k += 2) {
    const auto i = static_cast<std::size_t>(k);
    area += h / 3.0 * (ced[i] + 4.0 * ced[i + 1] + ced[i + 2]);
  }
  if (n % 2 == 1) {  // Simpson's 3/8 rule on the last three intervals
    const auto i = static_cast<std::size_t>(n - 3);
    area += 3.0 * h / 8.0 * (ced[i] + 3.0 * ced[i + 1] + 3.0 * ced[i + 2] + ced[i + 3]);
  }
  return area / threshold;
}

double keypoint_pck_auc(const std::vector<Landmarks>& predictions, const std::vector<Landmarks>& ground_truths,
                        const std::vector<std::vector<bool>>& masks, double norm_factor, int num_thresholds) {
  require(!predictions.empty(), "no instances");
  require(predictions.size() == ground_truths.size(),
          std::to_string(predictions.size()) + " predictions for " + std::to_string(ground_truths.size()) + " ground truths");
  require(masks.empty() || masks.size() == predictions.size(),
          std::to_string(masks.size()) + " masks for " + std::to_string(predictions.size()) + " instances");
  require(std::isfinite(norm_factor) && norm_factor > 0, "norm_factor must be finite and positive");
  require(num_thresholds > 0, "num_thresholds must be positive");
  const Eigen::Index k_count = ground_truths[0].rows();
  // distances[n][k], negative where the keypoint is not visible
  std::vector<std::vector<double>> distances(predictions.size(), std::vector<double>(static_cast<std::size_t>(k_count), -1));
  for (std::size_t n = 0; n < predictions.size(); ++n) {
    require(predictions[n].rows() == k_count && ground_truths[n].rows() == k_count,
            "instance " + std::to_string(n) + " has " + std::to_string(predictions[n].rows()) + " predicted and " +
                std::to_string(ground_truths[n].rows()) + " ground-truth keypoints; instance 0 has " +
                std::to_string(k_count));
    require(masks.empty() || masks[n].size() == static_cast<std::size_t>(k_count),
            "the mask of instance " + std::to_string(n) + " has " + std::to_string(masks.empty() ? 0 : masks[n].size()) +
                " entries for " + std::to_string(k_count) + " keypoints");
    for (Eigen::Index k = 0; k < k_count; ++k) {
      if (!masks.empty() && !masks[n][static_cast<std::size_t>(k)]) continue;
      const Eigen::Vector2d d = (predictions[n].row(k) - ground_truths[n].row(k)).transpose() / norm_factor;
      require(d.allFinite(), [&] {
        return "instance " + std::to_string(n) + " keypoint " + std::to_string(k) + " has a non-finite coordinate";
      });
      distances[n][static_cast<std::size_t>(k)] = d.norm();
    }
  }
  double auc = 0;
  bool any = false;
  for (int i = 0; i < num_thresholds; ++i) {
    const double thr = static_cast<double>(i) / num_thresholds;
    double acc_sum = 0;
    int valid_keypoints = 0;
    for (Eigen::Index k = 0; k < k_count; ++k) {
      int valid = 0, below = 0;
      for (const auto& row : distances) {
        const double d = row[static_cast<std::size_t>(k)];
        if (d < 0) continue;
        ++valid;
        if (d < thr) ++below;
      }
      if (valid == 0) continue;
      acc_sum += static_cast<double>(below) / valid;
      ++valid_keypoints;
    }
    if (valid_keypoints > 0) any = true;
    auc += (valid_keypoints > 0 ? acc_sum / valid_keypoints : 0.0) / num_thresholds;
  }
  require(any, "no visible keypoint: every mask entry is false");
  return auc;
}

}  // namespace furrow
