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
///       "origin": {"neutral": "scanned", "wrinkles": "generated"},  (optional: where the maps come from)
///       "albedo": {"color_space": "srgb", "neutral": "albedo_neutral.png",
///                  "compressed": "albedo_compressed.png", "expanded": "albedo_expanded.png"},
///       "displacement": {"mid_level": 0.0, "scale": 1.0, "units": "cm",
///                        "neutral": "displacement_neutral.exr", "compressed": "...", "expanded": "..."},
///       "tension": {"strength": 9.2, "bias": 0.0, "stretch_iterations": 0,   (optional: the settings the
///                   "compress_iterations": 0, "threshold": 0.001,          wrinkle maps were built with,
///                   "propagation": "addon",                                which rendering uses by default)
///                   "vertex_mask": "tension_mask.json",                    (optional)
///                   "calibration": {...}},                                 (optional: how strength was set)
///       "provenance": {...}                                   (optional: how the maps were made)
///     }
///
/// An identity with only neutral maps (a scan to graft wrinkles onto, or the input of `build-maps`)
/// leaves out "compressed" and "expanded" in both groups; it loads with has_wrinkle_maps = false and
/// the compressed and expanded maps equal to the neutral ones (synthesis then returns the neutral).
/// "provenance" is a free-form JSON object that build-maps and graft fill in (the expressions and
/// options used, the chosen graft source and its distance); furrow carries it but never reads it.
/// "tension" is typed: build-maps writes the settings it weighted the expressions with (strength
/// calibrated from them unless given, docs/maps.md#calibration), graft copies its source's, and
/// synth, render, export-blender and datasets blend frames with them unless told otherwise. Its keys
/// default to the add-on's values (strength 1, bias 0, no propagation, threshold 1e-3, "addon");
/// "vertex_mask" names a vertex-mask file (io/vertex_mask.h); "calibration" is a free-form record.
///
/// "origin" says where the neutral maps and the wrinkle maps come from: "scanned" (a scan's textures),
/// "generated" (made by furrow: procedural creases, docs/procedural.md) or "fixture" (test fixtures,
/// texture/fixtures.h); each defaults to "scanned", "wrinkles" to the neutral's. The older boolean
/// "fixture": true (both are fixtures) is still read; a manifest may not have both.
///
/// Relative paths are relative to the directory. Unknown keys are rejected (a typo must not be
/// silently ignored). Displacement files hold `mid_level + height / scale`; loading returns heights.

#include <furrow/core/atomic_file.h>
#include <furrow/io/image_io.h>
#include <furrow/texture/wrinkle_synthesis.h>

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace furrow {

/// Where an identity's maps come from.
enum class MapOrigin { scanned, generated, fixture };
/// "scanned", "generated" or "fixture".
const char* map_origin_name(MapOrigin origin);
/// The origin named `name`. \throws InvalidInput naming the accepted names.
MapOrigin parse_map_origin(const std::string& name);

struct Identity {
  std::string name;
  Mesh neutral;                          ///< rest positions and faces, with the layout's UVs
  WrinkleMaps maps;                      ///< albedo in its colour space, displacement as heights
  std::vector<std::string> uv_materials; ///< faces that own the UV tile (empty = all)
  MapOrigin neutral_origin = MapOrigin::scanned;  ///< of the neutral albedo and displacement
  MapOrigin wrinkle_origin = MapOrigin::scanned;  ///< of the compressed and expanded maps (when there are)
  std::string displacement_units = "";
  PixelFormat albedo_format = PixelFormat::uint8;        ///< as read; used when writing frames
  PixelFormat displacement_format = PixelFormat::float32;
  /// false when the manifest names only neutral maps (compressed and expanded are then copies of them)
  bool has_wrinkle_maps = true;
  std::string provenance;  ///< the manifest's "provenance" object as JSON text; empty when absent
  /// The manifest's "tension": the settings the wrinkle maps were built with; the add-on's defaults
  /// when the manifest has none (has_tension false).
  TensionOptions tension;
  bool has_tension = false;
  std::string tension_calibration;  ///< "tension"."calibration" as JSON text; empty when absent
};

/// The manifest as written: file names as given (relative ones are relative to the identity
/// directory), nothing opened or resolved.
struct IdentityManifest {
  std::string name;                       ///< empty when the manifest has no "name"
  std::string neutral_mesh;
  std::string uv_mesh;                    ///< empty when absent (the neutral mesh has the UVs)
  std::vector<std::string> uv_materials;  ///< empty = every face
  MapOrigin neutral_origin = MapOrigin::scanned;
  MapOrigin wrinkle_origin = MapOrigin::scanned;
  ColorSpace albedo_color_space = ColorSpace::srgb;
  std::string albedo_neutral, albedo_compressed, albedo_expanded;
  double displacement_mid_level = 0.0;    ///< finite
  double displacement_scale = 1.0;        ///< finite, not 0
  std::string displacement_units;
  std::string displacement_neutral, displacement_compressed, displacement_expanded;
  bool has_wrinkle_maps = true;           ///< false: the four compressed/expanded names are empty
  std::string provenance;                 ///< the "provenance" object as JSON text; empty when absent
  bool has_tension = false;               ///< a "tension" section is present
  TensionOptions tension;                 ///< its settings, without the vertex mask (a file, below)
  std::string tension_vertex_mask;        ///< "tension"."vertex_mask" as written; empty when absent
  std::string tension_calibration;        ///< "tension"."calibration" as JSON text; empty when absent
};

/// Parses and checks the text of an `identity.json` (the format above); `source` names it in
/// messages. Used by load_identity; opens no file.
/// \throws InvalidInput naming the key and what was expected (not JSON, not an object, a missing or
/// unknown key, a wrong type, a version other than 1, a non-finite or zero scale).
IdentityManifest parse_identity_manifest(std::string_view text, const std::string& source = "identity.json");

/// Loads and checks an identity directory: every file exists, the maps agree in size (albedo trio,
/// displacement trio), the UV mesh has UVs and the neutral's topology.
/// \throws InvalidInput naming the key or file; IoError when a file cannot be read.
Identity load_identity(const std::filesystem::path& dir);

/// Writes an identity directory: the manifest, albedo as PNG (identity.albedo_format, uint8 or
/// uint16) and displacement as float EXR with mid-level 0 and scale 1; only the neutral maps when
/// has_wrinkle_maps is false; the provenance (a JSON object, \throws InvalidInput otherwise); with
/// has_tension the "tension" section, its vertex mask (if any) as `tension_mask.json` beside it. Meshes are referenced by the
/// given paths, not copied: relative to the directory when
/// inside it (so the directory can move), else absolute. Nothing is written if the directory exists and overwrite is forbid.
void write_identity(const std::filesystem::path& dir, const Identity& identity,
                    const std::filesystem::path& neutral_mesh, const std::filesystem::path& uv_mesh,
                    Overwrite overwrite = Overwrite::forbid);

/// Tension settings as the text of a JSON object, the keys of the manifest's "tension" section
/// (strength, bias, stretch_iterations, compress_iterations, threshold, propagation) plus
/// "vertex_mask_size" (the number of masked vertices, 0 = every vertex): what metadata records.
std::string tension_settings_json(const TensionOptions& tension);

/// The record of the tension settings a frame was blended with, as the text of a JSON object:
/// {"settings": {...} (tension_settings_json of `used`), "source": "identity" (the settings its
/// manifest records: `recorded`) or "add-on defaults" (`recorded` null: it records none),
/// "overridden": [the keys the run set itself, empty when none], "identity_settings": {...} (the
/// recorded ones, when there are)}.
std::string tension_record_json(const TensionOptions* recorded, const TensionOptions& used,
                                const std::vector<std::string>& overridden);

}  // namespace furrow
