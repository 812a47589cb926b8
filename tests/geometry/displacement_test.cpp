// Displacement along smooth normals by a height texture (geometry/displacement.h): a constant
// height offsets a sphere, a step edge changes the silhouette, mid-level and scale round-trip, the
// seam rules, the sampler matches the texture layer's, normals of the displaced surface, bad input.
#include "support/expect.h"
#include "support/mesh_builders.h"
#include "support/test_data.h"

#include <furrow/geometry/displacement.h>
#include <furrow/geometry/primitives.h>
#include <furrow/geometry/subdivision.h>
#include <furrow/io/obj.h>
#include <furrow/texture/texel_map.h>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <iostream>
#include <numbers>
#include <random>

namespace furrow {
namespace {

using test::add_face;

// make_uv_sphere's vertices and faces with spherical UVs per corner: u = theta / 2 pi, v = 1 - phi / pi.
// A face across theta = 0 keeps its corners on one side (u near 1, so the seam has u = 0 on one side
// and 1 on the other); a pole corner takes the mean u of its triangle's other two corners.
Mesh sphere_with_uvs(Index segments, Index rings) {
  Mesh m = make_uv_sphere(segments, rings);
  const auto is_pole = [&](Index v) { return std::abs(m.positions(v, 2)) > 0.999999f; };
  std::vector<Eigen::RowVector2f> uvs;
  for (Index f = 0; f < m.face_count(); ++f) {
    std::vector<double> u;
    double lo = 1, hi = 0;
    for (Index c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c) {
      const Index v = m.face_vertices[c];
      double a = std::atan2(m.positions(v, 1), m.positions(v, 0)) / (2 * std::numbers::pi);
      if (a < 0) a += 1;
      u.push_back(a);
      if (!is_pole(v)) lo = std::min(lo, a), hi = std::max(hi, a);
    }
    double sum = 0;
    int n = 0;
    for (Index k = 0; k < m.face_size(f); ++k) {
      const Index v = m.face_vertices[m.face_offsets[f] + k];
      if (is_pole(v)) continue;
      if (hi - lo > 0.5 && u[k] < 0.5) u[k] += 1;
      sum += u[k];
      ++n;
    }
    for (Index k = 0; k < m.face_size(f); ++k) {
      const Index v = m.face_vertices[m.face_offsets[f] + k];
      if (is_pole(v)) u[k] = sum / n;
      const double z = std::clamp(double(m.positions(v, 2)), -1.0, 1.0);
      m.face_uvs.push_back(static_cast<Index>(uvs.size()));
      uvs.emplace_back(float(u[k]), float(1.0 - std::acos(z) / std::numbers::pi));
    }
  }
  m.uvs.resize(static_cast<Index>(uvs.size()), 2);
  for (std::size_t i = 0; i < uvs.size(); ++i) m.uvs.row(static_cast<Index>(i)) = uvs[i];
  validate(m);
  return m;
}

ImageF constant_map(Index w, Index h, float value) { return ImageF(h, w, 1, ColorSpace::data, value); }

SubdivisionOptions at_level(int l) {
  SubdivisionOptions o;
  o.level = l;
  return o;
}

TEST(Displacement, ConstantHeightOffsetsTheSphereAlongItsNormals) {
  const SubdividedMesh s = subdivide(sphere_with_uvs(24, 12), at_level(2));
  DisplacementOptions o;
  o.mid_level = 0.5;
  o.scale = 0.2;
  const DisplacedMesh d = displace(s, constant_map(16, 8, 0.75f), o);  // h = (0.75 - 0.5) * 0.2 = 0.05
  ASSERT_EQ(d.mesh.vertex_count(), s.mesh.vertex_count());
  double worst_normal = 0, worst_radial = 0;
  for (Index v = 0; v < d.mesh.vertex_count(); ++v) {
    EXPECT_NEAR(d.heights[v], 0.05f, 1e-6f);
    const Eigen::RowVector3f moved = d.mesh.positions.row(v) - s.mesh.positions.row(v);
    EXPECT_NEAR(moved.norm(), 0.05f, 1e-6f) << "vertex " << v;
    EXPECT_LT((moved / 0.05f - s.normals.row(v)).norm(), 1e-4f) << "along the smooth normal";
    const Eigen::RowVector3f radial = s.mesh.positions.row(v).normalized();
    worst_radial = std::max(worst_radial, double(std::acos(std::min(1.0f, s.normals.row(v).dot(radial)))));
    worst_normal = std::max(worst_normal, double(std::acos(std::min(1.0f, d.normals.row(v).dot(s.normals.row(v))))));
    // The radius grows by h where the limit surface is (close to) a sphere.
    EXPECT_NEAR(d.mesh.positions.row(v).norm() - s.mesh.positions.row(v).norm(), 0.05f, 1e-3f);
  }
  std::cout << "sphere: limit normals within " << worst_radial * 180 / std::numbers::pi
            << " deg of radial; displaced normals within " << worst_normal * 180 / std::numbers::pi << " deg\n";
  EXPECT_LT(worst_radial, 3.0 * std::numbers::pi / 180) << "the limit normals are (nearly) radial";
  EXPECT_LT(worst_normal, 3.0 * std::numbers::pi / 180) << "an offset surface keeps its normals";
}

TEST(Displacement, ZeroMapLeavesTheLimitSurfaceUnchanged) {
  const SubdividedMesh s = subdivide(sphere_with_uvs(16, 8), at_level(1));
  const DisplacedMesh d = displace(s, constant_map(8, 8, 0.0f));
  EXPECT_EQ(d.mesh.positions, s.mesh.positions);
  EXPECT_EQ(d.mesh.face_vertices, s.mesh.face_vertices);
  EXPECT_EQ(d.mesh.face_uvs, s.mesh.face_uvs);
  EXPECT_TRUE(d.heights.isZero());
}

// A height step across u = 1/2 raises half of the sphere: seen from above (+z, orthographic), the
// outline grows by h on the raised side (y < 0, theta in (pi, 2 pi)) and stays on the other.
TEST(Displacement, StepEdgeChangesTheSilhouette) {
  const SubdividedMesh s = subdivide(sphere_with_uvs(32, 16), at_level(2));
  ImageF step = constant_map(256, 4, 0.0f);
  for (Index y = 0; y < step.height; ++y) {
    for (Index x = step.width / 2; x < step.width; ++x) step.at(y, x, 0) = 1.0f;
  }
  DisplacementOptions o;
  o.scale = 0.15;
  const DisplacedMesh d = displace(s, step, o);
  // The outline radius per 30-degree sector of the XY plane, away from the step (|sin theta| > 0.5).
  double raised = 1e9, flat = 0, before = 0;
  for (Index v = 0; v < d.mesh.vertex_count(); ++v) {
    const auto p0 = s.mesh.positions.row(v);
    const double theta = std::atan2(p0(1), p0(0));
    if (std::abs(std::sin(theta)) < 0.5 || std::abs(p0(2)) > 0.05) continue;  // near the equator only
    const double r0 = std::hypot(p0(0), p0(1));
    const double r1 = std::hypot(d.mesh.positions(v, 0), d.mesh.positions(v, 1));
    before = std::max(before, r0);
    if (theta < 0) {
      raised = std::min(raised, r1 - r0);
    } else {
      flat = std::max(flat, std::abs(r1 - r0));
    }
  }
  EXPECT_GT(raised, 0.14) << "the raised half's outline moves out by about h";
  EXPECT_LT(flat, 1e-6) << "the other half's outline stays";
  EXPECT_GT(before, 0.95);
  // The normals follow the displaced surface: at the step they tilt away from the limit normals.
  double tilt = 0;
  for (Index v = 0; v < d.mesh.vertex_count(); ++v) tilt = std::max(tilt, double(1.0f - d.normals.row(v).dot(s.normals.row(v))));
  EXPECT_GT(tilt, 0.1) << "normals recomputed from the displaced surface";
}

TEST(Displacement, MidLevelAndScaleRoundTrip) {
  // A file holds mid_level + height / scale (docs/texture.md); reading it with the same mid-level
  // and scale returns the heights of the raw map.
  const SubdividedMesh s = subdivide(make_grid(6, 6, 2.0f, 2.0f), at_level(1));
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-0.3f, 0.3f);
  ImageF raw = constant_map(32, 24, 0.0f);
  for (float& p : raw.pixels) p = u(rng);
  for (const auto& [mid, scale] : {std::pair{0.5, 0.1}, std::pair{0.0, -2.0}, std::pair{0.25, 3.0}}) {
    ImageF stored = raw;
    for (float& p : stored.pixels) p = float(mid + p / scale);
    DisplacementOptions o;
    o.mid_level = mid;
    o.scale = scale;
    const VectorXf a = vertex_heights(s.mesh, raw);
    const VectorXf b = vertex_heights(s.mesh, stored, o);
    EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 2e-6f) << "mid " << mid << " scale " << scale;
    EXPECT_GT(a.cwiseAbs().maxCoeff(), 0.05f);
  }
}

TEST(Displacement, SamplerIsTheTextureLayersBilinear) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> val(-1, 1), coord(-0.1f, 1.1f);
  ImageF map = constant_map(37, 23, 0);
  for (float& p : map.pixels) p = val(rng);
  for (int i = 0; i < 2000; ++i) {
    const float u = coord(rng), v = coord(rng);
    float ref;
    sample_bilinear(map, u, v, &ref);
    EXPECT_EQ(sample_height(map, u, v), ref) << u << ", " << v;
  }
  // Texel centres return the texel.
  EXPECT_NEAR(sample_height(map, 3.5f / 37, 1.0f - 5.5f / 23), map.at(5, 3, 0), 1e-6f);
}

// The grid of subdivision_test's seam case: two UV islands, the middle column is a seam.
Mesh two_island_strip() {
  Mesh m = make_grid(2, 1, 2.0f, 1.0f);  // vertices 0 1 2 / 3 4 5; faces {0,1,4,3}, {1,2,5,4}
  m.uvs.resize(8, 2);
  m.uvs << 0.0f, 0.0f, 0.4f, 0.0f, 0.4f, 1.0f, 0.0f, 1.0f,  // left island
      0.6f, 0.0f, 1.0f, 0.0f, 1.0f, 1.0f, 0.6f, 1.0f;       // right island
  m.face_uvs = {0, 1, 2, 3, 4, 5, 6, 7};
  return m;
}

TEST(Displacement, SeamRules) {
  const Mesh m = two_island_strip();
  ImageF map = constant_map(100, 10, 1.0f);
  for (Index y = 0; y < 10; ++y) {
    for (Index x = 50; x < 100; ++x) map.at(y, x, 0) = 3.0f;
  }
  const VectorXf mean = vertex_heights(m, map);
  EXPECT_FLOAT_EQ(mean[0], 1.0f);
  EXPECT_FLOAT_EQ(mean[2], 3.0f);
  EXPECT_FLOAT_EQ(mean[1], 2.0f) << "seam vertex: mean of its two UVs' samples";
  EXPECT_FLOAT_EQ(mean[4], 2.0f);
  DisplacementOptions first;
  first.seam_rule = SeamRule::first_corner;
  const VectorXf f = vertex_heights(m, map, first);
  EXPECT_FLOAT_EQ(f[1], 1.0f) << "Blender's rule: the first face's corner";
  EXPECT_FLOAT_EQ(f[2], 3.0f);
  // Corners that share a UV index count once: the centre of a 2 x 2 grid with three faces in one
  // island and one in another is the mean of its two UVs' samples, not weighted 3 : 1.
  Mesh g = make_grid(2, 2, 2.0f, 2.0f);  // centre vertex 4; face 3 is {4, 5, 8, 7}
  g.uvs.resize(13, 2);
  for (Index v = 0; v < 9; ++v) g.uvs.row(v) << 0.1f + 0.1f * g.positions(v, 0), 0.5f + 0.4f * g.positions(v, 1);
  for (Index k = 0; k < 4; ++k) g.uvs.row(9 + k) << 0.9f, 0.5f;
  for (Index c = 12; c < 16; ++c) g.face_uvs[c] = 9 + (c - 12);
  const VectorXf centre = vertex_heights(g, map);
  EXPECT_FLOAT_EQ(centre[4], 2.0f);
  EXPECT_FLOAT_EQ(centre[0], 1.0f);
  EXPECT_FLOAT_EQ(centre[8], 3.0f);
  EXPECT_EQ(parse_seam_rule("first-corner"), SeamRule::first_corner);
  test::expect_invalid([] { parse_seam_rule("max"); }, "mean or first-corner");
}

TEST(Displacement, MaterialsSelectTheFacesThatOwnTheMap) {
  Mesh m = two_island_strip();
  m.material_names = {"skin", "eye"};
  m.face_materials = {0, 1};
  const ImageF map = constant_map(10, 10, 2.0f);
  DisplacementOptions o;
  o.materials = {"skin"};
  const VectorXf h = vertex_heights(m, map, o);
  EXPECT_FLOAT_EQ(h[0], 2.0f);
  EXPECT_FLOAT_EQ(h[1], 2.0f) << "shared vertex: its skin corner";
  EXPECT_FLOAT_EQ(h[2], 0.0f) << "eye-only vertex stays";
  o.materials = {"teeth"};
  test::expect_invalid([&] { vertex_heights(m, map, o); }, "material 'teeth'");
}

TEST(Displacement, VertexNormalsAreAngleWeighted) {
  // Two right triangles meet at vertex 0 at a right angle: its normal is the angle-weighted mean.
  Mesh m;
  m.positions.resize(4, 3);
  m.positions << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  add_face(m, {0, 1, 2});  // z = 0 plane, angle 90 at vertex 0, normal +z
  add_face(m, {0, 3, 1});  // y = 0 plane, angle 90 at vertex 0, normal (3 - 0) x (1 - 0) = +y
  const MatrixX3fR n = angle_weighted_normals(m, m.positions);
  const Eigen::Vector3d a(0, 0, 1);
  const Eigen::Vector3d e0(0, 0, 1), e1(1, 0, 0);
  const Eigen::Vector3d b = e0.cross(e1).normalized();  // face (0, 3, 1)'s normal, counter-clockwise
  const Eigen::Vector3d expect = (a * (std::numbers::pi / 2) + b * (std::numbers::pi / 2)).normalized();
  EXPECT_LT((n.row(0).cast<double>().transpose() - expect).norm(), 1e-6);
  // Vertex 2 sees only the first triangle.
  EXPECT_LT((n.row(2) - Eigen::RowVector3f(0, 0, 1)).norm(), 1e-6f);
  // A degenerate face (all corners equal) adds nothing; an isolated vertex has (0, 0, 0).
  Mesh d = m;
  d.positions.conservativeResize(6, 3);
  d.positions.row(4) << 2, 2, 2;
  d.positions.row(5) << 9, 9, 9;
  add_face(d, {4, 4, 4});
  const MatrixX3fR dn = angle_weighted_normals(d, d.positions);
  EXPECT_EQ(dn.row(4), Eigen::RowVector3f(0, 0, 0));
  EXPECT_EQ(dn.row(5), Eigen::RowVector3f(0, 0, 0));
  EXPECT_TRUE(dn.allFinite());
}

TEST(Displacement, BadInputIsRefused) {
  const SubdividedMesh s = subdivide(make_grid(2, 2, 1.0f, 1.0f), at_level(1));
  const ImageF ok = constant_map(4, 4, 0.0f);
  test::expect_invalid([&] { displace(s, ImageF{}); }, "displacement map is empty");
  test::expect_invalid([&] { displace(s, ImageF(4, 4, 3, ColorSpace::data, 0.0f)); }, "3 channels");
  ImageF nan = ok;
  nan.at(2, 3, 0) = std::nanf("");
  test::expect_invalid([&] { displace(s, nan); }, "texel (x 3, y 2) is NaN");
  ImageF inf = ok;
  inf.at(1, 0, 0) = INFINITY;
  test::expect_invalid([&] { displace(s, inf); }, "texel (x 0, y 1) is infinite");
  Mesh no_uv = s.mesh;
  no_uv.uvs.resize(0, 2);
  no_uv.face_uvs.clear();
  test::expect_invalid([&] { displace(no_uv, s.normals, ok); }, "has no UVs");
  test::expect_invalid([&] { displace(s.mesh, s.normals.topRows(3), ok); }, "3 normals were given");
  MatrixX3fR bad_n = s.normals;
  bad_n(4, 2) = std::nanf("");
  test::expect_invalid([&] { displace(s.mesh, bad_n, ok); }, "normal of vertex 4");
  DisplacementOptions o;
  o.mid_level = std::nan("");
  test::expect_invalid([&] { displace(s, ok, o); }, "mid-level");
  o = {};
  o.scale = INFINITY;
  test::expect_invalid([&] { displace(s, ok, o); }, "scale");
  test::expect_invalid([&] { angle_weighted_normals(s.mesh, s.mesh.positions.topRows(2)); }, "got 2");
}

TEST(DisplacementIct, NeutralAtLevelTwoDisplacedByAPattern) {
  const Mesh base = read_obj(test::data_path("ict-facekit/FaceXModel/generic_neutral_mesh.obj"));
  const SubdividedMesh s = subdivide(base, at_level(2));
  ImageF stripes = constant_map(512, 512, 0.0f);
  for (Index y = 0; y < 512; ++y) {
    for (Index x = 0; x < 512; ++x) stripes.at(y, x, 0) = float(std::sin(y * 2 * std::numbers::pi / 16));
  }
  DisplacementOptions o;
  o.scale = 0.05;  // 0.5 mm (cm units)
  o.materials = {"M_Face"};
  const DisplacedMesh d = displace(s, stripes, o);
  EXPECT_TRUE(d.mesh.positions.allFinite());
  EXPECT_TRUE(d.normals.allFinite());
  EXPECT_LE(d.heights.cwiseAbs().maxCoeff(), 0.05f + 1e-6f);
  EXPECT_GT(d.heights.cwiseAbs().maxCoeff(), 0.045f);
  Index moved = 0;
  for (Index v = 0; v < d.mesh.vertex_count(); ++v) moved += d.heights[v] != 0.0f;
  EXPECT_GT(moved, s.mesh.vertex_count() / 10) << "the face moved";
  EXPECT_LT(moved, s.mesh.vertex_count()) << "eyes, teeth and the rest (other materials) stay";
}

}  // namespace
}  // namespace furrow
