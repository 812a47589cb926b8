// Scan landmarks: the file formats, the menpo reordering, the frontal render and ray-cast lifting,
// and dlib on a real scan (Lee Perry-Smith, which ships no landmarks).
#include <furrow/fit/scan_landmarks.h>
#include <furrow/geometry/primitives.h>
#include <furrow/geometry/weld.h>
#include <furrow/io/image_io.h>
#include <furrow/io/obj.h>

#include "support/expect.h"
#include "support/test_data.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>

namespace furrow {
namespace {

TEST(FitParseScanLandmarks, ListsAndObjects) {
  const MatrixX3dR a = parse_scan_landmarks("[[1, 2, 3], [4, 5, 6.5]]");
  ASSERT_EQ(a.rows(), 2);
  EXPECT_EQ(a(1, 2), 6.5);
  EXPECT_EQ(parse_scan_landmarks(R"({"points": [[0,0,0],[1,1,1],[2,2,2]]})").rows(), 3);
  EXPECT_EQ(parse_scan_landmarks(R"({"landmarks": {"points": [[0,0,0]]}})").rows(), 1);
}

TEST(FitParseScanLandmarks, MenpoPartLayoutIsReorderedIntoIbugOrder) {
  // Point k of the file holds the value k; the labels are the James file's per-part layout.
  std::ostringstream s;
  s << R"({"version": 3, "groups": {"LJSON": {"landmarks": {"points": [)";
  for (int k = 0; k < 68; ++k) s << (k ? "," : "") << "[" << k << ",0,0]";
  s << R"(]}, "labels": [)"
    << R"({"label": "chin", "mask": [0,1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16]},)"
    << R"({"label": "leye", "mask": [17,18,19,20,21,22]}, {"label": "reye", "mask": [23,24,25,26,27,28]},)"
    << R"({"label": "leyebrow", "mask": [29,30,31,32,33]}, {"label": "nose", "mask": [34,35,36,37,38,39,40,41,42]},)"
    << R"({"label": "reyebrow", "mask": [43,44,45,46,47]},)"
    << R"({"label": "mouth", "mask": [48,49,50,51,52,53,54,55,56,57,58,59,60,61,62,63,64,65,66,67]}]}}})";
  const MatrixX3dR p = parse_scan_landmarks(s.str());
  ASSERT_EQ(p.rows(), 68);
  EXPECT_EQ(p(0, 0), 0);    // jaw unchanged
  EXPECT_EQ(p(17, 0), 29);  // iBUG 17..21: the brow menpo calls leyebrow
  EXPECT_EQ(p(22, 0), 43);  // iBUG 22..26: reyebrow
  EXPECT_EQ(p(27, 0), 34);  // iBUG 27..35: nose
  EXPECT_EQ(p(36, 0), 17);  // iBUG 36..41: leye
  EXPECT_EQ(p(42, 0), 23);  // iBUG 42..47: reye
  EXPECT_EQ(p(67, 0), 67);  // mouth unchanged
}

TEST(FitParseScanLandmarks, BadInputThrows) {
  test::expect_invalid([] { parse_scan_landmarks("{nope"); }, "not valid JSON");
  test::expect_invalid([] { parse_scan_landmarks("[[1, 2]]"); }, "point 0 is not [x, y, z]");
  test::expect_invalid([] { parse_scan_landmarks("[[1, 2, \"a\"]]"); }, "not a number");
  test::expect_invalid([] { parse_scan_landmarks("{\"x\": 1}"); }, "found no point list");
}

TEST(FitRenderScan, LiftedPixelsLieOnTheSurface) {
  const Mesh sphere = make_uv_sphere(48, 24);
  const SurfaceQuery q(sphere);
  ScanRenderOptions o;
  o.size = 64;
  const ScanRender r = render_scan(sphere, q, {}, o);
  EXPECT_EQ(r.image.width, 64);
  // The centre pixel is lit (the sphere), a corner is background.
  EXPECT_GT(r.image.at(32, 32, 0), 100);
  EXPECT_EQ(r.image.at(0, 0, 0), 0);
  const SurfacePoint s = r.lift(q, 40, 25);
  ASSERT_TRUE(s.found);
  EXPECT_NEAR(s.point.norm(), 1.0f, 5e-3f);
  EXPECT_GT(s.point.z(), 0);
  EXPECT_FALSE(r.lift(q, 0, 0).found);
}

TEST(FitDetectScanLandmarks, LeePerrySmithFrontalRender) {
  const Mesh scan = weld_by_position(read_obj(test::data_path("lee-perry-smith/derived/LeePerrySmith.obj"))).mesh;
  ImageF albedo = read_image(test::data_path("lee-perry-smith/Map-COL.jpg"), ColorSpace::srgb);
  // Its texture is stored upside down relative to its UVs (made for three.js's flipY): flip it.
  const std::size_t row = static_cast<std::size_t>(albedo.width) * albedo.channels;
  for (Index y = 0; y < albedo.height / 2; ++y) {
    std::swap_ranges(albedo.pixels.begin() + static_cast<std::ptrdiff_t>(y * row),
                     albedo.pixels.begin() + static_cast<std::ptrdiff_t>((y + 1) * row),
                     albedo.pixels.begin() + static_cast<std::ptrdiff_t>((albedo.height - 1 - y) * row));
  }
  const SurfaceQuery q(scan);
  const ScanLandmarks lm = detect_scan_landmarks(scan, q, albedo);
  ASSERT_EQ(lm.points.rows(), 68);
  // Every landmark lies on the scan, the subject's right eye (36) is on -X of the left one (45),
  // the nose tip (30) is in front of the eye corners and the chin (8) below the nose.
  for (Eigen::Index l = 0; l < 68; ++l) {
    EXPECT_LT(q.closest_point(lm.points.row(l).cast<float>().transpose()).distance, 1e-3f) << l;
  }
  EXPECT_LT(lm.points(36, 0), lm.points(45, 0));
  EXPECT_GT(lm.points(30, 2), lm.points(36, 2));
  EXPECT_LT(lm.points(8, 1), lm.points(30, 1));
  const double eyes = (lm.points.row(36) - lm.points.row(45)).norm();
  const double width = scan.positions.col(0).maxCoeff() - scan.positions.col(0).minCoeff();
  EXPECT_GT(eyes, 0.1 * width);  // the scan is a bust, wider than the face
  EXPECT_LT(eyes, 0.8 * width);
}

}  // namespace
}  // namespace furrow
