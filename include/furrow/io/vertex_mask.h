#pragma once
/// \file
/// Vertex masks as JSON: either an array of vertex indices, `[0, 1, 5]`, or an object with the key
/// `mask_vertex_indices` holding such an array (the format of the reference folder's masks).

#include <furrow/core/types.h>

#include <filesystem>
#include <string>
#include <vector>

namespace furrow {

/// Reads a vertex mask. Indices are 0-based; their range is checked by whoever knows the mesh.
/// \throws IoError if the file cannot be read; InvalidInput if it is not such JSON (naming the entry).
/// `key` names the object's array: another key reads e.g. ICT-FaceKit's vertex_indices.json lists
/// (`idx_to_fitting_verts`); a top-level array is read whatever the key.
std::vector<Index> read_vertex_mask(const std::filesystem::path& path, const std::string& key = "mask_vertex_indices");

/// Parses a vertex mask from JSON text. \throws InvalidInput as read_vertex_mask.
std::vector<Index> parse_vertex_mask(const std::string& text, const std::string& name = "<mask>",
                                     const std::string& key = "mask_vertex_indices");

}  // namespace furrow
