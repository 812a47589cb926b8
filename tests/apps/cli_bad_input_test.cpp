// Bad input to `furrow tension`: one `error:` line naming the problem, a non-zero exit, no output file.
#include "support/test_data.h"

#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>

namespace furrow {
namespace {
namespace fs = std::filesystem;

const char* kQuad = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
const char* kQuadMoved = "v 0 0 0\nv 2 0 0\nv 2 1 0\nv 0 1 0\nf 1 2 3 4\n";

struct BadCase {
  std::string name;
  std::string rest;      // OBJ text of the rest mesh ("" = do not create the file)
  std::string deformed;  // OBJ text of the deformed mesh
  std::vector<std::string> extra;  // extra arguments; "@mask" is replaced by a mask file path
  std::string mask;                // mask JSON text
  int exit_code;
  std::string message;  // fragment the error line must contain
  std::string output = "out.csv";
};

void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }

class CliBadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(CliBadInput, OneClearErrorAndNoOutput) {
  const BadCase& c = GetParam();
  test::TempDir tmp;
  const fs::path rest = tmp / "rest.obj", deformed = tmp / "deformed.obj", mask = tmp / "mask.json";
  const fs::path out = tmp / c.output;
  if (!c.rest.empty()) test::write_text(rest, c.rest);
  if (!c.deformed.empty()) test::write_text(deformed, c.deformed);
  if (!c.mask.empty()) test::write_text(mask, c.mask);
  std::vector<std::string> args = {"tension", rest.string(), deformed.string(), "--output", out.string()};
  for (const auto& a : c.extra) args.push_back(a == "@mask" ? mask.string() : a);
  const auto before = tmp.entries();

  const auto r = test::run_furrow(args);
  EXPECT_EQ(r.exit_code, c.exit_code) << r.err;
  // Exactly one line on stderr, starting with "error: ".
  ASSERT_FALSE(r.err.empty());
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(c.message), std::string::npos) << "expected '" << c.message << "' in: " << r.err;
  EXPECT_FALSE(fs::exists(out)) << "an output was written";
  EXPECT_EQ(tmp.entries(), before) << "the run left files behind";
  EXPECT_TRUE(r.out.empty()) << r.out;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, CliBadInput,
    ::testing::Values(
        BadCase{"MissingRestFile", "", kQuad, {}, "", 2, "cannot open"},
        BadCase{"MissingDeformedFile", kQuad, "", {}, "", 2, "deformed.obj"},
        BadCase{"MalformedCoordinate", "v 0 0 0\nv 1 0 abc\nv 1 1 0\nf 1 2 3\n", kQuad, {}, "", 1,
                "rest.obj:2: 'abc' is not a number"},
        BadCase{"TooFewCoordinates", "v 0 0 0\nv 1 0\nv 1 1 0\nf 1 2 3\n", kQuad, {}, "", 1, "rest.obj:2"},
        BadCase{"UnknownStatement", "v 0 0 0\nv 1 0 0\nv 1 1 0\nfoo 1 2\nf 1 2 3\n", kQuad, {}, "", 1,
                "rest.obj:4: unknown OBJ statement 'foo'"},
        BadCase{"FaceIndexOutOfRange", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 9\n", kQuad, {}, "", 1,
                "face 0 uses vertex 9 (1-based); the file has 3 vertices"},
        BadCase{"FaceIndexZero", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 0 1 2\n", kQuad, {}, "", 1, "index 0"},
        BadCase{"FaceWithTwoCorners", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2\n", kQuad, {}, "", 1, "at least 3 corners"},
        BadCase{"DifferentVertexCounts", kQuad, "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n", {}, "", 1,
                "has 3 vertices"},
        BadCase{"DifferentFaces", kQuad, "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 4 3\n", {}, "", 1,
                "face 0 corner 2"},
        BadCase{"DifferentFaceCount", kQuad, "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n", {}, "", 1,
                "has 2 faces"},
        BadCase{"NanInRest", "v 0 0 0\nv nan 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n", kQuad, {}, "", 1, "non-finite"},
        BadCase{"NanInDeformed", kQuad, "v 0 0 0\nv 1 0 0\nv 1 NaN 0\nv 0 1 0\nf 1 2 3 4\n", {}, "", 1,
                "deformed.obj:3"},
        BadCase{"InfInDeformed", kQuad, "v 0 0 0\nv 1 0 0\nv 1 inf 0\nv 0 1 0\nf 1 2 3 4\n", {}, "", 1, "non-finite"},
        BadCase{"EmptyMesh", "# nothing here\n", kQuad, {}, "", 1, "defines no vertices"},
        BadCase{"NoFaces", "v 0 0 0\nv 1 0 0\n", kQuad, {}, "", 1, "defines no faces"},
        BadCase{"MaskIndexOutOfRange", kQuad, kQuadMoved, {"--mask", "@mask"}, "[0, 1, 7]", 1,
                "vertex mask entry 2 is vertex 7; the mesh has 4 vertices"},
        BadCase{"MaskNotJson", kQuad, kQuadMoved, {"--mask", "@mask"}, "{oops", 1, "not valid JSON"},
        BadCase{"MaskWrongKey", kQuad, kQuadMoved, {"--mask", "@mask"}, "{\"indices\": [1]}", 1, "mask_vertex_indices"},
        BadCase{"MaskNegative", kQuad, kQuadMoved, {"--mask", "@mask"}, "[-1]", 1, "mask entry 0 is -1"},
        BadCase{"MissingMaskFile", kQuad, kQuadMoved, {"--mask", "/nonexistent/mask.json"}, "", 2, "cannot open"},
        BadCase{"UnknownOutputFormat", kQuad, kQuadMoved, {}, "", 1, "must end in .csv", "out.txt"},
        BadCase{"NonFiniteStrength", kQuad, kQuadMoved, {"--strength", "nan"}, "", 1, "strength must be finite"}),
    [](const auto& info) { return info.param.name; });

// test::expect_ok ends the test on a failed command (it was an ASSERT inside a helper, which returned
// from the helper only and let the test go on with a missing output).
TEST(CliOutput, ExpectOkEndsTheTestOnAFailedCommand) {
  static bool went_on = false;
  EXPECT_NONFATAL_FAILURE(
      {
        try {
          test::RunResult bad;
          bad.exit_code = 1;
          bad.err = "error: boom\n";
          test::expect_ok(bad);
          went_on = true;
        } catch (const std::runtime_error&) {
        }
      },
      "furrow exited with 1");
  EXPECT_FALSE(went_on);
  test::RunResult good;
  good.exit_code = 0;
  test::expect_ok(good);  // nothing happens
}

TEST(CliOutput, ExistingOutputNeedsForce) {
  test::TempDir tmp;
  test::write_text(tmp / "rest.obj", kQuad);
  test::write_text(tmp / "def.obj", kQuadMoved);
  test::write_text(tmp / "out.csv", "keep me");
  const std::vector<std::string> base = {"tension", (tmp / "rest.obj").string(), (tmp / "def.obj").string(),
                                         "--output", (tmp / "out.csv").string()};
  auto r = test::run_furrow(base);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("already exists; pass --force"), std::string::npos) << r.err;
  EXPECT_EQ(test::read_text(tmp / "out.csv"), "keep me");

  auto forced = base;
  forced.push_back("--force");
  r = test::run_furrow(forced);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::read_text(tmp / "out.csv").rfind("vertex_index,t_initial", 0), 0u);
  EXPECT_EQ(tmp.entries(), (std::vector<std::string>{"def.obj", "out.csv", "rest.obj"}));
}

TEST(CliOutput, MissingOutputFolderIsAnIoError) {
  test::TempDir tmp;
  test::write_text(tmp / "rest.obj", kQuad);
  const auto r = test::run_furrow({"tension", (tmp / "rest.obj").string(), (tmp / "rest.obj").string(), "--output",
                                   (tmp / "no" / "such" / "out.csv").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("does not exist"), std::string::npos) << r.err;
}

TEST(CliOutput, UsageErrorIsOneLine) {
  const auto r = test::run_furrow({"tension", "--strength", "abc"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
}

TEST(CliOutput, PlyOutputIsTheColouredDeformedMesh) {
  test::TempDir tmp;
  test::write_text(tmp / "rest.obj", kQuad);
  test::write_text(tmp / "def.obj", kQuadMoved);
  const auto r = test::run_furrow({"tension", (tmp / "rest.obj").string(), (tmp / "def.obj").string(), "--output",
                                   (tmp / "out.ply").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string ply = test::read_text(tmp / "out.ply");
  EXPECT_EQ(ply.rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
  EXPECT_NE(ply.find("element vertex 4\n"), std::string::npos);
  EXPECT_NE(ply.find("element face 1\n"), std::string::npos);
}

}  // namespace
}  // namespace furrow
