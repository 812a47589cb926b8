#include <furrow/render/camera.h>

#include "support/expect.h"

#include <gtest/gtest.h>

namespace furrow {
namespace {

TEST(Camera, LookAtPutsTheTargetAtTheCentreAndWorldXToTheRight) {
  const Camera c = look_at_camera({0, 0, 50}, {0, 0, 0}, {0, 1, 0}, 640, 480, 30);
  const Eigen::Vector3d t = c.project({0, 0, 0});
  EXPECT_NEAR(t.x(), 320, 1e-9);
  EXPECT_NEAR(t.y(), 240, 1e-9);
  EXPECT_NEAR(t.z(), 50, 1e-9);
  // Seen from the front (+Z), the subject's left (+X) is on the image's right; +Y (up) is up (smaller v).
  EXPECT_GT(c.project({1, 0, 0}).x(), 320);
  EXPECT_LT(c.project({0, 1, 0}).y(), 240);
  EXPECT_NEAR((c.center() - Eigen::Vector3d(0, 0, 50)).norm(), 0, 1e-12);
  // horizontal field of view: a point at the edge of the 30 degree cone lands on the image border
  const double half = 50 * std::tan(15.0 * M_PI / 180.0);
  EXPECT_NEAR(c.project({half, 0, 0}).x(), 640, 1e-6);
  EXPECT_NEAR(c.fx, c.fy, 0);
}

TEST(Camera, RaysAndProjectionsInvertEachOther) {
  const Camera c = look_at_camera({20, 10, 40}, {0, 1, 2}, {0, 1, 0}, 300, 200, 40);
  for (double u : {0.0, 17.5, 150.0, 299.9})
    for (double v : {0.0, 99.5, 199.0}) {
      const Eigen::Vector3d d = c.ray_direction(u, v);
      EXPECT_NEAR(d.norm(), 1, 1e-12);
      const Eigen::Vector3d p = c.center() + 37.0 * d;
      const Eigen::Vector3d back = c.project(p);
      EXPECT_NEAR(back.x(), u, 1e-9);
      EXPECT_NEAR(back.y(), v, 1e-9);
    }
  const Eigen::Matrix4d m = c.world_to_camera();
  EXPECT_NEAR((m.topLeftCorner<3, 3>() - c.rotation).norm(), 0, 0);
  EXPECT_EQ(c.intrinsics()(0, 2), c.cx);
}

TEST(Camera, RejectsBadCameras) {
  test::expect_invalid([] { look_at_camera({0, 0, 1}, {0, 0, 1}, {0, 1, 0}, 64, 64, 30); }, "same point");
  test::expect_invalid([] { look_at_camera({0, 5, 0}, {0, 0, 0}, {0, 1, 0}, 64, 64, 30); }, "parallel");
  test::expect_invalid([] { look_at_camera({0, 0, 5}, {0, 0, 0}, {0, 1, 0}, 0, 64, 30); }, "size");
  test::expect_invalid([] { look_at_camera({0, 0, 5}, {0, 0, 0}, {0, 1, 0}, 64, 64, 180); }, "field of view");
  Camera c = look_at_camera({0, 0, 5}, {0, 0, 0}, {0, 1, 0}, 64, 64, 30);
  c.rotation(0, 0) = 2;
  test::expect_invalid([&] { validate(c); }, "rotation");
  c = look_at_camera({0, 0, 5}, {0, 0, 0}, {0, 1, 0}, 64, 64, 30);
  c.fx = -1;
  test::expect_invalid([&] { validate(c); }, "focal");
}

}  // namespace
}  // namespace furrow
