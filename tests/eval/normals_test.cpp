// Surface-normal angular error: exact angles, masks, exclusions, statistics, decoding and file reading.
#include <furrow/core/error.h>
#include <furrow/eval/normals.h>
#include <furrow/io/image_io.h>

#include "support/test_data.h"

#include "support/expect.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace furrow {
namespace {

constexpr double kPi = 3.14159265358979323846;

using test::expect_invalid;

ImageF constant(Index h, Index w, float x, float y, float z) {
  ImageF img(h, w, 3, ColorSpace::data);
  for (Index r = 0; r < h; ++r) {
    for (Index c = 0; c < w; ++c) {
      img.at(r, c, 0) = x;
      img.at(r, c, 1) = y;
      img.at(r, c, 2) = z;
    }
  }
  return img;
}

// A normal tilted by `deg` degrees from +Z towards +X.
ImageF tilted(Index h, Index w, double deg) {
  const double a = deg * kPi / 180.0;
  return constant(h, w, static_cast<float>(std::sin(a)), 0.0f, static_cast<float>(std::cos(a)));
}

TEST(Normals, IdenticalMapsHaveZeroError) {
  const ImageF n = tilted(4, 5, 17.0);
  const NormalErrors e = normal_errors(n, n);
  ASSERT_EQ(e.scored(), 20);
  const NormalErrorStats s = summarize_normal_errors(e);
  EXPECT_NEAR(s.mean_deg, 0.0, 1e-5);
  EXPECT_NEAR(s.mean_cosine, 1.0, 1e-6);
  EXPECT_EQ(s.under_11_25, 1.0);
}

TEST(Normals, KnownAnglesAndThresholdShares) {
  // Four columns tilted by 5, 15, 25 and 40 degrees against a flat ground truth.
  ImageF pred(1, 4, 3, ColorSpace::data);
  const double angles[] = {5, 15, 25, 40};
  for (Index c = 0; c < 4; ++c) {
    const double a = angles[c] * kPi / 180.0;
    pred.at(0, c, 0) = static_cast<float>(std::sin(a));
    pred.at(0, c, 2) = static_cast<float>(std::cos(a));
  }
  const NormalErrors e = normal_errors(pred, constant(1, 4, 0, 0, 1));
  ASSERT_EQ(e.scored(), 4);
  for (Index c = 0; c < 4; ++c) EXPECT_NEAR(e.angles_deg[c], angles[c], 1e-4);
  const NormalErrorStats s = summarize_normal_errors(e);
  EXPECT_NEAR(s.mean_deg, 21.25, 1e-4);
  EXPECT_NEAR(s.median_deg, 20.0, 1e-4);  // mean of the middle two
  EXPECT_DOUBLE_EQ(s.under_11_25, 0.25);
  EXPECT_DOUBLE_EQ(s.under_22_5, 0.5);
  EXPECT_DOUBLE_EQ(s.under_30, 0.75);
  double cos_mean = 0;
  for (double a : angles) cos_mean += std::cos(a * kPi / 180.0) / 4.0;
  EXPECT_NEAR(s.mean_cosine, cos_mean, 1e-6);
}

TEST(Normals, ScaleOfThePredictionDoesNotMatterAndOppositeIs180) {
  const NormalErrors e = normal_errors(constant(1, 1, 0, 0, 5), constant(1, 1, 0, 0, 1));
  EXPECT_NEAR(e.angles_deg[0], 0.0, 1e-6);
  const NormalErrors o = normal_errors(constant(1, 1, 0, 0, -1), constant(1, 1, 0, 0, 1));
  EXPECT_NEAR(o.angles_deg[0], 180.0, 1e-4);
  EXPECT_NEAR(o.cosines[0], -1.0, 1e-6);
  // A 90-degree error: cosine 0.
  const NormalErrors r = normal_errors(constant(1, 1, 1, 0, 0), constant(1, 1, 0, 0, 1));
  EXPECT_NEAR(r.angles_deg[0], 90.0, 1e-4);
}

TEST(Normals, MaskAndInvalidPixelsAreExcludedAndCounted) {
  ImageF gt = constant(2, 3, 0, 0, 1);
  ImageF pred = tilted(2, 3, 10.0);
  gt.at(0, 1, 0) = gt.at(0, 1, 1) = gt.at(0, 1, 2) = 0.0f;                       // EXR background
  gt.at(0, 2, 0) = gt.at(0, 2, 1) = gt.at(0, 2, 2) = -1.0f;                      // black PNG background
  pred.at(1, 0, 0) = pred.at(1, 0, 1) = pred.at(1, 0, 2) = 0.0f;                 // zero prediction
  pred.at(1, 1, 2) = std::numeric_limits<float>::quiet_NaN();                    // NaN prediction
  Image8 mask(2, 3, 1, ColorSpace::data, 255);
  mask.at(1, 2, 0) = 0;
  const NormalErrors e = normal_errors(pred, gt, mask);
  EXPECT_EQ(e.outside_mask, 1);
  EXPECT_EQ(e.invalid_ground_truth, 2);
  EXPECT_EQ(e.invalid_prediction, 2);
  ASSERT_EQ(e.scored(), 1);  // only pixel (0, 0)
  EXPECT_NEAR(e.angles_deg[0], 10.0, 1e-4);
  NormalErrors pooled;
  pooled.append(e);
  pooled.append(e);
  EXPECT_EQ(pooled.scored(), 2);
  EXPECT_EQ(pooled.invalid_prediction, 4);
  expect_invalid([&] { summarize_normal_errors(NormalErrors{}); }, "no pixel was scored");
}

TEST(Normals, BadInputIsAClearError) {
  const ImageF n = constant(2, 2, 0, 0, 1);
  expect_invalid([&] { normal_errors(constant(2, 3, 0, 0, 1), n); }, "the predicted normal map is 2 x 3 pixels; the ground truth is 2 x 2");
  ImageF two(2, 2, 2, ColorSpace::data);
  expect_invalid([&] { normal_errors(two, n); }, "has 2 channels; a normal map needs 3");
  expect_invalid([&] { normal_errors(n, ImageF{}); }, "the ground-truth normal map is empty");
  expect_invalid([&] { normal_errors(n, n, Image8(3, 2, 1, ColorSpace::data)); }, "the mask is 3 x 2 pixels");
  NormalErrorOptions bad;
  bad.unit_tolerance = 0;
  expect_invalid([&] { normal_errors(n, n, bad); }, "unit_tolerance");
}

TEST(Normals, DecodesUnsignedMapsAndReadsPngFiles) {
  // An 8-bit PNG of (n + 1) / 2 reads back (through read_image_float) within quantisation.
  test::TempDir tmp;
  Image8 png(2, 2, 3, ColorSpace::srgb);
  for (Index r = 0; r < 2; ++r) {
    for (Index c = 0; c < 2; ++c) {
      png.at(r, c, 0) = 128;
      png.at(r, c, 1) = 128;
      png.at(r, c, 2) = 255;
    }
  }
  png.at(1, 1, 0) = 0;  // another value, to see the scaling
  write_image(tmp / "n.png", png);
  const ImageFileF file = read_image_float(tmp / "n.png");
  EXPECT_FALSE(file.floating_point);
  ASSERT_EQ(file.image.channels, 3);
  EXPECT_FLOAT_EQ(file.image.at(0, 0, 2), 1.0f);
  EXPECT_FLOAT_EQ(file.image.at(0, 0, 0), 128.0f / 255.0f);
  EXPECT_FLOAT_EQ(file.image.at(1, 1, 0), 0.0f);
  const ImageF decoded = decode_normal_map(file.image, NormalEncoding::unsigned_unit);
  EXPECT_NEAR(decoded.at(0, 0, 0), 1.0f / 255.0f, 1e-6);
  EXPECT_FLOAT_EQ(decoded.at(0, 0, 2), 1.0f);
  EXPECT_FLOAT_EQ(decoded.at(1, 1, 0), -1.0f);
  EXPECT_EQ(decode_normal_map(file.image, NormalEncoding::signed_unit).pixels, file.image.pixels);
  const NormalErrors e = normal_errors(decoded, constant(2, 2, 0, 0, 1));
  EXPECT_LT(e.angles_deg[0], 0.4);  // 8-bit quantisation of the zero components
  EXPECT_THROW(read_image_float(tmp / "missing.png"), IoError);
}

}  // namespace
}  // namespace furrow
