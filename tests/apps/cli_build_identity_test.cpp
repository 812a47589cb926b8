// furrow build-identity end to end on James (issue #24's chain): his real neutral scan and SYNTHETIC
// expression scans of his fit (furrow make-synthetic-scans: generated data with painted wrinkles) in
// one folder become an identity with wrinkle maps, a report and pictures; a run killed after its
// neutral fit resumes to the same bytes as an uninterrupted one; settings that differ from an
// unfinished run are refused; the finished folder can move.
#include "support/test_data.h"

#include <furrow/io/identity.h>
#include <furrow/io/image_io.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <thread>

namespace furrow {
namespace {
namespace fs = std::filesystem;


std::string bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(CliBuildIdentity, ScansBecomeAnIdentityWithWrinkleMapsAndAResumableReport) {
  test::TempDir tmp;
  const std::string ict = test::data_path("ict-facekit/FaceXModel").string();
  const std::string james = test::data_path("james-menpo3d/james.obj").string();
  const std::vector<std::string> quick = {"--stiffness", "20,5,2", "--iterations", "2", "--identity-iterations", "3",
                                          "--texture-size", "256"};
  // The synthetic scans come from a fit of James made the same way.
  std::vector<std::string> fit = {"fit", "--model", ict, "--scan", james, "--landmarks",
                                  test::data_path("james-menpo3d/james.ljson").string(), "--texture",
                                  test::data_path("james-menpo3d/james.jpg").string(), "--scan-units", "mm", "--quiet",
                                  "-o", (tmp / "james").string()};
  fit.insert(fit.end(), quick.begin(), quick.end());
  test::expect_ok(test::run_furrow(fit));
  const fs::path scans = tmp / "scans";
  test::expect_ok(test::run_furrow({"make-synthetic-scans", "--identity", (tmp / "james").string(), "--model", ict, "--expressions",
                                    "frown=browDown_L+browDown_R", "raise=browInnerUp_L+browInnerUp_R+browOuterUp_L:0.6+browOuterUp_R:0.6",
                                    "--quiet", "-o", scans.string()}));
  const auto synthetic = nlohmann::json::parse(test::read_text(scans / "synthetic.json"));
  EXPECT_TRUE(synthetic["generated"].get<bool>());
  ASSERT_EQ(synthetic["scans"].size(), 2u);
  EXPECT_NE(test::read_text(scans / "frown.obj").find("SYNTHETIC"), std::string::npos) << "the mesh file says it is generated";
  // The painted wrinkles are in the texture: the raised brows' forehead is not the photo's.
  EXPECT_NE(bytes(scans / "raise.png"), bytes(scans / "frown.png"));
  // One scan leaves its landmarks to dlib.
  fs::remove(scans / "raise.json");

  std::vector<std::string> args = {"build-identity", "--model", ict, "--neutral", james, "--expressions", scans.string(),
                                   "--scan-units", "mm", "--expression-iterations", "6"};
  args.insert(args.end(), quick.begin(), quick.end());
  const auto with_out = [&](const fs::path& out, std::vector<std::string> more = {}) {
    std::vector<std::string> a = args;
    a.insert(a.end(), more.begin(), more.end());
    a.insert(a.end(), {"-o", out.string()});
    return a;
  };
  // Without landmarks beside a scan, and without --detect-landmarks: refused before any work.
  test::expect_rejected("build-identity", {"--model", ict, "--neutral", james, "--expressions", scans.string()}, tmp / "bad", 1,
                        "raise.obj");
  EXPECT_FALSE(fs::exists(tmp / "bad.partial"));
  args.push_back("--detect-landmarks");

  // An uninterrupted run.
  const fs::path whole = tmp / "whole";
  test::expect_ok(test::run_furrow(with_out(whole, {"--quiet"})));
  EXPECT_FALSE(fs::exists(tmp / "whole.partial"));
  for (const char* f : {"report.md", "report.json", "pictures/steps.png", "pictures/maps.png", "identity/identity.json",
                        "neutral/previews/after.png", "fits/frown/previews/frown.fit.png", "fits/frown/previews/frown.tension.png",
                        "fits/raise/previews/raise.detected_landmarks.png", "fits/frown/previews/coarse_mask.png",
                        "identity/tension/frown.png"}) {
    EXPECT_TRUE(fs::exists(whole / f)) << f;
  }
  const auto report = nlohmann::json::parse(test::read_text(whole / "report.json"));
  EXPECT_EQ(report["made_by"], "furrow build-identity");
  ASSERT_EQ(report["expressions"].size(), 2u);
  const auto& frown = report["expressions"][0];
  const auto& raise = report["expressions"][1];
  EXPECT_EQ(frown["name"], "frown");
  EXPECT_EQ(frown["landmarks"]["kind"], "file");
  EXPECT_EQ(raise["landmarks"]["kind"], "detected");
  EXPECT_GT(frown["weights"].value("browDown_L", 0.0), 0.75) << frown["weights"].dump();
  EXPECT_GT(frown["weights"].value("browDown_R", 0.0), 0.75) << frown["weights"].dump();
  EXPECT_GT(raise["weights"].value("browInnerUp_L", 0.0), 0.6) << raise["weights"].dump();
  EXPECT_LT(frown["scan_to_fit"]["mean_mm"].get<double>(), frown["scan_to_neutral"]["mean_mm"].get<double>());
  EXPECT_GT(frown["maps"]["compressed_vertices"].get<double>(), 100);
  ASSERT_EQ(report["steps"].size(), 5u);  // neutral, two fits, maps, maps picture
  EXPECT_NE(report["steps"][0]["command"].get<std::string>().find("furrow fit "), std::string::npos);

  // The identity has wrinkle maps made from the scans' painted textures: the compressed albedo
  // differs from the neutral over a share of the face.
  const Identity id = load_identity(whole / "identity");
  EXPECT_TRUE(id.has_wrinkle_maps);
  EXPECT_EQ(id.wrinkle_origin, MapOrigin::scanned);
  EXPECT_EQ(id.maps.albedo_neutral.width, 256);
  std::size_t differ = 0;
  for (std::size_t p = 0; p < id.maps.albedo_neutral.pixels.size(); ++p) {
    differ += std::abs(id.maps.albedo_compressed.pixels[p] - id.maps.albedo_neutral.pixels[p]) > 0.03f;
  }
  EXPECT_GT(differ, id.maps.albedo_neutral.pixels.size() / 100) << "the painted wrinkles reach the compressed map";
  // Again without --force: refused, nothing touched.
  const auto again = test::run_furrow(with_out(whole, {"--quiet"}));
  EXPECT_NE(again.exit_code, 0);
  EXPECT_NE(again.err.find("already exists"), std::string::npos) << again.err;

  // Killed once its neutral fit is done, then run again: it keeps the neutral fit and ends with the
  // bytes of the uninterrupted run.
  const fs::path killed = tmp / "killed";
  const fs::path partial = tmp / "killed.partial";
  const pid_t pid = test::spawn_furrow(with_out(killed, {"--quiet"}));
  ASSERT_GT(pid, 0);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(5);
  while (!fs::exists(partial / "neutral" / ".furrow-output.json") && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ::kill(pid, SIGKILL);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run finished before it was killed";
  ASSERT_TRUE(fs::exists(partial / "neutral" / "identity.json"));
  EXPECT_FALSE(fs::exists(killed));
  const auto neutral_time = fs::last_write_time(partial / "neutral" / "identity.json");
  // Other settings are refused while the unfinished run is there.
  const auto other = test::run_furrow(with_out(killed, {"--aggregation", "paper"}));
  EXPECT_EQ(other.exit_code, 1);
  EXPECT_NE(other.err.find("settings differ ('aggregation')"), std::string::npos) << other.err;
  const auto resumed = test::run_furrow(with_out(killed));
  test::expect_ok(resumed);
  EXPECT_NE(resumed.err.find("neutral fit: kept from the earlier run"), std::string::npos) << resumed.err;
  EXPECT_FALSE(fs::exists(partial));
  EXPECT_EQ(fs::last_write_time(killed / "neutral" / "identity.json"), neutral_time);
  for (const char* f : {"identity/albedo_compressed.png", "identity/albedo_expanded.png", "identity/displacement_compressed.exr",
                        "fits/frown/frown.obj", "fits/raise/raise.albedo.png", "expressions.json"}) {
    EXPECT_EQ(bytes(killed / f), bytes(whole / f)) << f;
  }
  // The finished folder moves: the identity names its meshes inside itself.
  fs::rename(killed, tmp / "moved");
  EXPECT_TRUE(load_identity(tmp / "moved" / "identity").has_wrinkle_maps);
  const auto manifest = nlohmann::json::parse(test::read_text(tmp / "moved" / "identity" / "identity.json"));
  EXPECT_EQ(manifest["neutral_mesh"], "neutral.obj");
}

}  // namespace
}  // namespace furrow
