// Catmull-Clark subdivision with face-varying UVs (geometry/subdivision.h): counts, the known limit
// of a cube, boundary rules on a grid, UV seams, materials, vertex and face order, degenerate
// input, the automatic level, and ICT-FaceKit's neutral.
#include "support/expect.h"
#include "support/mesh_builders.h"
#include "support/test_data.h"

#include <furrow/geometry/displacement.h>
#include <furrow/geometry/primitives.h>
#include <furrow/geometry/subdivision.h>
#include <furrow/io/obj.h>

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <opensubdiv/far/error.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <numbers>
#include <memory>
#include <set>

namespace furrow {
namespace {

using test::add_face;

// The cube [-1, 1]^3, faces counter-clockwise seen from outside.
Mesh make_cube() {
  Mesh m;
  m.positions.resize(8, 3);
  for (Index i = 0; i < 8; ++i) {
    m.positions.row(i) << ((i & 1) ? 1.0f : -1.0f), ((i & 2) ? 1.0f : -1.0f), ((i & 4) ? 1.0f : -1.0f);
  }
  add_face(m, {0, 2, 3, 1});  // -z
  add_face(m, {4, 5, 7, 6});  // +z
  add_face(m, {0, 1, 5, 4});  // -y
  add_face(m, {2, 6, 7, 3});  // +y
  add_face(m, {0, 4, 6, 2});  // -x
  add_face(m, {1, 3, 7, 5});  // +x
  return m;
}

Index find_vertex(const Mesh& m, const Eigen::RowVector3f& p, float tol = 1e-5f) {
  for (Index i = 0; i < m.vertex_count(); ++i) {
    if ((m.positions.row(i) - p).norm() < tol) return i;
  }
  return -1;
}

SubdivisionOptions level(int l, bool limit = true) {
  SubdivisionOptions o;
  o.level = l;
  o.limit_surface = limit;
  return o;
}

TEST(Subdivision, DefaultsAreBlendersRenderDefaults) {
  const SubdivisionOptions o;
  EXPECT_EQ(o.level, 2);
  EXPECT_EQ(o.boundary, BoundaryInterpolation::edges_only);    // Boundary Smooth "All"
  EXPECT_EQ(o.uv_interpolation, UvInterpolation::boundaries);  // UV Smooth "Keep Boundaries"
  EXPECT_TRUE(o.limit_surface);                                // Use Limit Surface
}

TEST(Subdivision, CubeCountsAtLevelsOneTwoThree) {
  const Mesh cube = make_cube();
  const long long expect_v[] = {8, 26, 98, 386}, expect_f[] = {6, 24, 96, 384};
  for (int l = 0; l <= 3; ++l) {
    const SubdividedMesh s = subdivide(cube, level(l));
    EXPECT_EQ(s.mesh.vertex_count(), expect_v[l]) << "level " << l;
    EXPECT_EQ(s.mesh.face_count(), expect_f[l]) << "level " << l;
    const SubdivisionCounts c = subdivision_counts(cube, l);
    EXPECT_EQ(c.vertices, expect_v[l]);
    EXPECT_EQ(c.faces, expect_f[l]);
    EXPECT_EQ(c.corners, s.mesh.corner_count());
    for (Index f = 0; f < s.mesh.face_count(); ++f) EXPECT_EQ(s.mesh.face_size(f), 4);
    EXPECT_NO_THROW(validate(s.mesh));
  }
}

// Catmull-Clark's limit masks on the cube's control points, computed by hand: a corner (valence 3)
// has its limit at (n^2 v + 4 sum e + sum f) / (n (n + 5)) = (1/2, 1/2, 1/2); a face centre of the
// level-1 mesh (valence 4) at z = 68/81. The level-1 control point of the corner is at 5/9.
TEST(Subdivision, CubeReachesItsKnownLimitPoints) {
  const Mesh cube = make_cube();
  const Eigen::RowVector3f corner_limit(0.5f, 0.5f, 0.5f);
  for (int l = 1; l <= 3; ++l) {
    const SubdividedMesh s = subdivide(cube, level(l));
    EXPECT_LT((s.mesh.positions.row(7) - corner_limit).norm(), 1e-6f) << "level " << l;
    const Eigen::RowVector3f n = s.normals.row(7);
    EXPECT_LT((n - Eigen::RowVector3f::Constant(1.0f / std::sqrt(3.0f))).norm(), 1e-5f) << "radial at the corner";
    // The +z face's centre.
    const Index centre = find_vertex(s.mesh, Eigen::RowVector3f(0, 0, 68.0f / 81.0f));
    ASSERT_GE(centre, 0) << "level " << l;
    EXPECT_LT((s.normals.row(centre) - Eigen::RowVector3f(0, 0, 1)).norm(), 1e-5f);
  }
  // Control points (no limit) converge towards the limit, the error falling every level.
  double previous = 1e9;
  for (int l = 1; l <= 4; ++l) {
    const SubdividedMesh s = subdivide(cube, level(l, false));
    const double error = (s.mesh.positions.row(7) - corner_limit).norm();
    if (l == 1) {
      EXPECT_NEAR(s.mesh.positions(7, 0), 5.0f / 9.0f, 1e-6f);
    }
    EXPECT_LT(error, previous) << "level " << l;
    previous = error;
  }
  EXPECT_LT(previous, 0.01);
}

TEST(Subdivision, LimitNormalsPointOutwardAndAreUnit) {
  const SubdividedMesh s = subdivide(make_cube(), level(2));
  const MatrixX3fR faces = angle_weighted_normals(s.mesh, s.mesh.positions);
  for (Index v = 0; v < s.mesh.vertex_count(); ++v) {
    EXPECT_NEAR(s.normals.row(v).norm(), 1.0f, 1e-5f);
    EXPECT_GT(s.normals.row(v).dot(s.mesh.positions.row(v)), 0.0f) << "vertex " << v;
    EXPECT_GT(s.normals.row(v).dot(faces.row(v)), 0.95f) << "vertex " << v << " agrees with its faces";
  }
}

TEST(Subdivision, BaseVerticesKeepTheirIndicesAndFacesFollowTheirParents) {
  // Planar grid, corners kept: every base vertex is a vertex of the refined grid, at its index.
  const Mesh grid = make_grid(4, 3, 2.0f, 1.5f);
  SubdivisionOptions o = level(2);
  o.boundary = BoundaryInterpolation::edges_and_corners;
  const SubdividedMesh s = subdivide(grid, o);
  for (Index v = 0; v < grid.vertex_count(); ++v) {
    EXPECT_LT((s.mesh.positions.row(v) - grid.positions.row(v)).norm(), 1e-6f) << "vertex " << v;
  }
  ASSERT_EQ(static_cast<Index>(s.face_parent.size()), s.mesh.face_count());
  for (Index f = 0; f < s.mesh.face_count(); ++f) {
    EXPECT_EQ(s.face_parent[f], f / 16) << "faces grouped by base face, 4^2 each";
    // The child face lies inside its parent (a planar grid: inside its bounding box).
    const Index p = s.face_parent[f];
    for (Index c = s.mesh.face_offsets[f]; c < s.mesh.face_offsets[f + 1]; ++c) {
      const auto q = s.mesh.positions.row(s.mesh.face_vertices[c]);
      float lo_x = 1e9f, hi_x = -1e9f, lo_y = 1e9f, hi_y = -1e9f;
      for (Index k = grid.face_offsets[p]; k < grid.face_offsets[p + 1]; ++k) {
        lo_x = std::min(lo_x, grid.positions(grid.face_vertices[k], 0));
        hi_x = std::max(hi_x, grid.positions(grid.face_vertices[k], 0));
        lo_y = std::min(lo_y, grid.positions(grid.face_vertices[k], 1));
        hi_y = std::max(hi_y, grid.positions(grid.face_vertices[k], 1));
      }
      EXPECT_TRUE(q(0) >= lo_x - 1e-6f && q(0) <= hi_x + 1e-6f && q(1) >= lo_y - 1e-6f && q(1) <= hi_y + 1e-6f);
    }
  }
}

TEST(Subdivision, GridBoundaryRules) {
  const Mesh grid = make_grid(4, 4, 2.0f, 2.0f);  // vertex 0 is the corner (-1, -1), spacing 0.5
  SubdivisionOptions keep = level(2);
  keep.boundary = BoundaryInterpolation::edges_and_corners;
  const SubdividedMesh k = subdivide(grid, keep);
  EXPECT_LT((k.mesh.positions.row(0) - Eigen::RowVector3f(-1, -1, 0)).norm(), 1e-6f) << "Keep Corners";
  // A planar grid refines to the uniform grid, and its UVs stay the linear u = x/2 + 1/2.
  for (Index c = 0; c < k.mesh.corner_count(); ++c) {
    const auto p = k.mesh.positions.row(k.mesh.face_vertices[c]);
    const auto uv = k.mesh.uvs.row(k.mesh.face_uvs[c]);
    EXPECT_NEAR(uv(0), p(0) / 2 + 0.5f, 1e-6f);
    EXPECT_NEAR(uv(1), p(1) / 2 + 0.5f, 1e-6f);
    EXPECT_NEAR(std::fmod(p(0) + 1.0f + 1e-4f, 0.125f), 1e-4f, 2e-6f) << "on the 1/8 grid";
    EXPECT_EQ(p(2), 0.0f);
  }
  // Boundary Smooth "All": the corner is a smooth boundary point, its limit (e0 + 4 v + e1) / 6.
  const SubdividedMesh a = subdivide(grid, level(2));
  EXPECT_NEAR(a.mesh.positions(0, 0), -5.5f / 6.0f, 1e-6f);
  EXPECT_NEAR(a.mesh.positions(0, 1), -5.5f / 6.0f, 1e-6f);
  // Its UVs keep their boundaries (UV Smooth "Keep Boundaries"): the corner's UV stays (0, 0).
  bool found = false;
  for (Index c = 0; c < a.mesh.corner_count(); ++c) {
    if (a.mesh.face_vertices[c] != 0) continue;
    found = true;
    EXPECT_NEAR(a.mesh.uvs(a.mesh.face_uvs[c], 0), 0.0f, 1e-7f);
    EXPECT_NEAR(a.mesh.uvs(a.mesh.face_uvs[c], 1), 0.0f, 1e-7f);
  }
  EXPECT_TRUE(found);
  // Smoothed UVs ("All") move the corner's UV inward with the position.
  SubdivisionOptions smooth_uv = level(2);
  smooth_uv.uv_interpolation = UvInterpolation::smooth;
  const SubdividedMesh su = subdivide(grid, smooth_uv);
  for (Index c = 0; c < su.mesh.corner_count(); ++c) {
    if (su.mesh.face_vertices[c] == 0) {
      EXPECT_GT(su.mesh.uvs(su.mesh.face_uvs[c], 0), 0.01f);
    }
  }
  for (Index v = 0; v < a.mesh.vertex_count(); ++v) {
    EXPECT_LT((a.normals.row(v) - Eigen::RowVector3f(0, 0, 1)).norm(), 1e-5f) << "a plane's normal is +z";
  }
}

// A 4 x 2 grid whose two halves are separate UV islands: the middle column of vertices is a seam.
Mesh seam_grid() {
  Mesh m = make_grid(4, 2, 2.0f, 1.0f);
  // Vertices (i, r), i = 0..4, r = 0..2; the left island maps x in [-1, 0] to u in [0, 0.4], the right
  // island x in [0, 1] to u in [0.6, 1].
  m.uvs.resize(0, 2);
  std::map<std::pair<Index, int>, Index> uv_index;
  std::vector<Eigen::RowVector2f> uvs;
  m.face_uvs.assign(m.face_vertices.size(), 0);
  for (Index f = 0; f < m.face_count(); ++f) {
    const int island = (f % 4) < 2 ? 0 : 1;
    for (Index c = m.face_offsets[f]; c < m.face_offsets[f + 1]; ++c) {
      const Index v = m.face_vertices[c];
      auto [it, fresh] = uv_index.emplace(std::make_pair(v, island), static_cast<Index>(uvs.size()));
      if (fresh) {
        const float x = m.positions(v, 0), y = m.positions(v, 1);
        uvs.emplace_back(island == 0 ? 0.4f * (x + 1.0f) : 0.6f + 0.4f * x, y + 0.5f);
      }
      m.face_uvs[c] = it->second;
    }
  }
  m.uvs.resize(static_cast<Index>(uvs.size()), 2);
  for (std::size_t i = 0; i < uvs.size(); ++i) m.uvs.row(static_cast<Index>(i)) = uvs[i];
  return m;
}

TEST(Subdivision, UvSeamsSurvive) {
  const Mesh base = seam_grid();
  ASSERT_EQ(base.uvs.rows(), 18) << "15 vertices, 3 of them on the seam";
  for (int l = 1; l <= 2; ++l) {
    const SubdividedMesh s = subdivide(base, level(l));
    std::map<Index, std::set<Index>> uvs_of;
    for (Index c = 0; c < s.mesh.corner_count(); ++c) uvs_of[s.mesh.face_vertices[c]].insert(s.mesh.face_uvs[c]);
    Index seam_vertices = 0;
    for (const auto& [v, set] : uvs_of) {
      const float x = s.mesh.positions(v, 0);
      if (std::abs(x) < 1e-6f) {
        ++seam_vertices;
        ASSERT_EQ(set.size(), 2u) << "seam vertex " << v << " keeps two UVs";
        std::vector<float> us;
        for (Index uv : set) us.push_back(s.mesh.uvs(uv, 0));
        std::sort(us.begin(), us.end());
        EXPECT_NEAR(us[0], 0.4f, 1e-6f) << "linear along the seam (Keep Boundaries)";
        EXPECT_NEAR(us[1], 0.6f, 1e-6f);
      } else {
        EXPECT_EQ(set.size(), 1u) << "vertex " << v << " off the seam has one UV";
      }
    }
    EXPECT_EQ(seam_vertices, (1 << l) * 2 + 1) << "level " << l;
  }
}

TEST(Subdivision, MixedPolygonsMaterialsAndCounts) {
  // A triangle, a quad and a pentagon sharing edges, each with its own material.
  Mesh m;
  m.positions.resize(7, 3);
  m.positions << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 2, 0, 0, 2.2f, 0.8f, 0.1f, 0.5f, -1, 0;
  add_face(m, {0, 6, 1});        // triangle
  add_face(m, {0, 1, 2, 3});     // quad
  add_face(m, {1, 4, 5, 2, 3});  // pentagon (non-planar, shares 1-2 and 2-3... as a fan)
  m.face_uvs = m.face_vertices;
  m.uvs.resize(7, 2);
  for (Index v = 0; v < 7; ++v) m.uvs.row(v) << m.positions(v, 0) / 3 + 0.2f, m.positions(v, 1) / 3 + 0.4f;
  m.face_materials = {2, 0, 1};
  m.material_names = {"A", "B", "C"};
  for (int l = 1; l <= 3; ++l) {
    const SubdividedMesh s = subdivide(m, level(l));
    const SubdivisionCounts c = subdivision_counts(m, l);
    EXPECT_EQ(s.mesh.vertex_count(), c.vertices);
    EXPECT_EQ(s.mesh.face_count(), c.faces);
    EXPECT_EQ(s.mesh.face_count(), 12 << (2 * (l - 1)));
    EXPECT_EQ(s.mesh.material_names, m.material_names);
    std::vector<Index> children(3, 0);
    for (Index f = 0; f < s.mesh.face_count(); ++f) {
      EXPECT_EQ(s.mesh.face_size(f), 4);
      EXPECT_EQ(s.mesh.face_materials[f], m.face_materials[s.face_parent[f]]);
      ++children[s.face_parent[f]];
    }
    EXPECT_TRUE(std::is_sorted(s.face_parent.begin(), s.face_parent.end())) << "grouped by base face, in order";
    EXPECT_EQ(children[0], 3 << (2 * (l - 1)));
    EXPECT_EQ(children[1], 4 << (2 * (l - 1)));
    EXPECT_EQ(children[2], 5 << (2 * (l - 1)));
    EXPECT_NO_THROW(validate(s.mesh));
    EXPECT_TRUE(s.normals.allFinite());
  }
}

TEST(Subdivision, LevelZeroIsTheMeshWithItsNormals) {
  const Mesh grid = make_grid(3, 3, 1.0f, 1.0f);
  const SubdividedMesh s = subdivide(grid, level(0));
  EXPECT_EQ(s.mesh.positions, grid.positions);
  EXPECT_EQ(s.mesh.face_vertices, grid.face_vertices);
  EXPECT_EQ(s.mesh.face_uvs, grid.face_uvs);
  for (Index v = 0; v < grid.vertex_count(); ++v) EXPECT_NEAR(s.normals(v, 2), 1.0f, 1e-6f);
}

TEST(Subdivision, SubdividerEvaluatesFramesOfTheSameTopology) {
  const Mesh cube = make_cube();
  const Subdivider sub(cube, level(2));
  MatrixX3fR scaled = cube.positions * 3.0f;
  const SubdividedMesh a = sub.evaluate(cube.positions);
  SubdividedMesh b;
  sub.evaluate(scaled, b);
  EXPECT_EQ(a.mesh.face_vertices, b.mesh.face_vertices);
  EXPECT_LT((b.mesh.positions - 3.0f * a.mesh.positions).cwiseAbs().maxCoeff(), 1e-5f) << "subdivision is linear";
  EXPECT_LT((b.normals - a.normals).cwiseAbs().maxCoeff(), 1e-5f);
  test::expect_invalid([&] { sub.evaluate(MatrixX3fR::Zero(5, 3)); }, "5");
  MatrixX3fR nan = cube.positions;
  nan(3, 1) = std::nanf("");
  test::expect_invalid([&] { sub.evaluate(nan); }, "vertex 3");
}

TEST(Subdivision, IsolatedVertexStaysWithAZeroNormal) {
  Mesh grid = make_grid(2, 2, 1.0f, 1.0f);
  const Index extra = grid.vertex_count();
  grid.positions.conservativeResize(extra + 1, 3);
  grid.positions.row(extra) << 5, 5, 5;
  const SubdividedMesh s = subdivide(grid, level(1));
  EXPECT_EQ(s.mesh.positions.row(extra), Eigen::RowVector3f(5, 5, 5));
  EXPECT_EQ(s.normals.row(extra), Eigen::RowVector3f(0, 0, 0));
  EXPECT_TRUE(s.mesh.positions.allFinite() && s.normals.allFinite());
}

TEST(Subdivision, NonManifoldEdgeSubdividesWithoutNaN) {
  // Three quads sharing one edge (a "book").
  Mesh m;
  m.positions.resize(8, 3);
  m.positions << 0, 0, 0, 0, 1, 0, 1, 0, 0, 1, 1, 0, -1, 0, 0, -1, 1, 0, 0, 0, 1, 0, 1, 1;
  add_face(m, {0, 2, 3, 1});
  add_face(m, {1, 5, 4, 0});
  add_face(m, {0, 6, 7, 1});
  const SubdividedMesh s = subdivide(m, level(2));
  EXPECT_EQ(s.mesh.face_count(), 48);
  EXPECT_TRUE(s.mesh.positions.allFinite());
  EXPECT_TRUE(s.normals.allFinite());
  // A quad with a repeated corner (0, 1, 1, 2) next to a triangle, and a face listed twice: OpenSubdiv
  // tags them non-manifold and refines them; the result is finite.
  Mesh d;
  d.positions.resize(4, 3);
  d.positions << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0;
  add_face(d, {0, 1, 1, 2});
  add_face(d, {0, 2, 3});
  add_face(d, {0, 2, 3});
  const SubdividedMesh ds = subdivide(d, level(2));
  EXPECT_EQ(ds.mesh.face_count(), 10 * 4);
  EXPECT_TRUE(ds.mesh.positions.allFinite());
  EXPECT_TRUE(ds.normals.allFinite());
}

TEST(Subdivision, BadInputIsRefused) {
  const Mesh grid = make_grid(2, 2, 1.0f, 1.0f);
  test::expect_invalid([&] { subdivide(grid, level(-1)); }, "subdivision level -1");
  test::expect_invalid([&] { subdivide(grid, level(kMaxSubdivisionLevel + 1)); }, "outside 0..6");
  test::expect_invalid([&] { subdivide(Mesh{}, level(1)); }, "mesh to subdivide");
  Mesh bad = grid;
  bad.face_vertices[2] = 99;
  test::expect_invalid([&] { subdivide(bad, level(1)); }, "99");
  // 400 x 400 quads at level 6: 2.6e9 corners, refused before anything is allocated.
  test::expect_invalid([&] { Subdivider(make_grid(400, 400, 1.0f, 1.0f), level(6)); }, "fewer than 2^31");
  // Beyond OpenSubdiv's valence limit (65535): a polygon of 70,000 vertices, and a vertex shared by
  // 40,000 triangles (a fan), named before OpenSubdiv sees them.
  Mesh polygon;
  polygon.positions.resize(70000, 3);
  polygon.face_offsets = {0};
  for (Index i = 0; i < 70000; ++i) {
    const float a = 2.0f * std::numbers::pi_v<float> * static_cast<float>(i) / 70000.0f;
    polygon.positions.row(i) << std::cos(a), std::sin(a), 0.0f;
    polygon.face_vertices.push_back(i);
  }
  polygon.face_offsets.push_back(70000);
  test::expect_invalid([&] { subdivide(polygon, level(1)); }, "face 0 has 70000 vertices");
  Mesh fan;
  fan.positions.resize(40002, 3);
  fan.positions.row(0) << 0, 0, 0;
  for (Index i = 0; i <= 40000; ++i) {
    const float a = std::numbers::pi_v<float> * static_cast<float>(i) / 40000.0f;
    fan.positions.row(i + 1) << std::cos(a), std::sin(a), 0.0f;
  }
  for (Index i = 0; i < 40000; ++i) {
    fan.face_vertices.insert(fan.face_vertices.end(), {0, i + 1, i + 2});
    fan.face_offsets.push_back(fan.face_offsets.back() + 3);
  }
  test::expect_invalid([&] { subdivide(fan, level(1)); }, "vertex 0 is in 40000 faces");
  test::expect_invalid([] { parse_boundary_interpolation("sharp"); }, "edges-and-corners");
  test::expect_invalid([] { parse_uv_interpolation("keep"); }, "corners-plus1");
  EXPECT_EQ(parse_boundary_interpolation("keep-corners"), BoundaryInterpolation::edges_and_corners);
  EXPECT_EQ(parse_uv_interpolation(uv_interpolation_name(UvInterpolation::corners_plus2)),
            UvInterpolation::corners_plus2);
}

// OpenSubdiv's error callback is process-wide and belongs to the host (Blender sets its own): a host's
// callback set before furrow subdivides still receives OpenSubdiv's errors afterwards.
std::vector<std::string>& host_osd_errors() {
  static std::vector<std::string> e;
  return e;
}
void host_osd_callback(OpenSubdiv::Far::ErrorType, const char* message) { host_osd_errors().push_back(message); }

TEST(Subdivision, LeavesOpenSubdivsErrorCallbackToTheHost) {
  namespace far = OpenSubdiv::Far;
  far::SetErrorCallback(host_osd_callback);
  (void)subdivide(make_grid(3, 3, 1.0f, 1.0f), level(2));
  test::expect_invalid([] { subdivide(Mesh{}, level(1)); }, "mesh to subdivide");
  host_osd_errors().clear();
  far::TopologyDescriptor empty;  // no vertices: OpenSubdiv's factory refuses it through the callback
  using Factory = far::TopologyRefinerFactory<far::TopologyDescriptor>;
  std::unique_ptr<far::TopologyRefiner> refiner(Factory::Create(empty, Factory::Options(OpenSubdiv::Sdc::SCHEME_CATMARK)));
  far::SetErrorCallback(nullptr);
  EXPECT_EQ(refiner, nullptr);
  ASSERT_EQ(host_osd_errors().size(), 1u) << "furrow replaced the host's OpenSubdiv error callback";
  EXPECT_NE(host_osd_errors()[0].find("no vertices"), std::string::npos) << host_osd_errors()[0];
}

// The image's level: halve the median side (in pixels) until it spans at most the target.
TEST(AutoSubdivisionLevel, FromTheImageHalvesTheSideInPixels) {
  const Mesh grid = make_grid(10, 10, 1.0f, 1.0f);  // sides 0.1 long
  const AutoLevel a = auto_subdivision_level(grid, 64, 64);
  EXPECT_NEAR(a.median_edge_length, 0.1, 1e-6);
  EXPECT_EQ(image_subdivision_level(a.median_edge_length, 39.0, 1.0, 4), 2);  // 3.9 px -> 0.98 px
  EXPECT_EQ(image_subdivision_level(a.median_edge_length, 41.0, 1.0, 4), 3);  // 4.1 px -> 0.51 px
  EXPECT_EQ(image_subdivision_level(a.median_edge_length, 39.0, 2.0, 4), 1);
  EXPECT_EQ(image_subdivision_level(a.median_edge_length, 39.0, 1.0, 1), 1) << "capped";
  EXPECT_EQ(image_subdivision_level(a.median_edge_length, 5.0, 1.0, 4), 0) << "half a pixel already";
  test::expect_invalid([] { (void)image_subdivision_level(0.0, 40.0, 1.0, 4); }, "edge length");
  test::expect_invalid([] { (void)image_subdivision_level(0.1, -1.0, 1.0, 4); }, "pixels per mesh unit");
  test::expect_invalid([] { (void)image_subdivision_level(0.1, 40.0, 0.0, 4); }, "pixels per edge");
  test::expect_invalid([] { (void)image_subdivision_level(0.1, 40.0, 1.0, 9); }, "maximum subdivision level");
}

TEST(AutoSubdivisionLevel, HalvesTheMedianEdgeUntilItFitsTheTarget) {
  const Mesh grid = make_grid(10, 10, 1.0f, 1.0f);  // UV edges 0.1
  AutoLevel a = auto_subdivision_level(grid, 64, 64);  // 6.4 texels
  EXPECT_NEAR(a.median_edge_texels, 6.4, 1e-5);
  EXPECT_EQ(a.level, 2);  // 6.4 / 4 = 1.6 <= 2
  EXPECT_NEAR(a.subdivided_edge_texels, 1.6, 1e-5);
  EXPECT_FALSE(a.capped);
  EXPECT_EQ(a.sides_measured, 400);
  AutoLevelOptions one;
  one.texels_per_edge = 1.0;
  EXPECT_EQ(auto_subdivision_level(grid, 64, 64, one).level, 3);
  EXPECT_EQ(auto_subdivision_level(grid, 10, 10).level, 0) << "1 texel per edge already";
  a = auto_subdivision_level(grid, 4096, 4096);  // 409.6 texels: level 8 wanted, capped at 4
  EXPECT_EQ(a.level, 4);
  EXPECT_TRUE(a.capped);
  // Only the faces of the named materials count.
  Mesh two = grid;
  two.material_names = {"big", "small"};
  two.face_materials.assign(100, 0);
  for (Index f = 0; f < 100; f += 2) two.face_materials[f] = 1;
  for (Index c = 0; c < two.corner_count(); ++c) two.face_uvs[c] = two.face_vertices[c];
  AutoLevelOptions small;
  small.materials = {"small"};
  EXPECT_EQ(auto_subdivision_level(two, 64, 64, small).sides_measured, 200);
  test::expect_invalid([&] { auto_subdivision_level(two, 64, 64, AutoLevelOptions{2.0, 4, {"skin"}}); },
                       "material 'skin'");
  test::expect_invalid([&] { auto_subdivision_level(grid, 0, 64); }, "not positive");
  test::expect_invalid([&] { auto_subdivision_level(grid, 64, 64, AutoLevelOptions{0.0, 4, {}}); }, "texels per edge");
  Mesh no_uv = grid;
  no_uv.uvs.resize(0, 2);
  no_uv.face_uvs.clear();
  test::expect_invalid([&] { auto_subdivision_level(no_uv, 64, 64); }, "no UVs");
}

// ICT-FaceKit's neutral: quads and triangles, several materials, UV seams.
const Mesh& ict_neutral() {
  static const Mesh m = read_obj(test::data_path("ict-facekit/FaceXModel/generic_neutral_mesh.obj"));
  return m;
}

TEST(SubdivisionIct, NeutralAtLevelsOneAndTwo) {
  const Mesh& base = ict_neutral();
  const Subdivider one(base, level(1));
  for (int l = 1; l <= 2; ++l) {
    const SubdividedMesh s = l == 1 ? one.evaluate(base.positions) : subdivide(base, level(l));
    const SubdivisionCounts c = subdivision_counts(base, l);
    EXPECT_EQ(s.mesh.vertex_count(), c.vertices);
    EXPECT_EQ(s.mesh.face_count(), c.faces);
    EXPECT_EQ(s.mesh.face_count(), base.corner_count() << (2 * (l - 1)));
    EXPECT_TRUE(s.mesh.positions.allFinite());
    EXPECT_TRUE(s.mesh.uvs.allFinite());
    EXPECT_NO_THROW(validate(s.mesh));
    Index unit = 0;
    for (Index v = 0; v < s.mesh.vertex_count(); ++v) unit += std::abs(s.normals.row(v).norm() - 1.0f) < 1e-4f;
    EXPECT_EQ(unit, s.mesh.vertex_count()) << "every vertex has a unit normal";
    // The limit surface stays close to the control mesh: within 2 mm of some base vertex's
    // neighbourhood; a base vertex moves at most a few millimetres (cm units).
    double worst = 0;
    for (Index v = 0; v < base.vertex_count(); ++v) {
      worst = std::max(worst, double((s.mesh.positions.row(v) - base.positions.row(v)).norm()));
    }
    EXPECT_LT(worst, 1.0) << "cm";
    // Blender's Displace modifier displaces along the refined mesh's own (angle-weighted) vertex
    // normals, furrow along the limit normals: how far apart they are on a face.
    const MatrixX3fR faces = angle_weighted_normals(s.mesh, s.mesh.positions);
    std::vector<double> angles;
    for (Index v = 0; v < s.mesh.vertex_count(); ++v) {
      angles.push_back(std::acos(std::clamp(double(faces.row(v).dot(s.normals.row(v))), -1.0, 1.0)) * 180 / M_PI);
    }
    std::sort(angles.begin(), angles.end());
    const double median = angles[angles.size() / 2], p99 = angles[angles.size() * 99 / 100];
    std::cout << "ICT level " << l << ": limit vs angle-weighted normals, median " << median << " deg, 99th percentile "
              << p99 << " deg, max " << angles.back() << " deg\n";
    EXPECT_LT(median, l == 1 ? 2.0 : 1.0);
    EXPECT_TRUE(std::is_sorted(s.face_parent.begin(), s.face_parent.end()));
    // Materials carried to every child.
    for (Index f = 0; f < s.mesh.face_count(); f += 97) {
      EXPECT_EQ(s.mesh.face_materials[f], base.face_materials[s.face_parent[f]]);
    }
  }
  std::cout << "ICT neutral: " << base.vertex_count() << " vertices, " << base.face_count() << " faces; level 1 "
            << subdivision_counts(base, 1).vertices << " / " << subdivision_counts(base, 1).faces << ", level 2 "
            << subdivision_counts(base, 2).vertices << " / " << subdivision_counts(base, 2).faces << "\n";
}

TEST(SubdivisionIct, AutoLevelForA4kFaceMap) {
  AutoLevelOptions o;
  o.materials = {"M_Face"};
  const AutoLevel a = auto_subdivision_level(ict_neutral(), 4096, 4096, o);
  std::cout << "ICT M_Face at 4096^2: median side " << a.median_edge_texels << " texels over " << a.sides_measured
            << " sides -> level " << a.level << " (" << a.subdivided_edge_texels << " texels)\n";
  // The median face side spans about 33 texels: 2 texels need 4 halvings and a bit, so the
  // default cap (4) stops at 2.08 texels; a cap of 6 reaches level 5.
  EXPECT_GT(a.median_edge_texels, 16 * 2.0);
  EXPECT_LT(a.median_edge_texels, 32 * 2.0);
  EXPECT_EQ(a.level, 4);
  EXPECT_TRUE(a.capped);
  o.max_level = 6;
  const AutoLevel uncapped = auto_subdivision_level(ict_neutral(), 4096, 4096, o);
  EXPECT_EQ(uncapped.level, 5);
  EXPECT_FALSE(uncapped.capped);
  EXPECT_LE(uncapped.subdivided_edge_texels, 2.0);
  EXPECT_GT(uncapped.subdivided_edge_texels, 1.0) << "the smallest such level";
  const AutoLevel b = auto_subdivision_level(ict_neutral(), 1024, 1024, o);
  EXPECT_NEAR(b.median_edge_texels * 4, a.median_edge_texels, 1e-9 * a.median_edge_texels);
  EXPECT_EQ(b.level, uncapped.level - 2) << "a map 4x coarser needs two levels fewer";
}

}  // namespace
}  // namespace furrow
