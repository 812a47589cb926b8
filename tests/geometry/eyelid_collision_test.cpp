// Eyelid collision (geometry/eyelid_collision.h): the rest mesh is left exactly as it is, a skin
// patch pushed through a ball comes back out along the ray from its centre to the allowed clearance,
// a vertex inside the ball at rest goes no deeper, skin behind the ball or out of reach is left
// alone, a mesh without eyes is a no-op; and on ICT-FaceKit, a blink over eyeballs moved forward
// (what a fit that seats the eyes 1.5 mm too far out gives) ends with no lid vertex inside an eye.
// Eyelid closure: an open eye, a neutral face and a squint are left exactly as they are; a blink the
// model leaves 1 to 2.5 mm open is sealed, its margins passing each other by the overlap.
#include "support/expect.h"
#include "support/test_data.h"

#include <furrow/core/error.h>
#include <furrow/geometry/eyelid_collision.h>
#include <furrow/geometry/primitives.h>
#include <furrow/io/obj.h>
#include <furrow/io/vertex_mask.h>

#include <gtest/gtest.h>

#include <cmath>

namespace furrow {
namespace {

// A unit ball ("ball", centred at the origin), an iris marker in front of it at +Z ("iris", inside
// the ball), and a 9 x 9 skin grid ("skin") at z = 1.2 over [-0.6, 0.6]^2, plus one skin vertex
// behind the ball at z = -1.2 and one at rest inside it (z = 0.95, on the axis... of a corner quad).
struct Scene {
  Mesh mesh;
  Index skin_begin = 0, skin_end = 0, behind = 0, inside = 0;
};

Scene make_scene() {
  Scene s;
  Mesh ball = make_uv_sphere(32, 16);
  s.mesh = ball;
  s.mesh.face_materials.assign(static_cast<std::size_t>(ball.face_count()), 0);
  s.mesh.material_names = {"ball", "iris", "skin"};
  auto add_vertex = [&](double x, double y, double z) {
    const Index v = s.mesh.vertex_count();
    s.mesh.positions.conservativeResize(v + 1, 3);
    s.mesh.positions.row(v) << float(x), float(y), float(z);
    return v;
  };
  auto add_face = [&](std::initializer_list<Index> c, Index material) {
    for (Index v : c) s.mesh.face_vertices.push_back(v);
    s.mesh.face_offsets.push_back(static_cast<Index>(s.mesh.face_vertices.size()));
    s.mesh.face_materials.push_back(material);
  };
  s.mesh.uvs.resize(0, 2);
  s.mesh.face_uvs.clear();
  const Index i0 = add_vertex(-0.1, -0.1, 0.9), i1 = add_vertex(0.1, -0.1, 0.9), i2 = add_vertex(0.0, 0.1, 0.9);
  add_face({i0, i1, i2}, 1);
  s.skin_begin = s.mesh.vertex_count();
  const int n = 9;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) add_vertex(-0.6 + 1.2 * x / (n - 1), -0.6 + 1.2 * y / (n - 1), 1.2);
  for (int y = 0; y + 1 < n; ++y)
    for (int x = 0; x + 1 < n; ++x) {
      const Index a = s.skin_begin + y * n + x;
      add_face({a, a + 1, a + n + 1, a + n}, 2);
    }
  s.skin_end = s.mesh.vertex_count();
  s.behind = add_vertex(0.0, 0.0, -1.2);
  s.inside = add_vertex(0.3, 0.3, 0.0);
  s.mesh.positions.row(s.inside) = (Eigen::Vector3f(0.3f, 0.3f, 1.0f).normalized() * 0.95f).transpose();
  const Index b1 = add_vertex(0.0, 0.1, -1.3), b2 = add_vertex(0.1, 0.0, -1.3);
  add_face({s.behind, b1, b2}, 2);
  const Index c1 = add_vertex(0.35, 0.3, 0.85), c2 = add_vertex(0.3, 0.35, 0.85);
  s.mesh.positions.row(c1) = (Eigen::Vector3f(0.35f, 0.3f, 1.0f).normalized() * 1.2f).transpose();
  s.mesh.positions.row(c2) = (Eigen::Vector3f(0.3f, 0.35f, 1.0f).normalized() * 1.2f).transpose();
  add_face({s.inside, c1, c2}, 2);
  return s;
}

EyelidCollisionOptions scene_options() {
  EyelidCollisionOptions o;
  o.eyes = {{"ball", "iris"}};
  o.skin = {"skin"};
  o.margin = 0.05;
  o.reach = 1.6;
  return o;
}

TEST(EyelidCollision, TheRestMeshIsLeftExactlyAsItIs) {
  const Scene s = make_scene();
  const EyelidCollision c(s.mesh, scene_options());
  EXPECT_EQ(c.eye_count(), 1);
  EXPECT_GT(c.candidate_count(), 40);
  MatrixX3fR p = s.mesh.positions;
  EXPECT_EQ(c.resolve(p), 0);
  EXPECT_TRUE(p == s.mesh.positions);
}

TEST(EyelidCollision, SkinPushedThroughTheBallComesBackOutAlongItsRay) {
  const Scene s = make_scene();
  const EyelidCollision c(s.mesh, scene_options());
  MatrixX3fR posed = s.mesh.positions;
  for (Index v = s.skin_begin; v < s.skin_end; ++v) posed(v, 2) = 0.6f;  // through the ball
  MatrixX3fR p = posed;
  const Index moved = c.resolve(p);
  EXPECT_GT(moved, 20);
  int checked = 0;
  for (Index v = s.skin_begin; v < s.skin_end; ++v) {
    const Eigen::Vector3d before = posed.row(v).cast<double>().transpose();
    const Eigen::Vector3d after = p.row(v).cast<double>().transpose();
    if (before.norm() >= 1.0 + 0.05 || before.norm() > 1.6) continue;
    // moved out along the ray from the centre, to the ball's surface (radius <= 1) plus the margin
    EXPECT_NEAR(after.normalized().dot(before.normalized()), 1.0, 1e-6) << "vertex " << v;
    EXPECT_GT(after.norm(), 0.97 + 0.05) << "vertex " << v;
    EXPECT_LT(after.norm(), 1.0 + 0.05 + 1e-5) << "vertex " << v;
    ++checked;
  }
  EXPECT_GT(checked, 20);
  // skin behind the ball and the vertices clear of it are untouched
  EXPECT_TRUE(p.row(s.behind) == posed.row(s.behind));
  for (Index v = s.skin_begin; v < s.skin_end; ++v) {
    if (posed.row(v).norm() > 1.6f) {
      EXPECT_TRUE(p.row(v) == posed.row(v)) << "vertex " << v;
    }
  }
}

TEST(EyelidCollision, AVertexInsideTheBallAtRestGoesNoDeeper) {
  const Scene s = make_scene();
  const EyelidCollision c(s.mesh, scene_options());
  MatrixX3fR p = s.mesh.positions;
  const Eigen::Vector3f dir = s.mesh.positions.row(s.inside).normalized();
  p.row(s.inside) = (dir * 0.8f).transpose();
  EXPECT_EQ(c.resolve(p), 1);
  EXPECT_NEAR(p.row(s.inside).norm(), 0.95, 1e-5);
  // and moved further out than at rest it stays where it is
  p.row(s.inside) = (dir * 0.99f).transpose();
  const MatrixX3fR q = p;
  EXPECT_EQ(c.resolve(p), 0);
  EXPECT_TRUE(p == q);
}

TEST(EyelidCollision, TheEyesFollowTheBallWhenItMoves) {
  const Scene s = make_scene();
  const EyelidCollision c(s.mesh, scene_options());
  MatrixX3fR p = s.mesh.positions;
  for (Index v = 0; v < s.skin_begin; ++v) p(v, 2) += 0.4f;  // the ball and iris move forward
  EXPECT_GT(c.resolve(p), 20);
  for (Index v = s.skin_begin; v < s.skin_end; ++v) {
    const Eigen::Vector3f d = p.row(v) - Eigen::RowVector3f(0, 0, 0.4f);
    EXPECT_GT(d.norm(), 0.97f) << "vertex " << v;
  }
}

TEST(EyelidCollision, AMeshWithoutEyesOrDisabledIsANoOp) {
  const Mesh cube = make_uv_sphere(8, 4);
  const EyelidCollision none(cube);  // no materials at all
  EXPECT_EQ(none.eye_count(), 0);
  MatrixX3fR p = cube.positions * 0.5f;
  const MatrixX3fR q = p;
  EXPECT_EQ(none.resolve(p), 0);
  EXPECT_TRUE(p == q);
  const Scene s = make_scene();
  EyelidCollisionOptions off = scene_options();
  off.enabled = false;
  EXPECT_EQ(EyelidCollision(s.mesh, off).eye_count(), 0);
}

TEST(EyelidCollision, BadInput) {
  const Scene s = make_scene();
  EyelidCollisionOptions o = scene_options();
  o.margin = -0.1;
  EXPECT_THROW(EyelidCollision(s.mesh, o), InvalidInput);
  o = scene_options();
  o.reach = 1.0;
  EXPECT_THROW(EyelidCollision(s.mesh, o), InvalidInput);
  o = scene_options();
  o.skin = {"no_such_material"};
  EXPECT_THROW(EyelidCollision(s.mesh, o), InvalidInput);
  const EyelidCollision c(s.mesh, scene_options());
  MatrixX3fR wrong(3, 3);
  wrong.setZero();
  EXPECT_THROW(c.resolve(wrong), InvalidInput);
}

TEST(EyelidCollision, IctBlinkOverEyesSeatedTooFarOutEndsOutsideTheEyes) {
  const Mesh neutral = read_obj(test::ict_path("generic_neutral_mesh.obj"));
  const Mesh blink_l = read_obj(test::ict_path("eyeBlink_L.obj"));
  const Mesh blink_r = read_obj(test::ict_path("eyeBlink_R.obj"));
  const EyelidCollision c(neutral);
  ASSERT_EQ(c.eye_count(), 2);
  MatrixX3fR rest = neutral.positions;
  EXPECT_EQ(c.resolve(rest), 0);
  EXPECT_TRUE(rest == neutral.positions);

  // both blinks, the eyeballs 0.15 cm (1.5 mm) forward along +Z as a loose fit would seat them
  MatrixX3fR posed = blink_l.positions + blink_r.positions - neutral.positions;
  const std::vector<Index> balls = material_vertices(neutral, {"M_ScleraLeft", "M_ScleraRight", "M_IrisLeft", "M_IrisRight"});
  for (Index v : balls) posed(v, 2) += 0.15f;
  const EyelidCollision probe(neutral);
  MatrixX3fR p = posed;
  const Index moved = probe.resolve(p);
  EXPECT_GT(moved, 10) << "the forward eyes should have come through the closed lids";
  // resolving again moves nothing: every candidate is now at its allowed clearance or beyond
  MatrixX3fR again = p;
  EXPECT_EQ(probe.resolve(again), 0);
  EXPECT_TRUE(again == p);
}

struct IctLids {
  Mesh neutral = read_obj(test::ict_path("generic_neutral_mesh.obj"));
  std::vector<Index> ibug = read_vertex_mask(test::ict_path("vertex_indices.json"), "idx_to_landmark_verts");
  MatrixX3fR offsets(const std::vector<std::string>& shapes, float weight) const {
    MatrixX3fR p = neutral.positions;
    for (const std::string& s : shapes) p += weight * (read_obj(test::ict_path(s + ".obj")).positions - neutral.positions);
    return p;
  }
};

const IctLids& ict_lids() {
  static const IctLids m;
  return m;
}

double gap(const MatrixX3fR& p, Index a, Index b) { return (p.row(a) - p.row(b)).norm(); }

TEST(EyelidClosure, AnOpenEyeANeutralFaceAndASquintAreLeftAsTheyAre) {
  const IctLids& m = ict_lids();
  const EyelidClosure c(m.neutral, m.ibug);
  ASSERT_EQ(c.eye_count(), 2);
  MatrixX3fR rest = m.neutral.positions;
  for (double v : c.closure(rest)) EXPECT_NEAR(v, 0.0, 1e-6);
  EXPECT_EQ(c.resolve(rest), 0);
  EXPECT_TRUE(rest == m.neutral.positions);
  for (const char* shape : {"eyeSquint", "eyeWide", "browDown", "cheekSquint"}) {
    MatrixX3fR p = m.offsets({std::string(shape) + "_L", std::string(shape) + "_R"}, 1.0f);
    const std::vector<double> closure = c.closure(p);
    std::printf("[eyelid closure] %s: closure %.3f (right), %.3f (left)\n", shape, closure[0], closure[1]);
    const MatrixX3fR before = p;
    EXPECT_EQ(c.resolve(p), 0) << shape;
    EXPECT_TRUE(p == before) << shape;
  }
  // no landmarks, or disabled: nothing to do
  EXPECT_EQ(EyelidClosure(m.neutral, {}).eye_count(), 0);
  EyelidClosureOptions off;
  off.enabled = false;
  EXPECT_EQ(EyelidClosure(m.neutral, m.ibug, off).eye_count(), 0);
}

TEST(EyelidClosure, ABlinkLeftOpenIsSealed) {
  const IctLids& m = ict_lids();
  const EyelidClosure c(m.neutral, m.ibug);
  // ICT-FaceKit's own blink leaves 1.0-1.3 mm between the lid landmarks; at weight 0.85 (the 1.6 to
  // 2.5 mm that fitted identities keep) it is about 2 mm
  for (float w : {1.0f, 0.85f}) {
    MatrixX3fR p = m.offsets({"eyeBlink_L", "eyeBlink_R"}, w);
    const std::vector<double> closure = c.closure(p);
    const MatrixX3fR before = p;
    const Index moved = c.resolve(p);
    std::printf("[eyelid closure] eyeBlink at %.2f: closure %.3f, %.3f; %lld vertices moved\n", w, closure[0], closure[1],
                static_cast<long long>(moved));
    EXPECT_GT(closure[0], 0.75);
    EXPECT_GT(moved, 100);
    // the opposite lid landmarks come together in height (they are not at the same place along the
    // eye nor at the same depth, so their distance keeps that offset)
    for (const auto& [u, l] : {std::pair{37, 41}, {38, 40}, {43, 47}, {44, 46}}) {
      const Index a = m.ibug[static_cast<std::size_t>(u)], b = m.ibug[static_cast<std::size_t>(l)];
      std::printf("[eyelid closure]   %d-%d: %.3f cm apart, was %.3f; upper - lower height %.3f cm\n", u, l, gap(p, a, b),
                  gap(before, a, b), p(a, 1) - p(b, 1));
      const double height = before(a, 1) - before(b, 1);
      if (height > 0.05) {
        EXPECT_LT(p(a, 1) - p(b, 1), 0.15 * height) << "landmark " << u << " comes down to " << l;
      }
    }
    // the lids only: nothing moves farther than 0.12 D from an eye's landmarks, nor by more than 0.05 D
    const double D = gap(m.neutral.positions, m.ibug[36], m.ibug[45]);
    for (Index v = 0; v < p.rows(); ++v) {
      const double step = (p.row(v) - before.row(v)).norm();
      if (step == 0) continue;
      double nearest = 1e30;
      for (int k = 36; k <= 47; ++k) nearest = std::min(nearest, gap(before, v, m.ibug[static_cast<std::size_t>(k)]));
      EXPECT_LT(nearest, 0.12 * D) << "vertex " << v;
      EXPECT_LT(step, 0.05 * D) << "vertex " << v;
    }
  }
}

TEST(EyelidClosure, BadInput) {
  const IctLids& m = ict_lids();
  EyelidClosureOptions o;
  o.start = 0.8;
  o.sealed = 0.7;
  test::expect_invalid([&] { EyelidClosure(m.neutral, m.ibug, o); }, "start < sealed");
  o = {};
  o.overlap = 0.6;
  test::expect_invalid([&] { EyelidClosure(m.neutral, m.ibug, o); }, "overlap must be in [0, 0.05]");
  test::expect_invalid([&] { EyelidClosure(m.neutral, std::vector<Index>(12, 0)); }, "expected the 68 iBUG points");
  std::vector<Index> far = m.ibug;
  far[40] = m.neutral.vertex_count();
  test::expect_invalid([&] { EyelidClosure(m.neutral, far); }, "landmark 40 is vertex");
  const EyelidClosure c(m.neutral, m.ibug);
  MatrixX3fR wrong(3, 3);
  wrong.setZero();
  test::expect_invalid([&] { c.resolve(wrong); }, "3 positions for a mesh of 26719 vertices");
}

}  // namespace
}  // namespace furrow
