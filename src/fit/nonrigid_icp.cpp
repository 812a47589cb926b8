#include <furrow/core/error.h>
#include <furrow/geometry/normals.h>
#include <furrow/fit/nonrigid_icp.h>
#include <furrow/geometry/topology.h>

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace furrow {

namespace {

void check_options(const NonrigidIcpOptions& o) {
  require(!o.stiffness.empty(), "non-rigid ICP: the stiffness schedule is empty");
  for (std::size_t k = 0; k < o.stiffness.size(); ++k) {
    require(std::isfinite(o.stiffness[k]) && o.stiffness[k] > 0,
            "non-rigid ICP: stiffness " + std::to_string(k) + " must be finite and > 0");
  }
  require(o.iterations_per_step >= 1 && o.iterations_per_step <= 1000, "non-rigid ICP: iterations per step must be 1 to 1000");
  require(std::isfinite(o.tolerance) && o.tolerance >= 0, "non-rigid ICP: tolerance must be finite and >= 0");
  require(std::isfinite(o.landmark_weight_first) && o.landmark_weight_first >= 0 && std::isfinite(o.landmark_weight_last) &&
              o.landmark_weight_last >= 0,
          "non-rigid ICP: landmark weights must be finite and >= 0");
  require(std::isfinite(o.gamma) && o.gamma > 0, "non-rigid ICP: gamma must be finite and > 0");
  require(!(o.max_distance <= 0) && !std::isnan(o.max_distance), "non-rigid ICP: max distance must be > 0");
  require(std::isfinite(o.max_normal_angle_deg) && o.max_normal_angle_deg > 0 && o.max_normal_angle_deg <= 180,
          "non-rigid ICP: max normal angle must be in (0, 180] degrees");
}

}  // namespace

NonrigidIcpResult nonrigid_icp(const Mesh& source, const SurfaceQuery& target, const IcpLandmarks& landmarks,
                               const VectorXf& vertex_weights, const NonrigidIcpOptions& options) {
  validate(source, "non-rigid ICP template");
  check_options(options);
  const Index n = source.vertex_count();
  require(vertex_weights.size() == 0 || vertex_weights.size() == n,
          "non-rigid ICP: " + std::to_string(vertex_weights.size()) + " vertex weights for a template of " +
              std::to_string(n) + " vertices");
  for (Eigen::Index i = 0; i < vertex_weights.size(); ++i) {
    require(vertex_weights[i] >= 0 && vertex_weights[i] <= 1,
            [&] { return "non-rigid ICP: vertex weight " + std::to_string(i) + " must be in [0, 1]"; });
  }
  const std::size_t nl = landmarks.vertices.size();
  require(landmarks.targets.rows() == static_cast<Eigen::Index>(nl),
          "non-rigid ICP: " + std::to_string(nl) + " landmark vertices but " + std::to_string(landmarks.targets.rows()) +
              " landmark targets");
  require(landmarks.weights.size() == 0 || landmarks.weights.size() == static_cast<Eigen::Index>(nl),
          "non-rigid ICP: landmark weights do not match the landmarks");
  for (std::size_t l = 0; l < nl; ++l) {
    require(landmarks.vertices[l] >= 0 && landmarks.vertices[l] < n,
            "non-rigid ICP: landmark " + std::to_string(l) + " uses vertex " + std::to_string(landmarks.vertices[l]) +
                "; the template has " + std::to_string(n) + " vertices");
    require(landmarks.targets.row(l).allFinite(), "non-rigid ICP: landmark " + std::to_string(l) + " target is not finite");
    require(landmarks.weights.size() == 0 || (std::isfinite(landmarks.weights[l]) && landmarks.weights[l] >= 0),
            "non-rigid ICP: landmark weight " + std::to_string(l) + " must be finite and >= 0");
  }

  // Homogeneous, normalised template coordinates (conditioning): v_i = ((p_i - c) / r, 1).
  const Eigen::RowVector3d c = source.positions.cast<double>().colwise().mean();
  double r = std::sqrt((source.positions.cast<double>().rowwise() - c).rowwise().squaredNorm().mean());
  if (!(r > 0)) r = 1;
  Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor> V(n, 4);
  for (Index i = 0; i < n; ++i) {
    V.block<1, 3>(i, 0) = (source.positions.row(i).cast<double>() - c) / r;
    V(i, 3) = 1.0;
  }
  // X: 4n x 3, block i = [r I; c] (the identity map).
  Eigen::MatrixXd X(4 * static_cast<Eigen::Index>(n), 3);
  for (Index i = 0; i < n; ++i) {
    X.block<3, 3>(4 * i, 0) = r * Eigen::Matrix3d::Identity();
    X.row(4 * i + 3) = c;
  }
  const EdgeTopology topo = build_edge_topology(source);
  const double g2 = options.gamma * options.gamma;
  const double anchor2 = 1e-8;  // keeps components without data or landmarks determined

  NonrigidIcpResult result;
  result.positions = source.positions;
  std::vector<Eigen::Vector3d> corr(n);
  std::vector<double> corr_w(n);
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver;
  bool analysed = false;
  const double cos_max = std::cos(options.max_normal_angle_deg * M_PI / 180.0);
  const std::size_t steps = options.stiffness.size();

  for (std::size_t s = 0; s < steps; ++s) {
    const double alpha = options.stiffness[s];
    const double t = steps > 1 ? double(s) / double(steps - 1) : 1.0;
    double beta = options.landmark_weight_first;
    if (options.landmark_weight_first > 0 && options.landmark_weight_last > 0) {
      beta = options.landmark_weight_first * std::pow(options.landmark_weight_last / options.landmark_weight_first, t);
    } else {
      beta = (1 - t) * options.landmark_weight_first + t * options.landmark_weight_last;
    }
    IcpStep step;
    step.stiffness = alpha;
    step.landmark_weight = beta;
    for (int it = 0; it < options.iterations_per_step; ++it) {
      // Correspondences: closest target points of the current template, filtered.
      const MatrixX3fR normals = area_weighted_normals(source, result.positions);
      tbb::parallel_for(Index(0), n, [&](Index i) {
        corr_w[i] = 0;
        const float wv = vertex_weights.size() ? vertex_weights[i] : 1.0f;
        if (wv <= 0) return;
        const Eigen::Vector3f p = result.positions.row(i).transpose();
        const SurfacePoint q = target.closest_point(
            p, std::isfinite(options.max_distance) ? static_cast<float>(options.max_distance) : std::numeric_limits<float>::infinity());
        if (!q.found) return;
        if (options.reject_boundary && q.on_boundary) return;
        const Eigen::Vector3f nt = target.normal_at(q);
        const Eigen::Vector3f ns = normals.row(i).transpose();
        if (ns.squaredNorm() > 0 && nt.squaredNorm() > 0 && ns.dot(nt) < cos_max) return;
        corr[i] = q.point.cast<double>();
        corr_w[i] = wv;
      });
      Index accepted = 0;
      double dist_sum = 0;
      for (Index i = 0; i < n; ++i) {
        if (corr_w[i] > 0) {
          ++accepted;
          dist_sum += (corr[i] - result.positions.row(i).cast<double>().transpose()).norm();
        }
      }
      step.correspondences = accepted;
      step.mean_distance = accepted ? dist_sum / accepted : 0.0;

      // Normal equations A X = B, assembled per 4 x 4 block.
      std::vector<Eigen::Triplet<double>> trip;
      trip.reserve(16 * static_cast<std::size_t>(n) + 8 * topo.edges.size());
      Eigen::MatrixXd B = Eigen::MatrixXd::Zero(4 * static_cast<Eigen::Index>(n), 3);
      std::vector<Eigen::Matrix4d> diag(n, Eigen::Matrix4d::Zero());
      for (Index i = 0; i < n; ++i) {
        const Eigen::Vector4d v = V.row(i).transpose();
        const double deg = topo.degree(i);
        Eigen::Matrix4d& D = diag[i];
        D.diagonal() += alpha * alpha * deg * Eigen::Vector4d(1, 1, 1, g2);
        const double w2 = corr_w[i] * corr_w[i];
        D += (w2 + anchor2) * v * v.transpose();
        const Eigen::RowVector3d pos = result.positions.row(i).cast<double>();
        B.block<4, 3>(4 * i, 0) += v * (w2 > 0 ? Eigen::RowVector3d(w2 * corr[i].transpose() + anchor2 * pos)
                                               : Eigen::RowVector3d(anchor2 * pos));
      }
      for (std::size_t l = 0; l < nl; ++l) {
        const Index i = landmarks.vertices[l];
        const double wl = beta * beta * (landmarks.weights.size() ? landmarks.weights[l] * landmarks.weights[l] : 1.0);
        const Eigen::Vector4d v = V.row(i).transpose();
        diag[i] += wl * v * v.transpose();
        B.block<4, 3>(4 * i, 0) += wl * v * landmarks.targets.row(l);
      }
      for (Index i = 0; i < n; ++i) {
        for (int a = 0; a < 4; ++a) {
          for (int b = 0; b < 4; ++b) trip.emplace_back(4 * i + a, 4 * i + b, diag[i](a, b));
        }
      }
      for (const auto& e : topo.edges) {
        for (int a = 0; a < 4; ++a) {
          const double val = -alpha * alpha * (a == 3 ? g2 : 1.0);
          trip.emplace_back(4 * e[0] + a, 4 * e[1] + a, val);
          trip.emplace_back(4 * e[1] + a, 4 * e[0] + a, val);
        }
      }
      Eigen::SparseMatrix<double> A(4 * n, 4 * n);
      A.setFromTriplets(trip.begin(), trip.end());
      if (!analysed) {
        solver.analyzePattern(A);
        analysed = true;
      }
      solver.factorize(A);
      if (solver.info() != Eigen::Success) throw InvalidInput("non-rigid ICP: the linear system could not be factorised");
      X = solver.solve(B);
      double max_move = 0;
      for (Index i = 0; i < n; ++i) {
        const Eigen::RowVector3d p = V.row(i) * X.block<4, 3>(4 * i, 0);
        max_move = std::max(max_move, (p - result.positions.row(i).cast<double>()).norm());
        result.positions.row(i) = p.cast<float>();
      }
      step.iterations = it + 1;
      if (!std::isfinite(max_move)) throw InvalidInput("non-rigid ICP: the solve diverged (non-finite positions)");
      if (max_move < options.tolerance) break;
    }
    double lm2 = 0;
    for (std::size_t l = 0; l < nl; ++l) {
      lm2 += (result.positions.row(landmarks.vertices[l]).cast<double>() - landmarks.targets.row(l)).squaredNorm();
    }
    step.landmark_rms = nl ? std::sqrt(lm2 / nl) : 0.0;
    result.steps.push_back(step);
  }
  return result;
}

}  // namespace furrow
