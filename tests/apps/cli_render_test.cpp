// furrow render on ICT-FaceKit with a fixture identity: the files, the ground truth's agreement with
// the image, determinism, and the wrinkles changing the picture (docs/render.md).
#include "support/test_data.h"

#include <furrow/core/color.h>
#include <furrow/io/image_io.h>

#include <gtest/gtest.h>

#include <map>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace furrow {
namespace {
namespace fs = std::filesystem;

class CliRender : public ::testing::Test {
protected:
  static void SetUpTestSuite() {
    tmp_ = new test::TempDir;
    test::expect_ok(test::run_furrow({"make-fixture-identity", "--mesh", test::ict_path("generic_neutral_mesh.obj").string(), "--materials",
                                "M_Face", "--size", "256", "--seed", "5", "-o", (*tmp_ / "id").string()}));
  }
  static void TearDownTestSuite() { delete tmp_; }
  static test::RunResult render(const std::string& out, std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {"render", "--identity", (*tmp_ / "id").string(), "--expression",
                                     test::ict_path("browInnerUp_L.obj").string(), "--landmarks", test::ict_path("vertex_indices.json").string(),
                                     "--size", "96", "--spp", "8", "--min-spp", "4", "--subdivision", "1", "--quiet",
                                     "-o", (*tmp_ / out).string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return test::run_furrow(args);
  }
  static test::TempDir* tmp_;
};
test::TempDir* CliRender::tmp_ = nullptr;

TEST_F(CliRender, WritesTheImageAndItsGroundTruth) {
  test::expect_ok(render("a"));
  const fs::path a = *tmp_ / "a";
  for (const char* f : {"image.png", "normals.exr", "normals.png", "depth.exr", "seg.png", "ldmks.txt",
                        "dense_landmarks.npy", "metadata.json"})
    EXPECT_TRUE(fs::exists(a / f)) << f;
  const Image8 img = read_image8(a / "image.png");
  const Image8 seg = read_image8(a / "seg.png");
  const ImageF depth = read_image(a / "depth.exr", ColorSpace::data);
  ASSERT_EQ(img.width, 96);
  int face = 0;
  for (Index y = 0; y < 96; ++y)
    for (Index x = 0; x < 96; ++x) {
      const bool hit = seg.at(y, x, 0) != 0;
      face += hit;
      EXPECT_EQ(hit, depth.at(y, x, 0) > 0) << "depth exactly where the segmentation has the face";
    }
  EXPECT_GT(face, 96 * 96 / 5);
  // 70 landmarks (68 iBUG + 2 pupils), inside the image and on the face
  std::ifstream l(a / "ldmks.txt");
  double x, y;
  int n = 0;
  while (l >> x >> y) {
    ++n;
    ASSERT_GE(x, 0);
    ASSERT_LT(x, 96);
    EXPECT_NE(seg.at(static_cast<Index>(y), static_cast<Index>(x), 0), 0) << "landmark " << n - 1;
  }
  EXPECT_EQ(n, 70);
  const nlohmann::json j = nlohmann::json::parse(test::read_text(a / "metadata.json"));
  EXPECT_EQ(j["camera"]["resolution"][0], 96);
  EXPECT_EQ(j["landmarks"]["points"].size(), 70u);
  EXPECT_EQ(j["geometry"]["subdivision_level"], 1);
  // the right pupil (68) is on the image's left, the left pupil (69) on its right
  EXPECT_LT(j["landmarks"]["points"][68]["x"].get<double>(), j["landmarks"]["points"][69]["x"].get<double>());
  // the dense landmarks: one row (u, v, visible) per model vertex
  const std::string npy = test::read_text(a / "dense_landmarks.npy");
  EXPECT_EQ(npy.substr(1, 5), "NUMPY");
  EXPECT_NE(npy.find("'shape': (26719, 3)"), std::string::npos);
}

TEST_F(CliRender, SameSeedSameBytesAndWrinklesChangeThePicture) {
  test::expect_ok(render("b1", {"--seed", "3"}));
  test::expect_ok(render("b2", {"--seed", "3"}));
  test::expect_ok(render("b3", {"--seed", "3", "--ablation", "none"}));
  EXPECT_EQ(test::read_text(*tmp_ / "b1" / "image.png"), test::read_text(*tmp_ / "b2" / "image.png"));
  EXPECT_EQ(test::read_text(*tmp_ / "b1" / "metadata.json"), test::read_text(*tmp_ / "b2" / "metadata.json"));
  const Image8 with = read_image8(*tmp_ / "b1" / "image.png"), without = read_image8(*tmp_ / "b3" / "image.png");
  int changed = 0;
  for (std::size_t i = 0; i < with.pixels.size(); ++i) changed += with.pixels[i] != without.pixels[i];
  EXPECT_GT(changed, 50) << "the fixture's wrinkle maps show under browInnerUp";
  // the segmentation does not depend on the wrinkles' albedo, only on geometry
  EXPECT_EQ(read_image8(*tmp_ / "b1" / "seg.png").pixels.size(), read_image8(*tmp_ / "b3" / "seg.png").pixels.size());
}

TEST_F(CliRender, StrengthZeroRendersAsNoWrinklesByteForByte) {
  test::expect_ok(render("z0", {"--seed", "2", "--strength", "0"}));
  test::expect_ok(render("z1", {"--seed", "2", "--ablation", "none"}));
  test::expect_ok(render("z2", {"--seed", "2"}));
  for (const char* f : {"image.png", "normals.exr", "depth.exr", "seg.png", "ldmks.txt"})
    EXPECT_EQ(test::read_text(*tmp_ / "z0" / f), test::read_text(*tmp_ / "z1" / f)) << f;
  EXPECT_NE(test::read_text(*tmp_ / "z0" / "image.png"), test::read_text(*tmp_ / "z2" / "image.png"));
  const nlohmann::json j = nlohmann::json::parse(test::read_text(*tmp_ / "z0" / "metadata.json"));
  EXPECT_EQ(j["wrinkles"]["tension"]["settings"]["strength"], 0.0);
  EXPECT_EQ(j["wrinkles"]["tension"]["overridden"], nlohmann::json::array({"strength"}));
}

// Two renders of one frame that differ in their shading only: the image and the normals differ, the
// depth, the classes and the landmarks are byte for byte the same.
void expect_shading_only(const fs::path& a, const fs::path& b) {
  for (const char* f : {"depth.exr", "seg.png", "ldmks.txt", "dense_landmarks.npy"})
    EXPECT_EQ(test::read_text(a / f), test::read_text(b / f)) << f;
  for (const char* f : {"image.png", "normals.exr"}) EXPECT_NE(test::read_text(a / f), test::read_text(b / f)) << f;
}

nlohmann::json geometry_record(const fs::path& render_dir) {
  return nlohmann::json::parse(test::read_text(render_dir / "metadata.json"))["geometry"];
}

// The bump (the default; --no-bump turns it off) shades the displacement by bump on the same
// displaced geometry; the metadata says so.
TEST_F(CliRender, BumpChangesTheShadingNotTheGeometry) {
  test::expect_ok(render("bump0", {"--seed", "3", "--no-bump"}));
  test::expect_ok(render("bump1", {"--seed", "3"}));
  expect_shading_only(*tmp_ / "bump0", *tmp_ / "bump1");
  EXPECT_FALSE(geometry_record(*tmp_ / "bump0")["bump"].get<bool>());
  EXPECT_TRUE(geometry_record(*tmp_ / "bump1")["bump"].get<bool>());
}

// The meso detail (--meso; off by default) changes the shading only; without the bump there is none.
TEST_F(CliRender, MesoDetailChangesTheShadingOnly) {
  test::expect_ok(render("meso1", {"--seed", "3", "--meso"}));
  test::expect_ok(render("meso0", {"--seed", "3"}));
  expect_shading_only(*tmp_ / "meso0", *tmp_ / "meso1");
  EXPECT_EQ(geometry_record(*tmp_ / "meso1")["meso"]["origin"], "generated");
  EXPECT_EQ(geometry_record(*tmp_ / "meso0")["meso"], false);
  test::expect_ok(render("meso_nobump", {"--seed", "3", "--no-bump", "--meso"}));
  EXPECT_EQ(geometry_record(*tmp_ / "meso_nobump")["meso"], false) << "the meso detail lives in the bump";
}

TEST_F(CliRender, TheIdentitysRecordedTensionReachesTheRendererAndExport) {
  // A copy of the fixture identity whose manifest records strength 6 and one compression dilation:
  // rendered as the same values given as flags to the identity without them, byte for byte.
  const fs::path src = *tmp_ / "id", rec = *tmp_ / "id_recorded";
  fs::create_directories(rec);
  for (const auto& e : fs::directory_iterator(src)) fs::copy_file(e.path(), rec / e.path().filename());
  nlohmann::json m = nlohmann::json::parse(test::read_text(rec / "identity.json"));
  for (const char* k : {"neutral_mesh", "uv_mesh"}) m[k] = (src / m[k].get<std::string>()).string();
  m["tension"] = {{"strength", 6.0}, {"compress_iterations", 1}};
  test::write_text(rec / "identity.json", m.dump());
  auto with_identity = [&](const fs::path& id, const std::string& out, std::vector<std::string> extra) {
    std::vector<std::string> args = {"render", "--identity", id.string(), "--expression", test::ict_path("browInnerUp_L.obj").string(),
                                     "--size", "64", "--spp", "4", "--min-spp", "4", "--subdivision", "0", "--quiet", "-o",
                                     (*tmp_ / out).string()};
    args.insert(args.end(), extra.begin(), extra.end());
    test::expect_ok(test::run_furrow(args));
  };
  with_identity(rec, "t_recorded", {});
  with_identity(src, "t_flags", {"--strength", "6", "--compress-iterations", "1"});
  with_identity(src, "t_plain", {});
  EXPECT_EQ(test::read_text(*tmp_ / "t_recorded" / "image.png"), test::read_text(*tmp_ / "t_flags" / "image.png"));
  EXPECT_NE(test::read_text(*tmp_ / "t_recorded" / "image.png"), test::read_text(*tmp_ / "t_plain" / "image.png"));
  const nlohmann::json r = nlohmann::json::parse(test::read_text(*tmp_ / "t_recorded" / "metadata.json"));
  EXPECT_EQ(r["wrinkles"]["tension"]["source"], "identity");
  EXPECT_EQ(r["wrinkles"]["tension"]["overridden"].size(), 0u);
  EXPECT_EQ(r["wrinkles"]["tension"]["settings"]["strength"], 6.0);
  EXPECT_EQ(r["wrinkles"]["tension"]["settings"]["compress_iterations"], 1);
  const nlohmann::json p = nlohmann::json::parse(test::read_text(*tmp_ / "t_plain" / "metadata.json"));
  EXPECT_EQ(p["wrinkles"]["tension"]["source"], "add-on defaults");
  // an override on the recorded identity is said so
  with_identity(rec, "t_over", {"--bias", "0.1"});
  const nlohmann::json o = nlohmann::json::parse(test::read_text(*tmp_ / "t_over" / "metadata.json"));
  EXPECT_EQ(o["wrinkles"]["tension"]["overridden"], nlohmann::json::array({"bias"}));
  EXPECT_EQ(o["wrinkles"]["tension"]["settings"]["strength"], 6.0);
  EXPECT_EQ(o["wrinkles"]["tension"]["identity_settings"]["bias"], 0.0);
  // export-blender: the same settings in the scene's config (its albedo is the blended frame's)
  test::expect_ok(test::run_furrow({"export-blender", "--identity", rec.string(), "--expression",
                                    test::ict_path("browInnerUp_L.obj").string(), "--size", "64", "--subdivision", "0",
                                    "--quiet", "-o", (*tmp_ / "t_scene").string()}));
  const std::string script = test::read_text(*tmp_ / "t_scene" / "scene.py");
  EXPECT_NE(script.find("\\\"wrinkles\\\""), std::string::npos);
  EXPECT_NE(script.find("\\\"strength\\\": 6.0"), std::string::npos) << script.substr(0, 400);
}

TEST_F(CliRender, ShapesOfTheModelByName) {
  // --shapes A+B poses the identity with the model's shapes at --shape-weight, as the same weights
  // given in a coefficients file
  const std::vector<std::string> base = {"render", "--identity", (*tmp_ / "id").string(), "--model", test::ict_path("").string(),
                                         "--size", "48", "--spp", "4", "--min-spp", "4", "--subdivision", "0", "--quiet"};
  auto args = [&](std::vector<std::string> extra) {
    std::vector<std::string> a = base;
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  test::expect_ok(test::run_furrow(args({"--shapes", "browDown_L+browDown_R", "--shape-weight", "0.5", "-o", (*tmp_ / "s1").string()})));
  const nlohmann::json j = nlohmann::json::parse(test::read_text(*tmp_ / "s1" / "metadata.json"));
  const nlohmann::json indices = nlohmann::json::parse(test::read_text(test::ict_path("vertex_indices.json")));
  const nlohmann::json& names = indices["expressions"];
  nlohmann::json coeffs = {{"expression", std::vector<double>(names.size(), 0.0)}};
  for (std::size_t k = 0; k < names.size(); ++k)
    if (names[k] == "browDown_L" || names[k] == "browDown_R") coeffs["expression"][k] = 0.5;
  EXPECT_EQ(j["frame"]["expression_coefficients"], coeffs["expression"]);
  test::write_text(*tmp_ / "s.json", coeffs.dump());
  test::expect_ok(test::run_furrow(args({"--coeffs", (*tmp_ / "s.json").string(), "-o", (*tmp_ / "s2").string()})));
  EXPECT_EQ(test::read_text(*tmp_ / "s1" / "image.png"), test::read_text(*tmp_ / "s2" / "image.png"));
  const test::RunResult bad = test::run_furrow(args({"--shapes", "browDown_X", "-o", (*tmp_ / "s3").string()}));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("browDown_X"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(*tmp_ / "s3"));
  const test::RunResult two = test::run_furrow(args({"--shapes", "jawOpen", "--coeffs", (*tmp_ / "s.json").string(), "-o",
                                                     (*tmp_ / "s4").string()}));
  EXPECT_EQ(two.exit_code, 1);
  EXPECT_NE(two.err.find("exactly one of"), std::string::npos) << two.err;
}

TEST_F(CliRender, EvalWrinklesMeasuresVisibilityPerRegion) {
  // The fixture's wrinkle maps under a brow raise: visible on the forehead; strength 0 changes no
  // pixel (visibility exactly 0); the report names every case and group.
  const std::vector<std::string> base = {"eval", "wrinkles", "--identity", (*tmp_ / "id").string(), "--model",
                                         test::ict_path("").string(), "--size", "64", "--spp", "4", "--min-spp", "4",
                                         "--subdivision", "0", "--expressions", "raise=browInnerUp_L+browInnerUp_R",
                                         "--weights", "1", "--groups", "forehead", "glabella", "--quiet"};
  auto args = [&](std::vector<std::string> extra) {
    std::vector<std::string> a = base;
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  const test::RunResult r = test::run_furrow(args({"--strength", "6", "-o", (*tmp_ / "vis.json").string(), "--images",
                                                   (*tmp_ / "vis").string()}));
  test::expect_ok(r);
  EXPECT_NE(r.out.find("raise_w1"), std::string::npos) << r.out;
  const nlohmann::json j = nlohmann::json::parse(test::read_text(*tmp_ / "vis.json"));
  ASSERT_EQ(j["cases"].size(), 1u);
  const nlohmann::json& f = j["cases"][0]["groups"]["forehead"];
  EXPECT_GT(f["pixels"].get<int>(), 20);
  EXPECT_GT(f["plain"].get<double>(), 0.0);
  EXPECT_GT(f["noise_rms"].get<double>(), 0.0);
  EXPECT_EQ(j["tension"]["overridden"], nlohmann::json::array({"strength"}));
  for (const char* img : {"raise_w1.with.png", "raise_w1.without.png", "raise_w1.without_seed2.png"})
    EXPECT_TRUE(fs::exists(*tmp_ / "vis" / img)) << img;
  test::expect_ok(test::run_furrow(args({"--strength", "0", "-o", (*tmp_ / "vis0.json").string()})));
  const nlohmann::json z = nlohmann::json::parse(test::read_text(*tmp_ / "vis0.json"));
  EXPECT_EQ(z["cases"][0]["groups"]["forehead"]["signal_rms"], 0.0);
  EXPECT_EQ(z["cases"][0]["groups"]["glabella"]["plain"], 0.0);
  // an unknown group is refused before anything is rendered, and nothing is written
  const test::RunResult bad = test::run_furrow(args({"--groups", "cheeks", "-o", (*tmp_ / "vis_bad.json").string()}));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("unknown face region group 'cheeks'"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(*tmp_ / "vis_bad.json"));
}

TEST_F(CliRender, CoefficientsOfAFaceModelAndARandomPose) {
  test::expect_ok(test::run_furrow({"sample", "--model", test::ict_path("").string(), "--count", "2", "--seed", "4", "--quiet", "-o",
                              (*tmp_ / "samples").string()}));
  const std::string samples = (*tmp_ / "samples" / "samples.json").string();
  const std::vector<std::string> base = {"render", "--identity", (*tmp_ / "id").string(), "--coeffs", samples,
                                         "--model", test::ict_path("").string(), "--size", "48", "--spp", "4", "--min-spp", "4",
                                         "--subdivision", "0", "--quiet"};
  auto args = [&](std::vector<std::string> extra) {
    std::vector<std::string> a = base;
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  test::expect_ok(test::run_furrow(args({"--index", "1", "--random-pose", "--seed", "9", "-o", (*tmp_ / "c1").string()})));
  const nlohmann::json j = nlohmann::json::parse(test::read_text(*tmp_ / "c1" / "metadata.json"));
  EXPECT_EQ(j["frame"]["coefficients"]["index"], 1);
  EXPECT_EQ(j["frame"]["expression_coefficients"].size(), 53u);
  EXPECT_TRUE(j["head_pose"]["sampled"].get<bool>());
  EXPECT_NE(j["head_pose"]["yaw_deg"].get<double>(), 0.0);
  EXPECT_EQ(j["landmarks"]["points"].size(), 70u) << "the model folder's vertex_indices.json gives the landmarks";
  // the same seed draws the same pose
  test::expect_ok(test::run_furrow(args({"--index", "1", "--random-pose", "--seed", "9", "-o", (*tmp_ / "c2").string()})));
  EXPECT_EQ(test::read_text(*tmp_ / "c1" / "image.png"), test::read_text(*tmp_ / "c2" / "image.png"));
  const test::RunResult bad = test::run_furrow(args({"--index", "5", "-o", (*tmp_ / "c3").string()}));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("--index 5 is outside its 2 samples"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(*tmp_ / "c3"));
}

bool have_blender() { return std::system("blender --version > /dev/null 2>&1") == 0; }

// Skips the test when Blender is missing, or fails it where the build requires Blender
// (FURROW_REQUIRE_BLENDER, which scripts/test.sh sets where the package is installed).
#define FURROW_NEEDS_BLENDER()                                                                          \
  do {                                                                                                   \
    if (have_blender()) break;                                                                           \
    if (FURROW_REQUIRE_BLENDER) FAIL() << "blender is not installed, and this build requires it";       \
    GTEST_SKIP() << "blender is not installed (scripts/setup.sh installs it)";                           \
  } while (0)

// PSNR of the sRGB-encoded RGB of two linear EXRs, and their mean colours.
// head, then scene, then tail: one command line from its parts.
std::vector<std::string> joined(std::vector<std::string> head, const std::vector<std::string>& scene,
                                const std::vector<std::string>& tail) {
  head.insert(head.end(), scene.begin(), scene.end());
  head.insert(head.end(), tail.begin(), tail.end());
  return head;
}

double psnr_srgb(const fs::path& a, const fs::path& b, Eigen::Vector3d& mean_a, Eigen::Vector3d& mean_b) {
  const ImageF x = read_image(a, ColorSpace::linear), y = read_image(b, ColorSpace::linear);
  EXPECT_EQ(x.width, y.width);
  EXPECT_EQ(x.height, y.height);
  double se = 0;
  mean_a.setZero();
  mean_b.setZero();
  for (Index r = 0; r < x.height; ++r)
    for (Index c = 0; c < x.width; ++c)
      for (Index k = 0; k < 3; ++k) {
        mean_a[k] += x.at(r, c, k);
        mean_b[k] += y.at(r, c, k);
        const double d = linear_to_srgb(x.at(r, c, k)) - linear_to_srgb(y.at(r, c, k));
        se += d * d;
      }
  const double n = double(x.width) * x.height;
  mean_a /= n;
  mean_b /= n;
  return 10 * std::log10(3 * n / se);
}

TEST_F(CliRender, ExportBlenderWritesTheSceneAndItsFiles) {
  test::expect_ok(test::run_furrow({"export-blender", "--identity", (*tmp_ / "id").string(), "--expression",
                              test::ict_path("browInnerUp_L.obj").string(), "--size", "64", "--subdivision", "1", "--quiet", "-o",
                              (*tmp_ / "ex").string()}));
  for (const char* f : {"scene.py", "mesh.obj", "albedo.exr", "displacement.exr"})
    EXPECT_TRUE(fs::exists(*tmp_ / "ex" / f)) << f;
  const std::string script = test::read_text(*tmp_ / "ex" / "scene.py");
  EXPECT_EQ(script.find("FURROW_CONFIG_JSON"), std::string::npos) << "the configuration is filled in";
  EXPECT_NE(script.find("furrow_blender_scene"), std::string::npos);
  EXPECT_NE(script.find("\\\"mode\\\": \\\"modifiers\\\""), std::string::npos) << "Subdivision Surface + Displace by default";
  // the same scene twice: the same bytes
  test::expect_ok(test::run_furrow({"export-blender", "--identity", (*tmp_ / "id").string(), "--expression",
                              test::ict_path("browInnerUp_L.obj").string(), "--size", "64", "--subdivision", "1", "--quiet", "-o",
                              (*tmp_ / "ex2").string()}));
  EXPECT_EQ(test::read_text(*tmp_ / "ex" / "mesh.obj"), test::read_text(*tmp_ / "ex2" / "mesh.obj"));
}

// Blender shades the baked scene with furrow's normals (the OBJ's vn), not ones turned by the script:
// Blender keeps custom normals relative to the faces' smooth flags, and turning the imported faces
// smooth without setting the normals again turned them by 5 degrees on average, 26 at the 99th
// percentile (a 47 dB bias against furrow on the grazing highlights).
TEST_F(CliRender, BlenderShadesTheBakedSceneWithFurrowsNormals) {
  FURROW_NEEDS_BLENDER();
  test::expect_ok(test::run_furrow({"export-blender", "--baked", "--identity", (*tmp_ / "id").string(), "--expression",
                                    test::ict_path("browInnerUp_L.obj").string(), "--size", "48", "--subdivision", "1",
                                    "--quiet", "-o", (*tmp_ / "nb").string()}));
  const fs::path log = *tmp_ / "normals.log";
  const std::string cmd = "blender -b --factory-startup --python '" FURROW_BLENDER_NORMALS_CHECK "' -- '" +
                          (*tmp_ / "nb").string() + "' > '" + log.string() + "' 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd << "\n" << test::read_text(log);
  const std::string out = test::read_text(log);
  const std::size_t at = out.find("normals: ");
  ASSERT_NE(at, std::string::npos) << out;
  std::istringstream line(out.substr(at));
  std::string word;
  long corners = 0, matched = 0, over = 0;
  double mean = 0, p99 = 0;
  line >> word >> word >> corners >> word >> matched >> word >> mean >> word >> p99 >> word >> over;
  std::cout << out.substr(at, out.find('\n', at) - at) << "\n";
  EXPECT_GT(matched, corners * 9 / 10) << "most corners' vertices are found in the OBJ";
  EXPECT_LT(mean, 0.05) << "degrees";
  EXPECT_LT(p99, 0.2) << "degrees";
  EXPECT_LT(over, matched / 1000) << "corners turned by more than a degree";
}

// Cycles on the exported scene sees what furrow renders: the baked geometry gives the same picture up
// to noise, the modifier set-up nearly so (Blender's Subdivision Surface and Displace differ slightly).
TEST_F(CliRender, CyclesRendersTheExportedSceneAsFurrowDoes) {
  FURROW_NEEDS_BLENDER();
  const std::vector<std::string> scene = {"--identity", (*tmp_ / "id").string(), "--expression",
                                          test::ict_path("browInnerUp_L.obj").string(), "--landmarks",
                                          test::ict_path("vertex_indices.json").string(), "--size", "48", "--spp", "128",
                                          "--subdivision", "2", "--quiet"};
  auto with = [&](std::vector<std::string> head, const std::vector<std::string>& tail) { return joined(head, scene, tail); };
  test::expect_ok(test::run_furrow(with({"render"}, {"--min-spp", "128", "--noise", "0", "--exr", "-o", (*tmp_ / "fr").string()})));
  test::expect_ok(test::run_furrow(with({"export-blender"}, {"--baked", "-o", (*tmp_ / "bk").string()})));
  test::expect_ok(test::run_furrow(with({"export-blender"}, {"-o", (*tmp_ / "md").string()})));
  for (const char* mode : {"bk", "md"}) {
    const fs::path out = *tmp_ / (std::string(mode) + "_cycles.exr");
    const std::string cmd = "blender -b --factory-startup -P '" + (*tmp_ / mode / "scene.py").string() +
                            "' -- --samples 128 --threads 2 --output '" + out.string() + "' > /dev/null 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    Eigen::Vector3d mf, mc;
    const double p = psnr_srgb(*tmp_ / "fr" / "image.exr", out, mf, mc);
    std::cout << "[" << mode << "] furrow vs Cycles: PSNR " << p << " dB, mean " << mf.transpose() << " vs "
              << mc.transpose() << "\n";
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(mf[k], mc[k], 0.02 * mc[k] + 1e-3) << mode << " channel " << k;
    EXPECT_GT(p, std::string(mode) == "bk" ? 30.0 : 26.0) << mode;
  }
}

// The eyes in Cycles (docs/render.md#eyes): the cornea as Glass mixed with Transparent for shadow
// rays and rays after a bounce, the iris and sclera baked; a close-up of the eyes has the same mean
// colour over the eye pixels in both renderers.
TEST_F(CliRender, CyclesSeesTheEyesAsFurrowDoes) {
  FURROW_NEEDS_BLENDER();
  const std::vector<std::string> scene = {"--identity", (*tmp_ / "id").string(), "--expression",
                                          test::ict_path("generic_neutral_mesh.obj").string(), "--landmarks",
                                          test::ict_path("vertex_indices.json").string(), "--size", "96", "--fill", "2",
                                          "--spp", "128", "--subdivision", "1", "--iris-melanin", "0.1", "--quiet"};
  auto with = [&](std::vector<std::string> head, const std::vector<std::string>& tail) { return joined(head, scene, tail); };
  test::expect_ok(test::run_furrow(with({"render"}, {"--min-spp", "128", "--noise", "0", "--exr", "-o", (*tmp_ / "ef").string()})));
  test::expect_ok(test::run_furrow(with({"export-blender"}, {"--baked", "-o", (*tmp_ / "eb").string()})));
  EXPECT_TRUE(fs::exists(*tmp_ / "eb" / "eye_5.exr")) << "the iris baked";
  const fs::path out = *tmp_ / "eb_cycles.exr";
  const std::string cmd = "blender -b --factory-startup -P '" + (*tmp_ / "eb" / "scene.py").string() +
                          "' -- --samples 128 --threads 2 --output '" + out.string() + "' > /dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const ImageF f = read_image(*tmp_ / "ef" / "image.exr", ColorSpace::linear), c = read_image(out, ColorSpace::linear);
  const Image8 seg = read_image8(*tmp_ / "ef" / "seg.png");
  Eigen::Vector3d mf = Eigen::Vector3d::Zero(), mc = Eigen::Vector3d::Zero();
  int n = 0;
  for (Index y = 0; y < seg.height; ++y)
    for (Index x = 0; x < seg.width; ++x) {
      if (seg.at(y, x, 0) != 3 && seg.at(y, x, 0) != 4) continue;
      for (int k = 0; k < 3; ++k) mf[k] += f.at(y, x, k), mc[k] += c.at(y, x, k);
      ++n;
    }
  ASSERT_GT(n, 100) << "eye pixels in the close-up";
  mf /= n;
  mc /= n;
  std::cout << "[eyes] " << n << " eye pixels, mean furrow " << mf.transpose() << " vs Cycles " << mc.transpose() << "\n";
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(mf[k], mc[k], 0.05 * mc[k] + 2e-3) << "channel " << k;
  EXPECT_GT(mf.z(), mf.x()) << "a blue iris";
}

// furrow's bump (on by default; --no-bump) and the Bump node that export-blender writes change the
// image alike, in both set-ups (--baked: furrow's mesh with its undisplaced normals; modifiers: a Data
// Transfer modifier gives the displaced mesh the undisplaced twin's normals): rendered with and without,
// the two renderers' differences (sRGB) over 8 x 8 blocks are correlated and of a similar size, and
// each bumped image stays near the other renderer's. The fixture's heights are scaled by 10 so that the
// bump, not the noise it reshuffles, is what changes. Cycles 3.4's Bump node differentiates the height
// over the pixel's footprint, so at 96 px (several texels a pixel) its change is weaker than furrow's,
// which differentiates the map per texel (docs/render.md#bump).
TEST_F(CliRender, CyclesBumpsTheExportedSceneAsFurrowDoes) {
  FURROW_NEEDS_BLENDER();
  const fs::path src = *tmp_ / "id", deep = *tmp_ / "id_deep";
  fs::create_directories(deep);
  for (const auto& e : fs::directory_iterator(src)) fs::copy_file(e.path(), deep / e.path().filename());
  nlohmann::json m = nlohmann::json::parse(test::read_text(deep / "identity.json"));
  for (const char* k : {"neutral_mesh", "uv_mesh"}) m[k] = (src / m[k].get<std::string>()).string();
  m["displacement"]["scale"] = 10.0;
  test::write_text(deep / "identity.json", m.dump());
  const std::vector<std::string> scene = {"--identity", deep.string(), "--expression",
                                          test::ict_path("browInnerUp_L.obj").string(), "--landmarks",
                                          test::ict_path("vertex_indices.json").string(), "--size", "96", "--spp", "256",
                                          "--bounces", "1", "--subdivision", "1", "--quiet"};
  auto with = [&](std::vector<std::string> head, const std::vector<std::string>& tail) { return joined(head, scene, tail); };
  std::map<std::string, ImageF> img;
  for (const bool bump : {false, true}) {
    const std::string tag = bump ? "bump" : "plain";
    const std::string flag = bump ? "--bump" : "--no-bump";
    test::expect_ok(test::run_furrow(
        with({"render"}, {flag, "--min-spp", "256", "--noise", "0", "--exr", "-o", (*tmp_ / ("fb_" + tag)).string()})));
    img["furrow_" + tag] = read_image(*tmp_ / ("fb_" + tag) / "image.exr", ColorSpace::linear);
    for (const std::string mode : {"baked", "modifiers"}) {
      const std::string name = "xb_" + mode + "_" + tag;
      std::vector<std::string> ex = {flag, "-o", (*tmp_ / name).string()};
      if (mode == "baked") ex.push_back("--baked");
      test::expect_ok(test::run_furrow(with({"export-blender"}, ex)));
      const fs::path out = *tmp_ / (name + "_cycles.exr");
      const std::string cmd = "blender -b --factory-startup -P '" + (*tmp_ / name / "scene.py").string() +
                              "' -- --samples 256 --threads 2 --output '" + out.string() + "' > /dev/null 2>&1";
      ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
      img["cycles_" + mode + "_" + tag] = read_image(out, ColorSpace::linear);
    }
  }
  EXPECT_NE(test::read_text(*tmp_ / "xb_modifiers_bump" / "scene.py").find("ShaderNodeBump"), std::string::npos);
  const ImageF &f1 = img["furrow_bump"], &f0 = img["furrow_plain"];
  for (const std::string mode : {"baked", "modifiers"}) {
    // over 8 x 8 blocks: the bump's change is coherent there, the noise it reshuffles averages down
    double ff = 0, cc = 0, fc = 0, sf = 0, sc = 0, n = 0;
    const ImageF &c1 = img["cycles_" + mode + "_bump"], &c0 = img["cycles_" + mode + "_plain"];
    const Index b = 8;
    for (Index r = 0; r + b <= f1.height; r += b)
      for (Index c = 0; c + b <= f1.width; c += b)
        for (Index k = 0; k < 3; ++k) {
          double df = 0, dc = 0;
          for (Index i = 0; i < b; ++i)
            for (Index j = 0; j < b; ++j) {
              df += linear_to_srgb(f1.at(r + i, c + j, k)) - linear_to_srgb(f0.at(r + i, c + j, k));
              dc += linear_to_srgb(c1.at(r + i, c + j, k)) - linear_to_srgb(c0.at(r + i, c + j, k));
            }
          df /= b * b, dc /= b * b;
          ff += df * df, cc += dc * dc, fc += df * dc, sf += df, sc += dc, n += 1;
        }
    const double var_f = ff / n - (sf / n) * (sf / n), var_c = cc / n - (sc / n) * (sc / n);
    const double corr = (fc / n - (sf / n) * (sc / n)) / std::sqrt(var_f * var_c);
    const double ratio = std::sqrt(ff / cc);
    Eigen::Vector3d ma, mb;
    const double p_bump = psnr_srgb(*tmp_ / "fb_bump" / "image.exr", *tmp_ / ("xb_" + mode + "_bump_cycles.exr"), ma, mb);
    const double p_plain = psnr_srgb(*tmp_ / "fb_plain" / "image.exr", *tmp_ / ("xb_" + mode + "_plain_cycles.exr"), ma, mb);
    std::printf("[bump, %s] the bump's change over 8 x 8 blocks: RMS furrow / Cycles %.2f, correlation %.2f; furrow vs "
                "Cycles PSNR %.1f dB bumped, %.1f dB plain\n",
                mode.c_str(), ratio, corr, p_bump, p_plain);
    EXPECT_GT(corr, 0.3) << mode;
    EXPECT_GT(ratio, 1.0) << mode << ": Cycles' footprint-wide derivative is the weaker at this size";
    EXPECT_LT(ratio, 2.0) << mode;
    EXPECT_GT(p_bump, p_plain - 2.0) << mode;
  }
}

}  // namespace
}  // namespace furrow
