#pragma once
/// \file
/// Meshes built in code, with the vertex orders of `../shared/reference/mesh-tension/README.md`, for
/// tests, benchmarks and the demo's built-in example.

#include <furrow/core/mesh.h>

namespace furrow {

/// An open grid of nx x ny quads in the XY plane, (nx+1)(ny+1) vertices: rows of y from -sy/2 to
/// sy/2, each row running x from -sx/2 to sx/2. UVs: u = x/sx + 1/2, v = y/sy + 1/2, shared per vertex.
Mesh make_grid(Index nx, Index ny, float sx, float sy);

/// A UV sphere of radius 1 with `segments` vertices per latitude ring and `rings` bands: rings
/// k = 1..rings-1 (phi = pi k / rings) of `segments` vertices (theta = 2 pi j / segments), then the north
/// pole (0,0,1) and the south pole (0,0,-1); quads between rings, then alternating north and south fans.
Mesh make_uv_sphere(Index segments, Index rings);

/// A capped cylinder along Z: `rings` rings of `segments` vertices (ring k at z = -h/2 + h k/(rings-1),
/// vertex j at angle 2 pi j / segments, index segments*k + j), then the bottom and top cap centres;
/// side quads ring by ring, then alternating bottom and top fans. The reference uses
/// radius 0.5, height 2, 32 segments, 41 rings.
Mesh make_cylinder(float radius, float height, Index segments, Index rings);

}  // namespace furrow
