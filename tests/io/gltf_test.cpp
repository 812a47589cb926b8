#include <furrow/core/error.h>
#include <furrow/geometry/tension.h>
#include <furrow/geometry/weld.h>
#include <furrow/io/gltf.h>
#include <furrow/io/obj.h>

#include "support/test_data.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

namespace furrow {
namespace {

TEST(Gltf, FacecapHeadWithMorphTargetsAndAnimation) {
  const GltfMesh g = read_gltf(test::data_path("facecap/derived/facecap_decoded.glb"));
  EXPECT_EQ(g.name, "head");
  EXPECT_EQ(g.mesh.vertex_count(), 2694);
  EXPECT_EQ(g.mesh.face_count(), 5032);
  ASSERT_EQ(g.targets.size(), 52u);
  EXPECT_EQ(g.targets[0].name, "browInnerUp");
  EXPECT_EQ(g.targets[24].name, "jawOpen");
  EXPECT_EQ(g.targets[51].name, "tongueOut");
  EXPECT_EQ(g.targets[51].position_deltas.cwiseAbs().maxCoeff(), 0.0f) << "tongueOut is empty upstream";
  ASSERT_FALSE(g.animations.empty());
  const MorphAnimation& a = g.animations.front();
  EXPECT_EQ(a.times.size(), 335u);
  EXPECT_EQ(a.weights.rows(), 335);
  EXPECT_EQ(a.weights.cols(), 52);
  EXPECT_GE(a.weights.minCoeff(), 0.0f);
  EXPECT_LE(a.weights.maxCoeff(), 1.0f);
  EXPECT_GT(a.weights.maxCoeff(), 0.5f);
  EXPECT_TRUE(g.mesh.has_uvs());
}

TEST(Gltf, AnimationWeightsMatchTheDerivedJson) {
  // facecap_animation.json holds the same performance, decoded independently and rounded to 4
  // decimals: every key time and every weight of every target, by name, must agree.
  const GltfMesh g = read_gltf(test::data_path("facecap/derived/facecap_decoded.glb"));
  const nlohmann::json j = nlohmann::json::parse(test::read_text(test::data_path("facecap/derived/facecap_animation.json")));
  ASSERT_FALSE(g.animations.empty());
  const MorphAnimation& a = g.animations.front();
  const auto& names = j.at("target_names");
  const auto& times = j.at("times");
  const auto& weights = j.at("weights");
  ASSERT_EQ(names.size(), g.targets.size());
  EXPECT_EQ(a.interpolation, j.at("interpolation").get<std::string>());
  ASSERT_EQ(times.size(), a.times.size());
  ASSERT_EQ(weights.size(), static_cast<std::size_t>(a.weights.rows()));
  ASSERT_EQ(static_cast<Index>(a.weights.cols()), static_cast<Index>(g.targets.size()));
  double worst_time = 0, worst_weight = 0, weight_sum = 0;
  for (std::size_t k = 0; k < times.size(); ++k) {
    worst_time = std::max(worst_time, std::abs(a.times[k] - times[k].get<double>()));
    ASSERT_EQ(weights[k].size(), names.size()) << "key " << k;
    for (std::size_t c = 0; c < names.size(); ++c) {
      const Index t = find_morph_target(g, names[c].get<std::string>());
      const double expected = weights[k][c].get<double>();
      worst_weight = std::max(worst_weight, std::abs(a.weights(static_cast<Index>(k), t) - expected));
      weight_sum += expected;
    }
  }
  EXPECT_LT(worst_time, 1e-4) << "seconds";
  EXPECT_LT(worst_weight, 1e-4) << "the JSON's weights are rounded to 4 decimals";
  EXPECT_GT(weight_sum, 100.0) << "the performance moves the face";
}

TEST(Gltf, TargetTensionMatchesTheDerivedObj) {
  // The derived OBJs are the same head under a rigid rotation (and the glTF's v flip); tension is
  // invariant to that, so jawOpen's tension from the glb equals the one from the OBJ pair.
  const GltfMesh g = read_gltf(test::data_path("facecap/derived/facecap_decoded.glb"));
  const Mesh neutral = read_obj(test::data_path("facecap/derived/obj/head_neutral.obj"));
  const Mesh jaw = read_obj(test::data_path("facecap/derived/obj/head_jawOpen.obj"));
  ASSERT_EQ(neutral.vertex_count(), g.mesh.vertex_count());
  ASSERT_EQ(neutral.face_vertices, g.mesh.face_vertices);
  VectorXf w = VectorXf::Zero(52);
  w[find_morph_target(g, "jawOpen")] = 1.0f;
  const TensionResult from_glb = TensionEvaluator(g.mesh).evaluate(morph_positions(g, w));
  const TensionResult from_obj = TensionEvaluator(neutral).evaluate(jaw.positions);
  EXPECT_LT((from_glb.tension - from_obj.tension).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_GT(from_glb.tension.cwiseAbs().maxCoeff(), 0.05);
  // UVs: glTF v is flipped into OBJ convention.
  ASSERT_TRUE(neutral.has_uvs());
  for (Index c = 0; c < 30; ++c) {
    EXPECT_NEAR(g.mesh.uvs(g.mesh.face_uvs[c], 0), neutral.uvs(neutral.face_uvs[c], 0), 1e-5f);
    EXPECT_NEAR(g.mesh.uvs(g.mesh.face_uvs[c], 1), neutral.uvs(neutral.face_uvs[c], 1), 1e-5f);
  }
}

TEST(Gltf, FacecapIsSplitAlongSeamsAndWelds) {
  const GltfMesh g = read_gltf(test::data_path("facecap/derived/facecap_decoded.glb"));
  const WeldResult w = weld_by_position(g.mesh);
  EXPECT_EQ(w.mesh.vertex_count(), 2659);
}

TEST(Gltf, LeePerrySmithScanReads) {
  const GltfMesh g = read_gltf(test::data_path("lee-perry-smith/LeePerrySmith.glb"));
  EXPECT_EQ(g.mesh.vertex_count(), 9279);
  EXPECT_EQ(g.mesh.face_count(), 17684);
  EXPECT_TRUE(g.targets.empty());
  EXPECT_EQ(weld_by_position(g.mesh).mesh.vertex_count(), 8844);
}

TEST(Gltf, CompressedOriginalNamesTheExtension) {
  try {
    read_gltf(test::data_path("facecap/facecap.glb"));
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("requires the glTF extension(s) KHR_mesh_quantization, EXT_meshopt_compression"), std::string::npos) << e.what();
  }
}

TEST(Gltf, ErrorsAreClear) {
  EXPECT_THROW(read_gltf("/nonexistent.glb"), IoError);
  test::TempDir tmp;
  test::write_text(tmp / "bad.gltf", "{ not json");
  EXPECT_THROW(read_gltf(tmp / "bad.gltf"), InvalidInput);
  test::write_text(tmp / "trunc.glb", "glTF\x02\0\0\0");
  EXPECT_THROW(read_gltf(tmp / "trunc.glb"), InvalidInput);
  const GltfMesh g = read_gltf(test::data_path("facecap/derived/facecap_decoded.glb"));
  EXPECT_THROW(find_morph_target(g, "smirk"), InvalidInput);
  EXPECT_THROW(animation_frame_positions(g, 335), InvalidInput);
  EXPECT_THROW(morph_positions(g, VectorXf::Zero(3)), InvalidInput);
  EXPECT_THROW(read_gltf(test::data_path("facecap/derived/facecap_decoded.glb"), {"no_such_mesh"}), InvalidInput);
}

}  // namespace
}  // namespace furrow
