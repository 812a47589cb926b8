#pragma once
/// \file
/// Vertex normals of a polygon mesh at given positions: the one home of both weightings furrow uses.
/// The renderer, the displacement and the face regions take Blender's angle-weighted normals; the
/// fitting (closest points, correspondences' normal test, texture transfer) takes area-weighted ones.

#include <furrow/core/mesh.h>
#include <furrow/core/types.h>

namespace furrow {

/// Vertex normals of the surface `positions` (#V x 3) with the faces of `mesh`, angle-weighted as
/// Blender computes them: each polygon's unit normal (Newell's method, so n-gons and non-planar
/// quads have one) is added to each of its vertices weighted by the polygon's interior angle at
/// that corner; the sum is normalised. A vertex with no face, or whose sum is zero, gets (0, 0, 0).
/// \throws InvalidInput on a vertex-count mismatch.
MatrixX3fR angle_weighted_normals(const Mesh& mesh, PositionsRef positions);

/// Area-weighted vertex normals (#V x 3, unit; zero where undefined) of `positions` with the faces
/// of `topology`. \throws InvalidInput on a vertex-count mismatch.
MatrixX3fR area_weighted_normals(const Mesh& topology, PositionsRef positions);

}  // namespace furrow
