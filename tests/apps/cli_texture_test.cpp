// furrow make-fixture-identity, furrow synth and furrow bake through the CLI, with their bad input.
#include "support/csv.h"
#include "support/test_data.h"

#include <furrow/io/image_io.h>
#include <furrow/io/obj.h>
#include <furrow/geometry/primitives.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace furrow {
namespace {
namespace fs = std::filesystem;

struct GridIdentity {
  test::TempDir tmp;
  fs::path mesh = tmp / "grid.obj", squeezed = tmp / "squeezed.obj", id = tmp / "id";
  GridIdentity() {
    const Mesh g = make_grid(12, 12, 2.0f, 2.0f);
    write_obj(mesh, g);
    Mesh s = g;
    for (Index v = 0; v < s.vertex_count(); ++v) s.positions(v, 0) *= s.positions(v, 0) < 0 ? 0.7f : 1.3f;
    write_obj(squeezed, s);
    const auto r = test::run_furrow({"make-fixture-identity", "--mesh", mesh.string(), "--size", "64", "-o", id.string()});
    EXPECT_EQ(r.exit_code, 0) << r.err;
  }
};

TEST(CliSynth, WritesTheFrameMapsAndTheNeutralIsUnchanged) {
  GridIdentity g;
  auto r = test::run_furrow({"synth", "--identity", g.id.string(), "--expression", g.squeezed.string(), "--strength", "3",
                             "-o", (g.tmp / "out").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"albedo.png", "displacement.exr", "w_compress.png", "w_expand.png", "weights.png", "frame.json"}) {
    EXPECT_TRUE(fs::exists(g.tmp / "out" / f)) << f;
  }
  const auto meta = nlohmann::json::parse(test::read_text(g.tmp / "out" / "frame.json"));
  EXPECT_EQ(meta["map_origin"]["neutral"], "fixture");
  EXPECT_EQ(meta["map_origin"]["wrinkles"], "fixture");
  EXPECT_GT(meta["compressed_texels"].get<int>(), 100);
  EXPECT_GT(meta["expanded_texels"].get<int>(), 100);

  // The neutral mesh as the expression: the albedo file is the identity's neutral, byte for byte.
  r = test::run_furrow({"synth", "--identity", g.id.string(), "--expression", g.mesh.string(), "-o",
                        (g.tmp / "neutral").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image8 a = read_image8(g.tmp / "neutral" / "albedo.png"), b = read_image8(g.id / "albedo_neutral.png");
  EXPECT_EQ(a.pixels, b.pixels);
  EXPECT_EQ(read_image(g.tmp / "neutral" / "displacement.exr", ColorSpace::data).pixels,
            read_image(g.id / "displacement_neutral.exr", ColorSpace::data).pixels);
}

TEST(CliSynth, TheIdentitysRecordedTensionIsTheDefault) {
  GridIdentity g;
  // Without a "tension" section: the add-on's defaults. With one: its settings, which equal the
  // same values given as flags; a flag overrides it and the record says so.
  auto run = [&](const std::string& out, std::vector<std::string> extra) {
    std::vector<std::string> a = {"synth", "--identity", g.id.string(), "--expression", g.squeezed.string(), "-o",
                                  (g.tmp / out).string()};
    a.insert(a.end(), extra.begin(), extra.end());
    test::expect_ok(test::run_furrow(a));
    return nlohmann::json::parse(test::read_text(g.tmp / out / "frame.json"));
  };
  nlohmann::json j = run("plain", {});
  EXPECT_EQ(j["tension_record"]["source"], "add-on defaults");
  EXPECT_EQ(j["tension"]["strength"], 1.0);
  run("flags", {"--strength", "3.5", "--compress-iterations", "1"});
  auto m = nlohmann::json::parse(test::read_text(g.id / "identity.json"));
  m["tension"] = {{"strength", 3.5}, {"compress_iterations", 1}};
  test::write_text(g.id / "identity.json", m.dump());
  j = run("recorded", {});
  EXPECT_EQ(j["tension_record"]["source"], "identity");
  EXPECT_EQ(j["tension_record"]["overridden"].size(), 0u);
  EXPECT_EQ(j["tension"]["strength"], 3.5);
  EXPECT_EQ(j["tension"]["compress_iterations"], 1);
  for (const char* f : {"w_compress.exr", "w_expand.exr", "displacement.exr"})
    EXPECT_EQ(test::read_text(g.tmp / "recorded" / f), test::read_text(g.tmp / "flags" / f)) << f;
  j = run("override", {"--strength", "1"});
  EXPECT_EQ(j["tension"]["strength"], 1.0);
  EXPECT_EQ(j["tension"]["compress_iterations"], 1);
  EXPECT_EQ(j["tension_record"]["overridden"], nlohmann::json::array({"strength"}));
  EXPECT_EQ(j["tension_record"]["identity_settings"]["strength"], 3.5);
  EXPECT_NE(test::read_text(g.tmp / "override" / "w_compress.exr"), test::read_text(g.tmp / "recorded" / "w_compress.exr"));
}

TEST(CliSynth, BadInputWritesNothing) {
  GridIdentity g;
  const auto other = g.tmp / "other.obj";
  write_obj(other, make_grid(5, 5, 1, 1));
  struct Case {
    std::vector<std::string> args;
    int code;
    std::string message;
  };
  const std::string out = (g.tmp / "out").string();
  for (const Case& c : std::vector<Case>{
           {{"--identity", (g.tmp / "nope").string(), "--expression", g.mesh.string()}, 2, "does not exist"},
           {{"--identity", g.id.string(), "--expression", other.string()}, 1, "has 36 vertices; identity id has 169"},
           {{"--identity", g.id.string(), "--expression", g.mesh.string(), "--ablation", "wrinkles"}, 1, "unknown ablation"},
           {{"--identity", g.id.string(), "--expression", g.mesh.string(), "--target", "x"}, 1, "need a glTF expression"},
       }) {
    std::vector<std::string> args = {"synth"};
    args.insert(args.end(), c.args.begin(), c.args.end());
    args.push_back("-o");
    args.push_back(out);
    const auto r = test::run_furrow(args);
    EXPECT_EQ(r.exit_code, c.code) << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out));
  }
  // A broken manifest.
  test::write_text(g.id / "identity.json", "{\"furrow_identity\": 1}");
  const auto r = test::run_furrow({"synth", "--identity", g.id.string(), "--expression", g.mesh.string(), "-o", out});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("missing key 'neutral_mesh'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1);
}

TEST(CliSynth, GltfAnimationWritesOneFolderPerFrame) {
  test::TempDir tmp;
  const auto glb = test::data_path("facecap/derived/facecap_decoded.glb");
  auto r = test::run_furrow({"make-fixture-identity", "--mesh", glb.string(), "--size", "128", "-o", (tmp / "fc").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run_furrow({"synth", "--identity", (tmp / "fc").string(), "--expression", glb.string(), "--frames", "100:103",
                        "-o", (tmp / "seq").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::TempDir::entries_of(tmp / "seq"), (std::vector<std::string>{"frame_0000", "frame_0001", "frame_0002"}));
  EXPECT_TRUE(fs::exists(tmp / "seq" / "frame_0002" / "weights.png"));
}

TEST(CliBake, BakesACsvColumn) {
  test::TempDir tmp;
  const Mesh g = make_grid(4, 4, 1.0f, 1.0f);
  write_obj(tmp / "g.obj", g);
  std::string csv = "vertex_index,value,gappy\n";
  for (Index v = 0; v < g.vertex_count(); ++v) {
    csv += std::to_string(v) + "," + std::to_string(g.uvs(v, 0)) + "," + (v % 2 ? "" : "1") + "\n";
  }
  test::write_text(tmp / "v.csv", csv);
  auto r = test::run_furrow({"bake", (tmp / "g.obj").string(), (tmp / "v.csv").string(), "--column", "value", "--size", "32",
                             "-o", (tmp / "m.exr").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const ImageF m = read_image(tmp / "m.exr", ColorSpace::data);
  EXPECT_NEAR(m.at(5, 0, 0), 0.5f / 32, 1e-5f);
  EXPECT_NEAR(m.at(5, 31, 0), 31.5f / 32, 1e-5f);
  r = test::run_furrow({"bake", (tmp / "g.obj").string(), (tmp / "v.csv").string(), "--column", "gappy", "-o",
                        (tmp / "gap.exr").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("is empty; pass --empty-as"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(tmp / "gap.exr"));
  r = test::run_furrow({"bake", (tmp / "g.obj").string(), (tmp / "v.csv").string(), "--column", "nope", "-o",
                        (tmp / "gap.exr").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no column 'nope'"), std::string::npos) << r.err;
  write_obj(tmp / "s.obj", make_uv_sphere(6, 4));
  r = test::run_furrow({"bake", (tmp / "s.obj").string(), (tmp / "v.csv").string(), "-o", (tmp / "x.exr").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no texture coordinates"), std::string::npos) << r.err;
}

// --force replaces only what furrow made (issue #20): `-o . --force` in a folder holding a user's file
// is refused and leaves the file; a user's file inside an old output survives, and the command says
// why it refused; without such files the old output is replaced.
TEST(CliOutputs, ForceNeverDeletesWhatFurrowDidNotMake) {
  GridIdentity g;
  const fs::path work = g.tmp / "work";
  fs::create_directories(work);
  test::write_text(work / "user.txt", "mine");
  test::RunLimits here;
  here.working_dir = work.string();
  auto fixture = [&](const std::string& out, const test::RunLimits& limits = {}) {
    return test::run_furrow({"make-fixture-identity", "--mesh", g.mesh.string(), "--size", "16", "-o", out, "--force"},
                            limits);
  };
  for (const std::string& out : std::vector<std::string>{".", "..", work.string()}) {
    const test::RunResult r = fixture(out, here);
    EXPECT_NE(r.exit_code, 0) << out;
    EXPECT_NE(r.err.find("refusing to replace"), std::string::npos) << r.err;
  }
  EXPECT_EQ(test::TempDir::entries_of(work), (std::vector<std::string>{"user.txt"}));
  EXPECT_EQ(test::read_text(work / "user.txt"), "mine");

  const std::string manifest = test::read_text(g.id / "identity.json");
  ASSERT_EQ(read_image8(g.id / "albedo_neutral.png").width, 64);
  test::write_text(g.id / "notes.txt", "mine too");
  test::RunResult r = fixture(g.id.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("notes.txt"), std::string::npos) << r.err;
  EXPECT_EQ(test::read_text(g.id / "notes.txt"), "mine too");
  EXPECT_EQ(test::read_text(g.id / "identity.json"), manifest) << "the old output is untouched";
  fs::remove(g.id / "notes.txt");
  test::expect_ok(fixture(g.id.string()));
  EXPECT_EQ(read_image8(g.id / "albedo_neutral.png").width, 16) << "replaced: 16 x 16 maps now";
  EXPECT_FALSE(fs::exists(g.id / "notes.txt"));

  // a folder furrow did not make
  fs::create_directories(g.tmp / "theirs");
  r = fixture((g.tmp / "theirs").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("was not made by furrow"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace furrow
