// Real data: ICT-FaceKit's neutral mesh and UV layout with eyeBlink_L, browDown_L and jawOpen, over
// 2K fixture maps (make_fixture_maps: generated test patterns, not skin). The weight maps must put
// compression and stretch where a person expects them: around the closing left eye, over the
// lowered left brow, and on the chin and lips of the open jaw.
#include <furrow/io/obj.h>
#include <furrow/texture/fixtures.h>
#include <furrow/texture/wrinkle_synthesis.h>

#include "support/test_data.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>

namespace furrow {
namespace {

struct Ict {
  Mesh neutral;
  std::vector<Index> landmarks;  // 68 iBUG landmark vertices
  Ict() {
    const auto dir = test::data_path("ict-facekit/FaceXModel");
    neutral = read_obj(dir / "generic_neutral_mesh.obj");
    std::ifstream in(dir / "vertex_indices.json");
    const auto j = nlohmann::json::parse(in);
    for (const auto& v : j.at("idx_to_landmark_verts")) landmarks.push_back(v.get<Index>());
  }
  // The texel (x, y) of a vertex in a W x H face map (the first M_Face corner that uses it).
  Eigen::Vector2f texel_of(Index vertex, Index size) const {
    for (Index c = 0; c < neutral.corner_count(); ++c) {
      if (neutral.face_vertices[c] != vertex) continue;
      const float u = neutral.uvs(neutral.face_uvs[c], 0), v = neutral.uvs(neutral.face_uvs[c], 1);
      if (u < 0 || u > 1) continue;
      return {u * size, (1 - v) * size};
    }
    return {-1, -1};
  }
  Eigen::Vector2f mean_texel(std::initializer_list<Index> ids, Index size) const {
    Eigen::Vector2f s = Eigen::Vector2f::Zero();
    for (Index i : ids) s += texel_of(landmarks[i], size);
    return s / float(ids.size());
  }
};

const Ict& ict() {
  static const Ict data;
  return data;
}

// Share of a weight map's mass within `radius` texels of `centre`.
double mass_near(const ImageF& w, const Eigen::Vector2f& centre, double radius) {
  double near = 0, total = 0;
  for (Index y = 0; y < w.height; ++y)
    for (Index x = 0; x < w.width; ++x) {
      const double m = w.at(y, x, 0);
      total += m;
      if ((Eigen::Vector2f(x + 0.5f, y + 0.5f) - centre).norm() < radius) near += m;
    }
  return total > 0 ? near / total : 0.0;
}

class IctSynthesis : public ::testing::Test {
protected:
  static constexpr Index kSize = 2048;
  static void SetUpTestSuite() {
    SynthesisOptions o;
    o.texels.materials = {"M_Face"};
    synth_ = new WrinkleSynthesizer(ict().neutral, make_fixture_maps(kSize, kSize, 1), o);
  }
  static void TearDownTestSuite() { delete synth_; }
  static WrinkleFrame frame(const std::string& expression) {
    const Mesh m = read_obj(test::data_path("ict-facekit/FaceXModel/" + expression + ".obj"));
    return synth_->synthesize(m.positions);
  }
  static WrinkleSynthesizer* synth_;
};
WrinkleSynthesizer* IctSynthesis::synth_ = nullptr;

TEST_F(IctSynthesis, EyeBlinkLeftActsAroundTheLeftEye) {
  const WrinkleFrame f = frame("eyeBlink_L");
  const auto left_eye = ict().mean_texel({42, 43, 44, 45, 46, 47}, kSize);
  const auto right_eye = ict().mean_texel({36, 37, 38, 39, 40, 41}, kSize);
  const double c_left = mass_near(f.w_compress, left_eye, 0.08 * kSize);
  const double e_left = mass_near(f.w_expand, left_eye, 0.08 * kSize);
  const double c_right = mass_near(f.w_compress, right_eye, 0.08 * kSize);
  RecordProperty("compress_near_left_eye", std::to_string(c_left));
  RecordProperty("expand_near_left_eye", std::to_string(e_left));
  RecordProperty("compress_near_right_eye", std::to_string(c_right));
  EXPECT_GT(ict().neutral.positions(ict().landmarks[45], 0), 0.0f) << "landmarks 42-47 are the subject's left (+X) eye";
  EXPECT_GT(c_left, 0.6) << "compression around the closing left eye";
  EXPECT_GT(e_left, 0.6) << "the closing lid stretches";
  EXPECT_LT(c_right, 0.05) << "the right eye does not move";
  EXPECT_NE(f.albedo.pixels, synth_->albedo_neutral_linear().pixels);
}

TEST_F(IctSynthesis, BrowDownLeftCompressesOverTheLeftBrow) {
  const WrinkleFrame f = frame("browDown_L");
  const auto left_brow = ict().mean_texel({22, 23, 24, 25, 26}, kSize);
  const auto right_brow = ict().mean_texel({17, 18, 19, 20, 21}, kSize);
  const double c_left = mass_near(f.w_compress, left_brow, 0.12 * kSize);
  const double c_right = mass_near(f.w_compress, right_brow, 0.06 * kSize);
  RecordProperty("compress_near_left_brow", std::to_string(c_left));
  RecordProperty("compress_near_right_brow", std::to_string(c_right));
  EXPECT_GT(c_left, 0.6) << "compression over the lowered left brow";
  EXPECT_LT(c_right, c_left / 4);
}

TEST_F(IctSynthesis, JawOpenStretchesTheChinAndLips) {
  const WrinkleFrame f = frame("jawOpen");
  const auto chin = ict().mean_texel({7, 8, 9}, kSize);
  const auto mouth = ict().mean_texel({48, 54, 57}, kSize);
  const auto forehead = ict().mean_texel({19, 24}, kSize);
  const double e_lower = mass_near(f.w_expand, (chin + mouth) / 2, 0.2 * kSize);
  RecordProperty("expand_near_chin_and_lips", std::to_string(e_lower));
  RecordProperty("expand_near_forehead", std::to_string(mass_near(f.w_expand, forehead, 0.06 * kSize)));
  EXPECT_GT(e_lower, 0.5) << "the chin and lips stretch";
  EXPECT_LT(mass_near(f.w_expand, forehead, 0.06 * kSize), 0.02);
}

}  // namespace
}  // namespace furrow
