// Dataset configs: what is accepted, the defaults, and every rejection naming its key; sample drawing
// as a pure function of (config, seed, index); shards.
#include <furrow/core/error.h>
#include <furrow/dataset/dataset.h>
#include <furrow/dataset/dataset_config.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <set>

namespace furrow {
namespace {
using nlohmann::json;

json minimal() {
  return {{"furrow_dataset", 1}, {"count", 10}, {"identities", {"ids/a", "/abs/b"}}, {"model", "model"}};
}

DatasetConfig parse(const json& j) { return parse_dataset_config(j.dump(), "cfg.json", "/base"); }

// The config `j` is rejected with a message that contains `key` (and `what`, if given).
void expect_rejected(const json& j, const std::string& key, const std::string& what = "") {
  try {
    parse(j);
    ADD_FAILURE() << "accepted: " << j.dump();
  } catch (const InvalidInput& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(key), std::string::npos) << "message does not name " << key << ": " << m;
    EXPECT_NE(m.find("cfg.json"), std::string::npos) << m;
    if (!what.empty()) {
      EXPECT_NE(m.find(what), std::string::npos) << m;
    }
  }
}

TEST(DatasetConfig, MinimalConfigGetsTheDocumentedDefaults) {
  const DatasetConfig c = parse(minimal());
  EXPECT_EQ(c.count, 10);
  EXPECT_EQ(c.seed, 0u);
  EXPECT_EQ(c.samples_per_identity, 1);
  ASSERT_EQ(c.identities.size(), 2u);
  EXPECT_EQ(c.identities[0], "/base/ids/a");  // relative to the config's folder
  EXPECT_EQ(c.identities[1], "/abs/b");
  EXPECT_EQ(c.model, "/base/model");
  EXPECT_EQ(c.expression_source, DatasetConfig::ExpressionSource::prior);
  EXPECT_EQ(c.ablation, Ablation::full);
  EXPECT_EQ(c.subdivision, -1);
  EXPECT_EQ(c.size, 256);
  EXPECT_EQ(c.environments, std::vector<std::string>{"studio"});
  EXPECT_DOUBLE_EQ(c.yaw.sigma_deg, 20);
  EXPECT_DOUBLE_EQ(c.env_rotation_deg.high, 360);
}

// The bump is on by default and its canonical text names it with the image's level limit; off, the
// text has neither key, as a dataset made before the bump was the default: that one resumes with
// "bump": false and is refused (a changed config) without it.
TEST(DatasetConfig, TheBumpIsOnByDefaultAndItsTextSaysSo) {
  const DatasetConfig on = parse(minimal());
  EXPECT_TRUE(on.bump);
  EXPECT_DOUBLE_EQ(on.pixels_per_edge, 1.5);
  const json won = json::parse(canonical_json(on))["wrinkles"];
  EXPECT_EQ(won["bump"], true);
  EXPECT_EQ(won["pixels_per_edge"], 1.5);
  EXPECT_FALSE(on.meso.enabled) << "the meso detail is off by default";
  EXPECT_EQ(json::parse(canonical_json(on)).count("meso"), 0u);
  json nm = minimal();
  nm["meso"] = {{"depth_mm", 0.1}};
  const DatasetConfig with_meso = parse(nm);
  EXPECT_TRUE(with_meso.meso.enabled);
  EXPECT_EQ(json::parse(canonical_json(with_meso))["meso"]["depth_mm"], 0.1);
  EXPECT_EQ(canonical_json(parse_dataset_config(canonical_json(with_meso), "canonical")), canonical_json(with_meso));
  nm["meso"] = {{"enabled", false}};
  EXPECT_FALSE(parse(nm).meso.enabled);
  json j = minimal();
  j["wrinkles"] = {{"bump", false}};
  const json woff = json::parse(canonical_json(parse(j)))["wrinkles"];
  EXPECT_EQ(woff.count("bump"), 0u);
  EXPECT_EQ(woff.count("pixels_per_edge"), 0u);
  EXPECT_EQ(json::parse(canonical_json(parse(j))).count("meso"), 0u) << "no bump, no meso";
}

// "hair" is off without the section, and then absent from the canonical text (a dataset made before
// the key resumes); a section turns it on with the documented defaults, and its text round-trips.
TEST(DatasetConfig, HairIsOffUntilItsSectionTurnsItOn) {
  const DatasetConfig none = parse(minimal());
  EXPECT_FALSE(none.hair.enabled);
  EXPECT_EQ(json::parse(canonical_json(none)).count("hair"), 0u);
  json j = minimal();
  j["hair"] = {{"length_mm", {5, 20}}, {"eumelanin", 1.3}, {"lashes", false}};
  const DatasetConfig h = parse(j);
  EXPECT_TRUE(h.hair.enabled);
  EXPECT_DOUBLE_EQ(h.hair.length_mm.low, 5);
  EXPECT_DOUBLE_EQ(h.hair.length_mm.high, 20);
  EXPECT_DOUBLE_EQ(h.hair.eumelanin.low, 1.3);
  EXPECT_DOUBLE_EQ(h.hair.eumelanin.high, 1.3);
  EXPECT_DOUBLE_EQ(h.hair.pheomelanin.high, 0.6);
  EXPECT_EQ(h.hair.strands, 80000);
  EXPECT_FALSE(h.hair.lashes);
  EXPECT_TRUE(h.hair.brows);
  EXPECT_DOUBLE_EQ(h.hair.beard_share, 0.0) << "no beards unless asked for";
  EXPECT_EQ(canonical_json(parse_dataset_config(canonical_json(h), "canonical")), canonical_json(h));
  j["hair"] = {{"enabled", false}};
  EXPECT_FALSE(parse(j).hair.enabled);
}

TEST(DatasetConfig, FullConfigRoundTripsThroughCanonicalJson) {
  json j = minimal();
  j["seed"] = 18446744073709551615ull;
  j["samples_per_identity"] = 5;
  j["landmarks"] = "lm.json";
  j["expression"] = {{"source", "prior"}, {"shapes", {"jawOpen", "eyeBlink_L"}}, {"neutral_share", 0.25}};
  j["wrinkles"] = {{"ablation", "displacement"}, {"subdivision", 1}, {"max_level", 2}, {"bump", true}, {"pixels_per_edge", 2}};
  j["pose"] = {{"yaw", {{"sigma_deg", 10}, {"limit_deg", 30}}}};
  j["camera"] = {{"fov_deg", {20, 40}}, {"fill", 0.5}};
  j["lighting"] = {{"environments", {"studio", "hdr/room.exr"}}, {"rotation_deg", {-90, 90}}, {"strength", {0.5, 2}}};
  j["image"] = {{"size", 64}, {"spp", 8}, {"min_spp", 4}, {"noise", 0}, {"bounces", 2}};
  const DatasetConfig c = parse(j);
  EXPECT_EQ(c.seed, 18446744073709551615ull);
  EXPECT_EQ(c.shapes.size(), 2u);
  EXPECT_EQ(c.ablation, Ablation::displacement);
  EXPECT_EQ(c.subdivision, 1);
  EXPECT_TRUE(c.bump);
  EXPECT_DOUBLE_EQ(c.pixels_per_edge, 2);
  EXPECT_DOUBLE_EQ(c.fov_deg.low, 20);
  EXPECT_DOUBLE_EQ(c.fill.low, 0.5);
  EXPECT_DOUBLE_EQ(c.fill.high, 0.5);
  EXPECT_EQ(c.environments[0], "studio");          // a studio-light name stays a name
  EXPECT_EQ(c.environments[1], "/base/hdr/room.exr");
  EXPECT_DOUBLE_EQ(c.pitch.sigma_deg, 10);          // not given: default
  const std::string text = canonical_json(c);
  const DatasetConfig again = parse_dataset_config(text, "canonical");
  EXPECT_EQ(canonical_json(again), text);
}

TEST(DatasetConfig, RejectsNotJsonAndWrongVersions) {
  EXPECT_THROW(parse_dataset_config("{", "cfg.json"), InvalidInput);
  EXPECT_THROW(parse_dataset_config("[]", "cfg.json"), InvalidInput);
  json j = minimal();
  j["furrow_dataset"] = 2;
  expect_rejected(j, "furrow_dataset", "version");
  j.erase("furrow_dataset");
  expect_rejected(j, "furrow_dataset", "missing");
}

TEST(DatasetConfig, RejectsUnknownKeysAtEveryLevel) {
  json j = minimal();
  j["cout"] = 3;
  expect_rejected(j, "cout", "unknown key");
  j = minimal();
  j["camera"] = {{"fov", 30}};
  expect_rejected(j, "camera.fov", "unknown key");
  j = minimal();
  j["pose"] = {{"yaw", {{"sigma", 3}}}};
  expect_rejected(j, "pose.yaw.sigma", "unknown key");
  j = minimal();
  j["image"] = {{"width", 3}};
  expect_rejected(j, "image.width", "unknown key");
}

TEST(DatasetConfig, RejectsWrongTypesNamingTheKey) {
  struct Case {
    const char* key;
    json patch;
  };
  const std::vector<Case> cases = {
      {"count", {{"count", "ten"}}},
      {"count", {{"count", 2.5}}},
      {"seed", {{"seed", -1}}},
      {"seed", {{"seed", "7"}}},
      {"identities", {{"identities", "ids/a"}}},
      {"identities[1]", {{"identities", {"a", 3}}}},
      {"model", {{"model", 5}}},
      {"expression", {{"expression", "prior"}}},
      {"expression.shapes[0]", {{"expression", {{"shapes", {1}}}}}},
      {"wrinkles.subdivision", {{"wrinkles", {{"subdivision", "two"}}}}},
      {"camera.fov_deg", {{"camera", {{"fov_deg", {10, 20, 30}}}}}},
      {"camera.fov_deg[0]", {{"camera", {{"fov_deg", {"a", 20}}}}}},
      {"lighting.environments", {{"lighting", {{"environments", "studio"}}}}},
      {"image.size", {{"image", {{"size", "big"}}}}},
      {"image", {{"image", 256}}},
  };
  for (const Case& c : cases) {
    json j = minimal();
    j.merge_patch(c.patch);
    SCOPED_TRACE(j.dump());
    expect_rejected(j, c.key);
  }
}

TEST(DatasetConfig, RejectsImpossibleValuesNamingTheKey) {
  struct Case {
    const char* key;
    json patch;
  };
  const std::vector<Case> cases = {
      {"count", {{"count", 0}}},
      {"count", {{"count", -5}}},
      {"samples_per_identity", {{"samples_per_identity", 0}}},
      {"identities", {{"identities", json::array()}}},
      {"identities[0]", {{"identities", {""}}}},
      {"expression.source", {{"expression", {{"source", "dreams"}}}}},
      {"expression.neutral_share", {{"expression", {{"neutral_share", 1.5}}}}},
      {"expression.captures", {{"expression", {{"source", "capture"}}}}},
      {"expression.captures", {{"expression", {{"captures", {"a.json"}}}}}},
      {"wrinkles.ablation", {{"wrinkles", {{"ablation", "some"}}}}},
      {"wrinkles.subdivision", {{"wrinkles", {{"subdivision", 9}}}}},
      {"wrinkles.max_level", {{"wrinkles", {{"max_level", -1}}}}},
      {"wrinkles.bump", {{"wrinkles", {{"bump", 1}}}}},
      {"wrinkles.pixels_per_edge", {{"wrinkles", {{"pixels_per_edge", -1}}}}},
      {"meso.depth_mm", {{"meso", {{"depth_mm", -1}}}}},
      {"meso.sigma", {{"meso", {{"sigma", 1}}}}},
      {"hair.length_mm", {{"hair", {{"length_mm", -1}}}}},
      {"hair.eumelanin[1]", {{"hair", {{"eumelanin", {0, 30}}}}}},
      {"hair.strands", {{"hair", {{"strands", 1.5}}}}},
      {"hair.colour", {{"hair", {{"colour", "red"}}}}},
      {"hair.beard_share", {{"hair", {{"beard_share", 1.5}}}}},
      {"hair.beard_length_mm", {{"hair", {{"beard_length_mm", 0}}}}},
      {"pose.roll.limit_deg", {{"pose", {{"roll", {{"limit_deg", 0}}}}}}},
      {"pose.yaw.sigma_deg", {{"pose", {{"yaw", {{"sigma_deg", -1}}}}}}},
      {"camera.fov_deg", {{"camera", {{"fov_deg", 120}}}}},
      {"camera.fov_deg[0]", {{"camera", {{"fov_deg", {0, 20}}}}}},
      {"camera.fov_deg", {{"camera", {{"fov_deg", {40, 20}}}}}},
      {"camera.fill", {{"camera", {{"fill", 0}}}}},
      {"lighting.strength", {{"lighting", {{"strength", -1}}}}},
      {"lighting.environments", {{"lighting", {{"environments", json::array()}}}}},
      {"image.size", {{"image", {{"size", 8}}}}},
      {"image.size", {{"image", {{"size", 100000}}}}},
      {"image.spp", {{"image", {{"spp", 0}}}}},
      {"image.min_spp", {{"image", {{"spp", 4}, {"min_spp", 8}}}}},
      {"image.bounces", {{"image", {{"bounces", 65}}}}},
      {"image.noise", {{"image", {{"noise", -0.1}}}}},
  };
  for (const Case& c : cases) {
    json j = minimal();
    j.merge_patch(c.patch);
    SCOPED_TRACE(j.dump());
    expect_rejected(j, c.key);
  }
}

TEST(DatasetShards, ParseAndCoverEverySampleOnce) {
  EXPECT_EQ(parse_shard("2/4").index, 2);
  EXPECT_EQ(parse_shard("2/4").count, 4);
  for (const char* bad : {"4/4", "-1/4", "1/0", "1", "a/b", "1/2/3", "", "1 /2", "+1/2", "0/1x"})
    EXPECT_THROW(parse_shard(bad), InvalidInput) << bad;
  for (std::int64_t count : {1, 7, 10, 100}) {
    for (std::int64_t n : {1, 2, 3, 4, 7, 13}) {
      std::int64_t next = 0;
      for (std::int64_t i = 0; i < n; ++i) {
        const auto [lo, hi] = shard_range(count, {i, n});
        EXPECT_EQ(lo, next);
        EXPECT_LE(lo, hi);
        next = hi;
      }
      EXPECT_EQ(next, count);
    }
  }
}

TEST(SampleDrawer, IsAPureFunctionOfSeedAndIndex) {
  json j = minimal();
  j["seed"] = 11;
  j["samples_per_identity"] = 3;
  j["camera"] = {{"fov_deg", {20, 40}}};
  j["lighting"] = {{"environments", {"studio", "forest", "city"}}};
  const DatasetConfig c = parse(j);
  const std::vector<std::string> names = {"eyeBlink_L", "eyeBlink_R", "jawOpen", "mouthSmile_L", "mouthSmile_R"};
  const SampleDrawer a(c, names), b(c, names);
  std::set<double> fovs;
  std::set<std::size_t> envs;
  for (std::int64_t i : {9, 0, 5, 3}) {  // any order
    const SampleSpec x = a.draw(i), y = b.draw(i);
    EXPECT_EQ(x.identity, i / 3);
    EXPECT_EQ(x.library_entry, static_cast<std::size_t>((i / 3) % 2));
    EXPECT_EQ(x.expression, y.expression);
    EXPECT_EQ(x.pose.yaw_deg, y.pose.yaw_deg);
    EXPECT_EQ(x.fov_deg, y.fov_deg);
    EXPECT_EQ(x.render_seed, y.render_seed);
    EXPECT_GE(x.fov_deg, 20);
    EXPECT_LE(x.fov_deg, 40);
    EXPECT_LE(std::abs(x.pose.yaw_deg), 60);
    fovs.insert(x.fov_deg);
  }
  for (std::int64_t i = 0; i < 60; ++i) envs.insert(a.draw(i).environment);
  EXPECT_EQ(fovs.size(), 4u) << "neighbouring samples draw different cameras";
  EXPECT_EQ(envs.size(), 3u) << "every environment is used";
  j["seed"] = 12;
  const SampleDrawer other(parse(j), names);
  EXPECT_NE(other.draw(0).render_seed, a.draw(0).render_seed);
}

TEST(SampleDrawer, NeutralShareAndCaptures) {
  json j = minimal();
  j["expression"] = {{"neutral_share", 1.0}};
  const std::vector<std::string> names = {"jawOpen", "eyeBlink_L"};
  const SampleDrawer neutral(parse(j), names);
  EXPECT_EQ(neutral.draw(3).expression.squaredNorm(), 0.0f);
  j["expression"] = {{"source", "capture"}, {"captures", {"cap.json"}}};
  MatrixXfR frames(3, 2);
  frames << 0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f;
  const SampleDrawer cap(parse(j), names, {frames});
  for (std::int64_t i = 0; i < 10; ++i) {
    const SampleSpec s = cap.draw(i);
    ASSERT_GE(s.capture_frame, 0);
    ASSERT_LT(s.capture_frame, 3);
    EXPECT_EQ(s.expression, frames.row(s.capture_frame).transpose());
  }
  EXPECT_THROW(SampleDrawer(parse(j), names, {}), InvalidInput);
  EXPECT_THROW(SampleDrawer(parse(j), names, {MatrixXfR(3, 5)}), InvalidInput);
}

TEST(DatasetConfig, WrinkleTensionKeysRoundTripAndAbsentMeansTheIdentitys) {
  const DatasetConfig plain = parse(minimal());
  EXPECT_FALSE(plain.tension.any());
  EXPECT_EQ(json::parse(canonical_json(plain))["wrinkles"].count("strength"), 0u) << "absent is not a default value";
  json j = minimal();
  j["wrinkles"] = {{"strength_scale", {0.5, 2}}, {"bias", 0}, {"stretch_iterations", {-1, 2}}, {"compress_iterations", 1},
                   {"threshold", 0.002}, {"propagation", "morphology"}, {"vertex_mask", "mask.json"}, {"draw", "sample"}};
  const DatasetConfig c = parse(j);
  const DatasetTension& t = c.tension;
  ASSERT_TRUE(t.strength_scale && t.bias && t.stretch_iterations && t.compress_iterations && t.threshold && t.propagation);
  EXPECT_FALSE(t.strength);
  EXPECT_DOUBLE_EQ(t.strength_scale->high, 2);
  EXPECT_EQ(t.stretch_iterations->low, -1);
  EXPECT_EQ(t.compress_iterations->high, 1);
  EXPECT_EQ(*t.propagation, PropagationMode::morphology);
  EXPECT_EQ(t.vertex_mask, "/base/mask.json");
  EXPECT_EQ(t.draw, DatasetTension::Draw::sample);
  const std::string text = canonical_json(c);
  EXPECT_EQ(canonical_json(parse_dataset_config(text, "canonical")), text);
}

TEST(DatasetConfig, WrinkleTensionKeysAreCheckedNamingTheKey) {
  struct Case {
    const char* key;
    json wrinkles;
    const char* what;
  };
  const std::vector<Case> cases = {
      {"wrinkles.strength", {{"strength", "strong"}}, "expected a number or [low, high]"},
      {"wrinkles.strength[1]", {{"strength", {1, "x"}}}, "expected a number"},
      {"wrinkles.strength", {{"strength", {8, 4}}}, "low is above high"},
      {"wrinkles.strength_scale", {{"strength_scale", -1}}, "out of range"},
      {"wrinkles.strength_scale", {{"strength", 5}, {"strength_scale", 2}}, "not both"},
      {"wrinkles.bias[0]", {{"bias", {"a", 1}}}, "expected a number"},
      {"wrinkles.stretch_iterations", {{"stretch_iterations", 1.5}}, "expected an integer"},
      {"wrinkles.compress_iterations[1]", {{"compress_iterations", {0, 2000}}}, "out of range"},
      {"wrinkles.compress_iterations", {{"compress_iterations", {3, 1}}}, "low is above high"},
      {"wrinkles.threshold", {{"threshold", -0.1}}, "out of range"},
      {"wrinkles.propagation", {{"propagation", "dilate"}}, "expected \"addon\" or \"morphology\""},
      {"wrinkles.vertex_mask", {{"vertex_mask", 3}}, "expected a string"},
      {"wrinkles.draw", {{"strength", 2}, {"draw", "frame"}}, "expected \"identity\" or \"sample\""},
      {"wrinkles.draw", {{"draw", "sample"}}, "nothing to draw"},
      {"wrinkles.strenght", {{"strenght", 2}}, "unknown key"},
  };
  for (const Case& c : cases) {
    json j = minimal();
    j["wrinkles"] = c.wrinkles;
    SCOPED_TRACE(j.dump());
    expect_rejected(j, c.key, c.what);
  }
}

TEST(DatasetConfig, ProceduralSeverityIsCheckedAndRoundTrips) {
  json j = minimal();
  j["wrinkles"] = {{"procedural", {{"severity", {0.2, 0.9}}, {"levels", 4}}}};
  const DatasetConfig c = parse(j);
  EXPECT_TRUE(c.procedural.enabled);
  EXPECT_DOUBLE_EQ(c.procedural.severity.high, 0.9);
  EXPECT_EQ(c.procedural.levels, 4);
  EXPECT_TRUE(c.procedural.expressions.empty());
  EXPECT_EQ(default_procedural_expressions().size(), 7u);
  const std::string text = canonical_json(c);
  EXPECT_EQ(canonical_json(parse_dataset_config(text, "canonical")), text);
  EXPECT_FALSE(parse(minimal()).procedural.enabled);
  for (const auto& [patch, key] : std::vector<std::pair<json, std::string>>{
           {{{"severity", 1.5}}, "wrinkles.procedural.severity"},
           {{{"severity", {0.8, 0.2}}}, "wrinkles.procedural.severity"},
           {{{"levels", 1}}, "wrinkles.procedural.levels"},
           {{{"levels", -2}}, "wrinkles.procedural.levels"},
           {{{"expressions", "jawOpen"}}, "wrinkles.procedural.expressions"},
           {{{"severty", 0.5}}, "wrinkles.procedural.severty"}}) {
    json k = minimal();
    k["wrinkles"] = {{"procedural", patch}};
    SCOPED_TRACE(k.dump());
    expect_rejected(k, key);
  }
}

TEST(SampleDrawer, ProceduralSeverityIsDrawnPerIdentityOnLevels) {
  json j = minimal();
  j["seed"] = 9;
  j["samples_per_identity"] = 3;
  j["wrinkles"] = {{"procedural", {{"severity", {0, 1}}, {"levels", 5}}}};
  const SampleDrawer d(parse(j), {"jawOpen"});
  std::set<int> levels;
  for (std::int64_t i = 0; i < 60; ++i) {
    const SampleSpec s = d.draw(i);
    ASSERT_GE(s.severity_level, 0);
    ASSERT_LE(s.severity_level, 4);
    EXPECT_DOUBLE_EQ(s.severity, s.severity_level / 4.0);
    EXPECT_EQ(s.severity_level, d.draw(i - i % 3).severity_level) << "an identity's samples share it";
    levels.insert(s.severity_level);
  }
  EXPECT_EQ(levels.size(), 5u);
  j["wrinkles"]["procedural"]["levels"] = 0;
  const SampleSpec c = SampleDrawer(parse(j), {"jawOpen"}).draw(4);
  EXPECT_EQ(c.severity_level, -1);
  EXPECT_GE(c.severity, 0.0);
  EXPECT_LE(c.severity, 1.0);
  EXPECT_LT(SampleDrawer(parse(minimal()), {"jawOpen"}).draw(4).severity, 0.0) << "not configured";
}

TEST(SampleDrawer, WrinkleTensionIsDrawnPerIdentityOrPerSample) {
  json j = minimal();
  j["seed"] = 5;
  j["samples_per_identity"] = 4;
  j["wrinkles"] = {{"strength", {2, 20}}, {"compress_iterations", {0, 3}}};
  const std::vector<std::string> names = {"jawOpen"};
  const SampleDrawer per_identity(parse(j), names);
  std::set<double> strengths;
  std::set<int> iterations;
  for (std::int64_t i = 0; i < 40; ++i) {
    const SampleSpec s = per_identity.draw(i);
    ASSERT_TRUE(s.tension.strength && s.tension.compress_iterations);
    EXPECT_GE(*s.tension.strength, 2);
    EXPECT_LE(*s.tension.strength, 20);
    EXPECT_GE(*s.tension.compress_iterations, 0);
    EXPECT_LE(*s.tension.compress_iterations, 3);
    EXPECT_FALSE(s.tension.bias) << "keys not given are not drawn";
    // every sample of an identity shares the draw
    EXPECT_EQ(*s.tension.strength, *per_identity.draw(i - i % 4).tension.strength);
    strengths.insert(*s.tension.strength);
    iterations.insert(*s.tension.compress_iterations);
  }
  EXPECT_EQ(strengths.size(), 10u);
  EXPECT_EQ(iterations.size(), 4u) << "the integer range's ends are reached";
  // the same config draws the same values; per sample, samples of one identity differ
  EXPECT_EQ(*SampleDrawer(parse(j), names).draw(7).tension.strength, *per_identity.draw(7).tension.strength);
  j["wrinkles"]["draw"] = "sample";
  const SampleDrawer per_sample(parse(j), names);
  EXPECT_NE(*per_sample.draw(0).tension.strength, *per_sample.draw(1).tension.strength);
  // the other draws do not move when tension keys are added
  json k = minimal();
  k["seed"] = 5;
  k["samples_per_identity"] = 4;
  EXPECT_EQ(SampleDrawer(parse(k), names).draw(9).render_seed, per_identity.draw(9).render_seed);
  EXPECT_EQ(SampleDrawer(parse(k), names).draw(9).pose.yaw_deg, per_identity.draw(9).pose.yaw_deg);
}

TEST(DatasetConfig, ShapeFromTheModelIsCheckedAndRoundTrips) {
  json j = minimal();
  j["identity_count"] = 20000;
  j["shape"] = {{"source", "model"}, {"identity_modes", "modes.npy"}, {"modes", 50}, {"truncation", 2.5}};
  const DatasetConfig c = parse(j);
  EXPECT_EQ(c.shape.source, DatasetShape::Source::model);
  EXPECT_EQ(c.shape.identity_modes, "/base/modes.npy");
  EXPECT_EQ(c.shape.modes, 50);
  EXPECT_DOUBLE_EQ(c.shape.truncation, 2.5);
  EXPECT_DOUBLE_EQ(c.shape.scale, 1.0);
  EXPECT_EQ(c.identity_count, 20000);
  const std::string text = canonical_json(c);
  EXPECT_EQ(canonical_json(parse_dataset_config(text, "canonical")), text);
  // A library config's canonical text has neither key: datasets made before them resume.
  const std::string library = canonical_json(parse(minimal()));
  EXPECT_EQ(library.find("\"shape\""), std::string::npos);
  EXPECT_EQ(library.find("identity_count"), std::string::npos);
  EXPECT_EQ(parse(minimal()).shape.source, DatasetShape::Source::library);
  for (const auto& [patch, key] : std::vector<std::pair<json, std::string>>{
           {{{"source", "scan"}}, "shape.source"},
           {{{"source", "library"}, {"modes", 10}}, "shape.modes"},
           {{{"source", "model"}, {"modes", 0}}, "shape.modes"},
           {{{"source", "model"}, {"truncation", 0}}, "shape.truncation"},
           {{{"source", "model"}, {"scale", -1}}, "shape.scale"},
           {{{"source", "model"}, {"identity_modes", 3}}, "shape.identity_modes"},
           {{{"source", "model"}, {"mode", 3}}, "shape.mode"}}) {
    json k = minimal();
    k["shape"] = patch;
    SCOPED_TRACE(k.dump());
    expect_rejected(k, key);
  }
  json k = minimal();
  k["identity_count"] = 0;
  expect_rejected(k, "identity_count");
}

TEST(DatasetConfig, SkinToneIsCheckedRoundTripsAndIsDrawnPerIdentity) {
  json j = minimal();
  j["samples_per_identity"] = 4;
  j["skin_tone"] = {{"ita_deg", {-50, 65}}};
  const DatasetConfig c = parse(j);
  ASSERT_TRUE(c.skin_ita_deg);
  EXPECT_DOUBLE_EQ(c.skin_ita_deg->low, -50);
  const std::string text = canonical_json(c);
  EXPECT_EQ(canonical_json(parse_dataset_config(text, "canonical")), text);
  EXPECT_EQ(canonical_json(parse(minimal())).find("skin_tone"), std::string::npos);
  for (const auto& [patch, key] : std::vector<std::pair<json, std::string>>{
           {json::object(), "skin_tone.ita_deg"}, {{{"ita_deg", 90}}, "skin_tone.ita_deg"},
           {{{"ita_deg", {60, 10}}}, "skin_tone.ita_deg"}, {{{"ita", 10}}, "skin_tone"}}) {
    json k = minimal();
    k["skin_tone"] = patch;
    SCOPED_TRACE(k.dump());
    expect_rejected(k, key);
  }
  const SampleDrawer d(c, {"jawOpen"});
  std::set<double> tones;
  for (std::int64_t i = 0; i < 400; ++i) {
    const SampleSpec s = d.draw(i);
    ASSERT_TRUE(s.skin_ita_deg);
    EXPECT_EQ(*s.skin_ita_deg, *d.draw(i - i % 4).skin_ita_deg) << "an identity's samples share its tone";
    EXPECT_GE(*s.skin_ita_deg, -50);
    EXPECT_LE(*s.skin_ita_deg, 65);
    tones.insert(std::floor((*s.skin_ita_deg + 50) / 23));  // five bins of 23 degrees
  }
  EXPECT_EQ(tones.size(), 5u) << "the range is covered";
  EXPECT_FALSE(SampleDrawer(parse(minimal()), {"jawOpen"}).draw(0).skin_ita_deg);
}

// The paper's identities: per dataset identity, a shape drawn from the model's prior and,
// independently, a texture source from the library.
TEST(SampleDrawer, ShapesAndTextureSourcesAreDrawnPerIdentityIndependently) {
  json j = minimal();
  j["seed"] = 4;
  j["count"] = 100000;
  j["samples_per_identity"] = 5;
  j["identities"] = {"a", "b", "c", "d"};
  j["shape"] = {{"source", "model"}};
  const DatasetConfig c = parse(j);
  const SampleDrawer d(c, {"jawOpen"}, {}, 100);
  constexpr int kIdentities = 4000;
  std::vector<double> sum(100, 0.0), sum2(100, 0.0);
  std::vector<int> per_source(4, 0);
  double cross = 0;  // the first coefficient against the source index: independent draws
  for (int i = 0; i < kIdentities; ++i) {
    const SampleSpec s = d.draw(5 * i + 2);
    ASSERT_EQ(s.identity, i);
    ASSERT_EQ(s.shape.size(), 100);
    const SampleSpec first = d.draw(5 * i);
    EXPECT_EQ(first.shape, s.shape) << "an identity's samples share its shape";
    EXPECT_EQ(first.library_entry, s.library_entry) << "and its texture source";
    for (int k = 0; k < 100; ++k) {
      ASSERT_LE(std::abs(s.shape[k]), 3.0f) << "truncated at 3";
      sum[k] += s.shape[k];
      sum2[k] += double(s.shape[k]) * s.shape[k];
    }
    ++per_source[s.library_entry];
    cross += s.shape[0] * (static_cast<double>(s.library_entry) - 1.5);
  }
  // N(0, 1) truncated at 3 sigma: mean 0, variance 0.9733; over 4000 draws the standard errors are
  // 0.016 (mean) and 0.022 (variance).
  double worst_mean = 0, worst_var = 0;
  for (int k = 0; k < 100; ++k) {
    worst_mean = std::max(worst_mean, std::abs(sum[k] / kIdentities));
    worst_var = std::max(worst_var, std::abs(sum2[k] / kIdentities - 0.9733));
  }
  EXPECT_LT(worst_mean, 0.07);
  EXPECT_LT(worst_var, 0.1);
  for (int n : per_source) EXPECT_NEAR(n, kIdentities / 4, 120) << "sources drawn uniformly";
  EXPECT_LT(std::abs(cross / kIdentities), 0.06) << "shape and source are independent";
  // Different identities, different shapes; the library order does not decide the source.
  EXPECT_NE(d.draw(0).shape, d.draw(5).shape);
  int cyclic = 0;
  for (int i = 0; i < 400; ++i) cyclic += d.draw(5 * i).library_entry == static_cast<std::size_t>(i % 4);
  EXPECT_LT(cyclic, 160);
  // identity_count: identities repeat after that many.
  j["identity_count"] = 7;
  const SampleDrawer r(parse(j), {"jawOpen"}, {}, 100);
  EXPECT_EQ(r.draw(5 * 7 + 1).identity, 0);
  EXPECT_EQ(r.draw(5 * 7 + 1).shape, r.draw(0).shape);
  EXPECT_EQ(r.draw(5 * 9).identity, 2);
  // Without identity modes there is nothing to draw from.
  EXPECT_THROW(SampleDrawer(c, {"jawOpen"}), InvalidInput);
  // The library source (default) keeps the cyclic texture sources and no shape coefficients.
  const SampleSpec lib = SampleDrawer(parse(minimal()), {"jawOpen"}).draw(3);
  EXPECT_EQ(lib.library_entry, 1u);
  EXPECT_EQ(lib.shape.size(), 0);
}

}  // namespace
}  // namespace furrow
