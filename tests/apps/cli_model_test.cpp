// furrow sample through the CLI: meshes with the model's UVs and a JSON of coefficients, the same
// bytes for the same seed, replay of the facecap capture on ICT-FaceKit, and bad input that writes
// nothing.
#include "support/test_data.h"

#include <furrow/geometry/primitives.h>
#include <furrow/io/face_model_io.h>
#include <furrow/io/obj.h>
#include <furrow/model/face_model.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace furrow {
namespace {
namespace fs = std::filesystem;

// A small model in ICT-FaceKit's folder layout: a grid with 2 identity modes and 3 expressions.
struct GridModel {
  test::TempDir tmp;
  fs::path dir = tmp / "model";
  Mesh neutral = make_grid(8, 8, 2.0f, 2.0f);
  GridModel() {
    fs::create_directories(dir);
    write_obj(dir / "generic_neutral_mesh.obj", neutral);
    auto shape = [&](const std::string& name, float dx, float dz) {
      Mesh s = neutral;
      for (Index v = 0; v < s.vertex_count(); ++v) {
        s.positions(v, 0) += dx * s.positions(v, 0);
        s.positions(v, 2) += dz * (s.positions(v, 0) > 0 ? 1.0f : 0.2f);
      }
      write_obj(dir / (name + ".obj"), s);
    };
    shape("identity000", 0.1f, 0.0f);
    shape("identity001", -0.05f, 0.05f);
    shape("eyeBlink_L", 0.0f, 0.3f);
    shape("eyeBlink_R", 0.0f, -0.3f);
    shape("jawOpen", 0.2f, 0.1f);
    test::write_text(dir / "vertex_indices.json", R"({"expressions": ["eyeBlink_L", "eyeBlink_R", "jawOpen"]})");
  }
};

TEST(CliSample, WritesMeshesAndCoefficientsThatReproduceThem) {
  GridModel g;
  const fs::path out = g.tmp / "out";
  const auto r = test::run_furrow({"sample", "--model", g.dir.string(), "--count", "5", "--seed", "11", "--contact-sheet",
                                   "-o", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::TempDir::entries_of(out),
            (std::vector<std::string>{"contact_sheet.png", "sample_000000.obj", "sample_000001.obj", "sample_000002.obj",
                                      "sample_000003.obj", "sample_000004.obj", "samples.json"}));
  const auto j = nlohmann::json::parse(test::read_text(out / "samples.json"));
  EXPECT_EQ(j["seed"].get<int>(), 11);
  EXPECT_EQ(j["model"]["expression_names"].size(), 3u);
  ASSERT_EQ(j["samples"].size(), 5u);
  const FaceModel model = read_ict_face_model(g.dir);
  for (const auto& s : j["samples"]) {
    VectorXf id(2), ex(3);
    for (int k = 0; k < 2; ++k) id[k] = s["identity"][k].get<float>();
    for (int k = 0; k < 3; ++k) ex[k] = s["expression"][k].get<float>();
    EXPECT_LE(std::abs(id[0]), 3.0f);
    // The mesh is the model evaluated at the written coefficients, with the model's faces and UVs.
    const Mesh m = read_obj(out / s["mesh"].get<std::string>());
    EXPECT_EQ(m.positions, model.evaluate(id, ex));
    EXPECT_TRUE(same_faces(m, g.neutral));
    EXPECT_EQ(m.uvs, g.neutral.uvs);
    EXPECT_EQ(m.face_uvs, g.neutral.face_uvs);
    EXPECT_TRUE(s["pose"].contains("yaw_deg"));
    EXPECT_EQ(s["pose"]["rotation"].size(), 3u);
  }
}

TEST(CliSample, SameSeedSameBytesAndShardsAgree) {
  GridModel g;
  const auto a = g.tmp / "a", b = g.tmp / "b", c = g.tmp / "c";
  ASSERT_EQ(test::run_furrow({"sample", "--model", g.dir.string(), "--count", "4", "--seed", "3", "-o", a.string()}).exit_code, 0);
  ASSERT_EQ(test::run_furrow({"sample", "--model", g.dir.string(), "--count", "4", "--seed", "3", "-o", b.string()}).exit_code, 0);
  for (const auto& f : test::TempDir::entries_of(a)) EXPECT_EQ(test::read_text(a / f), test::read_text(b / f)) << f;
  // Sample 2 of a shard that starts at 2 is sample 2 of the whole run.
  ASSERT_EQ(test::run_furrow({"sample", "--model", g.dir.string(), "--count", "2", "--first", "2", "--seed", "3", "-o",
                              c.string()}).exit_code, 0);
  EXPECT_EQ(test::read_text(c / "sample_000002.obj"), test::read_text(a / "sample_000002.obj"));
  // Another seed, other faces.
  const auto d = g.tmp / "d";
  ASSERT_EQ(test::run_furrow({"sample", "--model", g.dir.string(), "--count", "1", "--seed", "4", "-o", d.string()}).exit_code, 0);
  EXPECT_NE(test::read_text(d / "sample_000000.obj"), test::read_text(a / "sample_000000.obj"));
}

TEST(CliSample, BadInputWritesNothing) {
  GridModel g;
  const fs::path out = g.tmp / "out";
  struct Case {
    std::vector<std::string> args;
    int code;
    std::string message;
  };
  const std::string model = g.dir.string();
  // A model folder with a mismatched shape, and one missing a listed file.
  const fs::path bad = g.tmp / "bad", missing = g.tmp / "missing";
  fs::copy(g.dir, bad);
  write_obj(bad / "jawOpen.obj", make_grid(5, 5, 1, 1), Overwrite::allow);
  fs::copy(g.dir, missing);
  fs::remove(missing / "eyeBlink_R.obj");
  for (const Case& c : std::vector<Case>{
           {{"--model", bad.string()}, 1, "jawOpen.obj has 36 vertices; the neutral generic_neutral_mesh.obj has 81"},
           {{"--model", missing.string()}, 1, "expression 'eyeBlink_R' (listed in vertex_indices.json) has no file"},
           {{"--model", (g.tmp / "nope").string()}, 2, "does not exist"},
           {{"--model", model, "--count", "0"}, 1, "--count must be 1 to 1000000"},
           {{"--model", model, "--identity-truncation", "0"}, 1, "--identity-truncation must be > 0"},
           {{"--model", model, "--frames", "0:3"}, 1, "--frames needs --replay"},
           {{"--model", model, "--replay", (g.tmp / "none.json").string()}, 2, "does not exist"},
       }) {
    test::expect_rejected("sample", c.args, out, c.code, c.message);
  }
  // A capture whose rows do not match its names; a capture with no name the model has.
  test::write_text(g.tmp / "short.json", R"({"target_names": ["jawOpen", "eyeBlink_L"], "weights": [[0.5, 0.1], [0.2]]})");
  auto r = test::run_furrow({"sample", "--model", model, "--replay", (g.tmp / "short.json").string(), "-o", out.string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("frame 1 has 1 weights; 'target_names' has 2"), std::string::npos) << r.err;
  test::write_text(g.tmp / "other.json", R"({"target_names": ["smile"], "weights": [[0.5]]})");
  r = test::run_furrow({"sample", "--model", model, "--replay", (g.tmp / "other.json").string(), "-o", out.string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("none of its 1 blendshape names matches"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  // No overwrite without --force; with it the folder is replaced.
  fs::create_directories(out);
  test::write_text(out / "keep.txt", "x");
  r = test::run_furrow({"sample", "--model", model, "-o", out.string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("already exists; pass --force"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(out / "keep.txt"));
  // --force replaces only a folder furrow made, and only its files: this one is the user's
  r = test::run_furrow({"sample", "--model", model, "--force", "-o", out.string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("was not made by furrow"), std::string::npos) << r.err;
  EXPECT_EQ(test::read_text(out / "keep.txt"), "x");
  fs::remove_all(out);
  test::expect_ok(test::run_furrow({"sample", "--model", model, "--count", "3", "-o", out.string()}));
  test::expect_ok(test::run_furrow({"sample", "--model", model, "--force", "-o", out.string()}));
  EXPECT_TRUE(fs::exists(out / "sample_000000.obj"));
  EXPECT_FALSE(fs::exists(out / "sample_000002.obj")) << "the old output's files are gone";
}

TEST(CliSample, IctFaceKitSamplesAndFacecapReplay) {
  test::TempDir tmp;
  const fs::path ict = test::data_path("ict-facekit/FaceXModel");
  auto r = test::run_furrow({"sample", "--model", ict.string(), "--count", "2", "--seed", "5", "-o", (tmp / "s").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Mesh neutral = read_obj(ict / "generic_neutral_mesh.obj");
  const Mesh s0 = read_obj(tmp / "s" / "sample_000000.obj");
  EXPECT_TRUE(same_faces(s0, neutral));
  EXPECT_EQ(s0.uvs, neutral.uvs);
  EXPECT_NE(s0.positions, neutral.positions);

  // facecap's capture on ICT-FaceKit: frames 100-102, ARKit names mapped (tongueOut dropped).
  const fs::path anim = test::data_path("facecap/derived/facecap_animation.json");
  r = test::run_furrow({"sample", "--model", ict.string(), "--replay", anim.string(), "--frames", "100:103", "-o",
                        (tmp / "r").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::TempDir::entries_of(tmp / "r"),
            (std::vector<std::string>{"frame_0100.obj", "frame_0101.obj", "frame_0102.obj", "frames.json"}));
  const auto j = nlohmann::json::parse(test::read_text(tmp / "r" / "frames.json"));
  EXPECT_EQ(j["replay"]["unmapped_source"], nlohmann::json::array({"tongueOut"}));
  const auto& f = j["frames"][0];
  EXPECT_EQ(f["frame"].get<int>(), 100);
  // Frame 100 of the capture has browInnerUp 0.9647: both of ICT's split brow shapes get it.
  EXPECT_FLOAT_EQ(f["active_expressions"]["browInnerUp_L"].get<float>(), 0.9647f);
  EXPECT_FLOAT_EQ(f["active_expressions"]["browInnerUp_R"].get<float>(), 0.9647f);
  EXPECT_EQ(f["capture_head_rotation_xyzw"].size(), 4u);
  const Mesh fr = read_obj(tmp / "r" / "frame_0100.obj");
  EXPECT_TRUE(same_faces(fr, neutral));
  // The open jaw of that frame moves the chin down by centimetres.
  EXPECT_GT((fr.positions - neutral.positions).cwiseAbs().maxCoeff(), 1.0f);
}

// All 100 identity modes (../shared's derived .npy): every sample draws 100 identity coefficients,
// and the model's 100 modes are named in the output.
TEST(CliSample, IctFaceKitWithTheHundredModeFile) {
  test::TempDir tmp;
  const fs::path ict = test::data_path("ict-facekit/FaceXModel");
  const fs::path modes = test::data_path("ict-facekit/derived/identity_modes_100.npy");
  auto r = test::run_furrow({"sample", "--model", ict.string(), "--identity-modes", modes.string(), "--count", "2",
                             "--seed", "5", "--quiet", "-o", (tmp / "s").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(test::read_text(tmp / "s" / "samples.json"));
  EXPECT_EQ(j["model"]["identity_names"].size(), 100u);
  EXPECT_NE(j["model"]["source"].get<std::string>().find("100 identity modes from"), std::string::npos);
  ASSERT_EQ(j["samples"].size(), 2u);
  const auto& beta = j["samples"][0]["identity"];
  ASSERT_EQ(beta.size(), 100u);
  int nonzero = 0;
  for (const auto& b : beta) nonzero += b.get<double>() != 0.0;
  EXPECT_GT(nonzero, 90) << "N(0, 1) per mode";
  // Only for an ICT-FaceKit folder; a file of another mesh is named.
  r = test::run_furrow({"sample", "--model", test::data_path("facecap/derived/facecap_decoded.glb").string(),
                        "--identity-modes", modes.string(), "-o", (tmp / "g").string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("only for an ICT-FaceKit model folder"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(tmp / "g"));
}

}  // namespace
}  // namespace furrow
