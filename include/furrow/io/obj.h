#pragma once
/// \file
/// Wavefront OBJ reading and writing that keeps vertex order, polygons of any size (no
/// triangulation) and per-corner texture coordinates.
///
/// The reader is strict, so that a broken file is reported instead of silently repaired: every
/// `v`, `vt`, `vn` and `f` line is checked (numbers that do not parse, NaN or infinite coordinates,
/// faces with fewer than 3 corners, indices that are 0 or outside the file's vertices, faces that mix
/// corners with and without texture coordinates, unknown statements). `o`, `g`, `s`, `mtllib`, `l`,
/// `p` and `vp` are accepted and ignored; `usemtl` sets the face material. Normals (`vn`) are checked
/// and dropped: furrow computes normals from the surface.

#include <furrow/core/atomic_file.h>
#include <furrow/core/mesh.h>

#include <filesystem>
#include <ostream>
#include <string>
#include <string_view>

namespace furrow {

/// Reads an OBJ file. \throws IoError if it cannot be read; InvalidInput naming the file and line
/// of the first malformed statement, or the first invalid element (see validate()).
Mesh read_obj(const std::filesystem::path& path);

/// Parses OBJ text; `name` is used in messages. \throws InvalidInput as read_obj.
Mesh parse_obj(std::string_view text, const std::string& name = "<obj>");

/// Writes `mesh` as OBJ: `v` lines with the shortest decimal that reads back to the same float32,
/// `vt` lines when the mesh has UVs, `usemtl` where the material changes, `f` lines (1-based,
/// `v/vt` with UVs). The file is written to a temporary name and renamed.
/// \throws IoError if it cannot be written or exists and overwrite is forbid.
void write_obj(const std::filesystem::path& path, const Mesh& mesh, Overwrite overwrite = Overwrite::forbid);
void write_obj(std::ostream& out, const Mesh& mesh);

}  // namespace furrow
