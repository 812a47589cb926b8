#include <furrow/geometry/normals.h>

#include <furrow/core/error.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace furrow {
namespace {

constexpr std::size_t kNormalGrain = 4096;  // vertices per task of the per-vertex pass

}  // namespace

MatrixX3fR angle_weighted_normals(const Mesh& mesh, PositionsRef positions) {
  if (positions.rows() != mesh.vertex_count()) {
    throw InvalidInput("normals need " + std::to_string(mesh.vertex_count()) + " positions; got " +
                       std::to_string(positions.rows()));
  }
  const Index nv = mesh.vertex_count(), nf = mesh.face_count();
  // Pass 1, per face in parallel: each corner's contribution (corner angle x the face's unit Newell
  // normal). Pass 2, per vertex in parallel: the sum over its corners, in corner order (the same
  // bits whatever the scheduling).
  MatrixX3dR contribution(mesh.corner_count(), 3);
  tbb::parallel_for(tbb::blocked_range<Index>(0, nf, 1024), [&](const tbb::blocked_range<Index>& r) {
    std::vector<Eigen::Vector3d> p;
    for (Index f = r.begin(); f < r.end(); ++f) {
      const Index b = mesh.face_offsets[f], n = mesh.face_size(f);
      p.resize(n);
      for (Index k = 0; k < n; ++k) p[k] = positions.row(mesh.face_vertices[b + k]).cast<double>().transpose();
      Eigen::Vector3d newell = Eigen::Vector3d::Zero();
      for (Index k = 0; k < n; ++k) {
        const Eigen::Vector3d& a = p[k];
        const Eigen::Vector3d& c = p[(k + 1) % n];
        newell += Eigen::Vector3d((a.y() - c.y()) * (a.z() + c.z()), (a.z() - c.z()) * (a.x() + c.x()),
                                  (a.x() - c.x()) * (a.y() + c.y()));
      }
      const double len = newell.norm();
      const bool ok = len > 0 && std::isfinite(len);
      const Eigen::Vector3d fn = ok ? Eigen::Vector3d(newell / len) : Eigen::Vector3d::Zero();
      for (Index k = 0; k < n; ++k) {
        double angle = 0;
        if (ok) {
          const Eigen::Vector3d e0 = p[(k + n - 1) % n] - p[k], e1 = p[(k + 1) % n] - p[k];
          const double l0 = e0.norm(), l1 = e1.norm();
          if (l0 > 0 && l1 > 0) angle = std::acos(std::clamp(e0.dot(e1) / (l0 * l1), -1.0, 1.0));
        }
        contribution.row(b + k) = angle * fn.transpose();
      }
    }
  });
  std::vector<Index> offsets(nv + 1, 0);
  for (Index c = 0; c < mesh.corner_count(); ++c) ++offsets[mesh.face_vertices[c] + 1];
  for (Index v = 0; v < nv; ++v) offsets[v + 1] += offsets[v];
  std::vector<Index> corners(mesh.corner_count()), fill(offsets.begin(), offsets.end() - 1);
  for (Index c = 0; c < mesh.corner_count(); ++c) corners[fill[mesh.face_vertices[c]]++] = c;
  MatrixX3fR normals(nv, 3);
  tbb::parallel_for(tbb::blocked_range<Index>(0, nv, kNormalGrain), [&](const tbb::blocked_range<Index>& r) {
    for (Index v = r.begin(); v < r.end(); ++v) {
      Eigen::RowVector3d sum = Eigen::RowVector3d::Zero();
      for (Index k = offsets[v]; k < offsets[v + 1]; ++k) sum += contribution.row(corners[k]);
      const double len = sum.norm();
      if (len > 0 && std::isfinite(len)) {
        normals.row(v) = (sum / len).cast<float>();
      } else {
        normals.row(v).setZero();
      }
    }
  });
  return normals;
}

MatrixX3fR area_weighted_normals(const Mesh& topology, PositionsRef positions) {
  require(positions.rows() == topology.vertex_count(),
          "vertex normals: " + std::to_string(positions.rows()) + " positions for a mesh of " +
              std::to_string(topology.vertex_count()) + " vertices");
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> n =
      Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>::Zero(positions.rows(), 3);
  for (Index f = 0; f < topology.face_count(); ++f) {
    const Index o = topology.face_offsets[f];
    const Index k = topology.face_size(f);
    const Eigen::Vector3d p0 = positions.row(topology.face_vertices[o]).cast<double>();
    for (Index j = 1; j + 1 < k; ++j) {
      const Index a = topology.face_vertices[o + j], b = topology.face_vertices[o + j + 1];
      const Eigen::Vector3d fn = (positions.row(a).cast<double>().transpose() - p0)
                                     .cross(positions.row(b).cast<double>().transpose() - p0);  // 2 x area
      n.row(topology.face_vertices[o]) += fn.transpose();
      n.row(a) += fn.transpose();
      n.row(b) += fn.transpose();
    }
  }
  MatrixX3fR out(positions.rows(), 3);
  for (Eigen::Index v = 0; v < n.rows(); ++v) {
    const double len = n.row(v).norm();
    if (len > 0) {
      out.row(v) = (n.row(v) / len).cast<float>();
    } else {
      out.row(v).setZero();
    }
  }
  return out;
}

}  // namespace furrow
