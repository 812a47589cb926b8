#include <furrow/core/error.h>
#include <furrow/geometry/topology.h>

#include <algorithm>
#include <cstdint>

namespace furrow {

EdgeTopology build_edge_topology(const Mesh& mesh) {
  const Index nv = mesh.vertex_count();
  EdgeTopology topo;
  topo.vertex_count = nv;

  std::vector<std::uint64_t> keys;
  keys.reserve(mesh.face_vertices.size());
  for (Index f = 0; f < mesh.face_count(); ++f) {
    const Index begin = mesh.face_offsets[f], end = mesh.face_offsets[f + 1];
    for (Index c = begin; c < end; ++c) {
      const Index a = mesh.face_vertices[c];
      const Index b = mesh.face_vertices[c + 1 < end ? c + 1 : begin];
      if (a < 0 || a >= nv || b < 0 || b >= nv) {
        throw InvalidInput("face " + std::to_string(f) + " uses vertex " + std::to_string(a < 0 || a >= nv ? a : b) +
                           "; the mesh has " + std::to_string(nv) + " vertices");
      }
      if (a == b) continue;
      const auto lo = static_cast<std::uint64_t>(std::min(a, b));
      const auto hi = static_cast<std::uint64_t>(std::max(a, b));
      keys.push_back(lo << 32 | hi);
    }
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());

  topo.edges.resize(keys.size());
  topo.offsets.assign(static_cast<std::size_t>(nv) + 1, 0);
  for (std::size_t e = 0; e < keys.size(); ++e) {
    const Index a = static_cast<Index>(keys[e] >> 32);
    const Index b = static_cast<Index>(keys[e] & 0xffffffffu);
    topo.edges[e] = {a, b};
    ++topo.offsets[a + 1];
    ++topo.offsets[b + 1];
  }
  for (Index v = 0; v < nv; ++v) topo.offsets[v + 1] += topo.offsets[v];

  topo.neighbors.resize(2 * keys.size());
  topo.incident_edges.resize(2 * keys.size());
  std::vector<Index> fill(topo.offsets.begin(), topo.offsets.end() - 1);
  // Edges are sorted by (a, b), so vertex v first receives its neighbours a < v (from edges (a, v), in
  // increasing a), then its neighbours b > v (from its own block (v, b), in increasing b): each row
  // comes out sorted. The check below keeps that an invariant rather than an assumption.
  for (std::size_t e = 0; e < keys.size(); ++e) {
    const auto [a, b] = topo.edges[e];
    topo.neighbors[fill[a]] = b;
    topo.incident_edges[fill[a]++] = static_cast<Index>(e);
    topo.neighbors[fill[b]] = a;
    topo.incident_edges[fill[b]++] = static_cast<Index>(e);
  }
  std::vector<std::pair<Index, Index>> row;
  for (Index v = 0; v < nv; ++v) {
    const Index begin = topo.offsets[v], end = topo.offsets[v + 1];
    if (std::is_sorted(topo.neighbors.begin() + begin, topo.neighbors.begin() + end)) continue;
    row.clear();
    for (Index k = begin; k < end; ++k) row.emplace_back(topo.neighbors[k], topo.incident_edges[k]);
    std::sort(row.begin(), row.end());
    for (Index k = begin; k < end; ++k) {
      topo.neighbors[k] = row[k - begin].first;
      topo.incident_edges[k] = row[k - begin].second;
    }
  }
  return topo;
}

}  // namespace furrow
