// FaceRenderer on ICT-FaceKit (render/face_render.h): the eyes of a frontal render stay inside their
// lids, and a blink shows no eye at all, for the model's mean face and for identity shapes drawn from
// its 100-mode prior (issue 19's rule: eye-class pixels inside the polygon of that eye's six iBUG
// landmarks grown by 3 % of the outer-canthal distance; none at eyeBlink_L = eyeBlink_R = 1).
#include "support/eye_pixels.h"
#include "support/test_data.h"

#include <furrow/io/face_model_io.h>
#include <furrow/io/vertex_mask.h>
#include <furrow/model/sampling.h>
#include <furrow/render/face_render.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

namespace furrow {
namespace {

struct IctWithModes {
  FaceModel model;
  std::vector<Index> ibug;
  IctWithModes() {
    IctModelOptions o;
    o.identity_modes_file = test::data_path("ict-facekit/derived/identity_modes_100.npy");
    o.expressions = {"eyeBlink_L", "eyeBlink_R"};
    model = read_ict_face_model(test::ict_path(""), o);
    ibug = read_vertex_mask(test::ict_path("vertex_indices.json"), "idx_to_landmark_verts");
  }
};

const IctWithModes& ict_with_modes() {
  static const IctWithModes m;
  return m;
}

// Flat maps: the test is about geometry and classes, not the wrinkles.
WrinkleMaps flat_maps() {
  WrinkleMaps m;
  m.albedo_neutral = ImageF(64, 64, 3, ColorSpace::linear, 0.5f);
  m.albedo_compressed = m.albedo_expanded = m.albedo_neutral;
  m.displacement_neutral = ImageF(64, 64, 1, ColorSpace::data, 0.0f);
  m.displacement_compressed = m.displacement_expanded = m.displacement_neutral;
  return m;
}

// Renders `positions` frontally at 256 px (one sample: the classes come from the pixel centres' rays)
// and counts each eye's class pixels inside and outside its grown landmark polygon.
test::EyePixels eye_pixels(const FaceRenderer& renderer, const MatrixX3fR& positions) {
  FaceView view;
  view.width = view.height = 256;
  const PreparedFace face = renderer.prepare(positions, view);
  RenderOptions ro;
  ro.min_samples = ro.max_samples = 1;
  const RenderedFace r = renderer.render(face, Environment::constant({1, 1, 1}), ro);
  std::vector<Eigen::Vector2d> landmarks;
  for (Index k = 0; k < r.landmarks.pixels.rows(); ++k) landmarks.emplace_back(r.landmarks.pixels(k, 0), r.landmarks.pixels(k, 1));
  return test::count_eye_pixels(r.image.segmentation.pixels, static_cast<int>(view.width), static_cast<int>(view.height),
                                landmarks);
}

TEST(FaceRenderer, EyesStayInsideTheirLidsAndABlinkShowsNone) {
  const IctWithModes& m = ict_with_modes();
  const VectorXf none = VectorXf::Zero(m.model.expression_count());
  VectorXf blink = none;
  blink(m.model.find_expression("eyeBlink_L")) = 1;
  blink(m.model.find_expression("eyeBlink_R")) = 1;
  // the mean face, then identity shapes drawn from the prior (N(0, 1) per mode, |z| <= 2)
  std::vector<VectorXf> shapes = {VectorXf::Zero(m.model.identity_count())};
  for (std::uint64_t i = 0; i < 4; ++i) {
    Rng rng = Rng::for_stream(19, i, 0);
    VectorXf z(m.model.identity_count());
    for (Index k = 0; k < z.size(); ++k) z(k) = static_cast<float>(rng.truncated_normal(1.0, 2.0));
    shapes.push_back(z);
  }
  for (std::size_t s = 0; s < shapes.size(); ++s) {
    const Mesh neutral = m.model.evaluate_mesh(shapes[s], none);
    for (const int level : {1, 2}) {  // 256 px frames get level 1 with the bump (the default), 2 without
      FaceRendererOptions o;
      o.landmark_vertices = m.ibug;
      o.uv_materials = {"M_Face"};
      o.subdivision_level = level;
      const FaceRenderer renderer(neutral, flat_maps(), o);
      const test::EyePixels open = eye_pixels(renderer, neutral.positions);
      const test::EyePixels closed = eye_pixels(renderer, m.model.evaluate(shapes[s], blink));
      std::printf("[face render] shape %zu, level %d: open eyes %d pixels inside the lids, %d outside; blinking %d\n", s,
                  level, open.inside, open.outside, closed.total());
      EXPECT_GT(open.inside, 40) << "shape " << s << ", level " << level << ": the open eyes show";
      EXPECT_EQ(open.outside, 0) << "shape " << s << ", level " << level << ": eye pixels outside the lids' landmark polygons";
      EXPECT_EQ(closed.total(), 0) << "shape " << s << ", level " << level << ": the eyeball shows through the closed lids";
    }
  }
}

// With the bump and the automatic level, a frame's level is no finer than its image shows: ICT-FaceKit's
// face with 1024^2 maps (texel-density level 2, the cap) gets level 0 at 128 px, 1 at 256 px and 2 at
// 512 px; without the bump, or with a given level, every size gets that level.
TEST(FaceRenderer, TheLevelFollowsTheImageWithTheBump) {
  const IctWithModes& m = ict_with_modes();
  const Mesh neutral = m.model.evaluate_mesh(VectorXf::Zero(m.model.identity_count()), VectorXf::Zero(m.model.expression_count()));
  WrinkleMaps maps;
  maps.albedo_neutral = ImageF(1024, 1024, 3, ColorSpace::linear, 0.5f);
  maps.albedo_compressed = maps.albedo_expanded = maps.albedo_neutral;
  maps.displacement_neutral = ImageF(1024, 1024, 1, ColorSpace::data, 0.0f);
  maps.displacement_compressed = maps.displacement_expanded = maps.displacement_neutral;
  auto levels = [&](bool bump, int given) {
    FaceRendererOptions o;
    o.landmark_vertices = m.ibug;
    o.uv_materials = {"M_Face"};
    o.bump = bump;
    o.subdivision_level = given;
    const FaceRenderer renderer(neutral, maps, o);
    std::vector<int> out;
    for (const Index size : {128, 256, 512}) {
      FaceView view;
      view.width = view.height = size;
      const PreparedFace f = renderer.prepare(neutral.positions, view);
      EXPECT_EQ(f.geometry.mesh.face_count(), subdivision_counts(renderer.neutral(), f.subdivision_level).faces);
      if (given < 0) {
        std::printf("[face render] %lld px: the median base side spans %.2f px, level %d (bump %d)\n",
                    static_cast<long long>(size), f.edge_pixels, f.subdivision_level, int(bump));
        EXPECT_GT(f.edge_pixels, 0.0);
        if (bump) EXPECT_LE(f.edge_pixels / std::ldexp(1.0, f.subdivision_level), o.pixels_per_edge);
      } else {
        EXPECT_EQ(f.edge_pixels, 0.0);
      }
      out.push_back(f.subdivision_level);
    }
    EXPECT_EQ(renderer.subdivision_level(), given < 0 ? 2 : given);
    return out;
  };
  EXPECT_EQ(levels(true, -1), (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(levels(false, -1), (std::vector<int>{2, 2, 2}));
  EXPECT_EQ(levels(true, 2), (std::vector<int>{2, 2, 2}));
}

// The segmentation names the face's parts (geometry/face_regions.h face_parts) in Face Synthetics'
// numbering and sides (a frontal image's: class 3, its right eye, is the subject's left); without
// landmarks the skin is one class.
TEST(FaceRenderer, SegmentationNamesTheFacePartsWithFaceSyntheticsSides) {
  const IctWithModes& m = ict_with_modes();
  const Mesh neutral = m.model.evaluate_mesh(VectorXf::Zero(m.model.identity_count()), VectorXf::Zero(m.model.expression_count()));
  auto render = [&](bool with_landmarks) {
    FaceRendererOptions o;
    if (with_landmarks) o.landmark_vertices = m.ibug;
    o.uv_materials = {"M_Face"};
    const FaceRenderer renderer(neutral, flat_maps(), o);
    FaceView view;
    view.width = view.height = 256;
    RenderOptions ro;
    ro.min_samples = ro.max_samples = 1;
    return renderer.render(renderer.prepare(neutral.positions, view), Environment::constant({1, 1, 1}), ro);
  };
  const RenderedFace r = render(true);
  const Image8& seg = r.image.segmentation;
  auto at = [&](const Eigen::Vector2d& p) {
    return static_cast<SegmentClass>(seg.at(static_cast<Index>(p.y()), static_cast<Index>(p.x()), 0));
  };
  auto lm = [&](int k) { return Eigen::Vector2d(r.landmarks.pixels(k, 0), r.landmarks.pixels(k, 1)); };
  EXPECT_EQ(at(lm(30)), SegmentClass::nose) << "the nose's tip";
  EXPECT_EQ(at(0.5 * (lm(28) + lm(29))), SegmentClass::nose) << "the bridge";
  EXPECT_EQ(at(lm(19) + Eigen::Vector2d(0, 2)), SegmentClass::left_brow) << "the subject's right brow";
  EXPECT_EQ(at(lm(24) + Eigen::Vector2d(0, 2)), SegmentClass::right_brow) << "the subject's left brow";
  EXPECT_EQ(at(0.5 * (lm(51) + lm(62))), SegmentClass::top_lip);
  EXPECT_EQ(at(0.5 * (lm(57) + lm(66))), SegmentClass::bottom_lip);
  EXPECT_EQ(at(lm(8) + Eigen::Vector2d(0, 0.1 * (lm(8) - lm(27)).norm())), SegmentClass::neck) << "below the chin";
  EXPECT_TRUE(is_skin_segment(at(0.5 * (lm(3) + lm(30))))) << "the cheek";
  EXPECT_EQ(at(0.5 * (lm(3) + lm(30))), SegmentClass::skin) << "the cheek";
  // each class's mean column: Face Synthetics' right (3, 5, 7) on the image's right
  std::map<int, std::pair<double, int>> column;
  for (Index y = 0; y < seg.height; ++y)
    for (Index x = 0; x < seg.width; ++x) {
      auto& c = column[seg.at(y, x, 0)];
      c.first += static_cast<double>(x);
      c.second += 1;
    }
  for (const auto& [c, n] : column)
    std::printf("[face render] class %2d %-14s %5d pixels\n", c, segment_class_name(static_cast<SegmentClass>(c)), n.second);
  for (const auto& [right, left] : {std::pair{3, 4}, {5, 6}, {7, 8}}) {
    ASSERT_GT(column[right].second, 5) << segment_class_name(static_cast<SegmentClass>(right));
    ASSERT_GT(column[left].second, 5) << segment_class_name(static_cast<SegmentClass>(left));
    EXPECT_GT(column[right].first / column[right].second, column[left].first / column[left].second)
        << segment_class_name(static_cast<SegmentClass>(right)) << " is on the image's right";
  }
  for (const SegmentClass c : face_segment_classes())
    if (c != SegmentClass::mouth_interior)  // the neutral's mouth is closed
      EXPECT_GT(column[static_cast<int>(c)].second, 0) << segment_class_name(c);
  // without landmarks: the materials' classes only
  const Image8& plain = render(false).image.segmentation;
  for (std::size_t i = 0; i < plain.pixels.size(); ++i) {
    const int c = plain.pixels[i];
    ASSERT_TRUE(c == 0 || c == 1 || c == 3 || c == 4 || c == 9) << "class " << c << " without landmarks";
  }
}

// The eyes (docs/render.md#eyes): the iris seen through the refracting cornea takes the identity's
// colour, a light in the environment puts a catchlight in the cornea, and the pupil landmarks stay
// visible through it.
TEST(FaceRenderer, EyesShowTheirIrisColourAndACatchlight) {
  const IctWithModes& m = ict_with_modes();
  const Mesh neutral = m.model.evaluate_mesh(VectorXf::Zero(m.model.identity_count()), VectorXf::Zero(m.model.expression_count()));
  FaceRendererOptions o;
  o.landmark_vertices = m.ibug;
  o.uv_materials = {"M_Face"};
  const FaceRenderer renderer(neutral, flat_maps(), o);
  // a dim sky with one small bright light above the camera
  ImageF sky(64, 128, 3, ColorSpace::linear, 0.3f);
  for (Index y = 20; y < 23; ++y)
    for (Index x = 94; x < 97; ++x)
      for (int c = 0; c < 3; ++c) sky.at(y, x, c) = 200.0f;
  const Environment env(sky);
  auto render = [&](double melanin) {
    FaceView view;
    view.width = view.height = 256;
    view.fill = 2.0;  // the eyes larger
    EyeTextureParameters e;
    e.iris_melanin = melanin;
    view.eyes = e;
    RenderOptions ro;
    ro.min_samples = ro.max_samples = 32;
    ro.noise_target = 0;
    return renderer.render(renderer.prepare(neutral.positions, view), env, ro);
  };
  for (const double melanin : {0.0, 1.0}) {
    const RenderedFace r = render(melanin);
    ASSERT_EQ(r.landmarks.pixels.rows(), 70);
    EXPECT_TRUE(r.landmarks.visible[68] && r.landmarks.visible[69]) << "the pupils are seen through the corneas";
    // the iris: eye pixels 5 to 10 px from the pupil landmark (outside the pupil, inside the limbus)
    Eigen::Vector3d iris = Eigen::Vector3d::Zero();
    int n = 0;
    double brightest = 0;
    for (int k : {68, 69}) {
      const Eigen::Vector2d c(r.landmarks.pixels(k, 0), r.landmarks.pixels(k, 1));
      for (Index y = 0; y < 256; ++y)
        for (Index x = 0; x < 256; ++x) {
          const int cls = r.image.segmentation.at(y, x, 0);
          if (cls != 3 && cls != 4) continue;
          const double d = (Eigen::Vector2d(x + 0.5, y + 0.5) - c).norm();
          const Eigen::Vector3d v(r.image.color.at(y, x, 0), r.image.color.at(y, x, 1), r.image.color.at(y, x, 2));
          if (d < 14) brightest = std::max(brightest, v.maxCoeff());
          if (d > 5 && d < 10) iris += v, ++n;
        }
    }
    ASSERT_GT(n, 20);
    iris /= n;
    std::printf("[face render] iris melanin %.0f: mean (%.3f, %.3f, %.3f) over %d pixels; brightest eye pixel %.2f\n",
                melanin, iris.x(), iris.y(), iris.z(), n, brightest);
    if (melanin == 0.0) EXPECT_GT(iris.z(), 1.2 * iris.x()) << "blue";
    if (melanin == 1.0) EXPECT_GT(iris.x(), 1.5 * iris.z()) << "brown";
    EXPECT_GT(brightest, 4 * iris.maxCoeff()) << "a catchlight of the light in the cornea";
  }
}


// A frontal view of `size` pixels and render options of exactly `spp` samples per pixel.
FaceView view_of(Index size) {
  FaceView view;
  view.width = view.height = size;
  return view;
}
RenderOptions fixed_samples(int spp) {
  RenderOptions ro;
  ro.min_samples = ro.max_samples = spp;
  ro.noise_target = 0;
  return ro;
}

// Distance from p to the triangle abc (Ericson, "Real-Time Collision Detection", 5.1.5).
double point_triangle_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                               const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return ap.norm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return bp.norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + d1 / (d1 - d3) * ab)).norm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return cp.norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + d2 / (d2 - d6) * ac)).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) return (p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).norm();
  const double denom = 1 / (va + vb + vc);
  return (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm();
}

// Lashes and brows (render/groom.h) on ICT-FaceKit's mean face: both lids of both eyes and both brows
// get strands; they grow from the rendered surface (every root within half a millimetre of it) and
// follow a blink (the upper lashes' tips come down with the lid); rendered, they darken the brows and
// the lash line and leave the ground truth (classes, depth, normals, landmarks) byte for byte as it was.
TEST(FaceRenderer, LashesAndBrowsGrowFromTheSkinAndFollowABlink) {
  const IctWithModes& m = ict_with_modes();
  const Mesh neutral = m.model.evaluate_mesh(VectorXf::Zero(m.model.identity_count()), VectorXf::Zero(m.model.expression_count()));
  VectorXf blink = VectorXf::Zero(m.model.expression_count());
  blink.setConstant(1.0f);  // both eyeBlink shapes
  const MatrixX3fR closed = m.model.evaluate(VectorXf::Zero(m.model.identity_count()), blink);
  FaceRendererOptions o;
  o.landmark_vertices = m.ibug;
  o.uv_materials = {"M_Face"};
  const FaceRenderer bald(neutral, flat_maps(), o);
  o.hair = true;
  o.groom.scalp.enabled = false;  // lashes and brows alone: they stay out of the ground truth
  const FaceRenderer haired(neutral, flat_maps(), o);
  const Groom& groom = haired.groom();
  std::printf("[face render] groom: %lld lashes, %lld brow hairs\n", static_cast<long long>(groom.lash_count()),
              static_cast<long long>(groom.brow_count()));
  EXPECT_EQ(groom.lash_count(), 2 * (120 + 70));
  EXPECT_GT(groom.brow_count(), 2 * 150);
  EXPECT_LT(groom.brow_count(), 2 * 1500);
  FaceView view;
  view.width = view.height = 128;
  const PreparedFace open = haired.prepare(neutral.positions, view);
  const PreparedFace shut = haired.prepare(closed, view);
  ASSERT_EQ(open.strands.size(), 2u);
  // roots on the surface: within the sink (0.1 mm) and an edge's sag of the rendered triangles
  double worst_root = 0;
  const Mesh& surface = open.geometry.mesh;
  for (const StrandGroup& g : open.strands)
    for (Index k = 0; k < g.strands.strand_count(); k += 11) {
      const Eigen::Vector3d root = g.strands.points.row(g.strands.offsets[k]).cast<double>().transpose();
      double best = 1e30;
      for (Index f = 0; f < surface.face_count(); ++f)
        for_each_fan_triangle(surface, f, [&](const std::array<Index, 3>& c) {
          const std::array<Index, 3> v = corner_vertices(surface, c);
          const Eigen::Vector3d a = surface.positions.row(v[0]).cast<double>().transpose();
          if ((a - root).squaredNorm() > 1.0) return;  // farther than 1 cm
          best = std::min(best, point_triangle_distance(root, a, surface.positions.row(v[1]).cast<double>().transpose(),
                                                              surface.positions.row(v[2]).cast<double>().transpose()));
        });
      worst_root = std::max(worst_root, best);
    }
  std::printf("[face render] farthest root from the rendered surface: %.4f cm\n", worst_root);
  EXPECT_LT(worst_root, 0.03) << "the sink is 0.01 cm";
  // the upper lashes (the first 120 of each eye's 190) come down with the lid
  const Strands& lo = open.strands[0].strands;
  const Strands& ls = shut.strands[0].strands;
  double drop = 0;
  int upper = 0;
  for (int eye = 0; eye < 2; ++eye)
    for (Index k = eye * 190; k < eye * 190 + 120; ++k) {
      const Index tip = lo.offsets[k + 1] - 1;
      drop += lo.points(tip, 1) - ls.points(tip, 1);
      ++upper;
    }
  drop /= upper;
  std::printf("[face render] a blink lowers the upper lashes' tips by %.2f cm on average\n", drop);
  EXPECT_GT(drop, 0.4);
  // rendered: the ground truth is the surfaces', the brows darker
  RenderOptions ro;
  ro.min_samples = ro.max_samples = 16;
  ro.noise_target = 0;
  const Environment env = Environment::constant({1, 1, 1});
  const RenderedFace with = haired.render(open, env, ro);
  const RenderedFace without = bald.render(bald.prepare(neutral.positions, view), env, ro);
  EXPECT_EQ(with.image.nonfinite_samples, 0);
  EXPECT_EQ(with.image.segmentation.pixels, without.image.segmentation.pixels);
  EXPECT_EQ(with.image.depth.pixels, without.image.depth.pixels);
  EXPECT_EQ(with.image.normals.pixels, without.image.normals.pixels);
  EXPECT_EQ(with.landmarks.visible, without.landmarks.visible);
  double brow_with = 0, brow_without = 0;
  int brow_pixels = 0;
  for (Index y = 0; y < 128; ++y)
    for (Index x = 0; x < 128; ++x) {
      const int cls = with.image.segmentation.at(y, x, 0);
      if (cls != static_cast<int>(SegmentClass::left_brow) && cls != static_cast<int>(SegmentClass::right_brow)) continue;
      brow_with += with.image.color.at(y, x, 1);
      brow_without += without.image.color.at(y, x, 1);
      ++brow_pixels;
    }
  ASSERT_GT(brow_pixels, 20);
  std::printf("[face render] brow pixels' mean green %.3f with brows, %.3f without (%d pixels)\n", brow_with / brow_pixels,
              brow_without / brow_pixels, brow_pixels);
  EXPECT_LT(brow_with, 0.85 * brow_without);
}


// Scalp hair (render/groom.h, scalp_area()): the strands cover the top of the head, and the pixels
// they cover in at least half of their samples are labelled hair (13), above the brows and nowhere on
// the face below them; frontally they hide none of the inner landmarks (17-67) and pupils; the render
// stays finite.
TEST(FaceRenderer, ScalpHairCoversTheHeadAndIsLabelledHair) {
  const IctWithModes& m = ict_with_modes();
  const Mesh neutral = m.model.evaluate_mesh(VectorXf::Zero(m.model.identity_count()), VectorXf::Zero(m.model.expression_count()));
  FaceRendererOptions o;
  o.landmark_vertices = m.ibug;
  o.uv_materials = {"M_Face"};
  const FaceRenderer bald(neutral, flat_maps(), o);
  o.hair = true;
  o.groom.scalp.strands = 20000;
  const FaceRenderer haired(neutral, flat_maps(), o);
  std::printf("[face render] scalp: %lld strands\n", static_cast<long long>(haired.groom().scalp_count()));
  EXPECT_GT(haired.groom().scalp_count(), 19000);
  EXPECT_LT(haired.groom().scalp_count(), 21000);
  const FaceView view = view_of(128);
  const RenderOptions ro = fixed_samples(8);
  const Environment env = Environment::constant({1, 1, 1});
  const PreparedFace face = haired.prepare(neutral.positions, view);
  const RenderedFace with = haired.render(face, env, ro);
  const RenderedFace without = bald.render(bald.prepare(neutral.positions, view), env, ro);
  EXPECT_EQ(with.image.nonfinite_samples, 0);
  // the brows' height in the image: the highest brow landmark
  double brow_v = 1e9;
  for (int k = 17; k <= 26; ++k) brow_v = std::min(brow_v, with.landmarks.pixels(k, 1));
  int hair = 0, hair_below_brows = 0;
  for (Index y = 0; y < 128; ++y)
    for (Index x = 0; x < 128; ++x)
      if (with.image.segmentation.at(y, x, 0) == static_cast<int>(SegmentClass::hair)) {
        ++hair;
        // the sideburns reach down beside the eyes; the face between them stays clear
        if (y > brow_v && std::abs(x - 64.0) < 20) ++hair_below_brows;
      }
  std::printf("[face render] hair pixels %d (%d below the brows between the eyes' outer corners)\n", hair, hair_below_brows);
  EXPECT_GT(hair, 400);
  EXPECT_EQ(hair_below_brows, 0);
  for (Index k = 17; k < 70; ++k)  // the jaw's top points beside the ears may be under the sideburns
    EXPECT_EQ(with.landmarks.visible[k], without.landmarks.visible[k]) << "frontally the hair hides no inner landmark: " << k;
  // where the label is hair, the depth is in front of the bald head's
  int nearer = 0, labelled = 0;
  for (Index i = 0; i < 128 * 128; ++i)
    if (with.image.segmentation.pixels[static_cast<std::size_t>(i)] == static_cast<int>(SegmentClass::hair) &&
        without.image.depth.pixels[static_cast<std::size_t>(i)] > 0) {
      ++labelled;
      nearer += with.image.depth.pixels[static_cast<std::size_t>(i)] < without.image.depth.pixels[static_cast<std::size_t>(i)];
    }
  EXPECT_GT(nearer, labelled / 2) << "most hair pixels' centre rays meet a strand in front of the scalp";
}


// A beard (render/groom.h BeardOptions, beard_area()): a 12 mm beard labels its pixels beard (14),
// below the nose and none above the eyes; stubble (2 mm) covers too little of a pixel to be labelled.
TEST(FaceRenderer, ABeardIsLabelledBeardAndStubbleIsNot) {
  const IctWithModes& m = ict_with_modes();
  const Mesh neutral = m.model.evaluate_mesh(VectorXf::Zero(m.model.identity_count()), VectorXf::Zero(m.model.expression_count()));
  const FaceView view = view_of(128);
  const RenderOptions ro = fixed_samples(8);
  const Environment env = Environment::constant({1, 1, 1});
  auto beard_pixels = [&](double length_mm, double& lowest_eye_v, int& above_eyes) {
    FaceRendererOptions o;
    o.landmark_vertices = m.ibug;
    o.uv_materials = {"M_Face"};
    o.hair = true;
    o.groom.scalp.enabled = false;
    o.groom.beard.enabled = true;
    o.groom.beard.length_mm = length_mm;
    const FaceRenderer r(neutral, flat_maps(), o);
    EXPECT_GT(r.groom().beard_count(), 2000);
    const RenderedFace out = r.render(r.prepare(neutral.positions, view), env, ro);
    EXPECT_EQ(out.image.nonfinite_samples, 0);
    lowest_eye_v = 0;
    for (int k = 36; k < 48; ++k) lowest_eye_v = std::max(lowest_eye_v, out.landmarks.pixels(k, 1));
    int n = 0;
    above_eyes = 0;
    for (Index y = 0; y < 128; ++y)
      for (Index x = 0; x < 128; ++x)
        if (out.image.segmentation.at(y, x, 0) == static_cast<int>(SegmentClass::beard)) {
          ++n;
          above_eyes += y < lowest_eye_v;
        }
    return n;
  };
  double eye_v = 0;
  int above = 0;
  const int full = beard_pixels(12, eye_v, above);
  std::printf("[face render] a 12 mm beard: %d beard pixels (%d above the eyes' lowest landmark)\n", full, above);
  EXPECT_GT(full, 300);
  EXPECT_EQ(above, 0);
  const int stubble = beard_pixels(2, eye_v, above);
  std::printf("[face render] 2 mm stubble: %d beard pixels\n", stubble);
  EXPECT_LT(stubble, full / 10);
}

}  // namespace
}  // namespace furrow
