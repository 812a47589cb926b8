#pragma once
/// \file
/// Displacement of a (subdivided) mesh along its smooth vertex normals by a height texture, and
/// normals recomputed from the displaced surface (SPEC sections 8 and 11; docs/subdivision.md).
///
/// Per vertex: the map is sampled bilinearly at each of the vertex's corner UVs (between texel
/// centres, clamped at the borders: the texture-space conventions of docs/texture.md, identical to
/// sample_bilinear in texture/texel_map.h), the samples are combined by the seam rule, and
///
///     height = (value - mid_level) * scale          (mesh units)
///     p' = p + height * n                           (n: the smooth unit normal at p)
///
/// the same formula as Blender's Displace modifier (Direction Normal, Coordinates UV: Midlevel =
/// mid_level, Strength = scale). furrow's own maps (identity heights, synthesised frames) are
/// heights already: mid_level 0, scale 1.

#include <furrow/core/image.h>
#include <furrow/core/mesh.h>
#include <furrow/geometry/normals.h>
#include <furrow/geometry/subdivision.h>

#include <string>
#include <vector>

namespace furrow {

/// How a vertex with several corner UVs (on a UV seam) combines its samples.
enum class SeamRule {
  /// The mean of the samples at its distinct corner UVs (default: symmetric, both sides of the seam
  /// count; where the map agrees across the seam, as baked maps with a gutter do, it is that value).
  mean,
  /// The sample at the UV of its first corner (lowest face, then corner order): what Blender's
  /// Displace modifier does ("verts are given the UV from the first face that uses them").
  first_corner,
};

/// Parses "mean" / "first-corner". \throws InvalidInput listing them.
SeamRule parse_seam_rule(const std::string& name);
const char* seam_rule_name(SeamRule rule);

struct DisplacementOptions {
  /// The map value that means "no displacement" (Blender's Midlevel). 0 for furrow's height maps;
  /// 0.5 is common for 8-bit maps.
  double mid_level = 0.0;
  /// Mesh units per map unit (Blender's Strength): height = (value - mid_level) * scale. A map in
  /// centimetres on an ICT-FaceKit mesh (cm) has scale 1; a map in millimetres, 0.1.
  double scale = 1.0;
  SeamRule seam_rule = SeamRule::mean;
  /// Faces that own the map's UV tile (ICT-FaceKit: {"M_Face"}; its eyeballs reuse the tile); a
  /// vertex is displaced only by the corners of these faces and stays put (height 0) when it has
  /// none. Empty = every face.
  std::vector<std::string> materials;
};

/// Checks mid_level and scale are finite and the seam rule known. \throws InvalidInput.
void validate(const DisplacementOptions& options);

/// A displaced mesh.
struct DisplacedMesh {
  Mesh mesh;           ///< the input mesh with displaced positions (faces, UVs, materials unchanged)
  MatrixX3fR normals;  ///< #V x 3 unit normals of the displaced surface (angle_weighted_normals)
  VectorXf heights;    ///< #V heights applied along the normals, in mesh units
};

/// Samples a 1-channel map at (u, v): bilinear between texel centres, clamped at the borders
/// (texel (x, y) has its centre at u = (x + 0.5) / W, v = 1 - (y + 0.5) / H).
/// The map is not checked (callers validate it once).
float sample_height(const ImageF& map, float u, float v);

/// Checks a height map: not empty, 1 channel, every texel finite. `what` names it in messages.
/// \throws InvalidInput naming the first bad texel.
void validate_height_map(const ImageF& map, const std::string& what = "displacement map");

/// Per-vertex heights (#V, mesh units) of `mesh` from `map`, by the seam rule.
/// \throws InvalidInput on an invalid mesh, a mesh without UVs, a bad map or options, an unknown
/// material.
VectorXf vertex_heights(const Mesh& mesh, const ImageF& map, const DisplacementOptions& options = {});

/// Moves each vertex of `mesh` along `normals` (#V x 3, unit, e.g. SubdividedMesh::normals) by its
/// height and recomputes the normals from the displaced faces.
/// \throws InvalidInput as vertex_heights, on a normals count mismatch or a non-finite normal.
DisplacedMesh displace(const Mesh& mesh, PositionsRef normals, const ImageF& map,
                       const DisplacementOptions& options = {});
/// displace(subdivided.mesh, subdivided.normals, map, options).
DisplacedMesh displace(const SubdividedMesh& subdivided, const ImageF& map, const DisplacementOptions& options = {});

}  // namespace furrow
