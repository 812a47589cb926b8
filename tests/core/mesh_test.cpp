#include <furrow/core/error.h>
#include <furrow/core/mesh.h>

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

namespace furrow {
namespace {

Mesh quad() {
  Mesh m;
  m.positions.resize(4, 3);
  m.positions << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0;
  m.face_vertices = {0, 1, 2, 3};
  m.face_offsets = {0, 4};
  return m;
}

void expect_invalid(const Mesh& m, const std::string& fragment) {
  try {
    validate(m, "test mesh");
    FAIL() << "no exception; expected '" << fragment << "'";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(Mesh, ValidQuadPasses) {
  const Mesh m = quad();
  EXPECT_NO_THROW(validate(m));
  EXPECT_EQ(m.vertex_count(), 4);
  EXPECT_EQ(m.face_count(), 1);
  EXPECT_EQ(m.face_size(0), 4);
  EXPECT_FALSE(m.has_uvs());
}

// The one fan triangulation: a triangle, a quad and a pentagon split from each face's first corner,
// in corner order (0-1-2, 0-2-3, ...), as Blender splits a quad.
TEST(Mesh, FanTrianglesSplitEachFaceFromItsFirstCorner) {
  Mesh m;
  m.positions = MatrixX3fR::Zero(8, 3);
  m.face_vertices = {0, 1, 2, /**/ 3, 4, 5, 6, /**/ 7, 6, 5, 4, 3};
  m.face_offsets = {0, 3, 7, 12};
  std::vector<std::array<Index, 3>> corners, vertices;
  for (Index f = 0; f < m.face_count(); ++f)
    for_each_fan_triangle(m, f, [&](const std::array<Index, 3>& c) {
      corners.push_back(c);
      vertices.push_back(corner_vertices(m, c));
    });
  const std::vector<std::array<Index, 3>> want_corners = {{0, 1, 2}, {3, 4, 5}, {3, 5, 6}, {7, 8, 9}, {7, 9, 10}, {7, 10, 11}};
  const std::vector<std::array<Index, 3>> want_vertices = {{0, 1, 2}, {3, 4, 5}, {3, 5, 6}, {7, 6, 5}, {7, 5, 4}, {7, 4, 3}};
  EXPECT_EQ(corners, want_corners);
  EXPECT_EQ(vertices, want_vertices);
  EXPECT_EQ(fan_triangle_count(m), 6);
}

TEST(Mesh, EmptyMeshIsRejected) {
  expect_invalid(Mesh{}, "has no vertices");
  Mesh m = quad();
  m.face_vertices.clear();
  m.face_offsets = {0};
  expect_invalid(m, "has no faces");
}

TEST(Mesh, IndexOutOfRangeNamesFaceAndVertex) {
  Mesh m = quad();
  m.face_vertices[2] = 10452;
  expect_invalid(m, "face 0 uses vertex 10452; the mesh has 4 vertices");
}

TEST(Mesh, FaceWithTwoCornersIsRejected) {
  Mesh m = quad();
  m.face_offsets = {0, 2, 4};
  expect_invalid(m, "face 0 has 2 corners");
}

TEST(Mesh, NonFinitePositionNamesVertex) {
  Mesh m = quad();
  m.positions(2, 1) = std::nanf("");
  expect_invalid(m, "vertex 2 has a non-finite coordinate");
}

TEST(Mesh, UvIndexOutOfRange) {
  Mesh m = quad();
  m.uvs.resize(2, 2);
  m.uvs.setZero();
  m.face_uvs = {0, 1, 1, 2};
  expect_invalid(m, "corner 3 uses texture coordinate 2");
}

TEST(Mesh, SameFaces) {
  Mesh a = quad(), b = quad();
  EXPECT_TRUE(same_faces(a, b));
  EXPECT_NO_THROW(require_same_faces(a, b, "a", "b"));
  b.face_vertices = {0, 1, 3, 2};
  EXPECT_FALSE(same_faces(a, b));
  EXPECT_THROW(require_same_faces(a, b, "a", "b"), InvalidInput);
}

TEST(Mesh, ValidatePositionsChecksCount) {
  MatrixX3fR p = MatrixX3fR::Zero(3, 3);
  EXPECT_THROW(validate_positions(p, 4), InvalidInput);
  EXPECT_NO_THROW(validate_positions(p, 3));
}

// require's lazy form builds its message only when the check fails.
TEST(Require, BuildsTheMessageOnlyOnFailure) {
  int built = 0;
  const auto message = [&] {
    ++built;
    return std::string("element ") + std::to_string(built) + " is bad";
  };
  for (int k = 0; k < 1000; ++k) require(k >= 0, message);
  EXPECT_EQ(built, 0);
  try {
    require(false, message);
    FAIL() << "require(false, ...) must throw";
  } catch (const InvalidInput& e) {
    EXPECT_STREQ(e.what(), "element 1 is bad");
  }
  EXPECT_EQ(built, 1);
}

}  // namespace
}  // namespace furrow
