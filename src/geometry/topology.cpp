#include <furrow/core/error.h>
#include <furrow/geometry/topology.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <queue>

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

namespace {

// Dijkstra over the edges from `sources`, through `allowed` vertices (all when empty), settling no
// vertex farther than `limit`, and stopping once `target` (if >= 0) is settled.
std::vector<double> shortest_paths(PositionsRef positions, const EdgeTopology& topology, const std::vector<Index>& sources,
                                   const std::vector<char>& allowed, std::vector<Index>* parent, std::vector<Index>* source,
                                   Index target, double limit) {
  const Index nv = topology.vertex_count;
  require(positions.rows() == nv, "edge distances: " + std::to_string(positions.rows()) + " positions for a topology of " +
                                      std::to_string(nv) + " vertices");
  require(allowed.empty() || allowed.size() == static_cast<std::size_t>(nv),
          "edge distances: the allowed flags have " + std::to_string(allowed.size()) + " entries; the topology has " +
              std::to_string(nv) + " vertices");
  std::vector<double> dist(static_cast<std::size_t>(nv), std::numeric_limits<double>::infinity());
  if (parent) parent->assign(static_cast<std::size_t>(nv), -1);
  if (source) source->assign(static_cast<std::size_t>(nv), -1);
  using Item = std::pair<double, Index>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  for (Index s : sources) {
    require(s >= 0 && s < nv, "edge distances: source vertex " + std::to_string(s) + " is outside the topology's " +
                                  std::to_string(nv) + " vertices");
    dist[static_cast<std::size_t>(s)] = 0;
    if (source) (*source)[static_cast<std::size_t>(s)] = s;
    queue.push({0.0, s});
  }
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > dist[static_cast<std::size_t>(v)]) continue;
    if (v == target) break;
    for (Index e = topology.offsets[v]; e < topology.offsets[v + 1]; ++e) {
      const Index u = topology.neighbors[e];
      if (!allowed.empty() && !allowed[static_cast<std::size_t>(u)]) continue;
      const double nd = d + (positions.row(u) - positions.row(v)).cast<double>().norm();
      if (nd < dist[static_cast<std::size_t>(u)] && nd <= limit) {
        dist[static_cast<std::size_t>(u)] = nd;
        if (parent) (*parent)[static_cast<std::size_t>(u)] = v;
        if (source) (*source)[static_cast<std::size_t>(u)] = (*source)[static_cast<std::size_t>(v)];
        queue.push({nd, u});
      }
    }
  }
  return dist;
}

}  // namespace

std::vector<double> edge_distances(PositionsRef positions, const EdgeTopology& topology, const std::vector<Index>& sources,
                                   const std::vector<char>& allowed, std::vector<Index>* parent, std::vector<Index>* source,
                                   double max_distance) {
  return shortest_paths(positions, topology, sources, allowed, parent, source, -1, max_distance);
}

std::vector<Index> edge_path(PositionsRef positions, const EdgeTopology& topology, Index a, Index b,
                             const std::vector<char>& allowed) {
  require(b >= 0 && b < topology.vertex_count, "edge path: vertex " + std::to_string(b) + " is outside the topology");
  std::vector<Index> parent;
  const std::vector<double> dist = shortest_paths(positions, topology, {a}, allowed, &parent, nullptr, b,
                                                  std::numeric_limits<double>::infinity());
  if (!std::isfinite(dist[static_cast<std::size_t>(b)])) return {a};
  std::vector<Index> path;
  for (Index v = b; v >= 0; v = parent[static_cast<std::size_t>(v)]) path.push_back(v);
  std::reverse(path.begin(), path.end());
  return path;
}

std::vector<Index> edge_path_through(PositionsRef positions, const EdgeTopology& topology,
                                     const std::vector<Index>& waypoints, std::vector<char> allowed) {
  if (!allowed.empty())
    for (Index w : waypoints) {
      require(w >= 0 && w < topology.vertex_count, "edge path: vertex " + std::to_string(w) + " is outside the topology");
      if (static_cast<std::size_t>(w) < allowed.size()) allowed[static_cast<std::size_t>(w)] = 1;
    }
  std::vector<Index> path;
  for (std::size_t i = 0; i + 1 < waypoints.size(); ++i) {
    const std::vector<Index> leg = edge_path(positions, topology, waypoints[i], waypoints[i + 1], allowed);
    if (leg.back() != waypoints[i + 1]) return {};
    path.insert(path.end(), leg.begin() + (path.empty() ? 0 : 1), leg.end());
  }
  if (path.empty() && waypoints.size() == 1) path = waypoints;
  return path;
}

}  // namespace furrow
