#include <furrow/core/error.h>
#include <furrow/geometry/primitives.h>
#include <furrow/render/preview.h>

#include <gtest/gtest.h>

namespace furrow {
namespace {

TEST(Preview, DrawsTheMeshInItsColoursOverTheBackground) {
  const Mesh s = make_uv_sphere(32, 16);
  ColorsF c = ColorsF::Zero(s.vertex_count(), 3);
  for (Index v = 0; v < s.vertex_count(); ++v) c(v, s.positions(v, 0) > 0 ? 0 : 1) = 1.0f;  // red +x, green -x
  PreviewOptions o;
  o.width = o.height = 128;
  const Image8 img = render_preview(s, s.positions, c, o);
  ASSERT_EQ(img.width, 128);
  ASSERT_EQ(img.channels, 3);
  // Front view: +X is to the right.
  const int y = 64;
  EXPECT_GT(img.at(y, 90, 0), img.at(y, 90, 1) + 60);
  EXPECT_GT(img.at(y, 38, 1), img.at(y, 38, 0) + 60);
  EXPECT_EQ(img.at(2, 2, 0), img.at(2, 2, 1)) << "corner is background";
  EXPECT_GT(img.at(2, 2, 0), 200);
}

TEST(Preview, BlackRegionsStillShowTheirShape) {
  const Mesh s = make_uv_sphere(32, 16);
  PreviewOptions o;
  o.width = o.height = 64;
  const Image8 img = render_preview(s, s.positions, ColorsF::Zero(s.vertex_count(), 3), o);
  EXPECT_LT(img.at(32, 32, 0), 120) << "the sphere is dark";
  EXPECT_GT(img.at(32, 32, 0), 0) << "but not flat black: the highlight shows its shape";
}

TEST(Preview, ViewsAndChecks) {
  EXPECT_EQ(parse_preview_view("side"), PreviewView::left);
  EXPECT_EQ(parse_preview_view("three-quarter"), PreviewView::three_quarter);
  EXPECT_THROW(parse_preview_view("up"), InvalidInput);
  const Mesh s = make_uv_sphere(8, 4);
  EXPECT_THROW(render_preview(s, s.positions, ColorsF::Zero(3, 3)), InvalidInput);
  EXPECT_THROW(tension_colors(VectorXf::Zero(2), VectorXf::Zero(3)), InvalidInput);
}

}  // namespace
}  // namespace furrow
