#pragma once
/// \file
/// Catmull-Clark subdivision with face-varying UVs through OpenSubdiv (SPEC section 8;
/// docs/subdivision.md has the exact OpenSubdiv settings and their Blender equivalents).
///
/// Uniform refinement of any polygon mesh (triangles, quads and n-gons together): after one level
/// every face is a quad (an n-gon becomes n quads), each further level splits every quad into four.
/// Positions are refined with Far::PrimvarRefiner and, by default, moved to their limit positions
/// (Blender's "Use Limit Surface"); UVs are refined per face corner in a face-varying channel, so UV
/// seams survive; each child face keeps its base face's material.
///
/// Vertex and face order of the result (tested):
/// - base vertex i is vertex i of the result (OpenSubdiv's default order puts the children of
///   vertices first), so per-vertex data of the base mesh (dense landmarks) indexes the result;
/// - faces come grouped by base face, in base-face order; `face_parent` names each one's base face.

#include <furrow/core/mesh.h>

#include <memory>
#include <string>
#include <vector>

namespace furrow {

/// How the open boundary of the surface (edges with one face) is smoothed. OpenSubdiv's
/// Sdc::Options::VtxBoundaryInterpolation; Blender's Subdivision Surface "Boundary Smooth".
enum class BoundaryInterpolation {
  edges_only,         ///< VTX_BOUNDARY_EDGE_ONLY: boundary edges are sharp curves, corners rounded (Blender "All", its default)
  edges_and_corners,  ///< VTX_BOUNDARY_EDGE_AND_CORNER: corners of valence 2 also stay put (Blender "Keep Corners")
};

/// How UVs are smoothed. OpenSubdiv's Sdc::Options::FVarLinearInterpolation; Blender's "UV Smooth".
enum class UvInterpolation {
  smooth,                    ///< FVAR_LINEAR_NONE: everything smooth (Blender "All")
  corners_only,              ///< FVAR_LINEAR_CORNERS_ONLY (Blender "Keep Corners")
  corners_plus1,             ///< FVAR_LINEAR_CORNERS_PLUS1 (Blender "Keep Corners, Junctions")
  corners_plus2,             ///< FVAR_LINEAR_CORNERS_PLUS2 (Blender "Keep Corners, Junctions, Concave")
  boundaries,                ///< FVAR_LINEAR_BOUNDARIES: UV boundaries and seams linear, interior smooth (Blender "Keep Boundaries", its default)
  linear,                    ///< FVAR_LINEAR_ALL: UVs interpolated linearly everywhere (Blender "None")
};

/// Parses "edges-only" / "edges-and-corners" (also Blender's "all" / "keep-corners").
/// \throws InvalidInput listing the names.
BoundaryInterpolation parse_boundary_interpolation(const std::string& name);
const char* boundary_interpolation_name(BoundaryInterpolation b);
/// Parses "smooth", "corners-only", "corners-plus1", "corners-plus2", "boundaries", "linear".
/// \throws InvalidInput listing the names.
UvInterpolation parse_uv_interpolation(const std::string& name);
const char* uv_interpolation_name(UvInterpolation u);

/// Highest level accepted (each level multiplies the face count by 4).
inline constexpr int kMaxSubdivisionLevel = 6;

/// Subdivision settings. The defaults are Blender 3.4's Subdivision Surface defaults at render
/// level: Catmull-Clark, 2 levels, Boundary Smooth "All", UV Smooth "Keep Boundaries", Use Limit
/// Surface on, Use Creases on (furrow meshes carry no creases: every edge is smooth).
struct SubdivisionOptions {
  /// 0 .. kMaxSubdivisionLevel; 0 returns the mesh unchanged, with angle-weighted vertex normals
  /// (OpenSubdiv's limit masks need the quads of a refined level).
  int level = 2;
  BoundaryInterpolation boundary = BoundaryInterpolation::edges_only;
  UvInterpolation uv_interpolation = UvInterpolation::boundaries;
  /// Move the refined vertices (and UVs) to their limit positions (Far::PrimvarRefiner::Limit),
  /// as Blender's "Use Limit Surface"; false keeps the level-N control points.
  bool limit_surface = true;
};

/// Checks the options. \throws InvalidInput naming the field.
void validate(const SubdivisionOptions& options);

/// A subdivided mesh and its smooth normals.
struct SubdividedMesh {
  /// The refined mesh: quads (level >= 1), positions float32, per-corner UVs when the base had
  /// UVs, materials per face when the base had them (same material_names).
  Mesh mesh;
  /// #V x 3 unit normals of the limit surface at each vertex (cross product of the limit
  /// tangents of Far::PrimvarRefiner::Limit, oriented like the faces' winding: counter-clockwise
  /// faces seen from outside give outward normals). They are the surface's normals whether or not
  /// limit_surface moves the vertices. Where the limit tangents degenerate (an isolated vertex, a
  /// collapsed face) the angle-weighted normal of the refined faces (angle_weighted_normals in
  /// displacement.h) is used instead, and (0, 0, 0) where that is zero too. At level 0: the
  /// angle-weighted normals of the base faces.
  MatrixX3fR normals;
  /// #F: the base face each face comes from.
  std::vector<Index> face_parent;
};

/// Topology refined once, then any number of frames (positions of the same topology) evaluated:
/// the renderer's per-frame path. evaluate() is const and thread-safe.
class Subdivider {
public:
  /// Builds the OpenSubdiv topology refiner and refines faces and UVs.
  /// \throws InvalidInput if the mesh is invalid (see validate()), the options are, the result
  /// would not fit furrow's 32-bit indices, or OpenSubdiv rejects the topology (its message).
  explicit Subdivider(const Mesh& base, const SubdivisionOptions& options = {});
  ~Subdivider();
  Subdivider(Subdivider&&) noexcept;
  Subdivider& operator=(Subdivider&&) noexcept;

  const SubdivisionOptions& options() const { return options_; }
  Index base_vertex_count() const { return base_vertex_count_; }
  /// The refined faces, UVs and materials; positions are the refined base positions.
  const Mesh& refined() const { return refined_; }
  const std::vector<Index>& face_parent() const { return face_parent_; }

  /// Refines `positions` (#V_base x 3, finite) with the base topology.
  /// \throws InvalidInput on a vertex-count mismatch or a non-finite coordinate.
  SubdividedMesh evaluate(PositionsRef positions) const;
  /// As above into `out`, reusing its buffers.
  void evaluate(PositionsRef positions, SubdividedMesh& out) const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  SubdivisionOptions options_;
  Index base_vertex_count_ = 0;
  Mesh refined_;
  std::vector<Index> face_parent_;
};

/// One-shot subdivision of `mesh` (Subdivider(mesh, options).evaluate(mesh.positions)).
/// \throws InvalidInput as Subdivider.
SubdividedMesh subdivide(const Mesh& mesh, const SubdivisionOptions& options = {});

/// Face, vertex and corner counts of `mesh` subdivided `level` times (level >= 1: sum of face
/// sizes times 4^(level-1) quads), without subdividing. Counts in 64 bits so callers can refuse a
/// level that would not fit. Vertices follow Euler's relation for the refined quads:
/// V_L = V_{L-1} + E_{L-1} + F_{L-1}, with unique edges counted from the faces.
struct SubdivisionCounts {
  long long vertices = 0, faces = 0, corners = 0;
};
/// \throws InvalidInput on an invalid mesh or a level outside [0, kMaxSubdivisionLevel].
SubdivisionCounts subdivision_counts(const Mesh& mesh, int level);

/// Choosing the level from the displacement map's texel density. Every face side (an edge is
/// counted once per face that has it) of the faces owning the map is measured in texels,
/// |(du W, dv H)|; sides of zero UV length are left out. Each level halves an edge, so the level is
/// the smallest L with median / 2^L <= texels_per_edge, capped at max_level.
struct AutoLevelOptions {
  double texels_per_edge = 2.0;  ///< target median length of a subdivided edge in texels (> 0)
  int max_level = 4;             ///< cap (0 .. kMaxSubdivisionLevel)
  /// Faces that own the map (ICT-FaceKit: {"M_Face"}, its eyeballs reuse the tile); empty = all.
  std::vector<std::string> materials;
};

struct AutoLevel {
  int level = 0;                   ///< chosen level
  double median_edge_texels = 0;   ///< median base side length in texels
  double median_edge_length = 0;   ///< median 3D length of the same sides, mesh units (image_subdivision_level)
  double subdivided_edge_texels = 0;  ///< median / 2^level
  Index sides_measured = 0;        ///< face sides that took part
  bool capped = false;             ///< true when max_level stopped it above the target
};

/// \throws InvalidInput if the mesh has no UVs or is invalid, the size is not positive, the options
/// are out of range, a material is not in the mesh, or no selected side has a non-zero UV length.
AutoLevel auto_subdivision_level(const Mesh& mesh, Index map_width, Index map_height,
                                 const AutoLevelOptions& options = {});

/// Choosing the level from the image: the smallest L with edge_length x pixels_per_unit / 2^L <=
/// pixels_per_edge, capped at max_level. `edge_length`: a base side (AutoLevel::median_edge_length,
/// mesh units); `pixels_per_unit`: the image's scale on the surface. Geometry finer than that cannot
/// change a pixel's silhouette or occlusion; shading detail finer than the mesh is the bump's
/// (render/face_render.h FaceRendererOptions::bump).
/// \throws InvalidInput for a length or scale that is not positive and finite, pixels_per_edge <= 0,
///   or max_level outside 0..kMaxSubdivisionLevel.
int image_subdivision_level(double edge_length, double pixels_per_unit, double pixels_per_edge, int max_level);

}  // namespace furrow
