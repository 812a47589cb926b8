#pragma once
/// \file
/// Welding vertices that share a position, for meshes split along UV seams (facecap, Lee
/// Perry-Smith): tension and normals need the surface connected across the seam. The map back to
/// the original vertices comes with the result, so per-vertex values return to the split mesh.

#include <furrow/core/mesh.h>
#include <furrow/geometry/tension.h>

#include <vector>

namespace furrow {

/// A welded mesh and the maps between it and the original.
struct WeldResult {
  /// Faces re-indexed onto the welded vertices; UVs (per corner) and materials unchanged, so seams
  /// survive in UV space. Welded vertices are numbered in order of their first original vertex.
  Mesh mesh;
  std::vector<Index> to_welded;       ///< #V_original: welded index of each original vertex
  std::vector<Index> representative;  ///< #V_welded: the lowest original index welded into it

  Index original_vertex_count() const { return static_cast<Index>(to_welded.size()); }
};

/// Welds vertices whose positions coincide. `tolerance` = 0 merges exactly equal float positions
/// (0.0 and -0.0 are equal); a positive tolerance merges each vertex into the first earlier welded
/// vertex within that Euclidean distance.
/// \throws InvalidInput if the mesh is invalid or the tolerance is negative or not finite.
WeldResult weld_by_position(const Mesh& mesh, float tolerance = 0.0f);

/// Positions of a frame of the original (split) mesh on the welded vertices: each welded vertex
/// takes its representative's position. \throws InvalidInput on a vertex-count mismatch.
MatrixX3fR weld_positions(const WeldResult& weld, PositionsRef original_positions);

/// Per-vertex values of the welded mesh carried back to the original vertices.
/// \throws InvalidInput if `welded_values` does not have one entry per welded vertex.
VectorXd unweld_values(const WeldResult& weld, const VectorXd& welded_values);
VectorXf unweld_values(const WeldResult& weld, const VectorXf& welded_values);

/// A tension result of the welded mesh carried back to the original vertices (every array).
/// \throws InvalidInput if `welded` does not have one entry per welded vertex.
TensionResult unweld_tension(const WeldResult& weld, const TensionResult& welded);

/// A vertex mask of the original mesh expressed on the welded vertices (a welded vertex is in the
/// mask when any of its original vertices is). \throws InvalidInput for an index out of range.
std::vector<Index> weld_vertex_mask(const WeldResult& weld, const std::vector<Index>& original_mask);

}  // namespace furrow
