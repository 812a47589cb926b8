#pragma once
// Small meshes built face by face in tests.

#include <furrow/core/mesh.h>

#include <initializer_list>

namespace furrow::test {

/// Appends a face with `corners` (vertex indices, in order) to `m`'s face arrays.
inline void add_face(Mesh& m, std::initializer_list<Index> corners) {
  for (Index c : corners) m.face_vertices.push_back(c);
  m.face_offsets.push_back(static_cast<Index>(m.face_vertices.size()));
}

}  // namespace furrow::test
