#include <furrow/core/error.h>
#include <furrow/geometry/normals.h>
#include <furrow/fit/fit_scan.h>
#include <furrow/fit/surface_query.h>
#include <furrow/geometry/eyelid_collision.h>
#include <furrow/geometry/weld.h>

#include <Eigen/Cholesky>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <set>

namespace furrow {

namespace {

// The faces of the fitted (or rigid) materials. \throws InvalidInput naming a material the model lacks.
std::vector<bool> faces_of_materials(const Mesh& mesh, const std::vector<std::string>& materials) {
  const std::vector<std::uint8_t> faces = material_faces(mesh, materials);
  return std::vector<bool>(faces.begin(), faces.end());
}

MatrixX3dR rows_of(PositionsRef p, const std::vector<Index>& idx) {
  MatrixX3dR out(static_cast<Eigen::Index>(idx.size()), 3);
  for (std::size_t k = 0; k < idx.size(); ++k) out.row(static_cast<Eigen::Index>(k)) = p.row(idx[k]).cast<double>();
  return out;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(std::ceil(q * double(v.size())) - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

DistanceStats distance_stats(const std::vector<double>& d) {
  DistanceStats s;
  s.count = static_cast<Index>(d.size());
  if (d.empty()) return s;
  double sum = 0;
  for (double x : d) {
    sum += x;
    s.max = std::max(s.max, x);
  }
  s.mean = sum / double(d.size());
  s.p95 = percentile(d, 0.95);
  return s;
}

namespace {

Mesh submesh_of(const Mesh& mesh, const std::vector<bool>& use, std::vector<Index>& vertices) {
  std::vector<std::uint8_t> faces(use.begin(), use.end());
  require(std::find(faces.begin(), faces.end(), 1) != faces.end(), "no face of the model's mesh has the materials asked for");
  return submesh(mesh, faces, vertices);
}

}  // namespace

Mesh submesh(const Mesh& mesh, const std::vector<std::uint8_t>& faces, std::vector<Index>& vertices) {
  require(faces.size() == static_cast<std::size_t>(mesh.face_count()),
          "submesh: " + std::to_string(faces.size()) + " face flags for a mesh of " + std::to_string(mesh.face_count()) + " faces");
  std::vector<Index> map(static_cast<std::size_t>(mesh.vertex_count()), -1);
  vertices.clear();
  Mesh out;
  out.face_offsets = {0};
  out.uvs = mesh.uvs;
  out.material_names = mesh.material_names;
  for (Index f = 0; f < mesh.face_count(); ++f) {
    if (!faces[static_cast<std::size_t>(f)]) continue;
    for (Index c = mesh.face_offsets[f]; c < mesh.face_offsets[f + 1]; ++c) {
      const Index v = mesh.face_vertices[c];
      if (map[static_cast<std::size_t>(v)] < 0) {
        map[static_cast<std::size_t>(v)] = static_cast<Index>(vertices.size());
        vertices.push_back(v);
      }
      out.face_vertices.push_back(map[static_cast<std::size_t>(v)]);
      if (mesh.has_uvs()) out.face_uvs.push_back(mesh.face_uvs[c]);
    }
    out.face_offsets.push_back(static_cast<Index>(out.face_vertices.size()));
    if (!mesh.face_materials.empty()) out.face_materials.push_back(mesh.face_materials[f]);
  }
  out.positions.resize(static_cast<Eigen::Index>(vertices.size()), 3);
  for (std::size_t k = 0; k < vertices.size(); ++k) out.positions.row(static_cast<Eigen::Index>(k)) = mesh.positions.row(vertices[k]);
  return out;
}

// The rigid parts (connected components of the faces of `materials`, their unfitted vertices) each move
// by one translation: the mean ICP displacement of the fitted landmark vertices within 10 % of the
// part's size (in the identity fit `current`: an eyeball's lid contour, the teeth's inner lips), else of
// every fitted vertex that near, else the mean of the part's own per-vertex transport.
void move_rigid_parts(const Mesh& mesh, const std::vector<std::string>& materials, const std::vector<char>& fitted,
                      const MatrixX3fR& current, const Mesh& start, const MatrixX3fR& icp, const std::vector<Index>& fit_vertices,
                      const std::vector<Index>& landmark_vertices, MatrixX3fR& positions) {
  std::vector<char> is_landmark(static_cast<std::size_t>(mesh.vertex_count()), 0);
  for (Index v : landmark_vertices) is_landmark[static_cast<std::size_t>(v)] = 1;
  std::vector<std::string> present;
  for (const std::string& m : materials)
    if (std::find(mesh.material_names.begin(), mesh.material_names.end(), m) != mesh.material_names.end()) present.push_back(m);
  if (present.empty() || mesh.face_materials.empty()) return;
  const std::vector<bool> use = faces_of_materials(mesh, present);
  // union-find over the vertices of those faces
  std::vector<Index> parent(static_cast<std::size_t>(mesh.vertex_count()));
  for (Index v = 0; v < mesh.vertex_count(); ++v) parent[static_cast<std::size_t>(v)] = v;
  const auto find = [&](Index v) {
    while (parent[static_cast<std::size_t>(v)] != v) v = parent[static_cast<std::size_t>(v)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(v)])];
    return v;
  };
  std::vector<char> in(static_cast<std::size_t>(mesh.vertex_count()), 0);
  for (Index f = 0; f < mesh.face_count(); ++f) {
    if (!use[static_cast<std::size_t>(f)]) continue;
    const Index a = mesh.face_vertices[mesh.face_offsets[f]];
    for (Index c = mesh.face_offsets[f]; c < mesh.face_offsets[f + 1]; ++c) {
      in[static_cast<std::size_t>(mesh.face_vertices[c])] = 1;
      parent[static_cast<std::size_t>(find(mesh.face_vertices[c]))] = find(a);
    }
  }
  std::map<Index, std::vector<Index>> parts;
  for (Index v = 0; v < mesh.vertex_count(); ++v)
    if (in[static_cast<std::size_t>(v)] && !fitted[static_cast<std::size_t>(v)]) parts[find(v)].push_back(v);
  for (const auto& [root, verts] : parts) {
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = -lo;
    for (Index v : verts) {
      lo = lo.cwiseMin(current.row(v).transpose());
      hi = hi.cwiseMax(current.row(v).transpose());
    }
    const float reach = 0.1f * (hi - lo).norm();
    Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sum_landmarks = Eigen::Vector3d::Zero();
    Index n = 0, n_landmarks = 0;
    for (std::size_t k = 0; k < fit_vertices.size(); ++k) {
      const Eigen::Vector3f p = current.row(fit_vertices[k]).transpose();
      if ((p.array() < lo.array() - reach).any() || (p.array() > hi.array() + reach).any()) continue;
      float best = 1e30f;
      for (Index v : verts) best = std::min(best, (current.row(v).transpose() - p).squaredNorm());
      if (best > reach * reach) continue;
      const Eigen::Vector3d d =
          (icp.row(static_cast<Eigen::Index>(k)) - start.positions.row(static_cast<Eigen::Index>(k))).cast<double>().transpose();
      sum += d;
      ++n;
      if (is_landmark[static_cast<std::size_t>(fit_vertices[k])]) {
        sum_landmarks += d;
        ++n_landmarks;
      }
    }
    if (n_landmarks > 0) {
      sum = sum_landmarks;
      n = n_landmarks;
    } else if (n == 0) {
      for (Index v : verts) sum += (positions.row(v) - current.row(v)).cast<double>().transpose();
      n = static_cast<Index>(verts.size());
    }
    const Eigen::RowVector3f d = (sum / static_cast<double>(n)).cast<float>().transpose();
    for (Index v : verts) positions.row(v) = current.row(v) + d;
  }
}

// FitOptions::seat_eyeballs. Returns, per eye of the model, how far its ball moved back.
std::vector<double> seat_eyeballs(const Mesh& mesh, const MatrixX3fR& model_positions,
                                  const std::vector<Index>& landmark_vertices, MatrixX3fR& positions) {
  if (landmark_vertices.size() != 68) return {};
  const EyeballSurfaces model(mesh, model_positions);
  std::vector<double> setback(static_cast<std::size_t>(model.eye_count()), 0.0);
  std::vector<std::vector<Index>> contour(static_cast<std::size_t>(model.eye_count()));
  for (std::size_t l = 36; l < 48; ++l) {
    const Index v = landmark_vertices[l];
    const Index best = model.nearest_eye(model_positions.row(v).cast<double>().transpose());
    if (best >= 0) contour[static_cast<std::size_t>(best)].push_back(v);
  }
  const auto mean_clearance = [&](const EyeballSurfaces& eyes, Index e, const MatrixX3fR& p) {
    double sum = 0;
    int n = 0;
    for (Index v : contour[static_cast<std::size_t>(e)]) {
      const double c = eyes.clearance(e, p.row(v).transpose());
      if (std::isfinite(c)) {
        sum += c;
        ++n;
      }
    }
    return n > 0 ? sum / n : std::numeric_limits<double>::quiet_NaN();
  };
  for (Index e = 0; e < model.eye_count(); ++e) {
    const double target = mean_clearance(model, e, model_positions);
    if (!std::isfinite(target)) continue;
    for (int it = 0; it < 4; ++it) {
      const EyeballSurfaces fitted(mesh, positions);
      const double gap = target - mean_clearance(fitted, e, positions);
      const Eigen::Vector3d axis = fitted.front(e);
      if (!(gap > 1e-3 * fitted.largest_radius()) || axis.norm() == 0) break;
      // moving the ball back by s raises a contour point's clearance by about s cos(its angle to the axis)
      double cos_sum = 0;
      for (Index v : contour[static_cast<std::size_t>(e)])
        cos_sum += std::max(0.3, (positions.row(v).cast<double>().transpose() - fitted.centre(e)).normalized().dot(axis));
      const double s = gap / (cos_sum / static_cast<double>(contour[static_cast<std::size_t>(e)].size()));
      const Eigen::RowVector3f shift = (-s * axis).transpose().cast<float>();
      for (Index v : fitted.vertices(e)) positions.row(v) += shift;
      setback[static_cast<std::size_t>(e)] += s;
    }
  }
  return setback;
}

Mesh submesh_by_materials(const Mesh& mesh, const std::vector<std::string>& materials, std::vector<Index>& vertices) {
  return submesh_of(mesh, faces_of_materials(mesh, materials), vertices);
}

Mesh submesh_by_faces(const Mesh& mesh, Index first, Index last, std::vector<Index>& vertices) {
  if (first == 0 && last == 0) last = mesh.face_count();
  require(first >= 0 && first < last && last <= mesh.face_count(),
          "face range " + std::to_string(first) + ":" + std::to_string(last) + " is outside the mesh's " +
              std::to_string(mesh.face_count()) + " faces");
  std::vector<bool> use(mesh.face_count(), false);
  for (Index f = first; f < last; ++f) use[f] = true;
  return submesh_of(mesh, use, vertices);
}

DistanceStats point_distance(const MatrixX3dR& a, const MatrixX3dR& b) {
  require(a.rows() == b.rows(), "point distance: the point sets differ in size");
  std::vector<double> d(static_cast<std::size_t>(a.rows()));
  for (Eigen::Index i = 0; i < a.rows(); ++i) d[static_cast<std::size_t>(i)] = (a.row(i) - b.row(i)).norm();
  return distance_stats(d);
}

DistanceStats surface_distance(PositionsRef points, const Mesh& surface, Index faces_first, Index faces_last,
                               const MatrixX3fR& normals, double max_normal_angle_deg,
                               const std::function<bool(const Eigen::Vector3f&)>& exclude) {
  require(normals.rows() == 0 || normals.rows() == points.rows(), "surface distance: normals do not match the points");
  std::vector<Index> verts;
  Mesh region = submesh_by_faces(surface, faces_first, faces_last, verts);
  const SurfaceQuery q(region);
  const double cos_max = std::cos(max_normal_angle_deg * M_PI / 180.0);
  std::vector<double> d(static_cast<std::size_t>(points.rows()), -1.0);
  tbb::parallel_for(Eigen::Index(0), points.rows(), [&](Eigen::Index i) {
    if (exclude && exclude(points.row(i).transpose())) return;
    const SurfacePoint s = q.closest_point(points.row(i).transpose());
    if (!s.found || s.on_boundary) return;
    if (normals.rows() > 0) {
      const Eigen::Vector3f n = normals.row(i).transpose();
      if (n.squaredNorm() > 0 && n.dot(q.normal_at(s)) < cos_max) return;
    }
    d[static_cast<std::size_t>(i)] = s.distance;
  });
  d.erase(std::remove(d.begin(), d.end(), -1.0), d.end());
  return distance_stats(d);
}

ScanEyes::ScanEyes(const Mesh& mesh, PositionsRef positions, const MatrixX3dR& scan_landmarks)
    : eyes_(mesh, positions) {
  tolerance_ = 0.1 * eyes_.largest_radius();
  if (eyes_.eye_count() == 0 || scan_landmarks.rows() != 68) return;
  for (int first : {36, 42}) {
    Eigen::Vector3d mid = Eigen::Vector3d::Zero();
    for (int l = first; l < first + 6; ++l) mid += scan_landmarks.row(l).transpose();
    mid /= 6.0;
    const Index eye = eyes_.nearest_eye(mid);
    const Eigen::Vector3d axis = eyes_.front(eye);
    if (axis.norm() == 0) continue;
    Contour c;
    c.eye = eye;
    c.centre = eyes_.centre(eye);
    c.u = axis.unitOrthogonal();
    c.w = axis.cross(c.u);
    Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
    for (int l = first; l < first + 6; ++l) {
      const Eigen::Vector3d d = scan_landmarks.row(l).transpose() - c.centre;
      c.polygon.emplace_back(d.dot(c.u), d.dot(c.w));
      centroid += c.polygon.back();
    }
    centroid /= 6.0;
    for (Eigen::Vector2d& q : c.polygon) q = centroid + 1.6 * (q - centroid);
    contours_.push_back(std::move(c));
  }
}

bool ScanEyes::is_eye(const Eigen::Vector3f& point) const {
  for (const Contour& c : contours_) {
    if (!(eyes_.clearance(c.eye, point) < tolerance_)) continue;
    const Eigen::Vector3d d = point.cast<double>() - c.centre;
    const Eigen::Vector2d q(d.dot(c.u), d.dot(c.w));
    bool inside = false;  // even-odd rule
    for (std::size_t i = 0, j = c.polygon.size() - 1; i < c.polygon.size(); j = i++) {
      const Eigen::Vector2d& a = c.polygon[i];
      const Eigen::Vector2d& b = c.polygon[j];
      if ((a.y() > q.y()) != (b.y() > q.y()) && q.x() < (b.x() - a.x()) * (q.y() - a.y()) / (b.y() - a.y()) + a.x())
        inside = !inside;
    }
    if (inside) return true;
  }
  return false;
}

void validate_scan_landmarks(const FaceModel& model, const std::vector<Index>& landmark_vertices, const Mesh& scan_in,
                             const MatrixX3dR& scan_landmarks) {
  require(model.vertex_count() > 0, "model: the face model is empty");
  require(scan_in.face_count() > 0, "scan: the mesh has no faces (a scan to fit needs a surface)");
  validate(scan_in, "scan");
  const std::size_t nl = landmark_vertices.size();
  require(nl >= 3, "model: needs at least 3 landmark vertices, has " + std::to_string(nl));
  require(scan_landmarks.rows() == static_cast<Eigen::Index>(nl),
          "landmarks: expected " + std::to_string(nl) + " points (one per landmark vertex of the model), found " +
              std::to_string(scan_landmarks.rows()));
  for (std::size_t l = 0; l < nl; ++l) {
    require(landmark_vertices[l] >= 0 && landmark_vertices[l] < model.vertex_count(),
            "model: landmark " + std::to_string(l) + " uses vertex " + std::to_string(landmark_vertices[l]) +
                "; the model has " + std::to_string(model.vertex_count()) + " vertices");
    require(scan_landmarks.row(static_cast<Eigen::Index>(l)).allFinite(), "landmarks: point " + std::to_string(l) + " is not finite");
  }
}

FitResult fit_scan(const FaceModel& model, const std::vector<Index>& landmark_vertices, const Mesh& scan_in,
                   const MatrixX3dR& scan_landmarks, const FitOptions& options) {
  validate_scan_landmarks(model, landmark_vertices, scan_in, scan_landmarks);
  const std::size_t nl = landmark_vertices.size();
  require(options.identity_iterations >= 0 && options.identity_iterations <= 100, "fit: identity iterations must be 0 to 100");
  require(std::isfinite(options.identity_regularization) && options.identity_regularization >= 0,
          "fit: identity regularization must be finite and >= 0");
  require(std::isfinite(options.identity_landmark_weight) && options.identity_landmark_weight >= 0,
          "fit: identity landmark weight must be finite and >= 0");
  require(options.max_distance > 0 && !std::isnan(options.max_distance), "fit: max distance must be > 0");
  require(options.max_normal_angle_deg > 0 && options.max_normal_angle_deg <= 180, "fit: max normal angle must be in (0, 180]");
  require(std::isfinite(options.contour_landmark_weight) && options.contour_landmark_weight >= 0,
          "fit: contour landmark weight must be finite and >= 0");
  std::vector<Index> rigid = options.rigid_landmarks;
  if (rigid.empty()) {
    for (Index l = nl == 68 ? 17 : 0; l < static_cast<Index>(nl); ++l) rigid.push_back(l);
  }
  for (Index l : rigid) {
    require(l >= 0 && l < static_cast<Index>(nl), "fit: rigid landmark " + std::to_string(l) + " is not a landmark index");
  }

  const Mesh& mean = model.mean();
  std::vector<Index> fit_vertices;
  Mesh fit_mesh = submesh_by_materials(mean, options.fit_materials, fit_vertices);
  {
    std::vector<Index> unused;
    (void)submesh_by_faces(mean, options.report_faces_first, options.report_faces_last, unused);  // validates the range
  }
  std::vector<Index> to_fit(mean.vertex_count(), -1);
  for (std::size_t k = 0; k < fit_vertices.size(); ++k) to_fit[fit_vertices[k]] = static_cast<Index>(k);

  FitResult r;
  r.fitted_vertices = static_cast<Index>(fit_vertices.size());
  const WeldResult weld = weld_by_position(scan_in);
  const Mesh& scan_welded = weld.mesh;
  const MatrixX3dR scan_lm_rigid = [&] {
    MatrixX3dR m(static_cast<Eigen::Index>(rigid.size()), 3);
    for (std::size_t k = 0; k < rigid.size(); ++k) m.row(static_cast<Eigen::Index>(k)) = scan_landmarks.row(rigid[k]);
    return m;
  }();
  auto align_to = [&](PositionsRef model_positions) {
    const MatrixX3dR target = rows_of(model_positions, landmark_vertices);
    MatrixX3dR t(static_cast<Eigen::Index>(rigid.size()), 3);
    for (std::size_t k = 0; k < rigid.size(); ++k) t.row(static_cast<Eigen::Index>(k)) = target.row(rigid[k]);
    return align_similarity(scan_lm_rigid, t);
  };
  auto map_scan = [&](const Similarity& s) {
    r.scan_to_model = s;
    r.scan = scan_welded;
    r.scan.positions = s.apply_float(scan_welded.positions);
    r.scan_landmarks = s.apply_double(scan_landmarks);
  };

  const Index K = model.identity_count();
  r.identity = VectorXf::Zero(K);
  const VectorXf no_expression = VectorXf::Zero(model.expression_count());
  MatrixX3fR current = model.evaluate(r.identity, no_expression);
  map_scan(align_to(current));
  r.aligned_mean = current;
  // Scan points that show an eye are not skin: no fit distance is measured from them.
  const auto not_eyes = [&](PositionsRef positions) {
    return [eyes = std::make_shared<const ScanEyes>(mean, positions, r.scan_landmarks)](const Eigen::Vector3f& p) {
      return eyes->is_eye(p);
    };
  };
  r.distance_before = surface_distance(r.scan.positions, [&] { Mesh m = mean; m.positions = current; return m; }(),
                                       options.report_faces_first, options.report_faces_last,
                                       area_weighted_normals(r.scan, r.scan.positions), 60, not_eyes(current));
  r.landmarks_before = point_distance(rows_of(current, landmark_vertices), r.scan_landmarks);

  // Identity coefficients: regularised least squares on closest points and landmarks, alternating
  // with the similarity (which the identity's size changes).
  const double cos_max = std::cos(options.max_normal_angle_deg * M_PI / 180.0);
  const ShapeDeltas& I = model.identity_deltas();
  for (int it = 0; it < options.identity_iterations && K > 0; ++it) {
    const SurfaceQuery scan_query(r.scan);
    Mesh cur_fit = fit_mesh;
    for (std::size_t k = 0; k < fit_vertices.size(); ++k) cur_fit.positions.row(static_cast<Eigen::Index>(k)) = current.row(fit_vertices[k]);
    const MatrixX3fR normals = area_weighted_normals(cur_fit, cur_fit.positions);
    std::vector<Eigen::Vector3f> target(fit_vertices.size()), target_normal(fit_vertices.size());
    std::vector<char> ok(fit_vertices.size(), 0);
    tbb::parallel_for(std::size_t(0), fit_vertices.size(), [&](std::size_t k) {
      const SurfacePoint s = scan_query.closest_point(cur_fit.positions.row(static_cast<Eigen::Index>(k)).transpose(),
                                                      static_cast<float>(options.max_distance));
      if (!s.found || s.on_boundary) return;
      const Eigen::Vector3f n = normals.row(static_cast<Eigen::Index>(k)).transpose();
      if (n.squaredNorm() > 0 && n.dot(scan_query.normal_at(s)) < cos_max) return;
      target[k] = s.point;
      target_normal[k] = scan_query.normal_at(s);
      ok[k] = 1;
    });
    Eigen::MatrixXd AtA = Eigen::MatrixXd::Zero(K, K);
    Eigen::VectorXd Atb = Eigen::VectorXd::Zero(K);
    double rows = 0;
    auto add = [&](Index v, const Eigen::Vector3d& u, double w) {
      const Eigen::MatrixXd Iv = I.block(3 * static_cast<Eigen::Index>(v), 0, 3, K).cast<double>();
      const Eigen::Vector3d m = mean.positions.row(v).cast<double>().transpose();
      AtA += w * Iv.transpose() * Iv;
      Atb += w * Iv.transpose() * (u - m);
      rows += w;
    };
    // Closest points as point-to-plane rows (they converge without sliding), landmarks point-to-point.
    for (std::size_t k = 0; k < fit_vertices.size(); ++k) {
      if (!ok[k]) continue;
      const Index v = fit_vertices[k];
      const Eigen::Vector3d n = target_normal[k].cast<double>();
      const Eigen::RowVectorXd a = n.transpose() * I.block(3 * static_cast<Eigen::Index>(v), 0, 3, K).cast<double>();
      const double b = n.dot(target[k].cast<double>() - mean.positions.row(v).cast<double>().transpose());
      AtA += a.transpose() * a;
      Atb += a.transpose() * b;
      rows += 1;
    }
    for (std::size_t l = 0; l < nl; ++l) {
      add(landmark_vertices[l], r.scan_landmarks.row(static_cast<Eigen::Index>(l)).transpose(), options.identity_landmark_weight);
    }
    AtA += options.identity_regularization * std::max(rows, 1.0) * Eigen::MatrixXd::Identity(K, K) / 100.0;
    const Eigen::VectorXd beta = AtA.ldlt().solve(Atb);
    require(beta.allFinite(), "fit: the identity solve failed (non-finite coefficients)");
    r.identity = beta.cast<float>();
    current = model.evaluate(r.identity, no_expression);
    map_scan(align_to(current));
  }
  r.identity_positions = current;
  Mesh identity_mesh = mean;
  identity_mesh.positions = current;
  r.distance_identity = surface_distance(r.scan.positions, identity_mesh, options.report_faces_first, options.report_faces_last,
                                         area_weighted_normals(r.scan, r.scan.positions), 60, not_eyes(current));
  r.landmarks_identity = point_distance(rows_of(current, landmark_vertices), r.scan_landmarks);

  r.positions = current;
  if (options.nonrigid) {
    // Non-rigid ICP of the skin, landmarks as a soft term.
    Mesh start = fit_mesh;
    for (std::size_t k = 0; k < fit_vertices.size(); ++k) start.positions.row(static_cast<Eigen::Index>(k)) = current.row(fit_vertices[k]);
    IcpLandmarks lm;
    std::vector<double> w;
    std::vector<Eigen::Index> rows_used;
    for (std::size_t l = 0; l < nl; ++l) {
      const Index v = to_fit[landmark_vertices[l]];
      if (v < 0) continue;  // a landmark outside the fitted region does not take part
      lm.vertices.push_back(v);
      rows_used.push_back(static_cast<Eigen::Index>(l));
      w.push_back(nl == 68 && l < 17 ? options.contour_landmark_weight : 1.0);
    }
    lm.targets.resize(static_cast<Eigen::Index>(rows_used.size()), 3);
    for (std::size_t k = 0; k < rows_used.size(); ++k) lm.targets.row(static_cast<Eigen::Index>(k)) = r.scan_landmarks.row(rows_used[k]);
    lm.weights = Eigen::Map<const VectorXd>(w.data(), static_cast<Eigen::Index>(w.size()));
    NonrigidIcpOptions icp = options.icp;
    icp.max_distance = options.max_distance;
    icp.max_normal_angle_deg = options.max_normal_angle_deg;
    const SurfaceQuery scan_query(r.scan);
    // The skin that touches the eyeballs in the model's fit (the lids' inner rims: clearance under
    // 10 % of the ball's radius) keeps to the stiffness term. Their closest scan points are the scan's
    // eye (or its closed lids), and fitted to them a rim spans the eye opening like a membrane, which
    // showed as a ring around James's right eye and a dome over the ball in a blink.
    VectorXf data_weights;
    if (options.seat_eyeballs) {
      const EyeballSurfaces eyes(mean, current);
      if (eyes.eye_count() > 0) {
        data_weights = VectorXf::Ones(static_cast<Eigen::Index>(fit_vertices.size()));
        const double tolerance = 0.1 * eyes.largest_radius();
        for (std::size_t k = 0; k < fit_vertices.size(); ++k) {
          const Eigen::Vector3f p = current.row(fit_vertices[k]).transpose();
          if (eyes.clearance(p) < tolerance) data_weights[static_cast<Eigen::Index>(k)] = 0;
        }
      }
    }
    const NonrigidIcpResult res = nonrigid_icp(start, scan_query, lm, data_weights, icp);
    r.icp_steps = res.steps;
    // Carry the vertices outside the fitted region by the displacement of their closest fitted point.
    const SurfaceQuery region(start);
    std::vector<char> fitted(mean.vertex_count(), 0);
    for (std::size_t k = 0; k < fit_vertices.size(); ++k) {
      r.positions.row(fit_vertices[k]) = res.positions.row(static_cast<Eigen::Index>(k));
      fitted[fit_vertices[k]] = 1;
    }
    tbb::parallel_for(Index(0), mean.vertex_count(), [&](Index v) {
      if (fitted[v]) return;
      const SurfacePoint s = region.closest_point(current.row(v).transpose());
      if (!s.found) return;
      const auto& t = region.triangle_vertices(s.triangle);
      const float b0 = 1 - s.b1 - s.b2;
      const Eigen::RowVector3f d = b0 * (res.positions.row(t[0]) - start.positions.row(t[0])) +
                                   s.b1 * (res.positions.row(t[1]) - start.positions.row(t[1])) +
                                   s.b2 * (res.positions.row(t[2]) - start.positions.row(t[2]));
      r.positions.row(v) = current.row(v) + d;
    });
    move_rigid_parts(mean, options.rigid_materials, fitted, current, start, res.positions, fit_vertices, landmark_vertices,
                     r.positions);
    if (options.seat_eyeballs) r.eyeball_setback = seat_eyeballs(mean, current, landmark_vertices, r.positions);
  }
  Mesh fitted_mesh = mean;
  fitted_mesh.positions = r.positions;
  r.distance_after = surface_distance(r.scan.positions, fitted_mesh, options.report_faces_first, options.report_faces_last,
                                      area_weighted_normals(r.scan, r.scan.positions), 60, not_eyes(r.positions));
  r.landmarks_after = point_distance(rows_of(r.positions, landmark_vertices), r.scan_landmarks);
  return r;
}

}  // namespace furrow
