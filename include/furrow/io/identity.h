#pragma once
/// \file
/// The identity directory (docs/texture.md#identity-directory): an `identity.json` manifest naming
/// the neutral mesh, the mesh whose UVs define the layout, and the six wrinkle maps with their colour
/// space, displacement mid-level and scale.
///
///     {
///       "furrow_identity": 1,
///       "name": "ict-fixture",
///       "neutral_mesh": "/path/to/generic_neutral_mesh.obj",
///       "uv_mesh": "/path/to/generic_neutral_mesh.obj",       (optional, default neutral_mesh)
///       "uv_materials": ["M_Face"],                           (optional, default every face)
///       "fixture": true,                                      (optional: maps are test fixtures)
///       "albedo": {"color_space": "srgb", "neutral": "albedo_neutral.png",
///                  "compressed": "albedo_compressed.png", "expanded": "albedo_expanded.png"},
///       "displacement": {"mid_level": 0.0, "scale": 1.0, "units": "cm",
///                        "neutral": "displacement_neutral.exr", "compressed": "...", "expanded": "..."}
///     }
///
/// Relative paths are relative to the directory. Unknown keys are rejected (a typo must not be
/// silently ignored). Displacement files hold `mid_level + height / scale`; loading returns heights.

#include <furrow/core/atomic_file.h>
#include <furrow/io/image_io.h>
#include <furrow/texture/wrinkle_synthesis.h>

#include <filesystem>
#include <string>
#include <vector>

namespace furrow {

struct Identity {
  std::string name;
  Mesh neutral;                          ///< rest positions and faces, with the layout's UVs
  WrinkleMaps maps;                      ///< albedo in its colour space, displacement as heights
  std::vector<std::string> uv_materials; ///< faces that own the UV tile (empty = all)
  bool fixture = false;                  ///< the maps are generated test fixtures, not scans
  std::string displacement_units = "";
  PixelFormat albedo_format = PixelFormat::uint8;        ///< as read; used when writing frames
  PixelFormat displacement_format = PixelFormat::float32;
};

/// Loads and checks an identity directory: every file exists, the maps agree in size (albedo trio,
/// displacement trio), the UV mesh has UVs and the neutral's topology.
/// \throws InvalidInput naming the key or file; IoError when a file cannot be read.
Identity load_identity(const std::filesystem::path& dir);

/// Writes an identity directory: the manifest, albedo as PNG (identity.albedo_format, uint8 or
/// uint16) and displacement as float EXR with mid-level 0 and scale 1. Meshes are referenced by the
/// given paths, not copied. Nothing is written if the directory exists and overwrite is forbid.
void write_identity(const std::filesystem::path& dir, const Identity& identity,
                    const std::filesystem::path& neutral_mesh, const std::filesystem::path& uv_mesh,
                    Overwrite overwrite = Overwrite::forbid);

}  // namespace furrow
