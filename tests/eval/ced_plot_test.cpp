// The CED picture: where curves land, colours, legend, and bad input.
#include <furrow/core/error.h>
#include <furrow/eval/ced_plot.h>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace furrow {
namespace {

std::array<std::uint8_t, 3> rgb(const Image8& img, Index x, Index y) {
  return {img.at(y, x, 0), img.at(y, x, 1), img.at(y, x, 2)};
}

struct Geometry {
  CedPlotOptions o;
  Index pw() const { return o.width - o.margin_left - o.margin_right; }
  Index ph() const { return o.height - o.margin_top - o.margin_bottom; }
  Index col(double e) const { return o.margin_left + static_cast<Index>(std::lround(e / o.max_error * (pw() - 1))); }
  Index row(double s) const { return o.height - o.margin_bottom - 1 - static_cast<Index>(std::lround(s * (ph() - 1))); }
};

TEST(CedPlot, CurvesFollowTheCumulativeDistribution) {
  Geometry g;
  // Curve 0: errors 0.02 and 0.06 -> share 0 before 0.02, 1/2 until 0.06, then 1.
  const Image8 img = plot_ced({{"a", {0.02, 0.06}}}, g.o);
  ASSERT_EQ(img.width, 640);
  ASSERT_EQ(img.height, 480);
  ASSERT_EQ(img.channels, 3);
  const auto c0 = ced_curve_color(0);
  EXPECT_EQ(rgb(img, g.col(0.04), g.row(0.5)), c0);   // the middle step
  EXPECT_EQ(rgb(img, g.col(0.09), g.row(1.0)), c0);   // the top, after the last error
  EXPECT_EQ(rgb(img, g.col(0.01), g.row(0.0)), c0);   // the bottom, before the first
  EXPECT_EQ(rgb(img, g.col(0.03), g.row(0.3)), (std::array<std::uint8_t, 3>{255, 255, 255}));  // empty plot area
  EXPECT_EQ(rgb(img, 2, 2), (std::array<std::uint8_t, 3>{255, 255, 255}));                     // margin
  // The axes are black where no curve crosses them.
  EXPECT_EQ(rgb(img, g.col(0.0), g.row(0.7)), (std::array<std::uint8_t, 3>{0, 0, 0}));
}

TEST(CedPlot, SeveralCurvesGetDistinctColoursAndALegend) {
  Geometry g;
  const Image8 img = plot_ced({{"all", {0.0, 0.0}}, {"hard", {0.5}}}, g.o);
  EXPECT_NE(ced_curve_color(0), ced_curve_color(1));
  EXPECT_EQ(rgb(img, g.col(0.05), g.row(1.0)), ced_curve_color(0));  // all errors 0: share 1 everywhere
  EXPECT_EQ(rgb(img, g.col(0.02), g.row(0.0)), ced_curve_color(1));  // beyond the axis: share 0
  // The legend's swatches sit in the bottom-right corner: some pixels of colour 1 appear there.
  Index found = 0;
  for (Index y = g.row(0.4); y < g.row(0.0) - 2; ++y) {
    for (Index x = g.col(0.06); x < g.col(0.1); ++x) found += rgb(img, x, y) == ced_curve_color(1) ? 1 : 0;
  }
  EXPECT_GT(found, 20);
}

TEST(CedPlot, InfiniteErrorsNeverReachTheCurve) {
  Geometry g;
  const Image8 img = plot_ced({{"", {0.01, std::numeric_limits<double>::infinity()}}}, g.o);
  EXPECT_EQ(rgb(img, g.col(0.08), g.row(0.5)), ced_curve_color(0));
  EXPECT_NE(rgb(img, g.col(0.08), g.row(1.0)), ced_curve_color(0));
}

TEST(CedPlot, BadInputIsAClearError) {
  EXPECT_THROW(plot_ced({}), InvalidInput);
  EXPECT_THROW(plot_ced({{"a", {std::numeric_limits<double>::quiet_NaN()}}}), InvalidInput);
  EXPECT_THROW(plot_ced({{"a", {-0.1}}}), InvalidInput);
  CedPlotOptions small;
  small.width = 90;
  EXPECT_THROW(plot_ced({{"a", {0.1}}}, small), InvalidInput);
  CedPlotOptions zero;
  zero.max_error = 0;
  EXPECT_THROW(plot_ced({{"a", {0.1}}}, zero), InvalidInput);
}

}  // namespace
}  // namespace furrow
