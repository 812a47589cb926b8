// Every CSV the published add-on produced (../shared/reference/mesh-tension/outputs) reproduced through
// `furrow tension`: t_initial, the propagated maps (which vertices are absent included), t_merged and
// both weights within 1e-6. The add-on's bias beta is passed as furrow's b = -beta.
#include "support/csv.h"
#include "support/test_data.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <sstream>

namespace furrow {
namespace {

using test::CsvTable;

struct ReferenceCase {
  std::string mesh, name, csv, mask;
  double strength = 1, bias = 0;
  int stretch = 0, compress = 0;
};

std::vector<ReferenceCase> load_cases() {
  std::vector<ReferenceCase> cases;
  try {
    std::ifstream in(test::reference_path("mesh-tension/cases.json"));
    const auto j = nlohmann::json::parse(in);
    for (const auto& c : j.at("cases")) {
      ReferenceCase rc;
      rc.mesh = c.at("mesh");
      rc.name = c.at("case");
      rc.csv = c.at("csv");
      // "left_half: vertices with rest x < 0 (indices listed in mask_left_half.json)" -> the file name.
      const std::string mask = c.at("vertex_mask");
      if (!mask.empty()) {
        const std::size_t at = mask.find("mask_");
        const std::size_t end = mask.find(".json", at);
        if (at == std::string::npos || end == std::string::npos) throw std::runtime_error("cannot read mask " + mask);
        rc.mask = mask.substr(at, end + 5 - at);
      }
      rc.strength = c.at("strength");
      rc.bias = c.at("bias");
      rc.stretch = c.at("stretch_iterations");
      rc.compress = c.at("compress_iterations");
      cases.push_back(rc);
    }
  } catch (const std::exception& e) {
    // Keep the failure visible: one case that fails with the reason.
    ReferenceCase missing;
    missing.mesh = "missing_reference";
    missing.name = e.what();
    cases.push_back(missing);
  }
  return cases;
}

void PrintTo(const ReferenceCase& c, std::ostream* os) { *os << c.mesh << "/" << c.name; }

class AddonReference : public ::testing::TestWithParam<ReferenceCase> {};

void expect_column(const CsvTable& ours, const std::string& our_col, const CsvTable& ref, const std::string& ref_col,
                   double tol, bool presence_matters) {
  const auto& a = ours.column(our_col);
  const auto& b = ref.column(ref_col);
  ASSERT_EQ(a.size(), b.size());
  int mismatches = 0;
  double worst = 0;
  for (std::size_t v = 0; v < a.size(); ++v) {
    if (presence_matters) {
      if (a[v].has_value() != b[v].has_value()) {
        if (++mismatches <= 5) {
          ADD_FAILURE() << our_col << ": vertex " << v << " is " << (a[v] ? "present" : "absent") << " in furrow but "
                        << (b[v] ? "present" : "absent") << " in the add-on's " << ref_col;
        }
        continue;
      }
    }
    if (!a[v] || !b[v]) continue;
    const double d = std::abs(*a[v] - *b[v]);
    worst = std::max(worst, d);
    if (d > tol && ++mismatches <= 5) {
      ADD_FAILURE() << our_col << ": vertex " << v << " furrow " << *a[v] << " add-on " << *b[v] << " (diff " << d << ")";
    }
  }
  EXPECT_EQ(mismatches, 0) << our_col << " vs " << ref_col << ", largest difference " << worst;
  ::testing::Test::RecordProperty(our_col + "_max_abs_diff", std::to_string(worst));
}

TEST_P(AddonReference, CliReproducesAddonCsv) {
  const ReferenceCase& c = GetParam();
  ASSERT_NE(c.mesh, "missing_reference") << c.name;
  const auto root = test::reference_path("mesh-tension");
  test::TempDir tmp;
  const auto out = tmp / "out.csv";
  std::vector<std::string> args = {"tension",
                                   (root / "meshes" / (c.mesh + "_rest.obj")).string(),
                                   (root / "meshes" / (c.mesh + "_deformed.obj")).string(),
                                   "--strength", std::to_string(c.strength),
                                   "--bias", std::to_string(-c.bias),  // add-on beta -> paper's b = -beta
                                   "--stretch-iterations", std::to_string(c.stretch),
                                   "--compress-iterations", std::to_string(c.compress),
                                   "--output", out.string()};
  if (!c.mask.empty()) {
    args.push_back("--mask");
    args.push_back((root / c.mask).string());
  }
  const auto run = test::run_furrow(args);
  ASSERT_EQ(run.exit_code, 0) << run.err;

  const CsvTable ours = test::read_csv(out);
  const CsvTable ref = test::read_csv(root / c.csv);
  ASSERT_EQ(ours.header, (std::vector<std::string>{"vertex_index", "t_initial", "t_stretch", "t_compress", "t_merged",
                                                   "w_stretch", "w_compress"}));
  ASSERT_EQ(ours.rows, ref.rows);
  expect_column(ours, "vertex_index", ref, "vertex_index", 0.0, true);
  expect_column(ours, "t_initial", ref, "t_initial", 1e-6, true);
  expect_column(ours, "t_stretch", ref, "t_stretch_propagated", 1e-6, true);
  expect_column(ours, "t_compress", ref, "t_compress_propagated", 1e-6, true);
  expect_column(ours, "t_merged", ref, "t_merged", 1e-6, true);
  expect_column(ours, "w_stretch", ref, "stretch_weight", 1e-6, true);
  expect_column(ours, "w_compress", ref, "compress_weight", 1e-6, true);
}

std::string case_name(const ::testing::TestParamInfo<ReferenceCase>& info) {
  std::string s = info.param.mesh + "__" + info.param.name;
  for (char& ch : s) {
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  }
  return s;
}

INSTANTIATE_TEST_SUITE_P(AllCases, AddonReference, ::testing::ValuesIn(load_cases()), case_name);

}  // namespace
}  // namespace furrow

namespace furrow {
namespace {

// A glTF with morph targets stands in for the DEFORMED file: --target NAME and --frame K.
TEST(CliGltf, TargetMatchesTheObjPairAndFramesAreChecked) {
  const auto glb = test::data_path("facecap/derived/facecap_decoded.glb");
  const auto obj = test::data_path("facecap/derived/obj");
  test::TempDir tmp;
  auto r = test::run_furrow({"tension", glb.string(), "--target", "jawOpen", "-o", (tmp / "glb.csv").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run_furrow({"tension", (obj / "head_neutral.obj").string(), (obj / "head_jawOpen.obj").string(), "-o",
                        (tmp / "obj.csv").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const test::CsvTable a = test::read_csv(tmp / "glb.csv"), b = test::read_csv(tmp / "obj.csv");
  ASSERT_EQ(a.rows, 2694u);
  double worst = 0;
  for (std::size_t v = 0; v < a.rows; ++v) worst = std::max(worst, std::abs(*a.column("t_merged")[v] - *b.column("t_merged")[v]));
  EXPECT_LT(worst, 1e-4) << "the OBJ pair is the same head under a rigid rotation";

  r = test::run_furrow({"tension", glb.string(), "--frame", "200", "--weld", "-o", (tmp / "f.csv").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::read_csv(tmp / "f.csv").rows, 2694u) << "welded results map back to every input vertex";

  r = test::run_furrow({"tension", glb.string(), "--frame", "335", "-o", (tmp / "bad.csv").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("has 335 frames"), std::string::npos) << r.err;
  r = test::run_furrow({"tension", glb.string(), "--target", "smirk", "-o", (tmp / "bad.csv").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no morph target 'smirk'"), std::string::npos) << r.err;
  r = test::run_furrow({"tension", (obj / "head_neutral.obj").string(), "--target", "jawOpen", "-o",
                        (tmp / "bad.csv").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("need a glTF rest mesh"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(tmp / "bad.csv"));
}

}  // namespace
}  // namespace furrow
