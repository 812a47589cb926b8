#include <furrow/core/error.h>
#include <furrow/geometry/eyelid_collision.h>
#include <furrow/geometry/topology.h>

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <limits>

namespace furrow {
namespace {

// Barycentric slack of the ray-triangle test: a ray along an edge of the ball's mesh (a UV sphere's
// meridian) must hit one of the two triangles, whatever the rounding.
constexpr double kEdge = 1e-7;

bool has_material(const Mesh& mesh, const std::string& name) {
  return std::find(mesh.material_names.begin(), mesh.material_names.end(), name) != mesh.material_names.end();
}

Eigen::Vector3d centroid(PositionsRef p, const std::vector<Index>& vertices) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (Index v : vertices) c += p.row(v).cast<double>().transpose();
  return c / static_cast<double>(vertices.size());
}

// The centre of the least-squares sphere through the vertices (|x|^2 = 2 c.x + k, linear in c and k),
// solved about their mean for conditioning; the mean when they do not determine a sphere.
Eigen::Vector3d sphere_centre(PositionsRef p, const std::vector<Index>& vertices) {
  const Eigen::Vector3d m = centroid(p, vertices);
  Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
  Eigen::Vector4d b = Eigen::Vector4d::Zero();
  for (Index v : vertices) {
    const Eigen::Vector3d x = p.row(v).cast<double>().transpose() - m;
    const Eigen::Vector4d row(2 * x.x(), 2 * x.y(), 2 * x.z(), 1.0);
    A += row * row.transpose();
    b += row * x.squaredNorm();
  }
  const Eigen::Vector4d sol = A.ldlt().solve(b);
  if (!sol.allFinite() || vertices.size() < 4) return m;
  return m + sol.head<3>();
}

double smoothstep(double lo, double hi, double x) {
  if (x <= lo) return 0.0;
  if (x >= hi) return 1.0;
  const double t = (x - lo) / (hi - lo);
  return t * t * (3 - 2 * t);
}

}  // namespace

void validate(const EyelidClosureOptions& o) {
  require(std::isfinite(o.start) && std::isfinite(o.sealed) && o.start >= 0 && o.start < o.sealed && o.sealed <= 1,
          "eyelid closure: need 0 <= start < sealed <= 1; found start " + std::to_string(o.start) + ", sealed " +
              std::to_string(o.sealed));
  require(std::isfinite(o.upper_share) && o.upper_share >= 0 && o.upper_share <= 1,
          "eyelid closure: the upper lid's share must be in [0, 1]; found " + std::to_string(o.upper_share));
  require(std::isfinite(o.overlap) && o.overlap >= 0 && o.overlap <= 0.05,
          "eyelid closure: the overlap must be in [0, 0.05] (outer-canthal distances); found " + std::to_string(o.overlap));
  require(std::isfinite(o.falloff) && o.falloff > 0,
          "eyelid closure: the falloff must be > 0 (outer-canthal distances); found " + std::to_string(o.falloff));
}

EyelidClosure::EyelidClosure(const Mesh& rest, const std::vector<Index>& ibug68, const EyelidClosureOptions& o)
    : options_(o) {
  validate(o);
  validate(rest, "eyelid closure's rest mesh");
  vertex_count_ = rest.vertex_count();
  if (!o.enabled || ibug68.empty()) return;
  require(ibug68.size() == 68, "eyelid closure: " + std::to_string(ibug68.size()) +
                                   " landmark vertices given; expected the 68 iBUG points");
  for (std::size_t k = 0; k < ibug68.size(); ++k)
    require(ibug68[k] >= 0 && ibug68[k] < vertex_count_,
            "eyelid closure: landmark " + std::to_string(k) + " is vertex " + std::to_string(ibug68[k]) + "; the mesh has " +
                std::to_string(vertex_count_) + " vertices");
  const auto L = [&](int k) { return ibug68[static_cast<std::size_t>(k)]; };
  const auto P = [&](Index v) -> Eigen::Vector3d { return rest.positions.row(v).cast<double>().transpose(); };
  const double D = (P(L(36)) - P(L(45))).norm();
  require(D > 0 && std::isfinite(D), "eyelid closure: the outer eye corners (landmarks 36 and 45) coincide");

  std::vector<char> skin(static_cast<std::size_t>(vertex_count_), 0);
  for (Index v : material_vertices(rest, o.skin)) skin[static_cast<std::size_t>(v)] = 1;  // throws naming a missing one
  const EdgeTopology topology = build_edge_topology(rest);

  // iBUG: the subject's right eye 36 (outer) 37 38 39 (inner) above, 41 40 below; the left 42 (inner)
  // 43 44 45 (outer) above, 47 46 below.
  struct Lids {
    int c0, u1, u2, c1, l1, l2;
  };
  const Lids lids[2] = {{36, 37, 38, 39, 41, 40}, {42, 43, 44, 45, 47, 46}};
  for (const Lids& k : lids) {
    Eye eye;
    eye.gap_pairs = {L(k.u1), L(k.l1), L(k.u2), L(k.l2)};
    eye.rest_gap = 0.5 * ((P(L(k.u1)) - P(L(k.l1))).norm() + (P(L(k.u2)) - P(L(k.l2))).norm());
    require(eye.rest_gap > 0, "eyelid closure: the lid landmarks " + std::to_string(k.u1) + " and " +
                                  std::to_string(k.l1) + " coincide on the rest mesh (a closed eye)");
    const Eigen::Vector3d a = P(L(k.c0)), axis = P(L(k.c1)) - a;
    const double len2 = axis.squaredNorm();
    const Eigen::Vector3d opening = 0.5 * (P(L(k.u1)) + P(L(k.u2)) - P(L(k.l1)) - P(L(k.l2)));
    eye.up = (opening - opening.dot(axis) / len2 * axis).normalized();
    require(eye.up.allFinite(), "eyelid closure: the lids of landmarks " + std::to_string(k.c0) + "-" +
                                    std::to_string(k.c1) + " have no opening across the eye");
    eye.overlap = o.overlap * D;
    const auto margin = [&](std::initializer_list<int> chain, const char* which) {
      Margin m;
      std::vector<Index> landmarks;
      std::string names;
      for (int c : chain) {
        landmarks.push_back(L(c));
        if (!names.empty()) names += '-';
        names += std::to_string(c);
      }
      const std::vector<Index> path = edge_path_through(rest.positions, topology, landmarks, skin);
      require(!path.empty(), std::string("eyelid closure: the skin's edges do not join the ") + which +
                                 " lid's landmarks " + names);
      std::vector<std::pair<double, Index>> sorted;
      for (Index v : path) sorted.push_back({std::clamp((P(v) - a).dot(axis) / len2, 0.0, 1.0), v});
      std::sort(sorted.begin(), sorted.end());
      m.vertices.clear();
      for (const auto& [t, v] : sorted) {
        m.place.push_back(t);
        m.vertices.push_back(v);
      }
      return m;
    };
    eye.upper = margin({k.c0, k.u1, k.u2, k.c1}, "upper");
    eye.lower = margin({k.c0, k.l1, k.l2, k.c1}, "lower");
    // The skin that follows: nearest margin (either lid's, corners excluded as they do not move).
    std::vector<Index> sources;
    for (const Margin* m : {&eye.upper, &eye.lower})
      for (Index v : m->vertices)
        if (v != L(k.c0) && v != L(k.c1)) sources.push_back(v);
    std::vector<Index> source;
    const double reach = o.falloff * D;
    const std::vector<double> dist = edge_distances(rest.positions, topology, sources, skin, nullptr, &source, reach);
    for (Index v = 0; v < vertex_count_; ++v) {
      const double d = dist[static_cast<std::size_t>(v)];
      if (!(d < reach) || !skin[static_cast<std::size_t>(v)] || v == L(k.c0) || v == L(k.c1)) continue;
      const Index s = source[static_cast<std::size_t>(v)];
      const auto find = [&](const Margin& m) -> Index {
        const auto it = std::find(m.vertices.begin(), m.vertices.end(), s);
        return it == m.vertices.end() ? -1 : static_cast<Index>(it - m.vertices.begin());
      };
      const Index iu = find(eye.upper);
      const Index i = iu >= 0 ? iu : find(eye.lower);
      eye.followers.push_back(v);
      eye.leader.push_back(i);
      eye.follows_upper.push_back(iu >= 0);
      eye.weight.push_back(static_cast<float>(1.0 - smoothstep(0.0, reach, d)));
    }
    eyes_.push_back(std::move(eye));
  }
}

std::vector<double> EyelidClosure::closure(PositionsRef positions) const {
  require(positions.rows() == vertex_count_, "eyelid closure: " + std::to_string(positions.rows()) +
                                                 " positions for a mesh of " + std::to_string(vertex_count_) + " vertices");
  std::vector<double> c;
  for (const Eye& e : eyes_) {
    const auto gap = [&](Index a, Index b) { return (positions.row(a) - positions.row(b)).cast<double>().norm(); };
    const double g = 0.5 * (gap(e.gap_pairs[0], e.gap_pairs[1]) + gap(e.gap_pairs[2], e.gap_pairs[3]));
    c.push_back(1.0 - g / e.rest_gap);
  }
  return c;
}

Index EyelidClosure::resolve(MatrixX3fR& positions) const {
  const std::vector<double> closures = closure(positions);
  Index moved = 0;
  for (std::size_t k = 0; k < eyes_.size(); ++k) {
    const Eye& e = eyes_[k];
    const double s = smoothstep(options_.start, options_.sealed, closures[k]);
    if (!(s > 0)) continue;
    // The point of margin m at place t along the eye, at the posed positions.
    const auto at = [&](const Margin& m, double t) -> Eigen::Vector3d {
      const auto row = [&](std::size_t i) -> Eigen::Vector3d { return positions.row(m.vertices[i]).cast<double>().transpose(); };
      if (t <= m.place.front()) return row(0);
      for (std::size_t i = 1; i < m.place.size(); ++i)
        if (t <= m.place[i]) {
          const double span = m.place[i] - m.place[i - 1];
          const double u = span > 0 ? (t - m.place[i - 1]) / span : 1.0;
          return (1 - u) * row(i - 1) + u * row(i);
        }
      return row(m.place.size() - 1);
    };
    // Each margin vertex's move, from the positions before any moves: its share of the way to the
    // opposite margin's point across the eye and in depth, and across the opening (along `up`) its
    // share of what it takes for the margins to pass each other by the overlap (nothing where they
    // already have).
    const auto moves = [&](const Margin& m, const Margin& opposite, double share, double sign) {
      std::vector<Eigen::Vector3d> d(m.vertices.size());
      for (std::size_t i = 0; i < m.vertices.size(); ++i) {
        const Eigen::Vector3d to = at(opposite, m.place[i]) - positions.row(m.vertices[i]).cast<double>().transpose();
        const double open = -sign * to.dot(e.up);  // > 0 while the margins are apart
        const Eigen::Vector3d across = to - to.dot(e.up) * e.up;
        d[i] = s * share * (across - sign * std::max(0.0, open + e.overlap) * e.up);
      }
      return d;
    };
    const std::vector<Eigen::Vector3d> du = moves(e.upper, e.lower, options_.upper_share, 1.0);
    const std::vector<Eigen::Vector3d> dl = moves(e.lower, e.upper, 1.0 - options_.upper_share, -1.0);
    for (std::size_t i = 0; i < e.followers.size(); ++i) {
      const Eigen::Vector3d& d = e.follows_upper[i] ? du[static_cast<std::size_t>(e.leader[i])]
                                                    : dl[static_cast<std::size_t>(e.leader[i])];
      const Eigen::Vector3d step = static_cast<double>(e.weight[i]) * d;
      if (step.squaredNorm() == 0) continue;
      positions.row(e.followers[i]) += step.transpose().cast<float>();
      ++moved;
    }
  }
  return moved;
}

void validate(const EyelidCollisionOptions& o) {
  require(std::isfinite(o.margin) && o.margin >= 0,
          "eyelid collision: the margin must be >= 0 (a share of the eyeball's radius); found " + std::to_string(o.margin));
  require(std::isfinite(o.reach) && o.reach > 1,
          "eyelid collision: the reach must be > 1 (eyeball radii); found " + std::to_string(o.reach));
  for (const EyeballParts& e : o.eyes) require(!e.ball.empty(), "eyelid collision: an eye without a ball material");
}

EyelidCollision::EyelidCollision(const Mesh& rest, const EyelidCollisionOptions& o) {
  validate(o);
  validate(rest, "eyelid collision's rest mesh");
  vertex_count_ = rest.vertex_count();
  if (!o.enabled) return;
  surfaces_ = EyeballSurfaces(rest, rest.positions, o.eyes);
  if (surfaces_.eye_count() == 0) return;
  const std::vector<Index> skin = material_vertices(rest, o.skin);  // throws naming a missing material
  for (Index e = 0; e < surfaces_.eye_count(); ++e) {
    Eye eye;
    eye.eye = e;
    const Eigen::Vector3d c = surfaces_.centre(e), front = surfaces_.front(e);
    const double radius = surfaces_.radius(e);
    for (Index v : skin) {
      const Eigen::Vector3f p = rest.positions.row(v).transpose();
      const Eigen::Vector3d d = p.cast<double>() - c;
      if (d.norm() > o.reach * radius || d.dot(front) < 0) continue;
      const double clearance = surfaces_.clearance(e, p);
      if (!std::isfinite(clearance)) continue;  // not over the ball (an open ball's gap)
      eye.candidates.push_back(v);
      eye.allowed.push_back(static_cast<float>(std::min(o.margin * radius, clearance)));
    }
    if (!eye.candidates.empty()) eyes_.push_back(std::move(eye));
  }
}

EyeballSurfaces::EyeballSurfaces(const Mesh& mesh, PositionsRef positions, const std::vector<EyeballParts>& eyes) {
  validate_positions(positions, mesh.vertex_count(), "eyeball positions");
  vertex_count_ = mesh.vertex_count();
  for (const EyeballParts& parts : eyes) {
    if (!has_material(mesh, parts.ball)) continue;
    Ball b;
    b.ball_vertices = material_vertices(mesh, {parts.ball});
    if (b.ball_vertices.size() < 4) continue;
    if (!parts.front.empty() && has_material(mesh, parts.front)) b.front_vertices = material_vertices(mesh, {parts.front});
    b.vertices = b.ball_vertices;
    b.vertices.insert(b.vertices.end(), b.front_vertices.begin(), b.front_vertices.end());
    const std::vector<std::uint8_t> faces = material_faces(mesh, {parts.ball});
    for (Index f = 0; f < mesh.face_count(); ++f) {
      if (!faces[static_cast<std::size_t>(f)]) continue;
      for_each_fan_triangle(mesh, f, [&](const std::array<Index, 3>& c) { b.triangles.push_back(corner_vertices(mesh, c)); });
    }
    place(b, positions);
    if (b.radius > 0) eyes_.push_back(std::move(b));
  }
}

void EyeballSurfaces::place(Ball& b, PositionsRef positions) const {
  b.centre = sphere_centre(positions, b.ball_vertices);
  b.radius = 0;
  for (Index v : b.ball_vertices) b.radius = std::max(b.radius, (positions.row(v).cast<double>().transpose() - b.centre).norm());
  b.front = Eigen::Vector3d::Zero();
  if (!b.front_vertices.empty()) {
    const Eigen::Vector3d f = centroid(positions, b.front_vertices) - b.centre;
    if (f.norm() > 0) b.front = f.normalized();
  }
  b.a.clear();
  b.e1.clear();
  b.e2.clear();
  for (const auto& t : b.triangles) {
    const Eigen::Vector3d a = positions.row(t[0]).cast<double>().transpose();
    b.a.push_back(a);
    b.e1.push_back(positions.row(t[1]).cast<double>().transpose() - a);
    b.e2.push_back(positions.row(t[2]).cast<double>().transpose() - a);
  }
}

EyeballSurfaces EyeballSurfaces::at(PositionsRef positions) const {
  validate_positions(positions, vertex_count_, "eyeball positions");
  EyeballSurfaces out = *this;
  for (Ball& b : out.eyes_) place(b, positions);
  return out;
}

double EyeballSurfaces::largest_radius() const {
  double r = 0;
  for (const Ball& b : eyes_) r = std::max(r, b.radius);
  return r;
}

double EyeballSurfaces::clearance(const Eigen::Vector3f& point) const {
  double best = std::numeric_limits<double>::infinity();
  for (Index e = 0; e < eye_count(); ++e) best = std::min(best, clearance(e, point));
  return best;
}

double EyeballSurfaces::clearance(Index eye, const Eigen::Vector3f& point) const {
  double best = std::numeric_limits<double>::infinity();
  const Eigen::Vector3d p = point.cast<double>();
  {
    const Ball& b = eyes_[static_cast<std::size_t>(eye)];
    const Eigen::Vector3d d = p - b.centre;
    const double r = d.norm();
    if (r > 2 * b.radius) return best;
    if (!(r > 0)) return -b.radius;
    const Eigen::Vector3d dir = d / r;
    double hit = -1;
    for (std::size_t t = 0; t < b.a.size(); ++t) {
      const Eigen::Vector3d h = dir.cross(b.e2[t]);
      const double det = b.e1[t].dot(h);
      if (std::abs(det) < 1e-18) continue;
      const double inv = 1.0 / det;
      const Eigen::Vector3d s = b.centre - b.a[t];
      const double u = inv * s.dot(h);
      if (u < -kEdge || u > 1 + kEdge) continue;
      const Eigen::Vector3d q = s.cross(b.e1[t]);
      const double v = inv * dir.dot(q);
      if (v < -kEdge || u + v > 1 + kEdge) continue;
      hit = std::max(hit, inv * b.e2[t].dot(q));
    }
    if (hit > 0) best = r - hit;
  }
  return best;
}

Index EyelidCollision::candidate_count() const {
  Index n = 0;
  for (const Eye& e : eyes_) n += static_cast<Index>(e.candidates.size());
  return n;
}

Index EyelidCollision::resolve(MatrixX3fR& positions) const {
  require(positions.rows() == vertex_count_, "eyelid collision: " + std::to_string(positions.rows()) +
                                                 " positions for a mesh of " + std::to_string(vertex_count_) + " vertices");
  if (eyes_.empty()) return 0;
  const EyeballSurfaces posed = surfaces_.at(positions);
  Index moved = 0;
  for (const Eye& eye : eyes_) {
    const Eigen::Vector3d c = posed.centre(eye.eye);
    const double tolerance = 1e-5 * posed.radius(eye.eye);  // at rest, float rounding is not a collision
    for (std::size_t i = 0; i < eye.candidates.size(); ++i) {
      const Index v = eye.candidates[i];
      const Eigen::Vector3f p = positions.row(v).transpose();
      const double clearance = posed.clearance(eye.eye, p);
      if (!std::isfinite(clearance) || clearance >= eye.allowed[i] - tolerance) continue;
      const Eigen::Vector3d d = p.cast<double>() - c;
      const double r = d.norm();
      if (!(r > 0)) continue;
      positions.row(v) = (c + (r - clearance + eye.allowed[i]) * (d / r)).transpose().cast<float>();
      ++moved;
    }
  }
  return moved;
}

}  // namespace furrow
