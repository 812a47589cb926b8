#pragma once
/// \file
/// A mesh file read by its extension: the one place that chooses the reader (docs/io.md).

#include <furrow/core/mesh.h>

#include <filesystem>
#include <string>

namespace furrow {

/// Reads `path` by its extension, case-insensitively: `.obj` (io/obj.h read_obj), `.gltf` and `.glb`
/// (io/gltf.h read_gltf: the mesh named `gltf_mesh`, or with an empty name the first mesh with morph
/// targets, else the first mesh; its rest positions).
/// \throws IoError if the file does not exist or cannot be read; InvalidInput for another extension
/// (naming it and the ones accepted) or a file its reader refuses.
Mesh read_mesh(const std::filesystem::path& path, const std::string& gltf_mesh = "");

}  // namespace furrow
