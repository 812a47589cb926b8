#pragma once
/// \file
/// Closest-point and ray queries on a polygon mesh through Embree 3 (`rtcPointQuery`,
/// `rtcIntersect1`), built once per mesh and queried many times (scan fitting, texture transfer,
/// landmark lifting). Polygons are split into a fan of triangles from their first corner, as
/// everywhere in furrow (docs/texture.md).

#include <furrow/core/mesh.h>
#include <furrow/geometry/normals.h>

#include <Eigen/Core>

#include <array>
#include <limits>
#include <memory>
#include <vector>

namespace furrow {

/// A point on the surface: the triangle it lies on and the barycentric weights of the triangle's
/// corners 1 and 2 (corner 0 has 1 - b1 - b2).
struct SurfacePoint {
  bool found = false;          ///< false when nothing lies within the query's radius / on the ray
  Eigen::Vector3f point = Eigen::Vector3f::Zero();
  Index triangle = -1;         ///< into SurfaceQuery's triangles
  float b1 = 0, b2 = 0;
  float distance = std::numeric_limits<float>::infinity();  ///< to the query point / along the ray
  /// Closest-point queries only: the point lies on a boundary edge (or vertex) of the mesh, where a
  /// closest point is usually not a real correspondence (Amberg et al. 2007 reject these).
  bool on_boundary = false;
};

/// An acceleration structure over a mesh's triangles (positions as given; build again after moving
/// them). Thread-safe const queries.
class SurfaceQuery {
public:
  /// \throws InvalidInput if the mesh is invalid (furrow::validate).
  explicit SurfaceQuery(const Mesh& mesh);
  ~SurfaceQuery();
  SurfaceQuery(SurfaceQuery&&) noexcept;
  SurfaceQuery& operator=(SurfaceQuery&&) noexcept;

  /// The closest surface point to `p` within `max_distance` (found = false when none is).
  SurfacePoint closest_point(const Eigen::Vector3f& p,
                             float max_distance = std::numeric_limits<float>::infinity()) const;

  /// The first hit of the ray origin + t * direction for t in [t_near, t_far] (direction need not
  /// be unit length; distance is t times its length).
  SurfacePoint intersect(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, float t_near = 0.0f,
                         float t_far = std::numeric_limits<float>::infinity()) const;

  Index triangle_count() const;
  /// Vertex indices, face corners (into face_vertices / face_uvs) and the source face of triangle t.
  const std::array<Index, 3>& triangle_vertices(Index t) const;
  const std::array<Index, 3>& triangle_corners(Index t) const;
  Index triangle_face(Index t) const;
  /// Area-weighted vertex normals of the mesh (#V x 3, unit; zero for isolated vertices).
  const MatrixX3fR& vertex_normals() const;
  /// The normal at a surface point, interpolated from the vertex normals and normalised.
  Eigen::Vector3f normal_at(const SurfacePoint& s) const;
  /// Per vertex, the length of the shortest path along the triangles' edges to a vertex of the
  /// mesh's open boundary (#V; 0 on the boundary, infinite where the vertex's part has none).
  /// Computed on each call (Dijkstra from every boundary vertex).
  /// Boundary loops (open boundary components) shorter than `min_loop_length` (mesh units) are holes
  /// and are not sources: a scan's small holes do not count as its rim.
  std::vector<float> boundary_distances(float min_loop_length = 0.0f) const;

  struct Impl;  ///< opaque (Embree scene and the triangle tables)

private:
  std::unique_ptr<Impl> impl_;
};


}  // namespace furrow
