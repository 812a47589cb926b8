#include <furrow/core/error.h>
#include <furrow/fit/surface_query.h>

#include <Eigen/Geometry>
#include <embree3/rtcore.h>

#include "../detail/embree_errors.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <queue>
#include <string>

namespace furrow {

namespace {

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection 5.1.5). Returns the
// barycentric weights of b and c and which feature holds the point: 0..2 vertex a/b/c, 3 edge ab,
// 4 edge bc, 5 edge ca, 6 the interior.
Eigen::Vector3f closest_on_triangle(const Eigen::Vector3f& p, const Eigen::Vector3f& a, const Eigen::Vector3f& b,
                                    const Eigen::Vector3f& c, float& v, float& w, int& feature) {
  const Eigen::Vector3f ab = b - a, ac = c - a, ap = p - a;
  const float d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) { v = 0; w = 0; feature = 0; return a; }
  const Eigen::Vector3f bp = p - b;
  const float d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) { v = 1; w = 0; feature = 1; return b; }
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    v = d1 / (d1 - d3); w = 0; feature = 3;
    return a + v * ab;
  }
  const Eigen::Vector3f cp = p - c;
  const float d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) { v = 0; w = 1; feature = 2; return c; }
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    w = d2 / (d2 - d6); v = 0; feature = 5;
    return a + w * ac;
  }
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    w = (d4 - d3) / ((d4 - d3) + (d5 - d6)); v = 1 - w; feature = 4;
    return b + w * (c - b);
  }
  const float denom = va + vb + vc;
  if (!(std::abs(denom) > 0)) {  // degenerate triangle: fall back to vertex a
    v = 0; w = 0; feature = 0;
    return a;
  }
  v = vb / denom;
  w = vc / denom;
  feature = 6;
  return a + ab * v + ac * w;
}

}  // namespace

struct SurfaceQuery::Impl {
  detail::EmbreeErrors errors;  // before the device: outlives it
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<Eigen::Vector3f> vertices;  // float3 copies (Embree wants 16-byte padding at the end)
  std::vector<std::array<Index, 3>> triangles, corners;
  std::vector<Index> faces;
  std::vector<std::array<bool, 3>> boundary_edge;  // sides 01, 12, 20 are mesh boundary sides
  std::vector<bool> boundary_vertex;
  std::vector<std::pair<Index, Index>> boundary_sides;  // sides of one triangle only
  MatrixX3fR normals;

  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

struct QueryState {
  const SurfaceQuery::Impl* impl;
  Eigen::Vector3f p;
  SurfacePoint best;
  int feature = 6;
};

static bool point_query_callback(RTCPointQueryFunctionArguments* args) {
  auto* s = static_cast<QueryState*>(args->userPtr);
  const auto& t = s->impl->triangles[args->primID];
  float v = 0, w = 0;
  int feature = 6;
  const Eigen::Vector3f q = closest_on_triangle(s->p, s->impl->vertices[t[0]], s->impl->vertices[t[1]],
                                                s->impl->vertices[t[2]], v, w, feature);
  const float d = (q - s->p).norm();
  if (d < args->query->radius || (!s->best.found && d <= args->query->radius)) {
    args->query->radius = d;
    s->best.found = true;
    s->best.point = q;
    s->best.triangle = static_cast<Index>(args->primID);
    s->best.b1 = v;
    s->best.b2 = w;
    s->best.distance = d;
    s->feature = feature;
    return true;
  }
  return false;
}

SurfaceQuery::SurfaceQuery(const Mesh& mesh) : impl_(std::make_unique<Impl>()) {
  validate(mesh, "surface query mesh");
  Impl& m = *impl_;
  m.vertices.resize(static_cast<std::size_t>(mesh.vertex_count()) + 1, Eigen::Vector3f::Zero());
  for (Index v = 0; v < mesh.vertex_count(); ++v) m.vertices[v] = mesh.positions.row(v).transpose();
  // Polygon sides used by exactly one face are boundary sides.
  std::map<std::pair<Index, Index>, int> side_uses;
  for (Index f = 0; f < mesh.face_count(); ++f) {
    const Index o = mesh.face_offsets[f], k = mesh.face_size(f);
    for (Index j = 0; j < k; ++j) {
      Index a = mesh.face_vertices[o + j], b = mesh.face_vertices[o + (j + 1) % k];
      if (a > b) std::swap(a, b);
      ++side_uses[{a, b}];
    }
  }
  auto is_boundary = [&](Index a, Index b) {
    if (a > b) std::swap(a, b);
    const auto it = side_uses.find({a, b});
    return it != side_uses.end() && it->second == 1;
  };
  m.boundary_vertex.assign(mesh.vertex_count(), false);
  for (const auto& [side, uses] : side_uses) {
    if (uses == 1) {
      m.boundary_vertex[side.first] = m.boundary_vertex[side.second] = true;
      m.boundary_sides.push_back(side);
    }
  }
  for (Index f = 0; f < mesh.face_count(); ++f) {
    // a fan triangle's first and third sides are the polygon's own only on its first and last triangle
    const Index first = mesh.face_offsets[f] + 1, last = mesh.face_offsets[f + 1] - 1;
    for_each_fan_triangle(mesh, f, [&](const std::array<Index, 3>& corners) {
      const auto [a, b, c] = corner_vertices(mesh, corners);
      m.triangles.push_back({a, b, c});
      m.corners.push_back(corners);
      m.faces.push_back(f);
      m.boundary_edge.push_back(
          {corners[1] == first && is_boundary(a, b), is_boundary(b, c), corners[2] == last && is_boundary(c, a)});
    });
  }
  m.normals = area_weighted_normals(mesh, mesh.positions);

  m.device = rtcNewDevice("threads=1");  // queries run on the caller's threads; build is small
  if (!m.device)
    throw IoError("surface query: Embree could not create a device (" +
                  std::string(detail::EmbreeErrors::name(rtcGetDeviceError(nullptr))) + ")");
  m.errors.attach(m.device);
  m.scene = rtcNewScene(m.device);
  rtcSetSceneBuildQuality(m.scene, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geom = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, m.vertices.data(), 0,
                             sizeof(Eigen::Vector3f), m.vertices.size() - 1);
  static_assert(sizeof(std::array<Index, 3>) == 3 * sizeof(unsigned));
  rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, m.triangles.data(), 0,
                             sizeof(std::array<Index, 3>), m.triangles.size());
  rtcCommitGeometry(geom);
  rtcAttachGeometry(m.scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(m.scene);
  m.errors.check(m.device, "surface query of " + std::to_string(mesh.face_count()) + " faces");
}

SurfaceQuery::~SurfaceQuery() = default;
SurfaceQuery::SurfaceQuery(SurfaceQuery&&) noexcept = default;
SurfaceQuery& SurfaceQuery::operator=(SurfaceQuery&&) noexcept = default;

SurfacePoint SurfaceQuery::closest_point(const Eigen::Vector3f& p, float max_distance) const {
  QueryState s{impl_.get(), p, {}, 6};
  RTCPointQuery q;
  q.x = p.x();
  q.y = p.y();
  q.z = p.z();
  q.time = 0.0f;
  q.radius = std::isfinite(max_distance) ? max_distance : std::numeric_limits<float>::infinity();
  RTCPointQueryContext ctx;
  rtcInitPointQueryContext(&ctx);
  rtcPointQuery(impl_->scene, &q, &ctx, point_query_callback, &s);
  if (s.best.found) {
    const auto& be = impl_->boundary_edge[s.best.triangle];
    const auto& t = impl_->triangles[s.best.triangle];
    switch (s.feature) {
      case 0: case 1: case 2: s.best.on_boundary = impl_->boundary_vertex[t[s.feature]]; break;
      case 3: s.best.on_boundary = be[0]; break;
      case 4: s.best.on_boundary = be[1]; break;
      case 5: s.best.on_boundary = be[2]; break;
      default: s.best.on_boundary = false;
    }
  }
  return s.best;
}

SurfacePoint SurfaceQuery::intersect(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, float t_near,
                                     float t_far) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  rh.ray.org_x = origin.x();
  rh.ray.org_y = origin.y();
  rh.ray.org_z = origin.z();
  rh.ray.dir_x = direction.x();
  rh.ray.dir_y = direction.y();
  rh.ray.dir_z = direction.z();
  rh.ray.tnear = t_near;
  rh.ray.tfar = t_far;
  rh.ray.time = 0.0f;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &ctx, &rh);
  SurfacePoint s;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return s;
  s.found = true;
  s.triangle = static_cast<Index>(rh.hit.primID);
  s.b1 = rh.hit.u;  // Embree's u, v weigh vertices 1 and 2
  s.b2 = rh.hit.v;
  s.point = origin + rh.ray.tfar * direction;
  s.distance = rh.ray.tfar * direction.norm();
  return s;
}

Index SurfaceQuery::triangle_count() const { return static_cast<Index>(impl_->triangles.size()); }
const std::array<Index, 3>& SurfaceQuery::triangle_vertices(Index t) const { return impl_->triangles[t]; }
const std::array<Index, 3>& SurfaceQuery::triangle_corners(Index t) const { return impl_->corners[t]; }
Index SurfaceQuery::triangle_face(Index t) const { return impl_->faces[t]; }
const MatrixX3fR& SurfaceQuery::vertex_normals() const { return impl_->normals; }

std::vector<float> SurfaceQuery::boundary_distances(float min_loop_length) const {
  const Impl& m = *impl_;
  const std::size_t nv = m.boundary_vertex.size();
  // The boundary's loops (connected by boundary sides) and their lengths: a loop shorter than
  // min_loop_length is a hole, not a source.
  std::vector<Index> parent(nv);
  for (std::size_t v = 0; v < nv; ++v) parent[v] = static_cast<Index>(v);
  const auto find = [&](Index v) {
    while (parent[static_cast<std::size_t>(v)] != v) v = parent[static_cast<std::size_t>(v)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(v)])];
    return v;
  };
  for (const auto& [a, b] : m.boundary_sides) parent[static_cast<std::size_t>(find(a))] = find(b);
  std::vector<float> loop_length(nv, 0.0f);
  for (const auto& [a, b] : m.boundary_sides) loop_length[static_cast<std::size_t>(find(a))] += (m.vertices[a] - m.vertices[b]).norm();
  std::vector<std::vector<std::pair<Index, float>>> adjacent(nv);
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      const Index a = t[k], b = t[(k + 1) % 3];
      const float len = (m.vertices[a] - m.vertices[b]).norm();
      adjacent[a].emplace_back(b, len);
      adjacent[b].emplace_back(a, len);
    }
  std::vector<float> d(nv, std::numeric_limits<float>::infinity());
  using Item = std::pair<float, Index>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  for (std::size_t v = 0; v < nv; ++v)
    if (m.boundary_vertex[v] && loop_length[static_cast<std::size_t>(find(static_cast<Index>(v)))] >= min_loop_length) {
      d[v] = 0;
      queue.push({0.0f, static_cast<Index>(v)});
    }
  while (!queue.empty()) {
    const auto [dv, v] = queue.top();
    queue.pop();
    if (dv > d[v]) continue;
    for (const auto& [w, len] : adjacent[v])
      if (dv + len < d[w]) {
        d[w] = dv + len;
        queue.push({d[w], w});
      }
  }
  return d;
}

Eigen::Vector3f SurfaceQuery::normal_at(const SurfacePoint& s) const {
  const auto& t = impl_->triangles[s.triangle];
  const Eigen::Vector3f n = (1 - s.b1 - s.b2) * impl_->normals.row(t[0]).transpose() +
                            s.b1 * impl_->normals.row(t[1]).transpose() + s.b2 * impl_->normals.row(t[2]).transpose();
  const float len = n.norm();
  if (len > 0) return n / len;
  const Eigen::Vector3f a = impl_->vertices[t[0]], b = impl_->vertices[t[1]], c = impl_->vertices[t[2]];
  const Eigen::Vector3f fn = (b - a).cross(c - a);
  return fn.norm() > 0 ? Eigen::Vector3f(fn.normalized()) : Eigen::Vector3f::Zero();
}

}  // namespace furrow
