// Landmark metrics: published test vectors (mmpose), constructed faces, properties and bad input.
#include <furrow/core/error.h>
#include <furrow/eval/metrics.h>

#include "eval/face_fixture.h"

#include "support/expect.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace furrow {
namespace {

using test::expect_invalid;

Landmarks points(std::initializer_list<std::pair<double, double>> xy) {
  Landmarks l(static_cast<Eigen::Index>(xy.size()), 2);
  Eigen::Index i = 0;
  for (const auto& [x, y] : xy) {
    l(i, 0) = x;
    l(i, 1) = y;
    ++i;
  }
  return l;
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// ---- mmpose's published vectors (tests/test_evaluation/test_functional/test_keypoint_eval.py) ------

TEST(Mmpose, KeypointNmeOfFivePointsWithOneMasked) {
  const Landmarks pred = points({{10, 4}, {10, 18}, {0, 0}, {40, 40}, {20, 10}});
  const Landmarks gt = points({{10, 0}, {10, 10}, {-1, -1}, {30, 30}, {0, 10}});
  const std::vector<bool> mask = {true, true, false, true, true};
  // (4 + 8 + sqrt(200) + 20) / 4
  EXPECT_NEAR(normalized_mean_error(pred, gt, 1.0, mask), 11.5355339, 1e-7);
  EXPECT_DOUBLE_EQ(normalized_mean_error(pred, gt, 1.0, mask), (32.0 + std::sqrt(200.0)) / 4.0);
  // Without the mask the third point (distance sqrt 2) counts too.
  EXPECT_DOUBLE_EQ(normalized_mean_error(pred, gt, 1.0), (32.0 + std::sqrt(200.0) + std::sqrt(2.0)) / 5.0);
}

TEST(Mmpose, KeypointAucWithNormaliserTwentyAndFourThresholds) {
  const Landmarks pred = points({{10, 4}, {10, 18}, {0, 0}, {40, 40}, {20, 10}});
  const Landmarks gt = points({{10, 0}, {10, 10}, {0, -1}, {30, 30}, {0, 10}});
  const std::vector<std::vector<bool>> mask = {{true, true, false, true, true}};
  // Distances / 20: 0.2, 0.4, 0.707, 1.0; PCK at 0, 0.25, 0.5, 0.75: 0, 1/4, 2/4, 3/4; mean 0.375.
  EXPECT_NEAR(keypoint_pck_auc({pred}, {gt}, mask, 20.0, 4), 0.375, 1e-12);
}

TEST(Mmpose, KeypointAucIsNotTheCedAuc) {
  // The same distances through ced_auc (per-point errors as if each were an image, threshold 1):
  // the CED integral of the step function 0.2, 0.4, 0.707, 1.0 over [0, 1] is 1 - mean = 0.4232.
  const std::vector<double> e = {0.2, 0.4, std::sqrt(200.0) / 20.0, 1.0};
  const double exact = 1.0 - (0.2 + 0.4 + std::sqrt(200.0) / 20.0 + 1.0) / 4.0;
  EXPECT_NEAR(ced_auc(e, 1.0), exact, 1e-4);
  EXPECT_GT(std::abs(ced_auc(e, 1.0) - 0.375), 0.04);
}

TEST(Mmpose, KeypointAucAveragesKeypointsOverInstances) {
  // Two instances, one keypoint: distances 0.1 and 0.6 (normaliser 1), thresholds 0, .5: PCK 0, 0.5.
  const Landmarks g = points({{0, 0}});
  const double auc = keypoint_pck_auc({points({{0.1, 0}}), points({{0.6, 0}})}, {g, g}, {}, 1.0, 2);
  EXPECT_DOUBLE_EQ(auc, 0.25);
  expect_invalid([&] { keypoint_pck_auc({g}, {g}, {{false}}, 1.0, 4); }, "no visible keypoint");
  expect_invalid([&] { keypoint_pck_auc({g}, {g, g}, {}, 1.0, 4); }, "1 predictions for 2 ground truths");
  expect_invalid([&] { keypoint_pck_auc({g}, {g}, {}, 0.0, 4); }, "norm_factor");
  expect_invalid([&] { keypoint_pck_auc({g}, {g}, {}, 1.0, 0); }, "num_thresholds");
  expect_invalid([&] { keypoint_pck_auc({points({{kNaN, 0}})}, {g}, {}, 1.0, 4); }, "non-finite");
}

// ---- NME ---------------------------------------------------------------------------------------------

TEST(Nme, SixtyEightPointsShiftedByThreeFour) {
  const Landmarks gt = test::synthetic_face(100.0);
  const Landmarks pred = gt.rowwise() + Eigen::RowVector2d(3, 4);
  EXPECT_EQ(nme_normalizer(gt, NmeNormalization::inter_ocular), 100.0);
  EXPECT_EQ(nme(pred, gt), 0.05);
  const std::vector<double> errors = {nme(pred, gt)};
  EXPECT_EQ(failure_rate(errors, 0.05), 0.0);  // strictly above
  EXPECT_EQ(failure_rate(errors, 0.0499), 1.0);
  EXPECT_EQ(cumulative_error_distribution(errors, 0.05), 1.0);
}

TEST(Nme, TheThreeNormalisers) {
  const Landmarks gt = test::synthetic_face(100.0);
  EXPECT_DOUBLE_EQ(nme_normalizer(gt, NmeNormalization::inter_ocular), 100.0);
  // Eye centroids: (-35, 0) and (35, 0).
  EXPECT_DOUBLE_EQ(nme_normalizer(gt, NmeNormalization::inter_pupil), 70.0);
  Landmarks gt70 = test::synthetic_face70(100.0);
  gt70(68, 0) -= 5;  // pupils given: used instead of the centroids
  EXPECT_DOUBLE_EQ(nme_normalizer(gt70, NmeNormalization::inter_pupil), 75.0);
  const Eigen::RowVector2d lo = gt.colwise().minCoeff(), hi = gt.colwise().maxCoeff();
  EXPECT_DOUBLE_EQ(nme_normalizer(gt, NmeNormalization::bbox_diagonal), (hi - lo).norm());
  const Landmarks pred = gt.rowwise() + Eigen::RowVector2d(3, 4);
  EXPECT_DOUBLE_EQ(nme(pred, gt, NmeNormalization::inter_pupil), 5.0 / 70.0);
  EXPECT_DOUBLE_EQ(nme(pred, gt, NmeNormalization::bbox_diagonal), 5.0 / (hi - lo).norm());
  EXPECT_EQ(parse_nme_normalization("inter_pupil"), NmeNormalization::inter_pupil);
  EXPECT_EQ(to_string(NmeNormalization::bbox_diagonal), "bbox_diagonal");
  expect_invalid([] { parse_nme_normalization("iod"); }, "unknown normalisation 'iod'");
}

TEST(Nme, SeventyPointSetsCompareTheSixtyEight) {
  const Landmarks gt = test::synthetic_face70();
  Landmarks pred = gt;
  pred.row(68) += Eigen::RowVector2d(30, 0);  // a wrong pupil does not enter the NME
  EXPECT_EQ(nme(pred, gt), 0.0);
  EXPECT_EQ(nme(pred.topRows(68), gt), 0.0);  // 68 against 70 is fine
}

TEST(Nme, ScalingTheImageScalesNothingNormalised) {
  const Landmarks gt = test::synthetic_face(100.0);
  Landmarks pred = gt;
  pred.row(10) += Eigen::RowVector2d(7, -3);
  pred.row(37) += Eigen::RowVector2d(1, 2);
  pred.row(44) += Eigen::RowVector2d(0, 3);
  for (double s : {0.25, 3.0, 17.5}) {
    const Landmarks gs = gt * s, ps = pred * s;
    for (auto n : {NmeNormalization::inter_ocular, NmeNormalization::inter_pupil, NmeNormalization::bbox_diagonal}) {
      EXPECT_NEAR(nme(ps, gs, n), nme(pred, gt, n), 1e-12);
    }
    EXPECT_NEAR(eyelid_error(ps, gs), eyelid_error(pred, gt), 1e-12);
    EXPECT_NEAR(eye_opening_error(ps, EyeLabel::closed), eye_opening_error(pred, EyeLabel::closed), 1e-12);
    EXPECT_NEAR(eye_opening_error(ps, EyeLabel::wink_left), eye_opening_error(pred, EyeLabel::wink_left), 1e-12);
  }
}

TEST(Nme, BadInputIsAClearError) {
  const Landmarks gt = test::synthetic_face();
  expect_invalid([&] { nme(gt.topRows(67), gt); }, "the prediction has 67 points; expected 68 or 70");
  expect_invalid([&] { normalized_mean_error(gt.topRows(5), gt, 1.0); }, "the prediction has 5 points; the ground truth has 68");
  expect_invalid([&] { normalized_mean_error(gt, gt, 1.0, {true}); }, "the mask has 1 entries for 68 points");
  expect_invalid([&] { normalized_mean_error(gt, gt, 0.0); }, "normaliser must be finite and positive");
  expect_invalid([&] { normalized_mean_error(gt, gt, kNaN); }, "normaliser must be finite and positive");
  expect_invalid([&] { normalized_mean_error(gt, gt, 1.0, std::vector<bool>(68, false)); }, "the mask excludes every point");
  Landmarks nan_pred = gt;
  nan_pred(12, 1) = kNaN;
  expect_invalid([&] { nme(nan_pred, gt); }, "point 12 has a non-finite coordinate");
  Landmarks nan_gt = gt;
  nan_gt(3, 0) = kInf;
  expect_invalid([&] { nme(gt, nan_gt); }, "point 3 has a non-finite coordinate");
  Landmarks closed_corners = gt;
  closed_corners.row(45) = closed_corners.row(36);
  expect_invalid([&] { nme(gt, closed_corners); }, "inter-ocular distance (points 36 and 45 coincide)");
  expect_invalid([&] { nme_normalizer(Landmarks::Zero(68, 2), NmeNormalization::bbox_diagonal); }, "normaliser is 0");
  // A masked-out NaN is not looked at (mmpose's third point).
  Landmarks p = gt;
  p(0, 0) = kNaN;
  std::vector<bool> mask(68, true);
  mask[0] = false;
  EXPECT_EQ(normalized_mean_error(p, gt, 1.0, mask), 0.0);
}

// ---- eyelids and eye opening -------------------------------------------------------------------------

TEST(Eyelids, PointsSlidAlongTheLidsScoreZero) {
  const Landmarks gt = test::synthetic_face();
  Landmarks pred = gt;
  // Slide every lid point along its own lid: 37 to a third of the way to 36, 38 to the middle of 37-38,
  // 40 two thirds of the way to 39, 44 to 45's side, 46 and 47 along the lower lid, corners along the lids.
  pred.row(37) = gt.row(37) + (gt.row(36) - gt.row(37)) / 3.0;
  pred.row(38) = 0.5 * (gt.row(37) + gt.row(38));
  pred.row(40) = gt.row(40) + 2.0 / 3.0 * (gt.row(39) - gt.row(40));
  pred.row(44) = gt.row(44) + 0.25 * (gt.row(45) - gt.row(44));
  pred.row(46) = 0.5 * (gt.row(46) + gt.row(47));
  pred.row(47) = gt.row(47) + 0.5 * (gt.row(42) - gt.row(47));
  EXPECT_NEAR(eyelid_error(pred, gt), 0.0, 1e-12);
  EXPECT_GT(nme(pred, gt), 0.004);  // the NME sees the sliding (30 px over 68 points), the eyelid error does not
}

TEST(Eyelids, DistanceToThePolylineOverTheBoxDiagonal) {
  const Landmarks gt = test::synthetic_face();
  Landmarks pred = gt;
  pred.row(37) += Eigen::RowVector2d(0, -2);  // 2 px above the flat 37-38 segment of the upper lid
  const double diagonal = ibug_box_diagonal(gt);
  EXPECT_NEAR(eyelid_error(pred, gt), 2.0 / 16.0 / diagonal, 1e-12);
  // Point-to-polyline distances by hand.
  const std::vector<Eigen::Vector2d> line = {{0, 0}, {10, 0}, {10, 10}};
  EXPECT_DOUBLE_EQ(point_to_polyline_distance({5, 3}, line), 3.0);
  EXPECT_DOUBLE_EQ(point_to_polyline_distance({13, 5}, line), 3.0);
  EXPECT_DOUBLE_EQ(point_to_polyline_distance({-3, -4}, line), 5.0);
  EXPECT_DOUBLE_EQ(point_to_polyline_distance({3, 4}, {{0, 0}, {0, 0}}), 5.0);  // a zero-length segment
  expect_invalid([] { point_to_polyline_distance({0, 0}, {}); }, "at least one point");
  EXPECT_EQ(eyelid_polylines()[1], (std::array<Index, 4>{39, 40, 41, 36}));
}

TEST(EyeOpening, ClosedEyeHasApertureZero) {
  Landmarks f = test::synthetic_face();
  EXPECT_DOUBLE_EQ(eye_aperture(f, Eye::right), 12.0);
  EXPECT_DOUBLE_EQ(eye_aperture(f, Eye::left), 12.0);
  for (Index i : {37, 38, 40, 41}) f(i, 1) = f(36, 1);  // right eye closed: lids on the corner line
  EXPECT_EQ(eye_aperture(f, Eye::right), 0.0);
  EXPECT_EQ(eye_opening_error(f, EyeLabel::wink_right), 0.0);
  const double diagonal = ibug_box_diagonal(f);
  EXPECT_DOUBLE_EQ(eye_opening_error(f, EyeLabel::wink_left), 12.0 / diagonal);  // that eye is open
  EXPECT_DOUBLE_EQ(eye_opening_error(f, EyeLabel::closed), 6.0 / diagonal);    // mean of 0 and 12
  for (Index i : {43, 44, 46, 47}) f(i, 1) = f(45, 1);
  EXPECT_EQ(eye_opening_error(f, EyeLabel::closed), 0.0);
  expect_invalid([&] { eye_opening_error(f, EyeLabel::open); }, "labelled open has no eye-opening error");
  expect_invalid([] { eye_opening_error(Landmarks::Constant(68, 2, 5.0), EyeLabel::closed); }, "box diagonal is 0");
  expect_invalid([] { eye_aperture(Landmarks::Zero(10, 2), Eye::left); }, "has 10 points");
}

// ---- FR, CED, AUC ------------------------------------------------------------------------------------

TEST(FailureRate, StrictlyAboveTheThreshold) {
  const std::vector<double> e = {0.01, 0.05, 0.08, 0.1, kInf};
  EXPECT_DOUBLE_EQ(failure_rate(e, 0.1), 0.2);   // only the infinite one
  EXPECT_DOUBLE_EQ(failure_rate(e, 0.08), 0.4);
  EXPECT_DOUBLE_EQ(failure_rate(e, 0.05), 0.6);
  EXPECT_DOUBLE_EQ(cumulative_error_distribution(e, 0.08), 0.6);
  EXPECT_DOUBLE_EQ(cumulative_error_distribution(e, 0.0), 0.0);
  expect_invalid([] { failure_rate(std::vector<double>{}, 0.1); }, "no errors");
  expect_invalid([] { failure_rate(std::vector<double>{0.1, kNaN}, 0.1); }, "error 1 is nan");
  expect_invalid([] { failure_rate(std::vector<double>{-0.1}, 0.1); }, "non-negative");
  expect_invalid([] { failure_rate(std::vector<double>{0.1}, 0.0); }, "threshold must be finite and positive");
}

TEST(CedAuc, SimpsonOnACoarseGridByHand) {
  // Errors 0.1 and 0.6, threshold 1, step 0.25: CED at 0, .25, .5, .75, 1 is 0, .5, .5, 1, 1.
  // Simpson: h/3 (0 + 4(.5) + .5) + h/3 (.5 + 4(1) + 1) = (.25/3) * 8 = 2/3.
  const std::vector<double> e = {0.1, 0.6};
  EXPECT_NEAR(ced_auc(e, 1.0, 0.25), 2.0 / 3.0, 1e-15);
  // Three intervals (threshold 0.75): Simpson's 3/8 rule, 3h/8 (0 + 3(.5) + 3(.5) + 1) = 0.375; / 0.75.
  EXPECT_NEAR(ced_auc(e, 0.75, 0.25), 0.5, 1e-15);
  // Five intervals: Simpson on the first two, 3/8 on the last three.
  // CED at 0, .2, .4, .6, .8, 1 = 0, .5, .5, 1, 1, 1 (0.6 <= 0.6).
  const double five = 0.2 / 3 * (0 + 4 * 0.5 + 0.5) + 3 * 0.2 / 8 * (0.5 + 3 * 1 + 3 * 1 + 1);
  EXPECT_NEAR(ced_auc(e, 1.0, 0.2), five, 1e-12);
}

TEST(CedAuc, KnownStepCedWithTheDefaultStep) {
  // CED of {0.01, 0.03} up to 0.05: 0 on [0, .01), 1/2 on [.01, .03), 1 on [.03, .05];
  // area 0.5 * 0.02 + 1 * 0.02 = 0.03; over 0.05: 0.6. Simpson's error at each jump is O(step).
  const std::vector<double> e = {0.01, 0.03};
  EXPECT_NEAR(ced_auc(e, 0.05), 0.6, 2 * 1e-4 / 0.05);
  // Off-grid jumps (errors between grid points) converge the same way.
  const std::vector<double> off = {0.01005, 0.03005};
  EXPECT_NEAR(ced_auc(off, 0.05), (0.5 * 0.02 + 0.01995) / 0.05, 2 * 1e-4 / 0.05);
  // Perfect predictions: AUC 1; every image failed: AUC 0.
  EXPECT_NEAR(ced_auc(std::vector<double>{0.0, 0.0}, 0.1), 1.0, 1e-12);
  EXPECT_EQ(ced_auc(std::vector<double>{0.2, kInf}, 0.1), 0.0);
  // The shifted face: NME 0.05 with threshold 0.1 covers half the range.
  EXPECT_NEAR(ced_auc(std::vector<double>{0.05}, 0.1), 0.5, 1e-3);
}

TEST(CedAuc, RejectsBadSteps) {
  const std::vector<double> e = {0.01};
  expect_invalid([&] { ced_auc(e, 0.1, 0.0); }, "step must be finite, positive");
  expect_invalid([&] { ced_auc(e, 0.1, 0.06); }, "at most half the threshold");
  expect_invalid([&] { ced_auc(e, 0.1, kNaN); }, "step");
  expect_invalid([&] { ced_auc(std::vector<double>{kNaN}, 0.1); }, "error 0 is nan");
}

}  // namespace
}  // namespace furrow
