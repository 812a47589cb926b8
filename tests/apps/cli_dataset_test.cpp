// furrow dataset / check / viz dataset on ICT-FaceKit with two fixture identities: the Face Synthetics
// layout, determinism (two runs, --jobs, 3 shards merged), SIGKILL at random points and resuming,
// ablation pairs, `furrow check` finding damage, and furrow's _ldmks.txt parsing as Face Synthetics' do.
#include "support/test_data.h"

#include <furrow/eval/landmarks.h>
#include <furrow/io/image_io.h>

#include <gtest/gtest.h>

#include <set>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <random>
#include <regex>
#include <sstream>
#include <thread>

extern char** environ;

namespace furrow {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

// Every regular file under `dir` (relative path -> bytes).
std::map<std::string, std::string> tree(const fs::path& dir) {
  std::map<std::string, std::string> t;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) t[fs::relative(e.path(), dir).string()] = test::read_text(e.path());
  return t;
}

// The two trees hold the same files with the same bytes; lists the first differences.
void expect_same_tree(const fs::path& a, const fs::path& b) {
  const auto ta = tree(a), tb = tree(b);
  std::vector<std::string> only_a, only_b, differ;
  for (const auto& [k, v] : ta) {
    auto it = tb.find(k);
    if (it == tb.end()) only_a.push_back(k);
    else if (it->second != v) differ.push_back(k);
  }
  for (const auto& [k, v] : tb)
    if (!ta.count(k)) only_b.push_back(k);
  auto list = [](const std::vector<std::string>& v) {
    std::string s;
    for (std::size_t i = 0; i < v.size() && i < 8; ++i) s += v[i] + " ";
    return s;
  };
  EXPECT_TRUE(only_a.empty()) << "only in " << a << ": " << list(only_a);
  EXPECT_TRUE(only_b.empty()) << "only in " << b << ": " << list(only_b);
  EXPECT_TRUE(differ.empty()) << "different bytes: " << list(differ);
  EXPECT_GT(ta.size(), 8u);
}

class CliDataset : public ::testing::Test {
protected:
  static constexpr int kCount = 6;
  static void SetUpTestSuite() {
    tmp_ = new test::TempDir;
    for (const char* seed : {"5", "6"}) {
      test::expect_ok(test::run_furrow({"make-fixture-identity", "--mesh", test::ict_path("generic_neutral_mesh.obj").string(),
                                  "--materials", "M_Face", "--size", "64", "--seed", seed, "-o",
                                  (*tmp_ / (std::string("id") + seed)).string()}));
    }
    json c = {{"furrow_dataset", 1},
              {"seed", 3},
              {"count", kCount},
              {"samples_per_identity", 2},
              {"identities", {"id5", "id6"}},
              {"model", test::ict_path("").string()},
              {"expression", {{"shapes", {"eyeBlink_L", "eyeBlink_R", "jawOpen", "mouthSmile_L", "mouthSmile_R", "browInnerUp_L"}}}},
              {"wrinkles", {{"subdivision", 0}}},
              {"camera", {{"fov_deg", {25, 35}}, {"fill", {0.55, 0.65}}}},
              {"lighting", {{"environments", {"studio", "forest"}}, {"strength", {0.8, 1.2}}}},
              {"image", {{"size", 32}, {"spp", 4}, {"min_spp", 2}, {"bounces", 1}}}};
    test::write_text(*tmp_ / "cfg.json", c.dump(1));
    // the reference: one uninterrupted single-process run
    test::expect_ok(run({"--out", ref().string()}));
  }
  static void TearDownTestSuite() { delete tmp_; }
  static fs::path ref() { return *tmp_ / "ref"; }
  static test::RunResult run(std::vector<std::string> extra, const std::string& cfg = "cfg.json") {
    std::vector<std::string> args = {"dataset", "--config", (*tmp_ / cfg).string(), "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    return test::run_furrow(args);
  }
  static test::TempDir* tmp_;
};
test::TempDir* CliDataset::tmp_ = nullptr;

TEST_F(CliDataset, WritesTheFaceSyntheticsLayoutWithFurrowsExtras) {
  const fs::path d = ref();
  for (int i = 0; i < kCount; ++i) {
    char p[16];
    std::snprintf(p, sizeof p, "%06d", i);
    for (const char* suffix : {".png", "_seg.png", "_ldmks.txt", "_normals.png", "_normals.exr", "_depth.exr",
                               "_dense_ldmks.npy", "_meta.json"})
      EXPECT_TRUE(fs::exists(d / (p + std::string(suffix)))) << p << suffix;
  }
  EXPECT_TRUE(fs::exists(d / "dataset.json"));
  EXPECT_TRUE(fs::exists(d / "manifest.json"));
  EXPECT_FALSE(fs::exists(d / "shards"));
  const Image8 img = read_image8(d / "000000.png");
  EXPECT_EQ(img.width, 32);
  EXPECT_EQ(img.channels, 3);
  const Image8 seg = read_image8(d / "000000_seg.png");
  EXPECT_EQ(seg.channels, 1);
  const json m = json::parse(test::read_text(d / "000003_meta.json"));
  EXPECT_EQ(m["index"], 3);
  EXPECT_EQ(m["identity"]["number"], 1);        // samples 2, 3 are identity 1
  EXPECT_EQ(m["identity"]["library_entry"], 1);
  EXPECT_EQ(m["landmarks"]["points"].size(), 70u);
  EXPECT_EQ(m["expression"]["coefficients"].size(), 6u);
  const json man = json::parse(test::read_text(d / "manifest.json"));
  EXPECT_EQ(man["samples"].size(), static_cast<std::size_t>(kCount));
  EXPECT_EQ(man["samples"][0]["files"].size(), 8u);
  // the samples differ (pose, expression, lighting)
  EXPECT_NE(test::read_text(d / "000000.png"), test::read_text(d / "000001.png"));
  test::expect_ok(test::run_furrow({"check", d.string()}));
}

TEST_F(CliDataset, TwoRunsAndParallelJobsGiveTheSameBytes) {
  // not a terminal: plain progress lines with rate and ETA
  const test::RunResult first = test::run_furrow({"dataset", "--config", (*tmp_ / "cfg.json").string(), "--out",
                                                  (*tmp_ / "again").string(), "--jobs", "3"});
  test::expect_ok(first);
  EXPECT_NE(first.err.find("dataset: 6 samples to render, 0 already finished\n"), std::string::npos) << first.err;
  EXPECT_TRUE(std::regex_search(first.err, std::regex("dataset: 6/6 samples, [0-9.]+/s, ETA 0s \\(100.0%\\)\n")))
      << first.err;
  EXPECT_EQ(first.err.find('\r'), std::string::npos) << "no bar when stderr is not a terminal";
  expect_same_tree(ref(), *tmp_ / "again");
  // resuming a finished dataset renders nothing and changes nothing
  const test::RunResult r = test::run_furrow({"dataset", "--config", (*tmp_ / "cfg.json").string(), "--out",
                                              (*tmp_ / "again").string()});
  test::expect_ok(r);
  EXPECT_NE(r.out.find("rendered 0, skipped 6"), std::string::npos) << r.out;
  expect_same_tree(ref(), *tmp_ / "again");
}

TEST_F(CliDataset, ThreeShardsMergedEqualOneRun) {
  const fs::path d = *tmp_ / "sharded";
  for (const char* s : {"2/3", "0/3"}) test::expect_ok(run({"--out", d.string(), "--shard", s}));
  EXPECT_FALSE(fs::exists(d / "manifest.json")) << "written only when every shard is done";
  const test::RunResult partial = test::run_furrow({"check", d.string()});
  EXPECT_EQ(partial.exit_code, 1);
  EXPECT_NE(partial.out.find("000002.png: missing"), std::string::npos) << partial.out;  // shard 1 holds 2, 3
  EXPECT_NE(partial.out.find("manifest.json: missing (2 shard(s) done"), std::string::npos) << partial.out;
  test::expect_ok(run({"--out", d.string(), "--shard", "1/3", "--jobs", "2"}));
  expect_same_tree(ref(), d);
}


TEST_F(CliDataset, SigkillAtRandomPointsThenResumeEqualsAnUninterruptedRun) {
  const fs::path d = *tmp_ / "killed";
  // A fixed seed, so a failure can be rerun with the same kill delays (their times still follow the
  // machine's speed); FURROW_TEST_KILL_SEED=N tries another.
  const char* seed_env = std::getenv("FURROW_TEST_KILL_SEED");
  const unsigned seed = seed_env && *seed_env ? static_cast<unsigned>(std::strtoul(seed_env, nullptr, 10)) : 20261221u;
  std::string seed_text = "kill-delay seed ";
  seed_text += std::to_string(seed);
  SCOPED_TRACE(seed_text);
  std::mt19937 rng(seed);
  // the time of a whole run and of a run that finds everything finished (start-up: model, identities)
  auto seconds = [](const std::function<void()>& f) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  const double whole = seconds([&] { test::expect_ok(run({"--out", (*tmp_ / "timing").string()})); });
  const double startup = seconds([&] { test::expect_ok(run({"--out", (*tmp_ / "timing").string()})); });
  double per_sample = std::max(0.02, (whole - startup) / kCount);
  int kills = 0, mid_run = 0, finished = 0;
  std::string trace;
  for (int attempt = 0; attempt < 20 && kills < 5; ++attempt) {
    if (finished == kCount) {
      if (kills >= 3 && mid_run >= 1) break;
      // A run outlived its kill (the timing runs above can be slower than this one, on a loaded
      // machine): start again from nothing, with earlier kills.
      fs::remove_all(d);
      finished = 0;
      per_sample *= 0.5;
      trace += " |";
    }
    const pid_t pid = test::spawn_furrow({"dataset", "--config", (*tmp_ / "cfg.json").string(), "--out", d.string(),
                                    "--quiet", "--jobs", attempt % 2 ? "2" : "1"});
    ASSERT_GT(pid, 0);
    // the first kill falls in the start-up; the others while the remaining samples render
    std::uniform_real_distribution<double> u(0.1, 0.9);
    const double delay = attempt == 0 ? u(rng) * startup : startup + u(rng) * per_sample * (kCount - finished);
    std::this_thread::sleep_for(std::chrono::duration<double>(delay));
    ::kill(pid, SIGKILL);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    const int before = finished;
    finished = 0;
    int temporaries = 0;
    if (fs::exists(d))
      for (const auto& e : fs::directory_iterator(d)) {
        const std::string n = e.path().filename().string();
        finished += n.size() > 10 && n.substr(n.size() - 10) == "_meta.json";
        temporaries += n.find(".tmp-") != std::string::npos;
      }
    trace += ' ';
    trace += std::to_string(finished);
    if (temporaries) trace += "+tmp";
    if (WIFSIGNALED(status)) {
      ++kills;
      if (finished > before && finished < kCount) ++mid_run;
    }
  }
  std::cout << "samples finished after each kill:" << trace << "\n";
  SCOPED_TRACE(trace);
  EXPECT_GE(kills, 3) << "most attempts were killed";
  EXPECT_GE(mid_run, 1) << "kills fell after some samples of a run had finished and before the last";
  test::expect_ok(run({"--out", d.string()}));
  for (const auto& e : fs::recursive_directory_iterator(d))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
  expect_same_tree(ref(), d);
  test::expect_ok(test::run_furrow({"check", d.string()}));
}

TEST_F(CliDataset, ProgressIsABarWithRateAndEtaOnATerminal) {
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
  ASSERT_GE(master, 0);
  ASSERT_EQ(::grantpt(master), 0);
  ASSERT_EQ(::unlockpt(master), 0);
  const std::string slave = ::ptsname(master);
  const int keep = ::open(slave.c_str(), O_RDWR | O_NOCTTY);  // open until the child is done: no EIO race
  ASSERT_GE(keep, 0);
  {
    termios t{};
    ASSERT_EQ(::tcgetattr(keep, &t), 0);
    t.c_oflag &= ~static_cast<tcflag_t>(OPOST);  // bytes as written (no \n -> \r\n)
    ASSERT_EQ(::tcsetattr(keep, TCSANOW, &t), 0);
  }
  const pid_t pid = test::spawn_furrow({"dataset", "--config", (*tmp_ / "cfg.json").string(), "--out", (*tmp_ / "tty").string()},
                                 slave, O_RDWR | O_NOCTTY);
  ASSERT_GT(pid, 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);  // the output (under 1 KB) fits the terminal's buffer
  ::close(keep);
  ::fcntl(master, F_SETFL, O_NONBLOCK);
  std::string text;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(master, buf, sizeof buf);
    if (n <= 0) break;
    text.append(buf, static_cast<std::size_t>(n));
  }
  ::close(master);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << text;
  EXPECT_NE(text.find("\rdataset [##############################] 6/6 samples, "), std::string::npos) << text;
  EXPECT_NE(text.find("\rdataset [..............................] 0/6 samples"), std::string::npos) << text;
  EXPECT_TRUE(std::regex_search(text, std::regex("/s, ETA [0-9]+s"))) << text;
}

TEST_F(CliDataset, ResumeRedoesPartialSamplesAndRemovesTemporaries) {
  const fs::path d = *tmp_ / "partial";
  fs::create_directories(d);
  fs::copy(ref(), d, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  fs::remove(d / "manifest.json");
  fs::remove(d / "000004_meta.json");                               // 4 unfinished: its other files are stale
  test::write_text(d / "000004.png", "garbage");
  test::write_text(d / "000005_seg.png.tmp-999-0.png", "partial");  // a killed run's temporary
  fs::remove(d / "000005_meta.json");
  const test::RunResult r = test::run_furrow({"dataset", "--config", (*tmp_ / "cfg.json").string(), "--out", d.string()});
  test::expect_ok(r);
  EXPECT_NE(r.out.find("rendered 2, skipped 4"), std::string::npos) << r.out;
  expect_same_tree(ref(), d);
}

TEST_F(CliDataset, CheckReportsDeletedFilesAndDamage) {
  const fs::path d = *tmp_ / "damaged";
  fs::copy(ref(), d, fs::copy_options::recursive);
  fs::remove(d / "000002_seg.png");
  test::write_text(d / "000001_ldmks.txt", "1 2\n3 4\n");
  test::write_text(d / "000003.png.tmp-1-0.png", "x");
  {  // a label no class has
    Image8 seg = read_image8(d / "000004_seg.png");
    seg.at(3, 5, 0) = 42;
    write_image(d / "000004_seg.png", seg, Overwrite::allow);
  }
  const test::RunResult r = test::run_furrow({"check", d.string()});
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("000002_seg.png: missing"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("000001_ldmks.txt: 2 landmarks; expected 70"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("000001_ldmks.txt: size differs from manifest.json"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("000003.png.tmp-1-0.png: temporary file left"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("000004_seg.png: 1 pixels of classes its 000004_meta.json does not list (the first, class 42, at x 5, y 3)"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.err.find("5 of 6 samples complete"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one error line: " << r.err;
}

TEST_F(CliDataset, RejectsAnotherConfigInTheSameFolderAndBadFlags) {
  json c = json::parse(test::read_text(*tmp_ / "cfg.json"));
  c["seed"] = 4;
  test::write_text(*tmp_ / "other.json", c.dump());
  const test::RunResult r = run({"--out", ref().string()}, "other.json");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("another config"), std::string::npos) << r.err;
  const test::RunResult s = run({"--out", (*tmp_ / "x").string(), "--shard", "3/3"});
  EXPECT_EQ(s.exit_code, 1);
  EXPECT_NE(s.err.find("--shard 3/3"), std::string::npos) << s.err;
  EXPECT_FALSE(fs::exists(*tmp_ / "x"));
  // a folder that is not a dataset is not written into
  fs::create_directories(*tmp_ / "notes");
  test::write_text(*tmp_ / "notes" / "a.txt", "mine");
  const test::RunResult n = run({"--out", (*tmp_ / "notes").string()});
  EXPECT_EQ(n.exit_code, 2);
  EXPECT_NE(n.err.find("not a furrow dataset"), std::string::npos) << n.err;
  EXPECT_EQ(test::TempDir::entries_of(*tmp_ / "notes"), std::vector<std::string>{"a.txt"});
  c["image"]["size"] = "big";
  test::write_text(*tmp_ / "bad.json", c.dump());
  const test::RunResult b = run({"--out", (*tmp_ / "y").string()}, "bad.json");
  EXPECT_EQ(b.exit_code, 1);
  EXPECT_NE(b.err.find("image.size"), std::string::npos) << b.err;
  EXPECT_FALSE(fs::exists(*tmp_ / "y")) << "nothing is written before the config is checked";
}

TEST_F(CliDataset, AblationPairsRenderTheSameSamplesWithEachVariant) {
  json c = json::parse(test::read_text(*tmp_ / "cfg.json"));
  c["count"] = 2;
  test::write_text(*tmp_ / "pairs.json", c.dump());
  const fs::path d = *tmp_ / "pairs";
  test::expect_ok(run({"--out", d.string(), "--ablation-pairs"}, "pairs.json"));
  for (const char* v : {"full", "none", "displacement", "albedo"}) {
    EXPECT_TRUE(fs::exists(d / v / "000001_meta.json")) << v;
    const json m = json::parse(test::read_text(d / v / "000001_meta.json"));
    EXPECT_EQ(m["variant"], v);
  }
  // the same sample: same camera and lighting, only the wrinkles differ; the full variant is the plain dataset's
  const json full = json::parse(test::read_text(d / "full/000000_meta.json")), none = json::parse(test::read_text(d / "none/000000_meta.json"));
  EXPECT_EQ(full["camera"], none["camera"]);
  EXPECT_EQ(full["environment"], none["environment"]);
  EXPECT_EQ(test::read_text(d / "full/000000.png"), test::read_text(ref() / "000000.png"));
  test::expect_ok(test::run_furrow({"check", d.string()}));
  test::expect_ok(test::run_furrow({"viz", "dataset", d.string(), "--variant", "none", "-o", (*tmp_ / "pairs.png").string()}));
}

TEST_F(CliDataset, WrinkleKeysAreDrawnPerIdentityAndRecorded) {
  // strength 0 renders each sample as its "none" variant, byte for byte (same draws otherwise)
  json c = json::parse(test::read_text(*tmp_ / "cfg.json"));
  c["count"] = 2;
  c["wrinkles"]["strength"] = 0;
  test::write_text(*tmp_ / "zero.json", c.dump());
  test::expect_ok(run({"--out", (*tmp_ / "zero").string()}, "zero.json"));
  if (!fs::exists(*tmp_ / "pairs" / "none" / "000000.png")) {
    json p = json::parse(test::read_text(*tmp_ / "cfg.json"));
    p["count"] = 2;
    test::write_text(*tmp_ / "pairs.json", p.dump());
    test::expect_ok(run({"--out", (*tmp_ / "pairs").string(), "--ablation-pairs"}, "pairs.json"));
  }
  for (const char* f : {"000000.png", "000001.png", "000001_normals.exr"})
    EXPECT_EQ(test::read_text(*tmp_ / "zero" / f), test::read_text(*tmp_ / "pairs" / "none" / f)) << f;
  const json z = json::parse(test::read_text(*tmp_ / "zero" / "000000_meta.json"));
  EXPECT_EQ(z["wrinkles"]["tension"]["settings"]["strength"], 0.0);
  EXPECT_EQ(z["wrinkles"]["tension"]["overridden"], json::array({"strength"}));
  EXPECT_EQ(z["wrinkles"]["drawn_per"], "identity");
  // a range, drawn once per identity: the samples of an identity share it, identities differ
  c = json::parse(test::read_text(*tmp_ / "cfg.json"));
  c["count"] = 4;
  c["wrinkles"]["strength_scale"] = {0.5, 2.0};
  test::write_text(*tmp_ / "scaled.json", c.dump());
  test::expect_ok(run({"--out", (*tmp_ / "scaled").string()}, "scaled.json"));
  std::vector<double> scale, strength;
  for (int i = 0; i < 4; ++i) {
    const json m = json::parse(test::read_text(*tmp_ / "scaled" / ("00000" + std::to_string(i) + "_meta.json")));
    scale.push_back(m["wrinkles"]["strength_scale"].get<double>());
    strength.push_back(m["wrinkles"]["tension"]["settings"]["strength"].get<double>());
    EXPECT_EQ(m["wrinkles"]["tension"]["source"], "add-on defaults") << "the fixture identities record no settings";
    EXPECT_NEAR(strength.back(), scale.back(), 1e-12) << "the add-on's strength 1, scaled";
  }
  EXPECT_EQ(scale[0], scale[1]);
  EXPECT_EQ(scale[2], scale[3]);
  EXPECT_NE(scale[0], scale[2]);
  test::expect_ok(test::run_furrow({"check", (*tmp_ / "scaled").string()}));
  // a vertex mask that is not a mask of the model is refused before anything is rendered
  c["wrinkles"] = {{"vertex_mask", "nomask.json"}};
  test::write_text(*tmp_ / "badmask.json", c.dump());
  const test::RunResult r = run({"--out", (*tmp_ / "badmask").string()}, "badmask.json");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("wrinkles.vertex_mask"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(*tmp_ / "badmask"));
}

TEST_F(CliDataset, ProceduralCreasesWithASeverityDrawnPerIdentity) {
  // An identity with neutral maps only: each dataset identity gets procedural creases at its drawn
  // severity (two levels: 0 and 1), built in memory; the samples say so and differ with the severity.
  test::expect_ok(test::run_furrow({"make-fixture-identity", "--mesh", test::ict_path("generic_neutral_mesh.obj").string(),
                                    "--materials", "M_Face", "--size", "64", "--seed", "8", "--neutral-only", "-o",
                                    (*tmp_ / "plain").string()}));
  json c = json::parse(test::read_text(*tmp_ / "cfg.json"));
  c["count"] = 4;
  c["samples_per_identity"] = 1;
  c["identities"] = {"plain"};
  c["expression"] = {{"shapes", {"browInnerUp_L", "browInnerUp_R"}}};
  c["wrinkles"]["procedural"] = {{"severity", {0, 1}}, {"levels", 2}, {"expressions", {"browInnerUp_L+browInnerUp_R"}}};
  test::write_text(*tmp_ / "proc.json", c.dump());
  test::expect_ok(run({"--out", (*tmp_ / "proc").string()}, "proc.json"));
  std::set<double> severities;
  for (int i = 0; i < 4; ++i) {
    const json m = json::parse(test::read_text(*tmp_ / "proc" / ("00000" + std::to_string(i) + "_meta.json")));
    ASSERT_TRUE(m["wrinkles"].contains("procedural")) << m["wrinkles"].dump();
    severities.insert(m["wrinkles"]["procedural"]["severity"].get<double>());
    EXPECT_NE(m["wrinkles"]["procedural"]["made"].get<std::string>().find("GENERATED"), std::string::npos);
    EXPECT_EQ(m["wrinkles"]["tension"]["source"], "identity") << "the calibrated strength of the build";
    EXPECT_EQ(m["identity"]["maps"]["wrinkles"], "generated") << "procedural creases built here";
    EXPECT_EQ(m["identity"]["maps"]["neutral"], "fixture");
    EXPECT_GT(m["wrinkles"]["tension"]["settings"]["strength"].get<double>(), 1.0);
  }
  EXPECT_EQ(severities, (std::set<double>{0.0, 1.0}));
  test::expect_ok(test::run_furrow({"check", (*tmp_ / "proc").string()}));
}

TEST_F(CliDataset, ShapesDrawnFromTheModelWearTheLibrarysTextures) {
  // "shape": "model" with all 100 ICT-FaceKit modes: each dataset identity is a drawn shape wearing a
  // drawn texture source; its samples share both, and the samples say which.
  json c = json::parse(test::read_text(*tmp_ / "cfg.json"));
  c["count"] = 4;
  c["samples_per_identity"] = 2;
  c["identities"] = {"id5"};
  c["shape"] = {{"source", "model"},
                {"identity_modes", test::data_path("ict-facekit/derived/identity_modes_100.npy").string()}};
  test::write_text(*tmp_ / "shaped.json", c.dump());
  const test::RunResult r = test::run_furrow({"dataset", "--config", (*tmp_ / "shaped.json").string(), "--out",
                                              (*tmp_ / "shaped").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("2 identities wearing 1 texture sources"), std::string::npos) << r.out;
  std::vector<json> meta;
  for (int i = 0; i < 4; ++i)
    meta.push_back(json::parse(test::read_text(*tmp_ / "shaped" / ("00000" + std::to_string(i) + "_meta.json"))));
  for (const json& m : meta) {
    EXPECT_EQ(m["identity"]["shape"]["source"], "model");
    EXPECT_EQ(m["identity"]["shape"]["coefficients"].size(), 100u);
    EXPECT_EQ(m["identity"]["dir"], (*tmp_ / "id5").string());
    EXPECT_NE(m["identity"]["shape"]["model"].get<std::string>().find("100 identity modes"), std::string::npos);
  }
  EXPECT_EQ(meta[0]["identity"]["shape"]["coefficients"], meta[1]["identity"]["shape"]["coefficients"]);
  EXPECT_NE(meta[0]["identity"]["shape"]["coefficients"], meta[2]["identity"]["shape"]["coefficients"]);
  // so are the eyes, drawn per identity within the defaults' ranges (docs/render.md#eyes)
  for (const json& m : meta) {
    EXPECT_GE(m["eyes"]["iris_melanin"].get<double>(), 0.0);
    EXPECT_LE(m["eyes"]["iris_melanin"].get<double>(), 1.0);
    EXPECT_GE(m["eyes"]["pupil"].get<double>(), 0.2);
    EXPECT_LE(m["eyes"]["pupil"].get<double>(), 0.45);
  }
  EXPECT_EQ(meta[0]["eyes"], meta[1]["eyes"]);
  EXPECT_NE(meta[0]["eyes"]["seed"], meta[2]["eyes"]["seed"]);
  // The two identities are different heads: their dense landmarks' pixels differ, and differ from
  // the library identity's own shape rendered with the same draws.
  const std::string d0 = test::read_text(*tmp_ / "shaped" / "000000_dense_ldmks.npy");
  const std::string d2 = test::read_text(*tmp_ / "shaped" / "000002_dense_ldmks.npy");
  EXPECT_NE(d0, d2);
  json lib = c;
  lib.erase("shape");
  test::write_text(*tmp_ / "unshaped.json", lib.dump());
  test::expect_ok(run({"--out", (*tmp_ / "unshaped").string()}, "unshaped.json"));
  EXPECT_NE(d0, test::read_text(*tmp_ / "unshaped" / "000000_dense_ldmks.npy"));
  EXPECT_EQ(json::parse(test::read_text(*tmp_ / "unshaped" / "000000_meta.json"))["identity"]["shape"]["source"], "library");
  test::expect_ok(test::run_furrow({"check", (*tmp_ / "shaped").string()}));
  // A model without identity modes cannot draw shapes: refused before anything is rendered.
  c["model"] = test::data_path("facecap/derived/facecap_decoded.glb").string();
  c["shape"] = {{"source", "model"}};
  c["expression"] = json::object();
  test::write_text(*tmp_ / "nomodes.json", c.dump());
  const test::RunResult bad = run({"--out", (*tmp_ / "nomodes").string()}, "nomodes.json");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("shape.source"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(*tmp_ / "nomodes"));
}

TEST_F(CliDataset, SkinTonesDrawnPerIdentity) {
  // Each dataset identity's texture source carried to its drawn tone: the samples record the target
  // ITA and the one the albedo reached, an identity's samples share it, and darker tones render darker.
  json c = json::parse(test::read_text(*tmp_ / "cfg.json"));
  c["count"] = 6;
  c["samples_per_identity"] = 2;
  c["identities"] = {"id5"};
  c["skin_tone"] = {{"ita_deg", {-50, 65}}};
  c["lighting"] = {{"environments", {"studio"}}};
  test::write_text(*tmp_ / "toned.json", c.dump());
  test::expect_ok(run({"--out", (*tmp_ / "toned").string()}, "toned.json"));
  std::vector<double> target;
  for (int i = 0; i < 6; ++i) {
    const json m = json::parse(test::read_text(*tmp_ / "toned" / ("00000" + std::to_string(i) + "_meta.json")));
    const json& t = m["identity"]["skin_tone"];
    target.push_back(t["target_ita_deg"].get<double>());
    EXPECT_NEAR(t["ita_deg"].get<double>(), target.back(), 1.5) << "the albedo reaches the drawn tone";
    EXPECT_NE(t["made"].get<std::string>().find("GENERATED"), std::string::npos);
    EXPECT_EQ(m["identity"]["maps"]["neutral"], "fixture");
    EXPECT_EQ(m["identity"]["maps"]["wrinkles"], "fixture");
    EXPECT_TRUE(m["identity"]["maps"].contains("albedo_tone"));
  }
  EXPECT_EQ(target[0], target[1]);
  EXPECT_EQ(target[2], target[3]);
  EXPECT_NE(target[0], target[2]);
  test::expect_ok(test::run_furrow({"check", (*tmp_ / "toned").string()}));
}

TEST_F(CliDataset, HairDrawnPerIdentityIsLabelledAndRecorded) {
  // "hair": each dataset identity's scalp hair (length and melanin drawn per identity), lashes and
  // brows: an identity's samples share them, the samples record them, the segmentation has hair
  // pixels (13) and lists the class, and two runs give the same bytes.
  json c = json::parse(test::read_text(*tmp_ / "cfg.json"));
  c["count"] = 4;
  c["samples_per_identity"] = 2;
  c["identities"] = {"id5"};
  c["hair"] = {{"length_mm", {15, 40}}, {"strands", 6000}, {"beard_share", 1.0}, {"beard_length_mm", {2, 8}}};
  c["image"] = {{"size", 64}, {"spp", 4}, {"min_spp", 2}, {"bounces", 1}};
  c["pose"] = {{"yaw", {{"sigma_deg", 0.001}}}, {"pitch", {{"sigma_deg", 0.001}}}, {"roll", {{"sigma_deg", 0.001}}}};
  test::write_text(*tmp_ / "haired.json", c.dump());
  test::expect_ok(run({"--out", (*tmp_ / "haired").string()}, "haired.json"));
  std::vector<json> meta;
  for (int i = 0; i < 4; ++i) {
    meta.push_back(json::parse(test::read_text(*tmp_ / "haired" / ("00000" + std::to_string(i) + "_meta.json"))));
    const json& h = meta.back()["hair"];
    EXPECT_GE(h["length_mm"].get<double>(), 15.0);
    EXPECT_LE(h["length_mm"].get<double>(), 40.0);
    EXPECT_GT(h["scalp_strands"].get<int>(), 5000);
    EXPECT_EQ(h["lashes"].get<int>(), 380);
    EXPECT_GT(h["brows"].get<int>(), 100);
    EXPECT_NE(h["origin"].get<std::string>().find("generated"), std::string::npos);
    EXPECT_EQ(meta.back()["segmentation_classes"]["13"], "hair");
    EXPECT_GT(h["beard_strands"].get<int>(), 1000) << "every identity has a beard (beard_share 1)";
    EXPECT_GE(h["beard_length_mm"].get<double>(), 2.0);
    EXPECT_EQ(meta.back()["segmentation_classes"]["14"], "beard");
    const Image8 seg = read_image8(*tmp_ / "haired" / ("00000" + std::to_string(i) + "_seg.png"));
    const auto hair = std::count(seg.pixels.begin(), seg.pixels.end(), std::uint8_t{13});
    EXPECT_GT(hair, 50) << "sample " << i;
  }
  EXPECT_EQ(meta[0]["hair"], meta[1]["hair"]);
  EXPECT_NE(meta[0]["hair"]["seed"], meta[2]["hair"]["seed"]);
  test::expect_ok(run({"--out", (*tmp_ / "haired2").string()}, "haired.json"));
  expect_same_tree(*tmp_ / "haired", *tmp_ / "haired2");
  test::expect_ok(test::run_furrow({"check", (*tmp_ / "haired").string()}));
}

// --force replaces a dataset folder only as far as its files are the dataset's: a user's file inside
// is named and the run refused before anything is deleted; without it the folder is rebuilt, the
// same bytes as the reference.
TEST_F(CliDataset, ForceReplacesOnlyTheDatasetsOwnFiles) {
  const fs::path d = *tmp_ / "forced";
  test::expect_ok(run({"--out", d.string()}));
  test::write_text(d / "notes.txt", "mine");
  const std::string first = test::read_text(d / "000000.png");
  test::RunResult r = run({"--out", d.string(), "--force"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("notes.txt"), std::string::npos) << r.err;
  EXPECT_EQ(test::read_text(d / "notes.txt"), "mine");
  EXPECT_EQ(test::read_text(d / "000000.png"), first) << "nothing deleted";
  fs::remove(d / "notes.txt");
  test::expect_ok(run({"--out", d.string(), "--force"}));
  expect_same_tree(ref(), d);
  // a folder that is not a dataset is not replaced
  fs::create_directories(*tmp_ / "plainfolder");
  test::write_text(*tmp_ / "plainfolder" / "x.txt", "x");
  r = run({"--out", (*tmp_ / "plainfolder").string(), "--force"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("not a furrow dataset"), std::string::npos) << r.err;
  EXPECT_EQ(test::read_text(*tmp_ / "plainfolder" / "x.txt"), "x");
}

TEST_F(CliDataset, ReplaysCapturedExpressions) {
  json c = json::parse(test::read_text(*tmp_ / "cfg.json"));
  c["count"] = 2;
  c["expression"] = {{"source", "capture"}, {"captures", {test::data_path("facecap/derived/facecap_animation.json").string()}}};
  test::write_text(*tmp_ / "capture.json", c.dump());
  const fs::path d = *tmp_ / "capture";
  test::expect_ok(run({"--out", d.string()}, "capture.json"));
  float total = 0;
  for (const char* f : {"000000_meta.json", "000001_meta.json"}) {
    const json m = json::parse(test::read_text(d / f));
    EXPECT_EQ(m["expression"]["source"], "capture");
    EXPECT_GE(m["expression"]["capture"]["frame"].get<int>(), 0);
    EXPECT_EQ(m["expression"]["coefficients"].size(), 53u) << "mapped onto every ICT-FaceKit shape";
    for (const json& w : m["expression"]["coefficients"]) total += w.get<float>();
  }
  EXPECT_GT(total, 0.0f) << "the captured frames drive the model";
  test::expect_ok(test::run_furrow({"check", d.string()}));
}

TEST_F(CliDataset, VizDatasetDrawsAContactSheetWithLandmarks) {
  const fs::path out = *tmp_ / "sheet.png";
  test::expect_ok(test::run_furrow({"viz", "dataset", ref().string(), "-o", out.string(), "--tile", "64", "--columns", "3"}));
  const Image8 sheet = read_image8(out);
  EXPECT_GE(sheet.width, 3 * 64);
  EXPECT_GE(sheet.height, 2 * 64);
  int green = 0;
  for (Index y = 0; y < sheet.height; ++y)
    for (Index x = 0; x < sheet.width; ++x)
      green += sheet.at(y, x, 0) == 60 && sheet.at(y, x, 1) == 255 && sheet.at(y, x, 2) == 60;
  EXPECT_GT(green, 6 * 20) << "landmark dots on every tile";
  const test::RunResult again = test::run_furrow({"viz", "dataset", ref().string(), "-o", out.string()});
  EXPECT_EQ(again.exit_code, 2) << "nothing overwritten without --force: " << again.err;
}

// The Face Synthetics files (../shared/data/facesynthetics-100) and furrow's parse alike through the
// eval module: same keys, 70 points each, the same "%.3f %.3f" lines and files next to them.
TEST_F(CliDataset, ParsesLikeFaceSynthetics) {
  const fs::path fsyn = test::data_path("facesynthetics-100/dataset_100");
  const LandmarkTable theirs = read_landmarks(fsyn);
  // read_landmarks takes *_ldmks.txt only; furrow's other .txt-less extras are ignored like their pngs
  const LandmarkTable ours = read_landmarks(ref());
  ASSERT_EQ(ours.size(), static_cast<std::size_t>(kCount));
  ASSERT_GE(theirs.size(), 20u);
  const std::regex key("^[0-9]{6}$"), line("^-?[0-9]+\\.[0-9]{3} -?[0-9]+\\.[0-9]{3}$");
  auto check = [&](const fs::path& dir, const LandmarkTable& t) {
    for (const auto& [k, pts] : t) {
      EXPECT_TRUE(std::regex_match(k, key)) << k;
      EXPECT_EQ(pts.rows(), kIbug70) << k;
      EXPECT_EQ(ibug68_points(pts).rows(), kIbug68);
      EXPECT_TRUE(fs::exists(dir / (k + ".png"))) << k;
      EXPECT_TRUE(fs::exists(dir / (k + "_seg.png"))) << k;
      const Image8 seg = read_image8(dir / (k + "_seg.png"));
      EXPECT_EQ(seg.channels, 1) << k;
      std::istringstream in(test::read_text(dir / (k + "_ldmks.txt")));
      std::string l;
      int n = 0;
      while (std::getline(in, l)) {
        if (!l.empty() && l.back() == '\r') l.pop_back();
        EXPECT_TRUE(std::regex_match(l, line)) << dir / k << ": " << l;
        ++n;
      }
      EXPECT_EQ(n, 70);
      // the file parsed alone gives the same points as the folder
      EXPECT_EQ(read_ldmks_txt(dir / (k + "_ldmks.txt")), pts);
    }
  };
  check(fsyn, theirs);
  check(ref(), ours);
  // pupils: 68 is the right pupil, on the image's left of the left pupil 69, in both (frontal-ish faces)
  int ours_ok = 0, theirs_ok = 0;
  for (const auto& [k, p] : ours) ours_ok += p(68, 0) < p(69, 0);
  for (const auto& [k, p] : theirs) theirs_ok += p(68, 0) < p(69, 0);
  EXPECT_GE(ours_ok, kCount - 1);
  EXPECT_GE(theirs_ok, static_cast<int>(theirs.size()) - 2);
  // and the right eye corner 36 is left of the left eye's 45, like theirs
  for (const auto& [k, p] : ours) EXPECT_LT(p(36, 0), p(45, 0)) << k;
}

}  // namespace
}  // namespace furrow
