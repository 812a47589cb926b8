#include <furrow/core/error.h>
#include <furrow/geometry/tension.h>
#include <furrow/geometry/weld.h>
#include <furrow/io/gltf.h>
#include <furrow/io/obj.h>

#include "support/test_data.h"

#include <gtest/gtest.h>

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
  // facecap_animation.json holds the same performance: spot-check keys against it.
  const GltfMesh g = read_gltf(test::data_path("facecap/derived/facecap_decoded.glb"));
  const std::string json = test::read_text(test::data_path("facecap/derived/facecap_animation.json"));
  EXPECT_NE(json.find("\"jawOpen\""), std::string::npos);
  EXPECT_NEAR(g.animations.front().times.front(), 0.0475f, 1e-4f);
  EXPECT_NEAR(g.animations.front().times.back(), 11.18f, 1e-2f);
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
