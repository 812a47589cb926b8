#include <furrow/core/error.h>
#include <furrow/geometry/eyelid_collision.h>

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

// The farthest hit of the ray c + t d (t > 0, d unit) on the triangles (Moller-Trumbore); -1 if none.
double farthest_hit(PositionsRef p, const std::vector<std::array<Index, 3>>& triangles, const Eigen::Vector3d& c,
                    const Eigen::Vector3d& d) {
  double best = -1;
  for (const auto& t : triangles) {
    const Eigen::Vector3d a = p.row(t[0]).cast<double>().transpose();
    const Eigen::Vector3d e1 = p.row(t[1]).cast<double>().transpose() - a;
    const Eigen::Vector3d e2 = p.row(t[2]).cast<double>().transpose() - a;
    const Eigen::Vector3d h = d.cross(e2);
    const double det = e1.dot(h);
    if (std::abs(det) < 1e-18) continue;
    const double inv = 1.0 / det;
    const Eigen::Vector3d s = c - a;
    const double u = inv * s.dot(h);
    if (u < -kEdge || u > 1 + kEdge) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = inv * d.dot(q);
    if (v < -kEdge || u + v > 1 + kEdge) continue;
    const double dist = inv * e2.dot(q);
    if (dist > 0) best = std::max(best, dist);
  }
  return best;
}

}  // namespace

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
  std::vector<const EyeballParts*> present;
  for (const EyeballParts& e : o.eyes)
    if (has_material(rest, e.ball)) present.push_back(&e);
  if (present.empty()) return;
  const std::vector<Index> skin = material_vertices(rest, o.skin);  // throws naming a missing material
  const PositionsRef p = rest.positions;

  for (const EyeballParts* parts : present) {
    Eye eye;
    eye.ball_vertices = material_vertices(rest, {parts->ball});
    const std::vector<std::uint8_t> faces = material_faces(rest, {parts->ball});
    for (Index f = 0; f < rest.face_count(); ++f) {
      if (!faces[static_cast<std::size_t>(f)]) continue;
      const Index b = rest.face_offsets[f];
      for (Index k = 1; k + 1 < rest.face_size(f); ++k)
        eye.triangles.push_back({rest.face_vertices[b], rest.face_vertices[b + k], rest.face_vertices[b + k + 1]});
    }
    const Eigen::Vector3d c = sphere_centre(p, eye.ball_vertices);
    double radius = 0;
    for (Index v : eye.ball_vertices) radius = std::max(radius, (p.row(v).cast<double>().transpose() - c).norm());
    if (!(radius > 0)) continue;
    Eigen::Vector3d front = Eigen::Vector3d::Zero();
    if (!parts->front.empty() && has_material(rest, parts->front)) {
      front = centroid(p, material_vertices(rest, {parts->front})) - c;
      if (front.norm() > 0) front.normalize();
    }
    const double margin = o.margin * radius;
    for (Index v : skin) {
      const Eigen::Vector3d d = p.row(v).cast<double>().transpose() - c;
      const double r = d.norm();
      if (!(r > 0) || r > o.reach * radius || d.dot(front) < 0) continue;
      const double hit = farthest_hit(p, eye.triangles, c, d / r);
      if (hit < 0) continue;  // not over the ball (an open ball's gap)
      eye.candidates.push_back(v);
      eye.allowed.push_back(static_cast<float>(std::min(margin, r - hit)));
    }
    eye.radius = radius;
    if (!eye.candidates.empty()) eyes_.push_back(std::move(eye));
  }
}

EyeballSurfaces::EyeballSurfaces(const Mesh& mesh, PositionsRef positions, const std::vector<EyeballParts>& eyes) {
  validate_positions(positions, mesh.vertex_count(), "eyeball positions");
  for (const EyeballParts& parts : eyes) {
    if (!has_material(mesh, parts.ball)) continue;
    const std::vector<Index> vertices = material_vertices(mesh, {parts.ball});
    if (vertices.size() < 4) continue;
    Ball b;
    b.centre = sphere_centre(positions, vertices);
    b.radius = 0;
    for (Index v : vertices) b.radius = std::max(b.radius, (positions.row(v).cast<double>().transpose() - b.centre).norm());
    const std::vector<std::uint8_t> faces = material_faces(mesh, {parts.ball});
    for (Index f = 0; f < mesh.face_count(); ++f) {
      if (!faces[static_cast<std::size_t>(f)]) continue;
      const Index o = mesh.face_offsets[f];
      const Eigen::Vector3d a = positions.row(mesh.face_vertices[o]).cast<double>().transpose();
      for (Index k = 1; k + 1 < mesh.face_size(f); ++k) {
        b.a.push_back(a);
        b.e1.push_back(positions.row(mesh.face_vertices[o + k]).cast<double>().transpose() - a);
        b.e2.push_back(positions.row(mesh.face_vertices[o + k + 1]).cast<double>().transpose() - a);
      }
    }
    b.vertices = vertices;
    if (!parts.front.empty() && has_material(mesh, parts.front)) {
      const std::vector<Index> fv = material_vertices(mesh, {parts.front});
      b.vertices.insert(b.vertices.end(), fv.begin(), fv.end());
      const Eigen::Vector3d f = centroid(positions, fv) - b.centre;
      if (f.norm() > 0) b.front = f.normalized();
    }
    if (b.radius > 0) eyes_.push_back(std::move(b));
  }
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
  Index moved = 0;
  for (const Eye& eye : eyes_) {
    const Eigen::Vector3d c = sphere_centre(positions, eye.ball_vertices);
    for (std::size_t i = 0; i < eye.candidates.size(); ++i) {
      const Index v = eye.candidates[i];
      const Eigen::Vector3d d = positions.row(v).cast<double>().transpose() - c;
      const double r = d.norm();
      if (!(r > 0)) continue;
      const Eigen::Vector3d dir = d / r;
      const double hit = farthest_hit(positions, eye.triangles, c, dir);
      if (hit < 0) continue;
      const double least = hit + static_cast<double>(eye.allowed[i]);
      if (r >= least - 1e-5 * eye.radius) continue;  // at rest, float rounding is not a collision
      positions.row(v) = (c + least * dir).transpose().cast<float>();
      ++moved;
    }
  }
  return moved;
}

}  // namespace furrow
