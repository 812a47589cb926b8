#pragma once
/// \file
/// The expression list of `furrow build-maps` (docs/maps.md): an identity's expression scans, each a
/// mesh registered to the identity's topology with albedo and displacement textures in its UV layout.
///
///     {
///       "furrow_expressions": 1,
///       "generated": false,                       (optional: textures are generated, not scanned)
///       "albedo_color_space": "srgb",             (optional, default srgb; or "linear")
///       "displacement": {"mid_level": 0.0, "scale": 1.0},   (optional: how the files store heights)
///       "expressions": [
///         {"name": "browDown_L", "mesh": "browDown_L.obj",
///          "albedo": "browDown_L_albedo.png", "displacement": "browDown_L_disp.exr"},
///         {"name": "jawOpen", "mesh": "face.glb", "target": "jawOpen", "albedo": "jawOpen.png"}
///       ]
///     }
///
/// Relative paths are relative to the list's folder. "target" picks a glTF morph target at weight 1.
/// An expression without "albedo" (or "displacement") uses the neutral's there: a scan without that
/// map. Unknown keys are rejected; names are unique.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace furrow {

struct ExpressionScan {
  std::string name;
  std::filesystem::path mesh;          ///< resolved
  std::string target;                  ///< glTF morph target; empty = the mesh as stored
  std::filesystem::path albedo;        ///< resolved; empty = the neutral's
  std::filesystem::path displacement;  ///< resolved; empty = the neutral's
};

struct ExpressionSet {
  bool generated = false;
  bool albedo_linear = false;          ///< albedo files hold linear colour (default: sRGB)
  double displacement_mid_level = 0.0; ///< files hold mid_level + height / scale
  double displacement_scale = 1.0;
  std::vector<ExpressionScan> expressions;  ///< at least one
};

/// Parses the list's text; relative paths are resolved against `base`. `source` names it in messages.
/// \throws InvalidInput naming the key or entry (not JSON, unknown key, wrong type, an empty list, a
/// repeated name, a zero scale).
ExpressionSet parse_expression_set(std::string_view text, const std::filesystem::path& base,
                                   const std::string& source = "expressions.json");

/// Reads and parses a list file. \throws IoError if it cannot be read; InvalidInput as above.
ExpressionSet load_expression_set(const std::filesystem::path& path);

/// Writes a list (paths as given; relative ones are relative to the file's folder), atomically.
/// \throws IoError if the file exists and overwrite is false, or on write failure.
void write_expression_set(const std::filesystem::path& path, const ExpressionSet& set, bool overwrite = false);

}  // namespace furrow
