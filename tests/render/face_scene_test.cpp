#include <furrow/geometry/primitives.h>
#include <furrow/io/obj.h>
#include <furrow/io/vertex_mask.h>
#include <furrow/render/face_scene.h>

#include "support/test_data.h"

#include <gtest/gtest.h>

#include <map>

namespace furrow {
namespace {

struct Ict {
  Mesh neutral = read_obj(test::data_path("ict-facekit/FaceXModel/generic_neutral_mesh.obj"));
  std::vector<Index> ibug = read_vertex_mask(test::data_path("ict-facekit/FaceXModel/vertex_indices.json"),
                                             "idx_to_landmark_verts");
};

const Ict& ict() {
  static const Ict m;
  return m;
}

TEST(FaceScene, IctMaterialsGetTheirClassesAndSides) {
  const Mesh& m = ict().neutral;
  auto albedo = std::make_shared<ImageF>(64, 64, 3, ColorSpace::linear, 0.4f);
  const std::vector<SurfaceMaterial> mats = face_materials(m, albedo);
  ASSERT_EQ(mats.size(), m.material_names.size());
  std::map<std::string, const SurfaceMaterial*> by;
  for (const SurfaceMaterial& s : mats) by[s.name] = &s;
  EXPECT_EQ(by.at("M_Face")->albedo_map, albedo);
  EXPECT_EQ(by.at("M_Face")->segment, SegmentClass::skin);
  EXPECT_FALSE(by.at("M_BackHead")->albedo_map) << "the back of the head is outside the map's tile";
  EXPECT_NEAR(by.at("M_BackHead")->albedo.x(), 0.4f, 1e-6) << "and takes the face's mean colour";
  EXPECT_EQ(by.at("M_Teeth")->segment, SegmentClass::mouth_interior);
  EXPECT_EQ(by.at("M_GumsTongue")->segment, SegmentClass::mouth_interior);
  // ICT-FaceKit: "Left" is the subject's left, +X
  // Face Synthetics' sides are a frontal image's: its right eye is the subject's left
  EXPECT_EQ(by.at("M_ScleraLeft")->segment, SegmentClass::right_eye);
  EXPECT_EQ(by.at("M_IrisRight")->segment, SegmentClass::left_eye);
  EXPECT_FALSE(by.at("M_EyeOcclusion")->visible);
  EXPECT_FALSE(by.at("M_LacrimalFluid")->visible);
  EXPECT_FALSE(by.at("M_EyeBlend")->visible);
  EXPECT_FALSE(by.at("M_EyeLashes")->visible);
}

TEST(FaceScene, CorneasLetTheIrisShowThrough) {
  Mesh m = ict().neutral;
  const std::size_t before = m.material_names.size();
  const Index moved = split_corneas(m);
  ASSERT_EQ(m.material_names.size(), before + 2) << "one cornea per eye";
  EXPECT_EQ(m.material_names[before], "M_ScleraLeft_Cornea");
  EXPECT_GT(moved, 20);
  EXPECT_LT(moved, 800) << "the front cap only: each sclera has 800 faces";
  int corneas = 0;
  for (const SurfaceMaterial& s : face_materials(m, nullptr)) {
    if (s.name.find("Cornea") != std::string::npos) {
      ++corneas;
      EXPECT_TRUE(s.visible && s.transmissive) << "a clear dielectric";
      EXPECT_FLOAT_EQ(s.ior, 1.376f);
      EXPECT_FALSE(s.occludes_points) << "the pupil landmark is seen through it";
      EXPECT_EQ(s.segment, s.name.find("Left") != std::string::npos ? SegmentClass::right_eye : SegmentClass::left_eye);
    }
    if (s.name.find("Iris") != std::string::npos || (s.name.find("Sclera") != std::string::npos && s.name.find("Cornea") == std::string::npos)) {
      ASSERT_TRUE(s.eye) << s.name << ": a procedural eye albedo";
      EXPECT_EQ(s.eye->part, s.name.find("Iris") != std::string::npos ? EyeShading::Part::iris : EyeShading::Part::sclera);
      EXPECT_GT(s.eye->axis.z(), 0.9) << "the eyes look forward";
      EXPECT_NEAR(s.eye->axis.dot(s.eye->reference), 0.0, 1e-9);
    }
  }
  EXPECT_EQ(corneas, 2);
  // seen from the front, the centre of each eye is the cornea, and behind it the iris
  const RenderScene scene(m, face_materials(m, nullptr));
  FaceLandmarkVertices lm;
  find_pupil_vertices(m, lm);
  for (Index pupil : {lm.pupil_left, lm.pupil_right}) {
    const Eigen::Vector3d p = m.positions.row(pupil).cast<double>().transpose();
    const RenderScene::Hit h = scene.intersect(p + Eigen::Vector3d(0, 0, 20), {0, 0, -1}, 0, 1e9);
    ASSERT_TRUE(h.hit);
    EXPECT_NE(scene.triangle_material(h.triangle).name.find("Cornea"), std::string::npos)
        << scene.triangle_material(h.triangle).name;
    const RenderScene::Hit behind = scene.intersect(p + Eigen::Vector3d(0, 0, 20), {0, 0, -1}, h.t * (1 + 1e-6) + 1e-6, 1e9);
    ASSERT_TRUE(behind.hit);
    EXPECT_NE(scene.triangle_material(behind.triangle).name.find("Iris"), std::string::npos)
        << scene.triangle_material(behind.triangle).name;
  }
  // the melanin reaches the iris' albedo: blue at 0, brown at 1, at the same point
  FaceMaterialOptions blue, brown;
  blue.eyes.iris_melanin = 0;
  brown.eyes.iris_melanin = 1;
  for (std::size_t i = 0; i < m.material_names.size(); ++i) {
    if (m.material_names[i].find("Iris") == std::string::npos) continue;
    const auto b = face_materials(m, nullptr, blue)[i].eye, r = face_materials(m, nullptr, brown)[i].eye;
    const Eigen::Vector3d at = b->centre + (b->axis + 0.35 * b->reference).normalized();  // mid-iris
    EXPECT_GT(b->albedo(at).z(), b->albedo(at).x()) << "blue";
    EXPECT_GT(r->albedo(at).x(), 2 * r->albedo(at).z()) << "brown";
  }
  Mesh plain = make_grid(2, 2, 1, 1);
  EXPECT_EQ(split_corneas(plain), 0);
}

TEST(FaceScene, PupilsAreTheFrontOfEachIris) {
  const Mesh& m = ict().neutral;
  FaceLandmarkVertices lm;
  find_pupil_vertices(m, lm);
  ASSERT_GE(lm.pupil_left, 0);
  ASSERT_GE(lm.pupil_right, 0);
  const Eigen::Vector3f l = m.positions.row(lm.pupil_left), r = m.positions.row(lm.pupil_right);
  EXPECT_GT(l.x(), 2.0f) << "cm: the left eye is at +X";
  EXPECT_LT(r.x(), -2.0f);
  EXPECT_NEAR(l.x(), -r.x(), 0.1f) << "symmetric";
  EXPECT_NEAR(l.y(), r.y(), 0.1f);
  // between the outer eye corners (iBUG 36 and 45) in x, and in front of them in z
  const auto& ib = ict().ibug;
  ASSERT_EQ(ib.size(), 68u);
  const Eigen::Vector3f c36 = m.positions.row(ib[36]), c45 = m.positions.row(ib[45]);
  EXPECT_LT(std::abs(l.x()), std::max(std::abs(c36.x()), std::abs(c45.x())));
  EXPECT_GT(l.z(), std::min(c36.z(), c45.z()));
  // a mesh without eyes has no pupils
  Mesh plain = m;
  plain.material_names.clear();
  plain.face_materials.clear();
  FaceLandmarkVertices none;
  find_pupil_vertices(plain, none);
  EXPECT_EQ(none.pupil_left, -1);
}

TEST(FaceScene, FrontalIctNeutralShowsSkinEyesAndItsLandmarks) {
  const Mesh& m = ict().neutral;
  const RenderScene scene(m, face_materials(m, nullptr));
  const Camera cam = look_at_camera({0, 0, 70}, {0, -1, 3}, {0, 1, 0}, 128, 128, 28);
  RenderOptions o;
  o.min_samples = o.max_samples = 1;
  const RenderResult r = render(scene, cam, Environment::constant({1, 1, 1}), o);
  std::map<int, int> count;
  for (std::uint8_t c : r.segmentation.pixels) ++count[c];
  EXPECT_GT(count[1], 4000) << "skin";
  EXPECT_GT(count[3], 5) << "right eye";
  EXPECT_GT(count[4], 5) << "left eye";
  EXPECT_GT(count[0], 1000) << "background";
  // Face Synthetics' right eye (3) is the one on the image's right: the subject's left (+X)
  double lx = 0, rx = 0;
  int ln = 0, rn = 0;
  for (Index y = 0; y < 128; ++y)
    for (Index x = 0; x < 128; ++x) {
      const int c = r.segmentation.at(y, x, 0);
      if (c == 4) lx += x, ++ln;
      if (c == 3) rx += x, ++rn;
    }
  EXPECT_LT(lx / ln, 64);
  EXPECT_GT(rx / rn, 64);
  // every iBUG landmark of a frontal neutral face is visible, and inside the skin or the eyes
  MatrixX3dR p(68, 3);
  for (int k = 0; k < 68; ++k) p.row(k) = m.positions.row(ict().ibug[k]).cast<double>();
  const ProjectedPoints pp = project_points(scene, cam, p);
  int visible = 0;
  for (int k = 0; k < 68; ++k) {
    visible += pp.visible[k];
    const Index x = static_cast<Index>(pp.pixels(k, 0)), y = static_cast<Index>(pp.pixels(k, 1));
    EXPECT_NE(r.segmentation.at(y, x, 0), 0) << "landmark " << k << " projects onto the background";
  }
  // hidden by the face itself: the jaw points next to the ears (1, 15) and the inner mouth corners
  // (60, 64) behind the lips
  EXPECT_GE(visible, 62);
  for (int k : {36, 37, 38, 39, 42, 43, 44, 45, 30, 8}) EXPECT_EQ(pp.visible[k], 1) << "landmark " << k;
}

}  // namespace
}  // namespace furrow
