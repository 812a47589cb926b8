#pragma once
/// \file
/// Edge topology of a polygon mesh: the unique polygon sides and a CSR vertex adjacency.

#include <furrow/core/mesh.h>

#include <array>
#include <limits>
#include <vector>

namespace furrow {

/// The unique polygon sides of a mesh and, per vertex, its neighbours and incident edges in CSR form.
struct EdgeTopology {
  Index vertex_count = 0;
  /// #E unique sides as (a, b) with a < b, sorted. A side whose two corners are the same vertex
  /// (a degenerate face) is not an edge.
  std::vector<std::array<Index, 2>> edges;
  /// #V+1 offsets into `neighbors` / `incident_edges`; vertex v's entries are
  /// offsets[v] .. offsets[v+1]-1, sorted by neighbour index. An isolated vertex has none.
  std::vector<Index> offsets;
  std::vector<Index> neighbors;       ///< #2E neighbour vertex of each entry
  std::vector<Index> incident_edges;  ///< #2E index into `edges` of each entry

  Index edge_count() const { return static_cast<Index>(edges.size()); }
  Index degree(Index v) const { return offsets[v + 1] - offsets[v]; }
};

/// Builds the edge topology of `mesh` (faces only; positions are not read).
/// \throws InvalidInput if a face uses a vertex outside [0, #V).
EdgeTopology build_edge_topology(const Mesh& mesh);

/// Shortest-path distances over the edges of `topology` (edge length = distance of `positions`, #V x 3,
/// in mesh units) from `sources` (distance 0), through vertices where `allowed` is non-zero only (every
/// vertex when `allowed` is empty; a source is reached even where not allowed). +infinity where
/// unreached. `parent` (optional) gets each vertex's predecessor on its path (-1 at a source and
/// where unreached); `source` (optional) the source its path starts from (-1 where unreached).
/// `max_distance`: vertices farther are left unreached (the search stops there).
/// \throws InvalidInput on a position count or `allowed` size that is not the topology's, or a
/// source outside [0, #V).
std::vector<double> edge_distances(PositionsRef positions, const EdgeTopology& topology, const std::vector<Index>& sources,
                                   const std::vector<char>& allowed = {}, std::vector<Index>* parent = nullptr,
                                   std::vector<Index>* source = nullptr,
                                   double max_distance = std::numeric_limits<double>::infinity());

/// The vertices of a shortest edge path from `a` to `b` through `allowed` vertices (as
/// edge_distances), a first and b last; {a} when b cannot be reached.
std::vector<Index> edge_path(PositionsRef positions, const EdgeTopology& topology, Index a, Index b,
                             const std::vector<char>& allowed = {});

/// The shortest edge paths joining consecutive `waypoints` (each leg as edge_path, through `allowed`
/// vertices and the waypoints themselves), concatenated without repeating the waypoints between legs:
/// e.g. an eyelid's margin through its iBUG landmarks. Empty when a leg cannot be joined.
std::vector<Index> edge_path_through(PositionsRef positions, const EdgeTopology& topology,
                                     const std::vector<Index>& waypoints, std::vector<char> allowed = {});

}  // namespace furrow
