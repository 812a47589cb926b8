// furrow subdivide through the CLI: subdivision alone, displacement by an explicit map and by an
// identity, the automatic level, the preview, and bad input that writes nothing.
#include "support/test_data.h"

#include <furrow/geometry/primitives.h>
#include <furrow/io/image_io.h>
#include <furrow/io/obj.h>

#include <gtest/gtest.h>

#include <cmath>

namespace furrow {
namespace {
namespace fs = std::filesystem;

struct Grid {
  test::TempDir tmp;
  fs::path mesh = tmp / "grid.obj", map = tmp / "step.exr";
  Grid() {
    write_obj(mesh, make_grid(8, 8, 2.0f, 2.0f));
    // File values 0.5 + height / 0.2: heights 0 on the left half (u < 1/2), 0.1 on the right.
    ImageF step(32, 32, 1, ColorSpace::data, 0.5f);
    for (Index y = 0; y < 32; ++y) {
      for (Index x = 16; x < 32; ++x) step.at(y, x, 0) = 0.5f + 0.1f / 0.2f;
    }
    write_image(map, step, PixelFormat::float32);
  }
};

TEST(CliSubdivide, SubdividesAndDisplaces) {
  Grid g;
  test::expect_ok(test::run_furrow({"subdivide", "--mesh", g.mesh.string(), "--level", "1", "-o", (g.tmp / "l1.obj").string()}));
  const Mesh l1 = read_obj(g.tmp / "l1.obj");
  EXPECT_EQ(l1.face_count(), 256);
  EXPECT_EQ(l1.vertex_count(), 17 * 17);
  EXPECT_TRUE(l1.has_uvs());

  const auto r = test::run_furrow({"subdivide", "--mesh", g.mesh.string(), "--displacement", g.map.string(), "--mid-level",
                                   "0.5", "--scale", "0.2", "--level", "2", "--boundary", "edges-and-corners", "-o",
                                   (g.tmp / "d.obj").string(), "--preview", (g.tmp / "d.png").string(), "--view",
                                   "three-quarter", "--size", "64"});
  test::expect_ok(r);
  EXPECT_NE(r.out.find("level 2"), std::string::npos) << r.out;
  const Mesh d = read_obj(g.tmp / "d.obj");
  EXPECT_EQ(d.face_count(), 1024);
  Index raised = 0, flat = 0;
  for (Index v = 0; v < d.vertex_count(); ++v) {
    const float x = d.positions(v, 0), z = d.positions(v, 2);
    if (x > 0.1f) {
      EXPECT_NEAR(z, 0.1f, 1e-5f) << "right half raised by 0.1 along +z";
      ++raised;
    } else if (x < -0.1f) {
      EXPECT_NEAR(z, 0.0f, 1e-6f) << "left half stays";
      ++flat;
    }
  }
  EXPECT_GT(raised, 400);
  EXPECT_GT(flat, 400);
  const Image8 preview = read_image8(g.tmp / "d.png");
  EXPECT_EQ(preview.width, 64);

  // An existing output needs --force.
  const auto again = test::run_furrow({"subdivide", "--mesh", g.mesh.string(), "--level", "1", "-o", (g.tmp / "l1.obj").string()});
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_NE(again.err.find("l1.obj"), std::string::npos) << again.err;
  test::expect_ok(test::run_furrow({"subdivide", "--mesh", g.mesh.string(), "--level", "1", "-o", (g.tmp / "l1.obj").string(), "--force"}));
}

TEST(CliSubdivide, AutoLevelAndIdentity) {
  Grid g;
  // 8 x 8 grid edges span 4 texels of the 32 x 32 map: one level gives 2 texels.
  auto r = test::run_furrow({"subdivide", "--mesh", g.mesh.string(), "--displacement", g.map.string(), "--mid-level", "0.5",
                             "--scale", "0.2", "--auto-level", "-o", (g.tmp / "auto.obj").string()});
  test::expect_ok(r);
  EXPECT_NE(r.out.find("level 1 (auto: median face side 4 texels"), std::string::npos) << r.out;
  EXPECT_EQ(read_obj(g.tmp / "auto.obj").face_count(), 256);
  // An identity: its neutral mesh and its neutral displacement (heights).
  test::expect_ok(test::run_furrow({"make-fixture-identity", "--mesh", g.mesh.string(), "--size", "64", "--neutral-only", "-o",
                              (g.tmp / "id").string()}));
  r = test::run_furrow({"subdivide", "--identity", (g.tmp / "id").string(), "--level", "1", "-o", (g.tmp / "id.obj").string()});
  test::expect_ok(r);
  EXPECT_NE(r.out.find("displaced by heights"), std::string::npos) << r.out;
  EXPECT_EQ(read_obj(g.tmp / "id.obj").face_count(), 256);
}

TEST(CliSubdivide, BadInputWritesNothing) {
  Grid g;
  const fs::path nan_map = g.tmp / "nan.exr";
  ImageF nan(8, 8, 1, ColorSpace::data, 0.0f);
  nan.at(3, 5, 0) = std::nanf("");
  write_image(nan_map, nan, PixelFormat::float32);
  Mesh no_uv = make_grid(2, 2, 1.0f, 1.0f);
  no_uv.uvs.resize(0, 2);
  no_uv.face_uvs.clear();
  write_obj(g.tmp / "no_uv.obj", no_uv);
  const std::string out = (g.tmp / "out.obj").string();
  const std::string mesh = g.mesh.string(), map = g.map.string();
  struct Case {
    std::vector<std::string> args;
    int code;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"--mesh", mesh, "--displacement", map, "-o", out}, 1, "explicit --mid-level and --scale"},
      {{"--mesh", mesh, "--level", "7", "-o", out}, 1, "subdivision level 7"},
      {{"--mesh", mesh, "--auto-level", "-o", out}, 1, "--auto-level follows a displacement map"},
      {{"--mesh", mesh, "--level", "1", "--auto-level", "--displacement", map, "--mid-level", "0", "--scale", "1", "-o", out},
       1, "either --level or --auto-level"},
      {{"--mesh", mesh, "--boundary", "sharp", "-o", out}, 1, "unknown boundary interpolation 'sharp'"},
      {{"--mesh", mesh, "--displacement", nan_map.string(), "--mid-level", "0", "--scale", "1", "-o", out}, 1,
       "texel (x 5, y 3) is NaN"},
      {{"--mesh", (g.tmp / "no_uv.obj").string(), "--displacement", map, "--mid-level", "0", "--scale", "1", "-o", out}, 1,
       "has no UVs"},
      {{"--mesh", mesh, "--displacement", map, "--mid-level", "0", "--scale", "1", "--materials", "M_Face", "-o", out}, 1,
       "material 'M_Face'"},
      {{"--mesh", mesh, "-o", (g.tmp / "out.ply").string()}, 1, ".obj"},
      {{"--mesh", (g.tmp / "missing.obj").string(), "-o", out}, 2, "missing.obj"},
      {{"--mesh", mesh, "--displacement", (g.tmp / "missing.exr").string(), "--mid-level", "0", "--scale", "1", "-o", out},
       2, "missing.exr"},
      {{"--mesh", mesh, "-o", (g.tmp / "no_such_dir" / "out.obj").string()}, 2, "no_such_dir"},
  };
  const auto before = g.tmp.entries();
  for (const Case& c : cases) {
    std::vector<std::string> args{"subdivide"};
    args.insert(args.end(), c.args.begin(), c.args.end());
    const auto r = test::run_furrow(args);
    EXPECT_EQ(r.exit_code, c.code) << ::testing::PrintToString(c.args) << "\n" << r.err;
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line: " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
    EXPECT_EQ(g.tmp.entries(), before) << "nothing written for " << ::testing::PrintToString(c.args);
  }
}

}  // namespace
}  // namespace furrow
