// Scoring sets of images: matching by key, counted exclusions, subsets, eye labels, Face Synthetics data.
#include <furrow/core/error.h>
#include <furrow/eval/evaluation.h>

#include "eval/face_fixture.h"
#include "support/test_data.h"

#include "support/expect.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace furrow {
namespace {

using test::expect_invalid;

Landmarks shifted(const Landmarks& l, double dx, double dy) { return l.rowwise() + Eigen::RowVector2d(dx, dy); }

Landmarks closed_eyes(Landmarks l) {
  for (Index i : {37, 38, 40, 41}) l(i, 1) = l(36, 1);
  for (Index i : {43, 44, 46, 47}) l(i, 1) = l(45, 1);
  return l;
}

TEST(Evaluation, ScoresMatchedImagesAndCountsEveryExclusion) {
  const Landmarks face = test::synthetic_face(100.0);
  Landmarks degenerate = face;
  degenerate.row(45) = degenerate.row(36);
  const LandmarkTable gt = {{"a", face}, {"b", face}, {"c", face}, {"d", degenerate}};
  const LandmarkTable pred = {{"a", shifted(face, 3, 4)}, {"b", shifted(face, 0, 20)}, {"d", face}, {"z", face}};
  const LandmarkEvaluation ev = evaluate_landmarks(pred, gt);
  ASSERT_EQ(ev.scores.size(), 2u);
  EXPECT_EQ(ev.scores[0].image, "a");
  EXPECT_EQ(ev.scores[0].nme, 0.05);
  EXPECT_EQ(ev.scores[0].normalizer, 100.0);
  EXPECT_DOUBLE_EQ(ev.scores[1].nme, 0.20);
  EXPECT_EQ(ev.missing_predictions, std::vector<std::string>{"c"});
  EXPECT_EQ(ev.degenerate_ground_truth, std::vector<std::string>{"d"});
  EXPECT_EQ(ev.unmatched_predictions, std::vector<std::string>{"z"});

  const LandmarkSummary s = summarize_landmarks(ev, "all");
  EXPECT_EQ(s.ground_truth_images, 4);
  EXPECT_EQ(s.scored, 2);
  EXPECT_EQ(s.missing_predictions, 1);
  EXPECT_EQ(s.degenerate, 1);
  ASSERT_TRUE(s.mean_nme.has_value());
  EXPECT_DOUBLE_EQ(*s.mean_nme, 0.125);  // missing and degenerate images stay out of the mean
  EXPECT_DOUBLE_EQ(*s.median_nme, 0.125);
  ASSERT_EQ(s.ced_errors.size(), 3u);   // the missing prediction is an error above every threshold
  EXPECT_TRUE(std::isinf(s.ced_errors[2]));
  EXPECT_DOUBLE_EQ(*s.failure_rate, 2.0 / 3.0);  // b (0.2) and the missing c fail at 0.1
  EXPECT_NEAR(*s.auc, (1.0 / 3.0) * 0.5, 1e-3);  // only a (0.05) is under the curve, for half the range

  LandmarkEvaluationOptions excluded;
  excluded.missing_as_failures = false;
  const LandmarkSummary s2 = summarize_landmarks(ev, "all", nullptr, excluded);
  EXPECT_DOUBLE_EQ(*s2.failure_rate, 0.5);
  EXPECT_EQ(s2.ced_errors.size(), 2u);
}

TEST(Evaluation, SubsetsSummariseTheirMembers) {
  const Landmarks face = test::synthetic_face(100.0);
  const LandmarkTable gt = {{"a", face}, {"b", face}, {"c", face}};
  const LandmarkTable pred = {{"a", shifted(face, 3, 4)}, {"b", shifted(face, 6, 8)}, {"c", face}};
  const LandmarkEvaluation ev = evaluate_landmarks(pred, gt);
  const std::set<std::string> members = {"a", "b", "nowhere"};
  const LandmarkSummary s = summarize_landmarks(ev, "common", &members);
  EXPECT_EQ(s.subset, "common");
  EXPECT_EQ(s.scored, 2);
  EXPECT_EQ(s.not_in_data, 1);
  EXPECT_DOUBLE_EQ(*s.mean_nme, 0.075);
  EXPECT_DOUBLE_EQ(*s.failure_rate, 0.0);
  const std::set<std::string> none = {"nowhere"};
  const LandmarkSummary empty = summarize_landmarks(ev, "empty", &none);
  EXPECT_EQ(empty.scored, 0);
  EXPECT_FALSE(empty.mean_nme.has_value());  // no NaN: absent
  EXPECT_FALSE(empty.failure_rate.has_value());
  EXPECT_FALSE(empty.auc.has_value());
}

TEST(Evaluation, EyeLabelsScoreTheOpeningOfPredictionsWithoutGroundTruth) {
  const Landmarks face = test::synthetic_face(100.0);
  const double diagonal = ibug_box_diagonal(face);
  const LandmarkTable gt = {{"g", face}};
  const LandmarkTable pred = {{"g", face}, {"shut", closed_eyes(face)}, {"half", face}, {"wl", face}, {"open", face}};
  const EyeLabels labels = {{"shut", EyeLabel::closed},    {"half", EyeLabel::closed},
                            {"wl", EyeLabel::wink_left},   {"gone", EyeLabel::wink_right},
                            {"open", EyeLabel::open}};
  const LandmarkEvaluation ev = evaluate_landmarks(pred, gt, labels);
  ASSERT_EQ(ev.eye_opening.size(), 3u);
  EXPECT_EQ(ev.eye_opening[0].image, "half");
  EXPECT_DOUBLE_EQ(ev.eye_opening[0].error, 12.0 / diagonal);  // predicted open where the label says closed
  EXPECT_EQ(ev.eye_opening[1].image, "shut");
  EXPECT_EQ(ev.eye_opening[1].error, 0.0);
  EXPECT_EQ(ev.eye_opening[2].label, EyeLabel::wink_left);
  ASSERT_EQ(ev.labels_without_prediction.size(), 1u);
  EXPECT_EQ(ev.labels_without_prediction[0].image, "gone");
  EXPECT_EQ(ev.open_labels, std::vector<std::string>{"open"});
  EXPECT_TRUE(ev.unmatched_predictions.empty());  // labelled images are not unmatched

  const LandmarkSummary s = summarize_landmarks(ev, "all");
  EXPECT_EQ(s.closed_images, 2);
  EXPECT_EQ(s.wink_images, 1);
  EXPECT_EQ(s.wink_missing, 1);
  EXPECT_EQ(s.closed_missing, 0);
  EXPECT_DOUBLE_EQ(*s.mean_closed_opening_error, 6.0 / diagonal);
  EXPECT_DOUBLE_EQ(*s.mean_wink_opening_error, 12.0 / diagonal);
  EXPECT_EQ(s.scored, 1);
}

TEST(Evaluation, BadInputNamesTheImage) {
  const Landmarks face = test::synthetic_face();
  expect_invalid([&] { evaluate_landmarks({{"a", face.topRows(60)}}, {{"a", face}}); },
                 "the prediction for 'a' has 60 points; expected 68 or 70");
  expect_invalid([&] { evaluate_landmarks({{"a", face}}, {{"a", Landmarks::Zero(5, 2)}}); },
                 "the ground truth of 'a' has 5 points");
  Landmarks nan = face;
  nan(40, 0) = std::numeric_limits<double>::quiet_NaN();
  expect_invalid([&] { evaluate_landmarks({{"a", nan}}, {{"a", face}}); },
                 "the prediction for 'a': point 40 has a non-finite coordinate");
  expect_invalid([&] { evaluate_landmarks({{"a", face}}, {{"a", nan}}); },
                 "the ground truth of 'a': point 40 has a non-finite coordinate");
  expect_invalid([&] { evaluate_landmarks({{"w", Landmarks::Zero(98, 2)}}, {}, {{"w", EyeLabel::closed}}); },
                 "the prediction for 'w' has 98 points");
  LandmarkEvaluationOptions bad;
  bad.threshold = 0;
  expect_invalid([&] { evaluate_landmarks({}, {}, {}, bad); }, "threshold must be finite and positive");
  bad.threshold = 0.1;
  bad.auc_step = 0.2;
  expect_invalid([&] { evaluate_landmarks({}, {}, {}, bad); }, "AUC step");
}

TEST(Evaluation, FaceSyntheticsGroundTruthAgainstItselfAndAPerturbation) {
  const LandmarkTable gt = read_landmarks(test::data_path("facesynthetics-100/dataset_100"));
  LandmarkTable pred;
  for (const auto& [key, l] : gt) pred[key] = shifted(l, 1.0, 0.0);
  LandmarkEvaluationOptions pupils;
  pupils.normalization = NmeNormalization::inter_pupil;
  const LandmarkEvaluation ev = evaluate_landmarks(pred, gt, {}, pupils);
  ASSERT_EQ(ev.scores.size(), 20u);
  for (const auto& s : ev.scores) {
    // 1 px over the pupil distance (the 70-point files give the pupils) is the NME.
    const Landmarks& l = gt.at(s.image);
    EXPECT_NEAR(s.normalizer, (l.row(68) - l.row(69)).norm(), 1e-12) << s.image;
    EXPECT_NEAR(s.nme, 1.0 / s.normalizer, 1e-12) << s.image;
    EXPECT_GT(s.normalizer, 20.0) << s.image;  // faces are tens of pixels wide in the 512 x 512 renders
  }
  const LandmarkSummary all = summarize_landmarks(ev, "all", nullptr, pupils);
  EXPECT_EQ(*all.failure_rate, 0.0);
  const LandmarkEvaluation self = evaluate_landmarks(gt, gt);
  EXPECT_EQ(*summarize_landmarks(self, "all").mean_nme, 0.0);
  EXPECT_NEAR(*summarize_landmarks(self, "all").auc, 1.0, 1e-12);
}

}  // namespace
}  // namespace furrow
