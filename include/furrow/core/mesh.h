#pragma once
/// \file
/// The polygon mesh value type: positions, polygon faces of any size, per-corner UVs.
///
/// Nothing is welded, split or triangulated behind the caller's back: vertex order is identity
/// across a rest mesh and its expression meshes.

#include <furrow/core/types.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace furrow {

/// A polygon mesh. Faces of any size share one buffer: face f has the corners
/// `face_offsets[f] .. face_offsets[f+1]-1`, and corner c uses vertex `face_vertices[c]`.
struct Mesh {
  MatrixX3fR positions;                ///< #V x 3, float32 (as Blender and glTF store them)
  std::vector<Index> face_offsets{0};  ///< #F+1, starts at 0, strictly increasing
  std::vector<Index> face_vertices;    ///< #corners, each in [0, #V)

  /// Texture coordinates, OBJ convention (u right, v up, origin at the bottom-left). Indexed per
  /// corner so seams survive: corner c has UV `uvs.row(face_uvs[c])`. Both empty when the mesh has
  /// no UVs; otherwise face_uvs has one entry per corner.
  MatrixX2fR uvs;
  std::vector<Index> face_uvs;

  /// Optional material per face (index into material_names); empty when the source had none.
  std::vector<Index> face_materials;
  std::vector<std::string> material_names;

  Index vertex_count() const { return static_cast<Index>(positions.rows()); }
  Index face_count() const { return static_cast<Index>(face_offsets.size()) - 1; }
  Index corner_count() const { return static_cast<Index>(face_vertices.size()); }
  Index face_size(Index f) const { return face_offsets[f + 1] - face_offsets[f]; }
  bool has_uvs() const { return !face_uvs.empty(); }
};

/// Checks every invariant of `mesh`: at least one vertex and one face, offsets consistent, faces of
/// at least 3 corners, vertex and UV indices in range, finite positions and UVs.
/// `what` names the mesh in messages ("rest mesh cube.obj").
/// \throws InvalidInput naming the first offending element.
void validate(const Mesh& mesh, const std::string& what = "mesh");

/// Checks that `positions` is a #V x 3 array of finite values for a mesh of `vertex_count` vertices.
/// \throws InvalidInput naming the first non-finite vertex or the count mismatch.
void validate_positions(PositionsRef positions, Index vertex_count, const std::string& what = "positions");

/// True when both meshes have the same faces (same sizes, same vertex indices, in the same order).
bool same_faces(const Mesh& a, const Mesh& b);

/// Throws InvalidInput describing the first face where `b` differs from `a` (face count, size or a
/// corner's vertex), or returns when they are the same.
void require_same_faces(const Mesh& a, const Mesh& b, const std::string& a_name, const std::string& b_name);

/// Per face, 1 when its material is one of `materials` (every face when `materials` is empty; no face
/// of a mesh without materials otherwise). \throws InvalidInput naming a material the mesh does not
/// have, with the ones it has.
std::vector<std::uint8_t> material_faces(const Mesh& mesh, const std::vector<std::string>& materials);

/// Fan triangulation, the one furrow uses wherever a polygon is split (as Blender and most bakers
/// split a quad: corners 0-1-2 and 0-2-3): for k = 1 .. face_size(f) - 2, face f's triangle k - 1 is
/// its corners {o, o + k, o + k + 1}, o = face_offsets[f] (indices into face_vertices and face_uvs).
/// Calls fn(corners) for each of face f's triangles in that order.
template <class Fn>
void for_each_fan_triangle(const Mesh& mesh, Index f, Fn&& fn) {
  const Index o = mesh.face_offsets[f], e = mesh.face_offsets[f + 1];
  for (Index c = o + 1; c + 1 < e; ++c) fn(std::array<Index, 3>{o, c, c + 1});
}

/// The vertices of a triangle's corners.
inline std::array<Index, 3> corner_vertices(const Mesh& mesh, const std::array<Index, 3>& corners) {
  return {mesh.face_vertices[corners[0]], mesh.face_vertices[corners[1]], mesh.face_vertices[corners[2]]};
}

/// The number of fan triangles of the whole mesh: the sum of face_size(f) - 2.
Index fan_triangle_count(const Mesh& mesh);

/// The vertices (sorted, each once) of the faces material_faces() selects.
/// \throws InvalidInput as material_faces.
std::vector<Index> material_vertices(const Mesh& mesh, const std::vector<std::string>& materials);

}  // namespace furrow
