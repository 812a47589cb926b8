// `furrow viz tension` draws the deformed mesh coloured by tension: red where compressed, green
// where stretched (checked against where the tension itself compresses and stretches the mesh), and
// the demo runs on the built-in example when there is no data.
#include "support/test_data.h"

#include <furrow/geometry/tension.h>
#include <furrow/io/image_io.h>
#include <furrow/io/obj.h>

#include <gtest/gtest.h>

#include <algorithm>

namespace furrow {
namespace {

struct Counts {
  int red = 0, green = 0, background = 0, other = 0;
};

Counts classify(const Image8& img) {
  Counts c;
  for (Index y = 0; y < img.height; ++y) {
    for (Index x = 0; x < img.width; ++x) {
      const int r = img.at(y, x, 0), g = img.at(y, x, 1), b = img.at(y, x, 2);
      if (r == g && g == b && r > 230) ++c.background;
      else if (r > 40 && 2 * r > 3 * g && 2 * r > 3 * b) ++c.red;
      else if (g > 40 && 2 * g > 3 * r && 2 * g > 3 * b) ++c.green;
      else ++c.other;
    }
  }
  return c;
}

TEST(CliViz, BentCylinderShowsCompressionAndStretch) {
  const auto root = test::reference_path("mesh-tension/meshes");
  test::TempDir tmp;
  const auto png = tmp / "bend.png";
  const auto r = test::run_furrow({"viz", "tension", (root / "cyl_bend_rest.obj").string(),
                                   (root / "cyl_bend_deformed.obj").string(), "-o", png.string(), "--view", "side",
                                   "--size", "256"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image8 img = read_image8(png);
  ASSERT_EQ(img.width, 256);
  ASSERT_EQ(img.height, 256);
  const Counts c = classify(img);
  // A bend compresses the inside and stretches the outside: both colours cover a real share.
  EXPECT_GT(c.red, 256 * 256 / 50) << "red " << c.red;
  EXPECT_GT(c.green, 256 * 256 / 50) << "green " << c.green;
  EXPECT_GT(c.background, 256 * 256 / 10);

  // And each where the tension is. The side view looks along -x with +y up. Where the add-on-exact
  // tension compresses the bent cylinder (the inside of the bend) and where it stretches it, by height:
  const Mesh rest = read_obj(root / "cyl_bend_rest.obj"), deformed = read_obj(root / "cyl_bend_deformed.obj");
  const TensionResult t = TensionEvaluator(rest).evaluate(deformed.positions);
  double y_compressed = 0, y_stretched = 0, w_compressed = 0, w_stretched = 0;
  for (Index v = 0; v < deformed.vertex_count(); ++v) {
    y_compressed += t.w_compress[v] * deformed.positions(v, 1);
    w_compressed += t.w_compress[v];
    y_stretched += t.w_stretch[v] * deformed.positions(v, 1);
    w_stretched += t.w_stretch[v];
  }
  ASSERT_GT(w_compressed, 1.0);
  ASSERT_GT(w_stretched, 1.0);
  const bool compressed_above = y_compressed / w_compressed > y_stretched / w_stretched;
  // In every image column across the bend's middle three fifths, the compressed side's edge is red and
  // the stretched side's green; and the red pixels lie on the compressed side of the green ones.
  double red_row = 0, green_row = 0;
  int red = 0, green = 0, columns = 0, ordered = 0;
  const auto is_red = [&](Index y, Index x) { const int r8 = img.at(y, x, 0), g8 = img.at(y, x, 1), b8 = img.at(y, x, 2);
                                              return r8 > 40 && 2 * r8 > 3 * g8 && 2 * r8 > 3 * b8; };
  const auto is_green = [&](Index y, Index x) { const int r8 = img.at(y, x, 0), g8 = img.at(y, x, 1), b8 = img.at(y, x, 2);
                                                return g8 > 40 && 2 * g8 > 3 * r8 && 2 * g8 > 3 * b8; };
  Index x_first = img.width, x_last = -1;  // the coloured pixels' horizontal extent
  for (Index y = 0; y < img.height; ++y)
    for (Index x = 0; x < img.width; ++x)
      if (is_red(y, x) || is_green(y, x)) x_first = std::min(x_first, x), x_last = std::max(x_last, x);
  for (Index x = 0; x < img.width; ++x) {
    Index first = -1, last = -1;
    for (Index y = 0; y < img.height; ++y) {
      if (is_red(y, x)) red_row += static_cast<double>(y), ++red;
      if (is_green(y, x)) green_row += static_cast<double>(y), ++green;
      if (is_red(y, x) || is_green(y, x)) {
        if (first < 0) first = y;
        last = y;
      }
    }
    if (first < 0 || last - first < 20) continue;
    if (x < x_first + (x_last - x_first) / 5 || x > x_last - (x_last - x_first) / 5) continue;  // not the caps
    ++columns;
    const Index top = first + 2, bottom = last - 2;  // inside the antialiased edge
    const bool top_red = is_red(top, x), bottom_green = is_green(bottom, x);
    const bool top_green = is_green(top, x), bottom_red = is_red(bottom, x);
    ordered += compressed_above ? (top_red && bottom_green) : (top_green && bottom_red);
  }
  ASSERT_GT(columns, 80);
  EXPECT_GT(ordered, columns * 9 / 10) << ordered << " of " << columns << " columns";
  red_row /= red;
  green_row /= green;
  if (compressed_above) {
    EXPECT_LT(red_row + 20, green_row) << "red is drawn where the bend stretches";
  } else {
    EXPECT_GT(red_row, green_row + 20) << "red is drawn where the bend stretches";
  }
}

TEST(CliViz, UnknownViewIsAnError) {
  const auto root = test::reference_path("mesh-tension/meshes");
  test::TempDir tmp;
  const auto r = test::run_furrow({"viz", "tension", (root / "cyl_bend_rest.obj").string(),
                                   (root / "cyl_bend_deformed.obj").string(), "-o", (tmp / "x.png").string(), "--view",
                                   "diagonal"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("unknown view 'diagonal'"), std::string::npos) << r.err;
  EXPECT_TRUE(tmp.entries().empty());
}

TEST(CliViz, SheetLaysImagesOutInRowsAndCrops) {
  test::TempDir tmp;
  for (int k = 0; k < 3; ++k) {
    Image8 img(40, 60, 3, ColorSpace::srgb);
    for (auto& p : img.pixels) p = static_cast<std::uint8_t>(60 * (k + 1));
    img.at(10, 20, 0) = 255;  // one red pixel at (20, 10)
    write_image(tmp / ("i" + std::to_string(k) + ".png"), img);
  }
  const std::string row = "A=" + (tmp / "i0.png").string() + "," + (tmp / "i1.png").string();
  test::expect_ok(test::run_furrow({"viz", "sheet", "--row", row, "--row", "B=" + (tmp / "i2.png").string(), "--labels",
                                    "ONE,TWO", "--tile", "120", "-o", (tmp / "sheet.png").string()}));
  const Image8 sheet = read_image8(tmp / "sheet.png");
  EXPECT_GT(sheet.width, 2 * 120);
  EXPECT_GT(sheet.height, 2 * 80);
  // --crop: a 4 x 4 crop around the red pixel, pixel-doubled up to the tile, keeps it red
  test::expect_ok(test::run_furrow({"viz", "sheet", "--row", "C=" + (tmp / "i0.png").string(), "--crop", "18", "8", "4", "4",
                                    "--tile", "64", "--title-width", "0", "-o", (tmp / "crop.png").string()}));
  const Image8 crop = read_image8(tmp / "crop.png");
  int red = 0;
  for (Index y = 0; y < crop.height; ++y)
    for (Index x = 0; x < crop.width; ++x) red += crop.at(y, x, 0) == 255 && crop.at(y, x, 1) == 60;
  EXPECT_EQ(red, 16 * 16) << "one source pixel is 16 x 16 at 16x";
  const auto bad = test::run_furrow({"viz", "sheet", "--row", "C=" + (tmp / "i0.png").string(), "--crop", "50", "30", "20",
                                     "20", "-o", (tmp / "bad.png").string()});
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("is outside"), std::string::npos) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(tmp / "bad.png"));
  const auto again = test::run_furrow({"viz", "sheet", "--row", row, "-o", (tmp / "sheet.png").string()});
  EXPECT_EQ(again.exit_code, 2) << "no overwrite without --force";
}

TEST(CliDemo, FallsBackToTheBuiltInExampleAndSaysSo) {
  test::TempDir tmp;
  const auto out = tmp / "demo";
  const auto r = test::run_furrow({"demo", "--data", (tmp / "no-data").string(), "-o", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("running the built-in example"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("--data DIR or FURROW_DATA=DIR"), std::string::npos) << r.out;
  EXPECT_TRUE(std::filesystem::exists(out / "tension_cylinder_bend.csv"));
  EXPECT_TRUE(std::filesystem::exists(out / "tension_cylinder_bend_front.png"));
  EXPECT_TRUE(std::filesystem::exists(out / "summary.json"));
  // A second run into the same folder needs --force.
  const auto again = test::run_furrow({"demo", "--data", (tmp / "no-data").string(), "-o", out.string()});
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_NE(again.err.find("--force"), std::string::npos);
}

}  // namespace
}  // namespace furrow
