// furrow fit through the CLI: the James scan (file landmarks) and Lee Perry-Smith (detected
// landmarks, displacement) become identity directories that load and drive `furrow synth`; bad
// input gives one error line and writes nothing. furrow fit-expressions turns synthetic expression
// scans of the fitted James into an expression list that build-maps takes. Both fits render with their eyes inside their lids,
// and blinking with no eye showing.
#include "support/eye_pixels.h"
#include "support/test_data.h"

#include <furrow/fit/rigid_alignment.h>
#include <furrow/fit/synthetic_scan.h>
#include <furrow/geometry/primitives.h>
#include <furrow/geometry/weld.h>
#include <furrow/io/expression_set.h>
#include <furrow/io/face_model_io.h>
#include <furrow/io/identity.h>
#include <furrow/io/image_io.h>
#include <furrow/io/obj.h>
#include <furrow/io/vertex_mask.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>

namespace furrow {
namespace {
namespace fs = std::filesystem;

// A quick schedule keeps the tests short (and bearable under ASan); the docs use the defaults.
const std::vector<std::string> kQuick = {"--stiffness", "20,5,2", "--iterations", "2", "--identity-iterations", "3",
                                         "--texture-size", "256", "--quiet"};

std::vector<std::string> args_with(std::vector<std::string> a, const std::vector<std::string>& more) {
  a.insert(a.end(), more.begin(), more.end());
  return a;
}

// The fitted neutral plus an ICT expression's deltas: an expression mesh of the fitted identity.
void write_expression(const fs::path& out, const Identity& id, const std::string& name) {
  IctModelOptions o;
  o.identity_modes = 0;
  o.expressions = {name};
  const FaceModel m = read_ict_face_model(test::data_path("ict-facekit/FaceXModel"), o);
  Mesh e = id.neutral;
  for (Index v = 0; v < e.vertex_count(); ++v) {
    for (int a = 0; a < 3; ++a) e.positions(v, a) += m.expression_deltas()(3 * v + a, 0);
  }
  write_obj(out, e);
}

// A fitted identity rendered frontally at 256 px, neutral and blinking (eyeBlink_L + eyeBlink_R = 1):
// the open eyes' pixels inside their grown lid polygons, none at the blink (test/eye_pixels.h).
void expect_clean_eyes(const fs::path& identity, const fs::path& tmp) {
  const std::string ict = test::data_path("ict-facekit/FaceXModel").string();
  const std::vector<std::string> common = {"--size", "256", "--spp", "1", "--min-spp", "1", "--subdivision", "2", "--quiet"};
  for (const bool blink : {false, true}) {
    const fs::path out = tmp / (blink ? "eyes_blink" : "eyes_open");
    std::vector<std::string> args = {"render", "--identity", identity.string(), "--model", ict, "-o", out.string()};
    if (blink) {
      args.insert(args.end(), {"--shapes", "eyeBlink_L+eyeBlink_R"});
    } else {
      args.insert(args.end(), {"--expression", (identity / "neutral.obj").string()});
    }
    args.insert(args.end(), common.begin(), common.end());
    const auto r = test::run_furrow(args);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const Image8 seg = read_image8(out / "seg.png");
    std::vector<Eigen::Vector2d> landmarks;
    std::ifstream in(out / "ldmks.txt");
    for (double x, y; in >> x >> y;) landmarks.emplace_back(x, y);
    ASSERT_GE(landmarks.size(), 68u);
    const test::EyePixels eyes = test::count_eye_pixels(seg.pixels, static_cast<int>(seg.width), static_cast<int>(seg.height), landmarks);
    std::printf("[cli fit] %s %s: %d eye pixels inside the lids, %d outside\n", identity.filename().c_str(),
                blink ? "blinking" : "open", eyes.inside, eyes.outside);
    if (blink) {
      EXPECT_EQ(eyes.total(), 0) << identity << ": the eyeball shows through the closed lids";
    } else {
      EXPECT_GT(eyes.inside, 40) << identity << ": the open eyes show";
      EXPECT_EQ(eyes.outside, 0) << identity << ": eye pixels outside the lids' landmark polygons";
    }
  }
}

TEST(CliFit, JamesBecomesAnIdentityThatSynthAccepts) {
  test::TempDir tmp;
  const fs::path out = tmp / "james";
  const auto r = test::run_furrow(args_with(
      {"fit", "--model", test::data_path("ict-facekit/FaceXModel").string(), "--scan",
       test::data_path("james-menpo3d/james.obj").string(), "--landmarks", test::data_path("james-menpo3d/james.ljson").string(),
       "--texture", test::data_path("james-menpo3d/james.jpg").string(), "--scan-units", "mm", "--previews", "-o", out.string()},
      kQuick));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  const Identity id = load_identity(out);
  EXPECT_EQ(id.neutral.vertex_count(), 26719);
  EXPECT_FALSE(id.has_wrinkle_maps);
  EXPECT_EQ(id.maps.albedo_neutral.width, 256);
  EXPECT_EQ(id.uv_materials, std::vector<std::string>{"M_Face"});
  // The manifest names the mesh inside the directory, so the directory can move.
  const auto manifest = nlohmann::json::parse(test::read_text(out / "identity.json"));
  EXPECT_EQ(manifest["neutral_mesh"], "neutral.obj");
  const auto& p = manifest["provenance"];
  EXPECT_EQ(p["landmarks"]["kind"], "file");
  EXPECT_EQ(p["identity_coefficients"].size(), 6u);
  const double after = p["scan_to_fit"]["after"]["mean_mm"].get<double>();
  const double before = p["scan_to_fit"]["before"]["mean_mm"].get<double>();
  EXPECT_LT(after, 1.0);
  EXPECT_LT(after, before);
  EXPECT_LT(p["landmark_error"]["after"]["mean_mm"].get<double>(), p["landmark_error"]["before"]["mean_mm"].get<double>());
  EXPECT_LT(p["landmark_error_inner"]["after"]["mean_mm"].get<double>(), 3.5);
  // The albedo is the scan's skin, not a flat fill: it varies and is mostly sampled.
  const auto& tt = p["texture_transfer"];
  EXPECT_GT(tt["projected_texels"].get<double>(), 0.5 * tt["layout_texels"].get<double>());
  for (const char* f : {"before.png", "after.png", "albedo_on_fit.png", "tension_jawOpen.png", "scan.png"}) {
    EXPECT_TRUE(fs::exists(out / "previews" / f)) << f;
  }
  // furrow synth takes it.
  write_expression(tmp / "jawOpen.obj", id, "jawOpen");
  const auto s = test::run_furrow({"synth", "--identity", out.string(), "--expression", (tmp / "jawOpen.obj").string(), "-o",
                                   (tmp / "frame").string()});
  ASSERT_EQ(s.exit_code, 0) << s.err;
  EXPECT_TRUE(fs::exists(tmp / "frame" / "albedo.png"));
  // Without --force the output is not overwritten.
  const auto again = test::run_furrow(args_with({"fit", "--model", test::data_path("ict-facekit/FaceXModel").string(), "--scan",
                                                 test::data_path("james-menpo3d/james.obj").string(), "--landmarks",
                                                 test::data_path("james-menpo3d/james.ljson").string(), "-o", out.string()},
                                                kQuick));
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_NE(again.err.find("already exists"), std::string::npos) << again.err;
  expect_clean_eyes(out, tmp.path());
}

TEST(CliFit, LeePerrySmithWithDetectedLandmarksAndDisplacement) {
  test::TempDir tmp;
  const fs::path out = tmp / "lps";
  const auto r = test::run_furrow(args_with(
      {"fit", "--model", test::data_path("ict-facekit/FaceXModel").string(), "--scan",
       test::data_path("lee-perry-smith/derived/LeePerrySmith.obj").string(), "--detect-landmarks", "--texture",
       test::data_path("lee-perry-smith/Map-COL.jpg").string(), "--displacement",
       test::data_path("lee-perry-smith/Infinite-Level_02_Disp_NoSmoothUV-4096.jpg").string(), "--displacement-mid-level",
       "0.5", "--displacement-scale", "0.02", "--flip-texture-v", "-o", out.string()},
      kQuick));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Identity id = load_identity(out);
  const auto p = nlohmann::json::parse(id.provenance);
  EXPECT_EQ(p["landmarks"]["kind"], "detected");
  EXPECT_LT(p["scan_to_fit"]["after"]["mean_mm"].get<double>(), 1.5);
  EXPECT_LT(p["scan_to_fit"]["after"]["mean_mm"].get<double>(), 0.6 * p["scan_to_fit"]["before"]["mean_mm"].get<double>());
  EXPECT_EQ(id.displacement_units, "cm");
  // The displacement carries the scan's detail: not all zero, and small next to the head.
  float lo = 0, hi = 0;
  for (float v : id.maps.displacement_neutral.pixels) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  EXPECT_LT(lo, 0.0f);
  EXPECT_GT(hi, 0.0f);
  EXPECT_LT(hi - lo, 1.0f);
  expect_clean_eyes(out, tmp.path());
}

// The accuracy docs/fitting.md#results states (means / 95th percentiles of the scan-to-fit distance,
// mm, 2026-12-20), at the settings its commands use (the defaults; --previews only draws). A fit
// more than 10 % away from them, better or worse, means the docs no longer describe furrow fit.
TEST(CliFit, DocumentedAccuracyAtTheDocumentedSettings) {
  struct Documented {
    const char* name;
    std::vector<std::string> args;
    double mean_mm, p95_mm;
  };
  const std::string model = test::data_path("ict-facekit/FaceXModel").string();
  const std::vector<Documented> scans = {
      {"James",
       {"--scan", test::data_path("james-menpo3d/james.obj").string(), "--landmarks",
        test::data_path("james-menpo3d/james.ljson").string(), "--texture", test::data_path("james-menpo3d/james.jpg").string(),
        "--scan-units", "mm"},
       0.44, 1.44},
      {"Lee Perry-Smith",
       {"--scan", test::data_path("lee-perry-smith/derived/LeePerrySmith.obj").string(), "--detect-landmarks", "--texture",
        test::data_path("lee-perry-smith/Map-COL.jpg").string(), "--flip-texture-v", "--displacement",
        test::data_path("lee-perry-smith/Infinite-Level_02_Disp_NoSmoothUV-4096.jpg").string(), "--displacement-mid-level",
        "0.5", "--displacement-scale", "0.02"},
       1.28, 1.50},
  };
  for (const Documented& d : scans) {
    test::TempDir tmp;
    std::vector<std::string> args = {"fit", "--model", model};
    args.insert(args.end(), d.args.begin(), d.args.end());
    args.insert(args.end(), {"--quiet", "-o", (tmp / "fit").string()});
    const auto r = test::run_furrow(args);
    ASSERT_EQ(r.exit_code, 0) << d.name << ": " << r.err;
    const auto p = nlohmann::json::parse(test::read_text(tmp / "fit" / "identity.json"))["provenance"]["scan_to_fit"]["after"];
    const double mean = p["mean_mm"].get<double>(), p95 = p["p95_mm"].get<double>();
    std::printf("[fit accuracy] %s: %.3f / %.3f mm (documented %.2f / %.2f)\n", d.name, mean, p95, d.mean_mm, d.p95_mm);
    EXPECT_NEAR(mean, d.mean_mm, 0.1 * d.mean_mm) << d.name << ": scan-to-fit mean, mm";
    EXPECT_NEAR(p95, d.p95_mm, 0.1 * d.p95_mm) << d.name << ": scan-to-fit 95th percentile, mm";
  }
}

// Synthetic expression scans of the fitted James (generated data: his own scan mesh carried by the
// ICT-FaceKit expressions added to his fit, fit/synthetic_scan.h) through fit-expressions, then
// build-maps.
TEST(CliFit, ExpressionScansBecomeAnExpressionListThatBuildMapsTakes) {
  test::TempDir tmp;
  const fs::path james = tmp / "james";
  const std::string ict = test::data_path("ict-facekit/FaceXModel").string();
  const std::string jpg = test::data_path("james-menpo3d/james.jpg").string();
  test::expect_ok(test::run_furrow(args_with({"fit", "--model", ict, "--scan", test::data_path("james-menpo3d/james.obj").string(),
                                              "--landmarks", test::data_path("james-menpo3d/james.ljson").string(), "--texture",
                                              jpg, "--scan-units", "mm", "-o", james.string()},
                                             kQuick)));
  const Identity id = load_identity(james);
  const auto prov = nlohmann::json::parse(test::read_text(james / "identity.json"))["provenance"];
  Similarity to_model;
  to_model.scale = prov["scan_to_model"]["scale"].get<double>();
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) to_model.rotation(i, k) = prov["scan_to_model"]["rotation"][i][k].get<double>();
    to_model.translation[i] = prov["scan_to_model"]["translation"][i].get<double>();
  }
  Mesh raw = weld_by_position(read_obj(test::data_path("james-menpo3d/james.obj"))).mesh;
  const SurfaceAttachment attach(id.neutral, to_model.apply_float(raw.positions));
  IctModelOptions o;
  o.identity_modes = 0;
  o.expressions = {"browDown_L", "browDown_R", "mouthSmile_L", "mouthSmile_R"};
  const FaceModel m = read_ict_face_model(ict, o);
  const std::vector<Index> lm_vertices = read_vertex_mask(test::ict_path("vertex_indices.json"), "idx_to_landmark_verts");
  const std::vector<std::pair<std::string, VectorXf>> poses = {{"frown", (VectorXf(4) << 1, 1, 0, 0).finished()},
                                                               {"smile", (VectorXf(4) << 0, 0, 0.8f, 0.8f).finished()}};
  const Similarity to_scan = to_model.inverse();
  std::vector<std::string> args = {"fit-expressions", "--identity", james.string(), "--model", ict, "--scan-units", "mm",
                                   "--quiet", "-o", (tmp / "expressions").string(), "--scans"};
  std::vector<std::string> landmarks = {"--landmarks"}, textures = {"--textures"};
  for (const auto& [name, w] : poses) {
    const MatrixX3fR truth = m.apply_to(id.neutral.positions, VectorXf::Zero(0), w);
    Mesh scan = raw;
    scan.positions = to_scan.apply_float(attach.carry(truth));
    write_obj(tmp / (name + ".obj"), scan);
    std::string lm = "[";
    for (int l = 0; l < 68; ++l) {
      const Eigen::Vector3d p = to_scan.apply(truth.row(lm_vertices[static_cast<std::size_t>(l)]).cast<double>().transpose());
      lm += (l ? ",[" : "[") + std::to_string(p.x()) + "," + std::to_string(p.y()) + "," + std::to_string(p.z()) + "]";
    }
    test::write_text(tmp / (name + ".json"), lm + "]");
    args.push_back((tmp / (name + ".obj")).string());
    landmarks.push_back((tmp / (name + ".json")).string());
    textures.push_back(jpg);
  }
  // And the neutral scan itself, with its own (menpo) landmarks: no expression at all.
  args.push_back(test::data_path("james-menpo3d/james.obj").string());
  landmarks.push_back(test::data_path("james-menpo3d/james.ljson").string());
  textures.push_back(jpg);
  args.insert(args.end(), landmarks.begin(), landmarks.end());
  args.insert(args.end(), textures.begin(), textures.end());
  test::expect_ok(test::run_furrow(args));
  const fs::path out = tmp / "expressions";
  const auto report = nlohmann::json::parse(test::read_text(out / "fit_report.json"));
  EXPECT_EQ(report["made_by"], "furrow fit-expressions");
  ASSERT_EQ(report["expressions"].size(), 3u);
  // The neutral scan as an expression: its landmarks' convention (menpo's jaw sits lower than
  // ICT-FaceKit's) and the neutral fit's own misfit are held out, so nothing moves.
  const auto& itself = report["expressions"][2];
  EXPECT_EQ(itself["name"], "james");
  for (const auto& [shape, w] : itself["weights"].items()) EXPECT_LT(w.get<double>(), 0.05) << shape;
  EXPECT_LT(itself["tension_sensitivity"]["mean"].get<double>(), 0.005);
  const auto& frown = report["expressions"][0];
  const auto& smile = report["expressions"][1];
  EXPECT_EQ(frown["name"], "frown");
  EXPECT_NEAR(frown["weights"].value("browDown_L", 0.0), 1.0, 0.15) << frown["weights"].dump();
  EXPECT_NEAR(frown["weights"].value("browDown_R", 0.0), 1.0, 0.15) << frown["weights"].dump();
  EXPECT_NEAR(smile["weights"].value("mouthSmile_L", 0.0), 0.8, 0.15) << smile["weights"].dump();
  EXPECT_LT(smile["scan_to_fit"]["mean_mm"].get<double>(), smile["scan_to_neutral"]["mean_mm"].get<double>());
  EXPECT_LT(smile["tension_sensitivity"]["mean"].get<double>(), 0.02);
  // Outside the coarse mask (furrow's expression area: the face and the neck) the textures are the
  // neutral's, inside they are the scan's.
  const ImageF coarse = read_image(out / "coarse_mask.png", ColorSpace::data);
  const ImageF neutral_albedo = read_image(james / "albedo_neutral.png", ColorSpace::srgb);
  const ImageF smile_albedo = read_image(out / "smile.albedo.png", ColorSpace::srgb);
  ASSERT_EQ(coarse.width, neutral_albedo.width);
  std::size_t kept = 0, outside_differs = 0, inside_differs = 0;
  for (std::size_t p = 0; p < coarse.pixels.size(); ++p) {
    bool differs = false;
    for (int c = 0; c < 3; ++c) differs |= smile_albedo.pixels[3 * p + c] != neutral_albedo.pixels[3 * p + c];
    if (coarse.pixels[p] > 0.5f) {
      ++kept;
      inside_differs += differs;
    } else {
      outside_differs += differs;
    }
  }
  EXPECT_GT(kept, coarse.pixels.size() / 5);
  EXPECT_LT(kept, coarse.pixels.size() * 9 / 10);  // the ears, the sides behind them, the mouth socket are out
  EXPECT_EQ(outside_differs, 0u);
  EXPECT_GT(inside_differs, kept / 4) << "the smile's own texture inside";
  const ExpressionSet set = load_expression_set(out / "expressions.json");
  ASSERT_EQ(set.expressions.size(), 3u);
  EXPECT_EQ(read_obj(set.expressions[1].mesh).vertex_count(), 26719);
  EXPECT_EQ(read_image(set.expressions[1].albedo, ColorSpace::srgb).width, id.maps.albedo_neutral.width);
  test::expect_ok(test::run_furrow({"build-maps", "--neutral", james.string(), "--expressions", (out / "expressions.json").string(),
                                    "--quiet", "-o", (tmp / "james_maps").string()}));
  EXPECT_TRUE(load_identity(tmp / "james_maps").has_wrinkle_maps);
  // Bad input: one line, nothing written.
  test::expect_rejected("fit-expressions",
                        {"--identity", james.string(), "--model", ict, "--scans", (tmp / "frown.obj").string(), (tmp / "smile.obj").string(),
                         "--landmarks", (tmp / "frown.json").string()},
                        tmp / "bad", 1, "--landmarks names 1 files for 2 scans");
  test::expect_rejected("fit-expressions",
                        {"--identity", (tmp / "james_maps").string(), "--model", ict, "--scans", (tmp / "frown.obj").string(),
                         "--landmarks", (tmp / "frown.json").string()},
                        tmp / "bad", 1, "was not made by furrow fit");
}

TEST(CliFit, BadInputWritesNothing) {
  test::TempDir tmp;
  const fs::path out = tmp / "out";
  const std::string model = test::data_path("ict-facekit/FaceXModel").string();
  const std::string james = test::data_path("james-menpo3d/james.obj").string();
  const std::string ljson = test::data_path("james-menpo3d/james.ljson").string();
  test::write_text(tmp / "nofaces.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  test::write_text(tmp / "twelve.json", "[[0,0,0],[1,0,0],[0,1,0],[0,0,1],[1,1,0],[1,0,1],[0,1,1],[1,1,1],[2,0,0],[0,2,0],[0,0,2],[2,2,2]]");
  // A model folder whose identity mode has another vertex count than its neutral.
  const fs::path bad_model = tmp / "badmodel";
  fs::create_directories(bad_model);
  write_obj(bad_model / "generic_neutral_mesh.obj", make_grid(4, 4, 1, 1));
  write_obj(bad_model / "identity000.obj", make_grid(3, 3, 1, 1));
  test::write_text(bad_model / "vertex_indices.json", R"({"expressions": []})");
  // A model folder that does not name its landmark vertices.
  const fs::path no_landmarks = tmp / "nolandmarks";
  fs::create_directories(no_landmarks);
  write_obj(no_landmarks / "generic_neutral_mesh.obj", make_grid(4, 4, 1, 1));
  write_obj(no_landmarks / "identity000.obj", make_grid(4, 4, 1.1f, 1));
  struct Case {
    std::vector<std::string> args;
    int code;
    std::string message;
  };
  for (const Case& c : std::vector<Case>{
           {{"--model", model, "--scan", (tmp / "nofaces.obj").string(), "--landmarks", ljson}, 1, "nofaces.obj: the file defines no faces"},
           {{"--model", model, "--scan", james, "--landmarks", (tmp / "twelve.json").string()}, 1,
            "landmarks: expected 68 points (iBUG order), found 12"},
           {{"--model", bad_model.string(), "--scan", james, "--landmarks", ljson}, 1,
            "identity000.obj has 16 vertices; the neutral generic_neutral_mesh.obj has 25"},
           {{"--model", no_landmarks.string(), "--scan", james, "--landmarks", ljson}, 1, "has no vertex_indices.json"},
           {{"--model", model, "--scan", james}, 1, "pass exactly one of --landmarks FILE and --detect-landmarks"},
           {{"--model", model, "--scan", james, "--detect-landmarks"}, 1, "--detect-landmarks renders the scan with its texture"},
           {{"--model", model, "--scan", james, "--landmarks", ljson, "--stiffness", "5,x"}, 1, "--stiffness '5,x'"},
           {{"--model", model, "--scan", (tmp / "none.obj").string(), "--landmarks", ljson}, 2, "no such file"},
       }) {
    test::expect_rejected("fit", c.args, out, c.code, c.message);
  }
  // Nothing else appeared next to the output (no temporary folder left behind).
  EXPECT_EQ(tmp.entries(), (std::vector<std::string>{"badmodel", "nofaces.obj", "nolandmarks", "twelve.json"}));
}

}  // namespace
}  // namespace furrow
