#pragma once
/// \file
/// Binary PLY writing with per-vertex colours, for looking at per-vertex fields in any mesh viewer.

#include <furrow/core/atomic_file.h>
#include <furrow/core/mesh.h>

#include <cstdint>
#include <filesystem>

namespace furrow {

using ColorsU8 = Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 3, Eigen::RowMajor>;  ///< #V x 3 RGB

/// Writes `positions` (#V x 3) with the faces of `topology` and per-vertex RGB `colors` (#V x 3) as
/// binary little-endian PLY (polygons kept as they are). Temporary file, then rename.
/// \throws InvalidInput on size mismatches; IoError if it cannot be written.
void write_ply(const std::filesystem::path& path, const Mesh& topology, PositionsRef positions,
               const ColorsU8& colors, Overwrite overwrite = Overwrite::forbid);

}  // namespace furrow
