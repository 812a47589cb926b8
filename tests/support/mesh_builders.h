#pragma once
// Small meshes built face by face in tests.

#include <furrow/core/mesh.h>

#include <cmath>
#include <initializer_list>

namespace furrow::test {

/// Appends a face with `corners` (vertex indices, in order) to `m`'s face arrays.
inline void add_face(Mesh& m, std::initializer_list<Index> corners) {
  for (Index c : corners) m.face_vertices.push_back(c);
  m.face_offsets.push_back(static_cast<Index>(m.face_vertices.size()));
}

/// `p` scaled radially by 1 + amplitude sin(frequency x + phase) cos(frequency z): a smooth frame that
/// stretches some regions and compresses others.
inline MatrixX3fR radial_wave(const MatrixX3fR& p, double amplitude, double frequency, double phase) {
  MatrixX3fR out = p;
  for (Index v = 0; v < p.rows(); ++v) {
    const double s = 1.0 + amplitude * std::sin(frequency * p(v, 0) + phase) * std::cos(frequency * p(v, 2));
    out.row(v) = (p.row(v).cast<double>() * s).cast<float>();
  }
  return out;
}

}  // namespace furrow::test
