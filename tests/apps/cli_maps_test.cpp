// furrow make-fixture-expressions, build-maps, graft, viz maps through the CLI: the full chain on
// ICT-FaceKit meshes (SPEC sections 4 and 6), and its bad input.
#include "support/test_data.h"

#include <furrow/core/color.h>
#include <furrow/geometry/primitives.h>
#include <furrow/io/identity.h>
#include <furrow/io/image_io.h>
#include <furrow/io/obj.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>

namespace furrow {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kSize = "256";

fs::path ict_obj(const std::string& name) { return test::ict_path(name + ".obj"); }

// The expressions the maps are built from: brows, eyes, nose, mouth and jaw, both sides of some.
const std::vector<std::string> kBuild{"browDown_L",   "browDown_R", "browInnerUp_L", "browInnerUp_R",
                                      "eyeBlink_L",   "eyeSquint_R", "noseSneer_L",  "mouthSmile_L",
                                      "mouthSmile_R", "mouthPucker", "jawOpen",      "cheekPuff_L"};

std::vector<std::string> ict_expressions() {
  std::ifstream in(test::data_path("ict-facekit/FaceXModel/vertex_indices.json"));
  const json j = json::parse(in);
  return j["expressions"].get<std::vector<std::string>>();
}

double distance(const ImageF& a, const ImageF& b, std::size_t texel) {
  double d = 0;
  for (Index c = 0; c < 3; ++c) {
    const double x = a.pixels[texel * a.channels + c] - b.pixels[texel * b.channels + c];
    d += x * x;
  }
  return d;
}

// Built once for the suite: a source identity with maps from 12 labelled fixture expressions, and a
// second ICT identity (identity001's shape, other fixture skin) with neutral maps only.
class MapsChain : public ::testing::Test {
protected:
  static void SetUpTestSuite() {
    tmp_ = new test::TempDir();
    const fs::path neutral = ict_obj("generic_neutral_mesh");
    test::expect_ok(test::run_furrow({"make-fixture-identity", "--mesh", neutral.string(), "--materials", "M_Face", "--size",
                                kSize, "--seed", "3", "--neutral-only", "-o", dir("source_neutral").string()}));
    std::vector<std::string> args{"make-fixture-expressions", "--identity", dir("source_neutral").string(), "-o",
                                  dir("expressions").string(), "--meshes"};
    for (const auto& e : kBuild) args.push_back(ict_obj(e).string());
    test::expect_ok(test::run_furrow(args));
    test::expect_ok(test::run_furrow({"build-maps", "--neutral", dir("source_neutral").string(), "--expressions",
                                (dir("expressions") / "expressions.json").string(), "-o", dir("source").string()}));
    test::expect_ok(test::run_furrow({"make-fixture-identity", "--mesh", ict_obj("identity001").string(), "--materials", "M_Face",
                                "--size", kSize, "--seed", "11", "--neutral-only", "-o", dir("target").string()}));
    test::expect_ok(test::run_furrow({"graft", "--sources", dir("source").string(), "--target", dir("target").string(), "-o",
                                dir("grafted").string()}));
  }
  static void TearDownTestSuite() {
    delete tmp_;
    tmp_ = nullptr;
  }
  static fs::path dir(const std::string& name) { return tmp_->path() / name; }
  static test::TempDir* tmp_;
};
test::TempDir* MapsChain::tmp_ = nullptr;

TEST_F(MapsChain, BuildMapsRecordsItAndEachPatternIsWhereItsExpressionDominates) {
  const Identity id = load_identity(dir("source"));
  EXPECT_TRUE(id.has_wrinkle_maps);
  EXPECT_EQ(id.neutral_origin, MapOrigin::fixture);
  EXPECT_EQ(id.wrinkle_origin, MapOrigin::fixture) << "fixture expressions of a fixture identity";
  const json prov = json::parse(id.provenance);
  EXPECT_EQ(prov["made_by"], "furrow build-maps");
  EXPECT_TRUE(prov["generated_textures"].get<bool>());
  ASSERT_EQ(prov["expressions"].size(), kBuild.size());
  for (const auto& e : prov["expressions"]) {
    EXPECT_GT(e["compressed_vertices"].get<int>() + e["expanded_vertices"].get<int>(), 100) << e["name"];
    const std::string name = e["name"];
    for (const char* kind : {"compress", "expand", "tension"}) {
      EXPECT_TRUE(fs::exists(dir("source") / prov["weight_maps"][name][kind].get<std::string>())) << name << " " << kind;
    }
  }
  // The maps differ from the neutral (a map that is the neutral again is a failure).
  std::size_t changed = 0;
  for (std::size_t i = 0; i < id.maps.albedo_compressed.pixels.size(); ++i) {
    changed += id.maps.albedo_compressed.pixels[i] != id.maps.albedo_neutral.pixels[i];
  }
  EXPECT_GT(changed, id.maps.albedo_neutral.pixels.size() / 4);
  {  // each expression's pattern is in the compressed map where that expression dominates
    const Identity id = load_identity(dir("source"));
    const json prov = json::parse(id.provenance);
    std::vector<ImageF> textures;
    for (const auto& e : kBuild) textures.push_back(read_image(dir("expressions") / (e + ".albedo.png"), ColorSpace::srgb));
    int expressions_seen = 0;
    for (std::size_t j = 0; j < kBuild.size(); ++j) {
      const ImageF w = read_image(dir("source") / prov["weight_maps"][kBuild[j]]["compress"].get<std::string>(), ColorSpace::data);
      // Where expression j has >= 90 % of the softmax weight, the compressed map is its texture (up to
      // the others' 10 % and 8-bit rounding), far closer to it than to the neutral.
      std::size_t dominant = 0;
      double own = 0, to_neutral = 0;
      for (std::size_t i = 0; i < w.pixels.size(); ++i) {
        if (w.pixels[i] < 0.9f) continue;
        ++dominant;
        own += distance(id.maps.albedo_compressed, textures[j], i);
        to_neutral += distance(id.maps.albedo_compressed, id.maps.albedo_neutral, i);
      }
      if (dominant < 50) continue;
      ++expressions_seen;
      const double rms_own = std::sqrt(own / (3.0 * dominant)), rms_neutral = std::sqrt(to_neutral / (3.0 * dominant));
      EXPECT_LT(rms_own, 0.04) << kBuild[j] << " over " << dominant << " texels";
      EXPECT_LT(rms_own, 0.25 * rms_neutral) << kBuild[j];
    }
    EXPECT_GE(expressions_seen, 8);
  }
}

TEST_F(MapsChain, BuildMapsRecordsItsTensionSettingsAndGraftCarriesThem) {
  // build-maps calibrates the strength from its expressions and records it, typed, in the manifest
  const json m = json::parse(test::read_text(dir("source") / "identity.json"));
  ASSERT_TRUE(m.contains("tension"));
  const json& t = m["tension"];
  const json& c = t["calibration"];
  EXPECT_EQ(c["strength_source"], "calibrated");
  EXPECT_FALSE(c["fallback"].get<bool>());
  EXPECT_DOUBLE_EQ(t["strength"].get<double>(), c["calibrated_strength"].get<double>());
  EXPECT_NEAR(t["strength"].get<double>(), 1.0 / c["reference_tension"].get<double>(), 1e-9);
  EXPECT_GT(t["strength"].get<double>(), 3.0) << "full ICT expressions compress the skin by about a tenth";
  EXPECT_EQ(c["expressions"].size(), kBuild.size());
  EXPECT_TRUE(fs::exists(dir("source") / "tension_calibration.json"));
  EXPECT_TRUE(fs::exists(dir("source") / "tension_calibration.png"));
  const Identity s = load_identity(dir("source"));
  EXPECT_TRUE(s.has_tension);
  EXPECT_DOUBLE_EQ(s.tension.strength, t["strength"].get<double>());
  // the provenance's copy agrees (what the softmax weighted the expressions with)
  EXPECT_DOUBLE_EQ(json::parse(s.provenance)["tension"]["strength"].get<double>(), s.tension.strength);
  // graft: the maps are the source's deltas, weighted as the source's were built
  const Identity g = load_identity(dir("grafted"));
  EXPECT_TRUE(g.has_tension);
  EXPECT_EQ(g.tension, s.tension);
  // a given strength is used, and the calibration still recorded
  const fs::path given = tmp_->path() / "given";
  test::expect_ok(test::run_furrow({"build-maps", "--neutral", dir("source_neutral").string(), "--expressions",
                                    (dir("expressions") / "expressions.json").string(), "--strength", "1",
                                    "--no-weight-maps", "--quiet", "-o", given.string()}));
  const json gm = json::parse(test::read_text(given / "identity.json"));
  EXPECT_EQ(gm["tension"]["strength"], 1.0);
  EXPECT_EQ(gm["tension"]["calibration"]["strength_source"], "given (--strength)");
  EXPECT_DOUBLE_EQ(gm["tension"]["calibration"]["calibrated_strength"].get<double>(), s.tension.strength);
}

// --aggregation paper (docs/maps.md#the-papers-form): recorded, with its temperature 1 and no neutral
// score; its compressed map differs from furrow's and, having no neutral candidate, departs from the
// neutral over more of the face.
TEST_F(MapsChain, BuildMapsOffersThePapersLiteralSoftmax) {
  const fs::path paper = tmp_->path() / "paper";
  test::expect_ok(test::run_furrow({"build-maps", "--neutral", dir("source_neutral").string(), "--expressions",
                                    (dir("expressions") / "expressions.json").string(), "--aggregation", "paper",
                                    "--no-weight-maps", "--quiet", "-o", paper.string()}));
  const Identity p = load_identity(paper), f = load_identity(dir("source"));
  const json prov = json::parse(p.provenance);
  EXPECT_EQ(prov["aggregation"], "paper");
  EXPECT_EQ(prov["temperature"], 1.0);
  EXPECT_TRUE(prov["neutral_score"].is_null());
  EXPECT_EQ(json::parse(f.provenance)["aggregation"], "furrow");
  std::size_t differ = 0, away_p = 0, away_f = 0;
  const auto& n = f.maps.albedo_neutral.pixels;
  for (std::size_t i = 0; i < n.size(); ++i) {
    differ += p.maps.albedo_compressed.pixels[i] != f.maps.albedo_compressed.pixels[i];
    away_p += std::abs(p.maps.albedo_compressed.pixels[i] - n[i]) > 0.01f;
    away_f += std::abs(f.maps.albedo_compressed.pixels[i] - n[i]) > 0.01f;
  }
  EXPECT_GT(differ, n.size() / 4);
  EXPECT_GT(away_p, away_f) << "without a neutral candidate every texel is a mixture of expressions";
  const test::RunResult bad = test::run_furrow({"build-maps", "--neutral", dir("source_neutral").string(), "--expressions",
                                                (dir("expressions") / "expressions.json").string(), "--aggregation",
                                                "literal", "-o", (tmp_->path() / "bad").string()});
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_FALSE(fs::exists(tmp_->path() / "bad"));
}

TEST_F(MapsChain, GraftRecordsTheSourceAndTheGraftedIdentitySynthesisesIctExpressions) {
  const Identity g = load_identity(dir("grafted"));
  const Identity t = load_identity(dir("target"));
  const Identity s = load_identity(dir("source"));
  const json prov = json::parse(g.provenance);
  EXPECT_EQ(prov["made_by"], "furrow graft");
  EXPECT_EQ(prov["source"], s.name);
  EXPECT_GT(prov["mse"].get<double>(), 0.0);
  EXPECT_GT(prov["region_texels"].get<int>(), 1000);
  // Displacement deltas transfer exactly: C_t - N_t = C_s - N_s.
  for (std::size_t i = 0; i < g.maps.displacement_compressed.pixels.size(); i += 7) {
    ASSERT_NEAR(g.maps.displacement_compressed.pixels[i] - t.maps.displacement_neutral.pixels[i],
                s.maps.displacement_compressed.pixels[i] - s.maps.displacement_neutral.pixels[i], 1e-6);
  }
  EXPECT_EQ(g.maps.albedo_neutral.pixels, t.maps.albedo_neutral.pixels);
  // The contact sheet of the grafted identity shows source and target.
  const auto r = test::run_furrow({"viz", "maps", dir("grafted").string(), "-o", (tmp_->path() / "graft.png").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image8 sheet = read_image8(tmp_->path() / "graft.png");
  EXPECT_GT(sheet.width, 4 * 256);
  EXPECT_GT(sheet.height, 4 * 256);
  {  // the grafted identity synthesises 29 ICT expressions
    // 29 ICT expressions (the list's order, without the eye-gaze shapes, which move no skin), each on the
    // target's own shape: target neutral + (expression - generic neutral).
    const Mesh generic = read_obj(ict_obj("generic_neutral_mesh"));
    const Mesh target = read_obj(ict_obj("identity001"));
    std::vector<std::string> names;
    for (const auto& e : ict_expressions()) {
      if (e.rfind("eyeLook", 0) != 0 && names.size() < 29) names.push_back(e);
    }
    ASSERT_EQ(names.size(), 29u);
    const Identity g = load_identity(dir("grafted"));
    const ImageF neutral = g.maps.albedo_neutral;
    int with_wrinkles = 0;
    for (const auto& name : names) {
      Mesh m = target;
      m.positions += read_obj(ict_obj(name)).positions - generic.positions;
      const fs::path mesh = tmp_->path() / ("target_" + name + ".obj");
      write_obj(mesh, m);
      const fs::path out = tmp_->path() / ("frame_" + name);
      const auto r = test::run_furrow({"synth", "--identity", dir("grafted").string(), "--expression", mesh.string(), "-o",
                                       out.string()});
      ASSERT_EQ(r.exit_code, 0) << name << ": " << r.err;
      const ImageF albedo = read_image(out / "albedo.png", ColorSpace::srgb);
      const ImageF wc = read_image(out / "w_compress.exr", ColorSpace::data);
      const ImageF we = read_image(out / "w_expand.exr", ColorSpace::data);
      // Texels with no tension stay neutral; where the frame's weight is high and the (grafted) map has
      // wrinkle content, the albedo changes.
      std::size_t moved = 0, changed = 0, still = 0, unchanged = 0;
      for (std::size_t i = 0; i < wc.pixels.size(); ++i) {
        const bool diff = distance(albedo, neutral, i) > 1e-6;
        const bool content = (wc.pixels[i] > 0.2f && distance(g.maps.albedo_compressed, neutral, i) > 0.0025) ||
                             (we.pixels[i] > 0.2f && distance(g.maps.albedo_expanded, neutral, i) > 0.0025);
        if (content) {
          ++moved;
          changed += diff;
        } else if (wc.pixels[i] == 0.0f && we.pixels[i] == 0.0f) {
          ++still;
          unchanged += !diff;
        }
      }
      EXPECT_EQ(unchanged, still) << name << ": texels with no tension must stay neutral";
      if (moved > 0) {
        EXPECT_GE(changed, moved * 99 / 100) << name;
        ++with_wrinkles;
      }
      // For the expressions the maps were built from: where the frame compresses the face and the
      // expression dominates the compressed map, the albedo moves towards that expression's pattern.
      const auto it = std::find(kBuild.begin(), kBuild.end(), name);
      if (it != kBuild.end()) {
        const ImageF own = read_image(dir("expressions") / (name + ".albedo.png"), ColorSpace::srgb);
        const ImageF dom = read_image(dir("source") / "weights" / (name + ".compress.png"), ColorSpace::data);
        std::size_t n = 0, towards = 0;
        for (std::size_t i = 0; i < wc.pixels.size(); ++i) {
          if (wc.pixels[i] < 0.5f || dom.pixels[i] < 0.9f) continue;
          ++n;
          double dot = 0;
          for (Index c = 0; c < 3; ++c) {
            dot += double(albedo.pixels[3 * i + c] - neutral.pixels[3 * i + c]) * (own.pixels[3 * i + c] - neutral.pixels[3 * i + c]);
          }
          towards += dot > 0;
        }
        if (n > 20) {
          EXPECT_GE(towards, n * 95 / 100) << name << ": " << towards << " of " << n;
        }
      }
    }
    EXPECT_GE(with_wrinkles, 25);
  }
}

// --- bad input: a clear error, nothing written ---

struct BadInput : ::testing::Test {
  test::TempDir tmp;
  fs::path id = tmp / "id", out = tmp / "out";
  void SetUp() override {
    const Mesh g = make_grid(8, 8, 2.0f, 2.0f);
    write_obj(tmp / "grid.obj", g);
    Mesh s = g;
    for (Index v = 0; v < s.vertex_count(); ++v) s.positions(v, 0) *= 0.8f;
    write_obj(tmp / "squeezed.obj", s);
    write_obj(tmp / "other.obj", make_grid(4, 4, 2.0f, 2.0f));
    ASSERT_EQ(test::run_furrow({"make-fixture-identity", "--mesh", (tmp / "grid.obj").string(), "--size", "32",
                                "--neutral-only", "-o", id.string()})
                  .exit_code,
              0);
  }
  void write_list(const json& expressions) {
    std::ofstream(tmp / "list.json") << json{{"furrow_expressions", 1}, {"expressions", expressions}}.dump();
  }
  void expect_refused(const std::vector<std::string>& args, int code, const std::string& fragment) {
    const auto r = test::run_furrow(args);
    EXPECT_EQ(r.exit_code, code) << r.err;
    EXPECT_NE(r.err.find(fragment), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out));
    for (const auto& e : tmp.entries()) EXPECT_EQ(e.find(".tmp-"), std::string::npos) << e;
  }
  std::vector<std::string> build() {
    return {"build-maps", "--neutral", id.string(), "--expressions", (tmp / "list.json").string(), "-o", out.string()};
  }
};

TEST_F(BadInput, BuildMapsRefusesAnotherTopology) {
  write_list({{{"name", "a"}, {"mesh", (tmp / "other.obj").string()}}});
  expect_refused(build(), 1, "has 25 vertices; the identity's neutral mesh has 81");
}

TEST_F(BadInput, BuildMapsRefusesATextureOfAnotherSize) {
  write_image(tmp / "small.png", ImageF(16, 16, 3, ColorSpace::srgb, 0.5f), PixelFormat::uint8);
  write_list({{{"name", "a"}, {"mesh", (tmp / "squeezed.obj").string()}, {"albedo", (tmp / "small.png").string()}}});
  expect_refused(build(), 1, "is 16 x 16; the identity's neutral map is 32 x 32");
}

TEST_F(BadInput, BuildMapsRefusesAnEmptyListAMissingFileAndAnUnknownKey) {
  write_list(json::array());
  expect_refused(build(), 1, "the expression list is empty");
  write_list({{{"name", "a"}, {"mesh", (tmp / "missing.obj").string()}}});
  expect_refused(build(), 2, "missing.obj");
  write_list({{{"name", "a"}, {"mesh", (tmp / "squeezed.obj").string()}, {"albedo_map", "x.png"}}});
  expect_refused(build(), 1, "unknown key 'albedo_map'");
  write_list({{{"name", "a"}, {"mesh", (tmp / "squeezed.obj").string()}}, {{"name", "a"}, {"mesh", (tmp / "grid.obj").string()}}});
  expect_refused(build(), 1, "the name 'a' is listed twice");
  write_list({{{"name", "a"}, {"mesh", (tmp / "squeezed.obj").string()}}});
  auto args = build();
  args.insert(args.end(), {"--temperature", "0"});
  expect_refused(args, 1, "temperature must be a positive number");
}

TEST_F(BadInput, BuildMapsDoesNotOverwriteWithoutForce) {
  write_list({{{"name", "a"}, {"mesh", (tmp / "squeezed.obj").string()}}});
  ASSERT_EQ(test::run_furrow(build()).exit_code, 0);
  const auto r = test::run_furrow(build());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("already exists; pass --force"), std::string::npos) << r.err;
  auto args = build();
  args.push_back("--force");
  EXPECT_EQ(test::run_furrow(args).exit_code, 0);
}

TEST_F(BadInput, GraftRefusesASourceWithoutWrinkleMapsAndAnotherSize) {
  expect_refused({"graft", "--sources", id.string(), "--target", id.string(), "-o", out.string()}, 1,
                 "has only neutral maps; a graft source needs wrinkle maps");
  ASSERT_EQ(test::run_furrow({"make-fixture-identity", "--mesh", (tmp / "grid.obj").string(), "--size", "64", "-o",
                              (tmp / "big").string()})
                .exit_code,
            0);
  expect_refused({"graft", "--sources", (tmp / "big").string(), "--target", id.string(), "-o", out.string()}, 1,
                 "neutral albedo is 64 x 64 x 3; the target's is 32 x 32 x 3");
}

TEST_F(BadInput, AMissingMaskIsAnIoErrorAndNothingIsWritten) {
  write_list({{{"name", "a"}, {"mesh", (tmp / "squeezed.obj").string()}}});
  auto args = build();
  args.insert(args.end(), {"--mask", (tmp / "no_mask.json").string()});
  expect_refused(args, 2, "no_mask.json");
  ASSERT_EQ(test::run_furrow({"make-fixture-identity", "--mesh", (tmp / "grid.obj").string(), "--size", "32", "-o",
                              (tmp / "src").string()})
                .exit_code,
            0);
  expect_refused({"graft", "--sources", (tmp / "src").string(), "--target", id.string(), "--region",
                  (tmp / "no_region.png").string(), "-o", out.string()},
                 2, "no_region.png");
}

}  // namespace
}  // namespace furrow
