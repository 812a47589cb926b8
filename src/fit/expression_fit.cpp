#include <furrow/core/error.h>
#include <furrow/fit/expression_fit.h>
#include <furrow/fit/surface_query.h>
#include <furrow/geometry/eyelid_collision.h>
#include <furrow/geometry/normals.h>
#include <furrow/geometry/tension.h>
#include <furrow/geometry/topology.h>
#include <furrow/geometry/weld.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

namespace furrow {

namespace {

MatrixX3dR expression_fit_rows(PositionsRef p, const std::vector<Index>& idx) {
  MatrixX3dR out(static_cast<Eigen::Index>(idx.size()), 3);
  for (std::size_t k = 0; k < idx.size(); ++k) out.row(static_cast<Eigen::Index>(k)) = p.row(idx[k]).cast<double>();
  return out;
}

// The pose taking `source` (scan frame) onto `target` (model frame): a similarity, or, with a given
// scale, a rigid motion of the scaled source.
Similarity expression_fit_pose(const MatrixX3dR& source, const MatrixX3dR& target, const VectorXd& weights, double scale) {
  if (scale <= 0) return align_similarity(source, target, weights);
  RigidAlignmentOptions rigid;
  rigid.allow_scale = false;
  Similarity s = align_similarity(scale * source, target, weights, rigid);
  s.scale = scale;
  return s;
}

// The fitted skin of a template (a submesh by materials), its correspondences on a scan and the
// residual solve along its normals: shared by fit_expression_scan and neutral_scan_offsets.
struct ExpressionFitSkin {
  struct Pair {
    Eigen::Vector3f point, normal;
    bool ok = false;
  };
  const Mesh& mean;
  const ExpressionFitOptions& options;
  std::vector<Index> vertices;  // skin vertex k's template vertex
  Mesh mesh;                    // the skin's faces over its own vertices
  Eigen::Index count = 0;
  std::vector<char> rim;        // the lids' inner rims: no data term (fit_scan's rule)
  double cos_max = 0;

  ExpressionFitSkin(const Mesh& mean_mesh, PositionsRef neutral, const ExpressionFitOptions& o) : mean(mean_mesh), options(o) {
    mesh = submesh_by_materials(mean, options.fit_materials, vertices);
    count = static_cast<Eigen::Index>(vertices.size());
    cos_max = std::cos(options.max_normal_angle_deg * M_PI / 180.0);
    // Clearance to the eyeball under 10 % of its radius in the neutral: their closest scan points are
    // the eye, as in fit_scan.
    rim.assign(static_cast<std::size_t>(count), 0);
    const EyeballSurfaces eyes(mean, neutral);
    if (eyes.eye_count() > 0) {
      const double tolerance = 0.1 * eyes.largest_radius();
      for (Eigen::Index k = 0; k < count; ++k)
        if (eyes.clearance(neutral.row(vertices[static_cast<std::size_t>(k)]).transpose()) < tolerance) rim[static_cast<std::size_t>(k)] = 1;
    }
  }

  MatrixX3fR gather(PositionsRef p) const {
    MatrixX3fR out(count, 3);
    for (Eigen::Index k = 0; k < count; ++k) out.row(k) = p.row(vertices[static_cast<std::size_t>(k)]);
    return out;
  }
  MatrixX3fR normals(PositionsRef p) const { return area_weighted_normals(mesh, gather(p)); }

  // Closest points on `scan` (model frame) of the skin at `seen` (#V x 3, model frame): rejected when
  // too far, when the normals disagree, on the scan's boundary, at the lids' rims or showing an eye.
  Index correspond(const Mesh& scan, const MatrixX3dR& scan_landmarks, PositionsRef seen, std::vector<Pair>& pairs) const {
    const SurfaceQuery query(scan);
    const MatrixX3fR p = gather(seen);
    const MatrixX3fR n = area_weighted_normals(mesh, p);
    const ScanEyes eyes(mean, seen, scan_landmarks);
    pairs.assign(static_cast<std::size_t>(count), Pair{});
    tbb::parallel_for(Eigen::Index(0), count, [&](Eigen::Index k) {
      if (rim[static_cast<std::size_t>(k)]) return;
      const SurfacePoint s = query.closest_point(p.row(k).transpose(), static_cast<float>(options.max_distance));
      if (!s.found || s.on_boundary) return;
      const Eigen::Vector3f sn = query.normal_at(s);
      const Eigen::Vector3f nk = n.row(k).transpose();
      if (nk.squaredNorm() > 0 && nk.dot(sn) < cos_max) return;
      if (eyes.is_eye(s.point)) return;
      pairs[static_cast<std::size_t>(k)] = Pair{s.point, sn, true};
    });
    Index found = 0;
    for (const Pair& q : pairs) found += q.ok ? 1 : 0;
    return found;
  }

  // Offsets h (#skin) along `normals` (#skin x 3, of the skin at `base`) on top of `fixed` (#skin, the
  // neutral's scan offsets): min sum_k (n_c . (p_k + (f_k + h_k) n_k - c_k))^2 + alpha sum_edges
  // (h_a - h_b)^2 + eps |h|^2, re-solved from updated closest points.
  Eigen::VectorXd residual(const Mesh& scan, const MatrixX3dR& scan_landmarks, PositionsRef base, const MatrixX3fR& normals,
                           const Eigen::VectorXd& fixed, double alpha) const {
    const EdgeTopology topo = build_edge_topology(mesh);
    const double eps = 1e-3;
    std::vector<Eigen::Triplet<double>> lap;
    lap.reserve(4 * topo.edges.size() + static_cast<std::size_t>(count));
    for (const auto& e : topo.edges) {
      lap.emplace_back(e[0], e[0], alpha);
      lap.emplace_back(e[1], e[1], alpha);
      lap.emplace_back(e[0], e[1], -alpha);
      lap.emplace_back(e[1], e[0], -alpha);
    }
    const MatrixX3fR p0 = gather(base);
    Eigen::VectorXd h = Eigen::VectorXd::Zero(count);
    std::vector<Pair> pairs;
    for (int it = 0; it < options.residual_iterations; ++it) {
      MatrixX3fR seen = MatrixX3fR(base);
      for (Eigen::Index k = 0; k < count; ++k)
        seen.row(vertices[static_cast<std::size_t>(k)]) += static_cast<float>(fixed[k] + h[k]) * normals.row(k);
      correspond(scan, scan_landmarks, seen, pairs);
      std::vector<Eigen::Triplet<double>> t = lap;
      Eigen::VectorXd b = Eigen::VectorXd::Zero(count);
      for (Eigen::Index k = 0; k < count; ++k) {
        double diag = eps;
        const Pair& q = pairs[static_cast<std::size_t>(k)];
        if (q.ok) {
          const Eigen::Vector3d n = normals.row(k).cast<double>().transpose();
          const Eigen::Vector3d nc = q.normal.cast<double>();
          const double a = nc.dot(n);
          diag += a * a;
          b[k] = a * (nc.dot(q.point.cast<double>() - p0.row(k).cast<double>().transpose()) - a * fixed[k]);
        }
        t.emplace_back(k, k, diag);
      }
      Eigen::SparseMatrix<double> A(count, count);
      A.setFromTriplets(t.begin(), t.end());
      const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(A);
      require(solver.info() == Eigen::Success, "expression fit: the residual solve failed");
      h = solver.solve(b);
      require(h.allFinite(), "expression fit: the residual solve gave non-finite offsets");
      h = h.cwiseMax(-options.max_residual).cwiseMin(options.max_residual);
    }
    return h;
  }
};

}  // namespace

void validate(const ExpressionFitOptions& o) {
  require(o.iterations >= 1 && o.iterations <= 100, "expression fit: iterations must be 1 to 100, got " + std::to_string(o.iterations));
  require(o.landmark_iterations >= 0 && o.landmark_iterations <= o.iterations,
          "expression fit: landmark iterations must be 0 to iterations (" + std::to_string(o.iterations) + "), got " +
              std::to_string(o.landmark_iterations));
  require(std::isfinite(o.scale) && o.scale >= 0, "expression fit: scale must be finite and >= 0 (0 = estimate)");
  require(std::isfinite(o.landmark_weight) && o.landmark_weight >= 0, "expression fit: landmark weight must be finite and >= 0");
  require(std::isfinite(o.regularization) && o.regularization >= 0, "expression fit: regularization must be finite and >= 0");
  require(o.max_distance > 0 && !std::isnan(o.max_distance), "expression fit: max distance must be > 0");
  require(o.max_normal_angle_deg > 0 && o.max_normal_angle_deg <= 180, "expression fit: max normal angle must be in (0, 180]");
  require(o.residual_iterations >= 1 && o.residual_iterations <= 100, "expression fit: residual iterations must be 1 to 100");
  require(std::isfinite(o.residual_smoothness) && o.residual_smoothness > 0, "expression fit: residual smoothness must be finite and > 0");
  require(std::isfinite(o.neutral_smoothness) && o.neutral_smoothness > 0, "expression fit: neutral smoothness must be finite and > 0");
  require(std::isfinite(o.robust_scale) && o.robust_scale >= 0, "expression fit: robust scale must be finite and >= 0");
  require(std::isfinite(o.contour_landmark_weight) && o.contour_landmark_weight >= 0,
          "expression fit: contour landmark weight must be finite and >= 0");
  require(o.neutral_scan_landmarks.allFinite(), "expression fit: a neutral scan landmark is not finite");
  require(o.max_residual > 0 && !std::isnan(o.max_residual), "expression fit: max residual must be > 0");
}

int solve_box_qp(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lower_bounds,
                 const Eigen::VectorXd& upper_bounds, Eigen::VectorXd& w, int max_sweeps, double tolerance) {
  const Eigen::Index n = H.rows();
  require(H.cols() == n && g.size() == n && w.size() == n && lower_bounds.size() == n && upper_bounds.size() == n,
          "box QP: H must be n x n and g, the bounds and w of length n");
  for (Eigen::Index i = 0; i < n; ++i)
    require(!(lower_bounds[i] > upper_bounds[i]) && !std::isnan(lower_bounds[i]) && !std::isnan(upper_bounds[i]),
            "box QP: bound " + std::to_string(i) + " has lower above upper (or NaN)");
  for (Eigen::Index i = 0; i < n; ++i) require(H(i, i) > 0, "box QP: diagonal entry " + std::to_string(i) + " is not positive");
  w = w.cwiseMax(lower_bounds).cwiseMin(upper_bounds);
  const auto lower = [&](Eigen::Index i) { return lower_bounds[i]; };
  const auto upper = [&](Eigen::Index i) { return upper_bounds[i]; };
  int sweeps = 0;
  // Rounds of projected Gauss-Seidel, each followed by an exact solve on the entries it leaves inside
  // the box: accepted when that stays inside and every bound entry's gradient points out of the box
  // (the KKT conditions), so correlated columns (a left and a right shape) need not crawl there.
  for (int round = 0; round < 50 && sweeps < max_sweeps; ++round) {
    for (int s = 0; s < 50 && sweeps < max_sweeps; ++s, ++sweeps) {
      double change = 0;
      for (Eigen::Index i = 0; i < n; ++i) {
        const double r = g[i] - H.row(i).dot(w) + H(i, i) * w[i];
        const double wi = std::clamp(r / H(i, i), lower(i), upper(i));
        change = std::max(change, std::abs(wi - w[i]));
        w[i] = wi;
      }
      if (change <= tolerance) return sweeps + 1;
    }
    std::vector<Eigen::Index> free;
    for (Eigen::Index i = 0; i < n; ++i)
      if (w[i] > lower(i) && w[i] < upper(i)) free.push_back(i);
    if (free.empty()) continue;
    const Eigen::Index m = static_cast<Eigen::Index>(free.size());
    Eigen::MatrixXd Hf(m, m);
    Eigen::VectorXd gf(m);
    for (Eigen::Index a = 0; a < m; ++a) {
      gf[a] = g[free[a]];
      for (Eigen::Index i = 0; i < n; ++i)
        if (!(w[i] > lower(i) && w[i] < upper(i))) gf[a] -= H(free[a], i) * w[i];
      for (Eigen::Index b = 0; b < m; ++b) Hf(a, b) = H(free[a], free[b]);
    }
    const Eigen::VectorXd wf = Hf.ldlt().solve(gf);
    bool inside = wf.allFinite();
    for (Eigen::Index k = 0; k < m && inside; ++k) inside = wf[k] >= lower(free[k]) && wf[k] <= upper(free[k]);
    if (!inside) continue;
    Eigen::VectorXd trial = w;
    for (Eigen::Index a = 0; a < m; ++a) trial[free[a]] = wf[a];
    const Eigen::VectorXd grad = H * trial - g;
    bool kkt = true;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (trial[i] > lower(i) && trial[i] < upper(i)) continue;
      const double scale = std::max(1.0, std::abs(g[i]));
      if ((trial[i] <= lower(i) && grad[i] < -1e-9 * scale) || (trial[i] >= upper(i) && grad[i] > 1e-9 * scale)) kkt = false;
    }
    w = trial;
    if (kkt) return sweeps;
  }
  return sweeps;
}

ExpressionFitResult fit_expression_scan(const FaceModel& model, PositionsRef neutral, const std::vector<Index>& landmark_vertices,
                                        const Mesh& scan_in, const MatrixX3dR& scan_landmarks, const ExpressionFitOptions& options) {
  validate(options);
  require(model.vertex_count() > 0, "model: the face model is empty");
  require(model.expression_count() > 0, "model: it has no expression shapes; an expression fit needs them");
  require(neutral.rows() == model.vertex_count(), "neutral: it has " + std::to_string(neutral.rows()) +
                                                      " vertices; the model has " + std::to_string(model.vertex_count()));
  require(neutral.allFinite(), "neutral: a coordinate is not finite");
  validate_scan_landmarks(model, landmark_vertices, scan_in, scan_landmarks);
  const std::size_t nl = landmark_vertices.size();
  require(options.neutral_scan_landmarks.rows() == 0 || options.neutral_scan_landmarks.rows() == static_cast<Eigen::Index>(nl),
          "expression fit: " + std::to_string(options.neutral_scan_landmarks.rows()) + " neutral scan landmarks for " +
              std::to_string(nl) + " landmark vertices");
  // Per landmark, the neutral fit's misfit (model frame): the landmarks' convention, held out.
  MatrixX3dR convention = MatrixX3dR::Zero(static_cast<Eigen::Index>(nl), 3);
  if (options.neutral_scan_landmarks.rows() > 0)
    for (std::size_t l = 0; l < nl; ++l)
      convention.row(static_cast<Eigen::Index>(l)) =
          options.neutral_scan_landmarks.row(static_cast<Eigen::Index>(l)) - neutral.row(landmark_vertices[l]).cast<double>();
  std::vector<Index> rigid = options.rigid_landmarks;
  if (rigid.empty()) {
    if (nl == 68) {
      for (Index l = 27; l <= 35; ++l) rigid.push_back(l);
      for (Index l : {36, 39, 42, 45}) rigid.push_back(l);
    } else {
      for (Index l = 0; l < static_cast<Index>(nl); ++l) rigid.push_back(l);
    }
  }
  require(rigid.size() >= 3, "expression fit: needs at least 3 rigid landmarks");
  for (Index l : rigid) require(l >= 0 && l < static_cast<Index>(nl), "expression fit: rigid landmark " + std::to_string(l) + " is not a landmark index");

  const Mesh& mean = model.mean();
  const Index nv = model.vertex_count();
  const Index J = model.expression_count();
  require(options.neutral_offsets.size() == 0 || options.neutral_offsets.size() == nv,
          "expression fit: neutral offsets have " + std::to_string(options.neutral_offsets.size()) +
              " entries; the model has " + std::to_string(nv) + " vertices");
  require(options.neutral_offsets.allFinite(), "expression fit: a neutral offset is not finite");
  const ExpressionFitSkin skin(mean, neutral, options);
  const Eigen::Index nf = skin.count;
  const std::vector<Index>& fit_vertices = skin.vertices;
  Eigen::VectorXd fixed = Eigen::VectorXd::Zero(nf);
  if (options.neutral_offsets.size() > 0)
    for (Eigen::Index k = 0; k < nf; ++k) fixed[k] = options.neutral_offsets[fit_vertices[static_cast<std::size_t>(k)]];
  std::vector<Index> report_vertices;
  {
    std::vector<Index> in_range;
    (void)submesh_by_faces(mean, options.report_faces_first, options.report_faces_last, in_range);
    std::vector<char> fitted(static_cast<std::size_t>(nv), 0);
    for (Index v : fit_vertices) fitted[static_cast<std::size_t>(v)] = 1;
    for (Index v : in_range)
      if (fitted[static_cast<std::size_t>(v)]) report_vertices.push_back(v);
  }
  std::vector<char> is_rigid(static_cast<std::size_t>(nv), 0);
  {
    std::vector<std::string> present;
    for (const std::string& m : options.rigid_materials)
      if (std::find(mean.material_names.begin(), mean.material_names.end(), m) != mean.material_names.end()) present.push_back(m);
    if (!present.empty())
      for (Index v : material_vertices(mean, present)) is_rigid[static_cast<std::size_t>(v)] = 1;
  }

  ExpressionFitResult r;
  r.fitted_vertices = static_cast<Index>(nf);
  const WeldResult weld = weld_by_position(scan_in);
  const auto map_scan = [&](const Similarity& s) {
    r.scan_to_model = s;
    r.scan = weld.mesh;
    r.scan.positions = s.apply_float(weld.mesh.positions);
    r.scan_landmarks = s.apply_double(scan_landmarks);
  };

  const ShapeDeltas& X = model.expression_deltas();
  Eigen::VectorXd w = Eigen::VectorXd::Zero(J);
  const auto positions_of = [&](const Eigen::VectorXd& weights) {
    const Eigen::VectorXf d = X * weights.cast<float>();
    MatrixX3fR p = neutral;
    for (Index v = 0; v < nv; ++v) p.row(v) += d.segment<3>(3 * v).transpose();
    return p;
  };
  // What the scan shows of positions p: p with the neutral's scan offsets along p's skin normals.
  const auto seen_of = [&](const MatrixX3fR& p, const MatrixX3fR& normals, const Eigen::VectorXd& h) {
    MatrixX3fR out = p;
    for (Eigen::Index k = 0; k < nf; ++k) out.row(fit_vertices[static_cast<std::size_t>(k)]) += static_cast<float>(fixed[k] + h[k]) * normals.row(k);
    return out;
  };
  const auto block = [&](Index v) { return X.block(3 * static_cast<Eigen::Index>(v), 0, 3, J).cast<double>().eval(); };

  // The starting pose: the rigid landmarks on the neutral.
  {
    const MatrixX3dR target = expression_fit_rows(neutral, landmark_vertices) + convention;
    MatrixX3dR t(static_cast<Eigen::Index>(rigid.size()), 3);
    for (std::size_t k = 0; k < rigid.size(); ++k) t.row(static_cast<Eigen::Index>(k)) = target.row(rigid[k]);
    MatrixX3dR s(static_cast<Eigen::Index>(rigid.size()), 3);
    for (std::size_t k = 0; k < rigid.size(); ++k) s.row(static_cast<Eigen::Index>(k)) = scan_landmarks.row(rigid[k]);
    map_scan(expression_fit_pose(s, t, {}, options.scale));
  }

  std::vector<ExpressionFitSkin::Pair> pairs;
  const Eigen::VectorXd no_residual = Eigen::VectorXd::Zero(nf);
  // Unknowns: the J weights, then a small rotation omega (about the landmarks' centroid o) and a
  // translation tau that move the scan: every row is linear in (w, omega, tau) (a Gauss-Newton step
  // of pose and expression together, so neither drags the other across the skin).
  const Eigen::Index P = J + 6;
  Eigen::VectorXd lower = Eigen::VectorXd::Constant(P, -std::numeric_limits<double>::infinity());
  Eigen::VectorXd upper = Eigen::VectorXd::Constant(P, std::numeric_limits<double>::infinity());
  lower.head(J).setZero();
  upper.head(J).setOnes();
  if (options.expressions.empty()) {
    for (Index j = 0; j < J; ++j)
      if (model.expression_names()[static_cast<std::size_t>(j)].rfind("eyeLook", 0) == 0) upper[j] = 0;
  } else {
    upper.head(J).setZero();
    for (const std::string& name : options.expressions) upper[model.find_expression(name)] = 1;
  }
  for (int it = 0; it < options.iterations; ++it) {
    const bool dense = it >= options.landmark_iterations;
    const MatrixX3fR p = positions_of(w);
    const MatrixX3fR normals = skin.normals(p);
    const MatrixX3fR seen = seen_of(p, normals, no_residual);
    const Index count = dense ? skin.correspond(r.scan, r.scan_landmarks, seen, pairs) : 0;
    const Eigen::Vector3d o = r.scan_landmarks.colwise().mean().transpose();
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(P, P);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(P);
    double rows = 0;
    Eigen::RowVectorXd a(P);
    // One row: n . (neutral_v + X_v w + f_v) - n . (c + omega x (c - o) + tau) = 0, f_v the neutral's
    // scan offset at v (held for the step).
    const auto add_row = [&](Index v, const Eigen::Vector3d& n, const Eigen::Vector3d& c, const Eigen::Vector3d& f, double weight) {
      a.head(J) = n.transpose() * block(v);
      a.segment<3>(J) = -((c - o).cross(n)).transpose();
      a.tail<3>() = -n.transpose();
      H.noalias() += weight * a.transpose() * a;
      g += weight * a.transpose() * n.dot(c - neutral.row(v).cast<double>().transpose() - f);
    };
    for (std::size_t l = 0; l < nl; ++l) {
      const Index v = landmark_vertices[l];
      const double wl = (dense ? options.landmark_weight : 1.0) * (nl == 68 && l < 17 ? options.contour_landmark_weight : 1.0);
      const Eigen::Vector3d c = r.scan_landmarks.row(static_cast<Eigen::Index>(l)).transpose();
      // The scan's landmark moves with the scan (omega, tau); its convention offset is the model's.
      const Eigen::Vector3d f = (seen.row(v) - p.row(v)).cast<double>().transpose() + convention.row(static_cast<Eigen::Index>(l)).transpose();
      for (int axis = 0; axis < 3; ++axis) add_row(v, Eigen::Vector3d::Unit(axis), c, f, wl);
      rows += wl;
    }
    if (dense) {
      // Robust weights (Cauchy) on the point-to-plane distances, scaled by their median absolute
      // value: a pair that the model cannot reach (skin a fold hid in the neutral) does not pull.
      std::vector<double> dist(static_cast<std::size_t>(nf), 0.0), sorted;
      for (Eigen::Index k = 0; k < nf; ++k) {
        const ExpressionFitSkin::Pair& q = pairs[static_cast<std::size_t>(k)];
        if (!q.ok) continue;
        const Index v = fit_vertices[static_cast<std::size_t>(k)];
        dist[static_cast<std::size_t>(k)] = std::abs(q.normal.dot(seen.row(v).transpose() - q.point));
        sorted.push_back(dist[static_cast<std::size_t>(k)]);
      }
      double scale2 = 0;
      if (!sorted.empty() && options.robust_scale > 0) {
        std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
        const double c = options.robust_scale * 1.4826 * std::max(sorted[sorted.size() / 2], 1e-6);
        scale2 = c * c;
      }
      for (Eigen::Index k = 0; k < nf; ++k) {
        const ExpressionFitSkin::Pair& q = pairs[static_cast<std::size_t>(k)];
        if (!q.ok) continue;
        const Index v = fit_vertices[static_cast<std::size_t>(k)];
        const double d = dist[static_cast<std::size_t>(k)];
        const double weight = scale2 > 0 ? 1.0 / (1.0 + d * d / scale2) : 1.0;
        add_row(v, q.normal.cast<double>(), q.point.cast<double>(), (seen.row(v) - p.row(v)).cast<double>().transpose(), weight);
        rows += weight;
      }
      r.correspondences = count;
    }
    for (Eigen::Index j = 0; j < J; ++j) H(j, j) += options.regularization * std::max(rows, 1.0) / 100.0 + 1e-12;
    for (Eigen::Index j = J; j < P; ++j) H(j, j) += 1e-9 * std::max(rows, 1.0);
    Eigen::VectorXd x(P);
    x.head(J) = w;
    x.tail<6>().setZero();
    solve_box_qp(H, g, lower, upper, x);
    require(x.allFinite(), "expression fit: the coefficient solve failed (non-finite weights)");
    w = x.head(J);
    const Eigen::Vector3d omega = x.segment<3>(J), tau = x.tail<3>();
    const double angle = omega.norm();
    const Eigen::Matrix3d Rd = angle > 0 ? Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
    Similarity next = r.scan_to_model;
    next.rotation = Rd * next.rotation;
    next.translation = Rd * (next.translation - o) + o + tau;
    map_scan(next);
  }
  r.expression = w.cast<float>();
  r.coefficient_positions = positions_of(w);
  r.positions = r.coefficient_positions;
  const MatrixX3fR normals = skin.normals(r.coefficient_positions);

  Eigen::VectorXd h = no_residual;
  if (options.residual) {
    h = skin.residual(r.scan, r.scan_landmarks, r.coefficient_positions, normals, fixed, options.residual_smoothness);
    std::vector<char> fitted(static_cast<std::size_t>(nv), 0);
    for (Eigen::Index k = 0; k < nf; ++k) {
      const Index v = fit_vertices[static_cast<std::size_t>(k)];
      r.positions.row(v) += static_cast<float>(h[k]) * normals.row(k);
      fitted[static_cast<std::size_t>(v)] = 1;
    }
    // Vertices outside the skin and the rigid parts (lashes, the mouth's inside) follow the offset of
    // their closest skin point.
    Mesh at_coefficients = skin.mesh;
    at_coefficients.positions = skin.gather(r.coefficient_positions);
    const SurfaceQuery region(at_coefficients);
    tbb::parallel_for(Index(0), nv, [&](Index v) {
      if (fitted[static_cast<std::size_t>(v)] || is_rigid[static_cast<std::size_t>(v)]) return;
      const SurfacePoint s = region.closest_point(r.coefficient_positions.row(v).transpose());
      if (!s.found) return;
      const auto& tri = region.triangle_vertices(s.triangle);
      const float b0 = 1 - s.b1 - s.b2;
      const Eigen::RowVector3f d = b0 * static_cast<float>(h[tri[0]]) * normals.row(tri[0]) +
                                   s.b1 * static_cast<float>(h[tri[1]]) * normals.row(tri[1]) +
                                   s.b2 * static_cast<float>(h[tri[2]]) * normals.row(tri[2]);
      r.positions.row(v) += d;
    });
  }
  {
    std::vector<double> d(static_cast<std::size_t>(nf));
    for (Eigen::Index k = 0; k < nf; ++k) d[static_cast<std::size_t>(k)] = std::abs(h[k]);
    r.residual = distance_stats(d);
  }

  // Reports: distances from the scan to what was matched to it (the fit with the neutral's scan offsets).
  const MatrixX3fR scan_normals = area_weighted_normals(r.scan, r.scan.positions);
  const auto distance_to = [&](const MatrixX3fR& p) {
    Mesh m = mean;
    m.positions = p;
    const auto eyes = std::make_shared<const ScanEyes>(mean, p, r.scan_landmarks);
    return surface_distance(r.scan.positions, m, options.report_faces_first, options.report_faces_last, scan_normals, 60,
                            [eyes](const Eigen::Vector3f& x) { return eyes->is_eye(x); });
  };
  const MatrixX3fR neutral_copy = neutral;
  r.distance_neutral = distance_to(seen_of(neutral_copy, skin.normals(neutral_copy), no_residual));
  r.distance_coefficients = distance_to(seen_of(r.coefficient_positions, normals, no_residual));
  r.distance_after = distance_to(seen_of(r.coefficient_positions, normals, h));
  r.landmarks_coefficients = point_distance(expression_fit_rows(r.coefficient_positions, landmark_vertices) + convention, r.scan_landmarks);
  r.landmarks_after = point_distance(expression_fit_rows(r.positions, landmark_vertices) + convention, r.scan_landmarks);
  {
    Mesh rest = mean;
    rest.positions = neutral;
    const TensionEvaluator tension(rest);
    const VectorXd tc = tension.evaluate(r.coefficient_positions).tension;
    const VectorXd ta = tension.evaluate(r.positions).tension;
    std::vector<double> d;
    d.reserve(report_vertices.size());
    for (Index v : report_vertices) d.push_back(std::abs(ta[v] - tc[v]));
    r.tension_sensitivity = distance_stats(d);
  }
  return r;
}

VectorXf neutral_scan_offsets(const FaceModel& model, PositionsRef neutral, const Mesh& scan, const MatrixX3dR& scan_landmarks,
                              const ExpressionFitOptions& options) {
  validate(options);
  require(model.vertex_count() > 0, "model: the face model is empty");
  require(neutral.rows() == model.vertex_count(), "neutral: it has " + std::to_string(neutral.rows()) +
                                                      " vertices; the model has " + std::to_string(model.vertex_count()));
  require(neutral.allFinite(), "neutral: a coordinate is not finite");
  require(scan.face_count() > 0, "neutral scan: the mesh has no faces");
  validate(scan, "neutral scan");
  require(scan_landmarks.allFinite(), "neutral scan: a landmark is not finite");
  const ExpressionFitSkin skin(model.mean(), neutral, options);
  const MatrixX3fR normals = skin.normals(neutral);
  const Eigen::VectorXd h =
      skin.residual(scan, scan_landmarks, neutral, normals, Eigen::VectorXd::Zero(skin.count), options.neutral_smoothness);
  VectorXf out = VectorXf::Zero(model.vertex_count());
  for (Eigen::Index k = 0; k < skin.count; ++k) out[skin.vertices[static_cast<std::size_t>(k)]] = static_cast<float>(h[k]);
  return out;
}

VectorXf neutral_scan_offsets(const FaceModel& model, const FitResult& neutral_fit, const ExpressionFitOptions& options) {
  return neutral_scan_offsets(model, neutral_fit.positions, neutral_fit.scan, neutral_fit.scan_landmarks, options);
}

}  // namespace furrow
