#include <furrow/core/error.h>
#include <furrow/geometry/primitives.h>

#include <cmath>
#include <numbers>

namespace furrow {
namespace {

void add_face(Mesh& m, std::initializer_list<Index> corners) {
  for (Index c : corners) m.face_vertices.push_back(c);
  m.face_offsets.push_back(static_cast<Index>(m.face_vertices.size()));
}

}  // namespace

Mesh make_grid(Index nx, Index ny, float sx, float sy) {
  require(nx >= 1 && ny >= 1, "a grid needs at least 1 x 1 quads");
  Mesh m;
  const Index row = nx + 1;
  m.positions.resize(row * (ny + 1), 3);
  m.uvs.resize(row * (ny + 1), 2);
  for (Index r = 0; r <= ny; ++r) {
    for (Index i = 0; i <= nx; ++i) {
      const double x = -0.5 * sx + double(sx) * i / nx;
      const double y = -0.5 * sy + double(sy) * r / ny;
      m.positions.row(r * row + i) << float(x), float(y), 0.0f;
      m.uvs.row(r * row + i) << float(double(i) / nx), float(double(r) / ny);
    }
  }
  for (Index r = 0; r < ny; ++r) {
    for (Index i = 0; i < nx; ++i) {
      const Index a = r * row + i;
      add_face(m, {a, a + 1, a + row + 1, a + row});
    }
  }
  m.face_uvs = m.face_vertices;
  return m;
}

Mesh make_uv_sphere(Index segments, Index rings) {
  require(segments >= 3 && rings >= 2, "a UV sphere needs at least 3 segments and 2 rings");
  Mesh m;
  const Index nring = rings - 1;
  m.positions.resize(segments * nring + 2, 3);
  for (Index k = 1; k <= nring; ++k) {
    const double phi = std::numbers::pi * k / rings;
    for (Index j = 0; j < segments; ++j) {
      const double theta = 2.0 * std::numbers::pi * j / segments;
      m.positions.row((k - 1) * segments + j) << float(std::sin(phi) * std::cos(theta)),
          float(std::sin(phi) * std::sin(theta)), float(std::cos(phi));
    }
  }
  const Index north = segments * nring, south = north + 1;
  m.positions.row(north) << 0.0f, 0.0f, 1.0f;
  m.positions.row(south) << 0.0f, 0.0f, -1.0f;
  for (Index k = 0; k + 1 < nring; ++k) {
    for (Index j = 0; j < segments; ++j) {
      const Index j1 = (j + 1) % segments;
      add_face(m, {k * segments + j, (k + 1) * segments + j, (k + 1) * segments + j1, k * segments + j1});
    }
  }
  const Index last = (nring - 1) * segments;
  for (Index j = 0; j < segments; ++j) {
    const Index j1 = (j + 1) % segments;
    add_face(m, {north, j, j1});
    add_face(m, {south, last + j1, last + j});
  }
  return m;
}

Mesh make_cylinder(float radius, float height, Index segments, Index rings) {
  require(segments >= 3 && rings >= 2, "a cylinder needs at least 3 segments and 2 rings");
  Mesh m;
  m.positions.resize(segments * rings + 2, 3);
  for (Index k = 0; k < rings; ++k) {
    const double z = -0.5 * height + double(height) * k / (rings - 1);
    for (Index j = 0; j < segments; ++j) {
      const double theta = 2.0 * std::numbers::pi * j / segments;
      m.positions.row(k * segments + j) << float(radius * std::cos(theta)), float(radius * std::sin(theta)),
          float(z);
    }
  }
  const Index bottom = segments * rings, top = bottom + 1;
  m.positions.row(bottom) << 0.0f, 0.0f, -0.5f * height;
  m.positions.row(top) << 0.0f, 0.0f, 0.5f * height;
  for (Index k = 0; k + 1 < rings; ++k) {
    for (Index j = 0; j < segments; ++j) {
      const Index j1 = (j + 1) % segments;
      add_face(m, {k * segments + j, k * segments + j1, (k + 1) * segments + j1, (k + 1) * segments + j});
    }
  }
  const Index last = (rings - 1) * segments;
  for (Index j = 0; j < segments; ++j) {
    const Index j1 = (j + 1) % segments;
    add_face(m, {bottom, j1, j});
    add_face(m, {top, last + j, last + j1});
  }
  return m;
}

}  // namespace furrow
