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
      const Index o = mesh.face_offsets[f];
      for (Index k = 1; k + 1 < mesh.face_size(f); ++k)
        b.triangles.push_back({mesh.face_vertices[o], mesh.face_vertices[o + k], mesh.face_vertices[o + k + 1]});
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
