#include <furrow/core/error.h>
#include <furrow/geometry/strain.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace furrow {

SurfaceStrain surface_strain(const Mesh& rest, PositionsRef deformed) {
  validate(rest, "rest mesh");
  validate_positions(deformed, rest.vertex_count(), "deformed positions");
  SurfaceStrain s;
  s.triangle_face.reserve(static_cast<std::size_t>(fan_triangle_count(rest)));
  for (Index f = 0; f < rest.face_count(); ++f) {
    for (Index k = 2; k < rest.face_size(f); ++k) s.triangle_face.push_back(f);
  }
  const Index nt = s.triangle_count();
  s.stretch_min.assign(nt, 1.0f);
  s.stretch_max.assign(nt, 1.0f);
  s.compress_direction = MatrixX3fR::Zero(nt, 3);
  s.rest_area.assign(nt, 0.0f);
  // Triangle t's corners: the fan of its face; the first triangle of each face is found by a prefix.
  std::vector<Index> first(static_cast<std::size_t>(rest.face_count()) + 1, 0);
  for (Index f = 0; f < rest.face_count(); ++f) first[f + 1] = first[f] + rest.face_size(f) - 2;

  tbb::parallel_for(Index{0}, rest.face_count(), [&](Index f) {
    Index next = first[f];
    for_each_fan_triangle(rest, f, [&](const std::array<Index, 3>& corners) {
      const Index t = next++;
      const std::array<Index, 3> v = corner_vertices(rest, corners);
      const Eigen::Vector3d X0 = rest.positions.row(v[0]).cast<double>().transpose();
      const Eigen::Vector3d e1 = rest.positions.row(v[1]).cast<double>().transpose() - X0;
      const Eigen::Vector3d e2 = rest.positions.row(v[2]).cast<double>().transpose() - X0;
      const Eigen::Vector3d n = e1.cross(e2);
      const double area2 = n.norm();
      if (!(area2 > 0.0) || !(e1.norm() > 0.0)) return;  // degenerate: no part
      const Eigen::Vector3d t1 = e1.normalized();
      const Eigen::Vector3d t2 = n.cross(e1).normalized();  // in-plane, perpendicular to t1
      Eigen::Matrix2d P;
      P << e1.dot(t1), e2.dot(t1), e1.dot(t2), e2.dot(t2);
      const Eigen::Vector3d x0 = deformed.row(v[0]).cast<double>().transpose();
      Eigen::Matrix<double, 3, 2> E;
      E.col(0) = deformed.row(v[1]).cast<double>().transpose() - x0;
      E.col(1) = deformed.row(v[2]).cast<double>().transpose() - x0;
      const Eigen::Matrix<double, 3, 2> F = E * P.inverse();
      const Eigen::Matrix2d C = F.transpose() * F;
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(C);
      const Eigen::Vector2d mu = eig.eigenvalues().cwiseMax(0.0);  // ascending
      const Eigen::Vector2d w = eig.eigenvectors().col(0);
      s.stretch_min[t] = static_cast<float>(std::sqrt(mu(0)));
      s.stretch_max[t] = static_cast<float>(std::sqrt(mu(1)));
      const Eigen::Vector3d d = (w(0) * t1 + w(1) * t2).normalized();
      s.compress_direction.row(t) = d.cast<float>().transpose();
      s.rest_area[t] = static_cast<float>(0.5 * area2);
    });
  });
  return s;
}

VectorXf vertex_stretch(const Mesh& rest, const SurfaceStrain& strain) {
  const Index nv = rest.vertex_count();
  VectorXd sum = VectorXd::Zero(nv), area = VectorXd::Zero(nv);
  Index t = 0;
  for (Index f = 0; f < rest.face_count(); ++f) {
    for_each_fan_triangle(rest, f, [&](const std::array<Index, 3>& corners) {
      require(t < strain.triangle_count(), "vertex_stretch: the strain is not of this mesh's triangles");
      const Index i = t++;
      const double a = strain.rest_area[i];
      if (!(a > 0.0)) return;
      const double s = std::max(0.0, double(strain.stretch_max[i]) - 1.0);
      for (const Index v : corner_vertices(rest, corners)) {
        area(v) += a;
        sum(v) += a * s;
      }
    });
  }
  require(t == strain.triangle_count(), "vertex_stretch: the strain is not of this mesh's triangles");
  VectorXf out = VectorXf::Zero(nv);
  for (Index v = 0; v < nv; ++v)
    if (area(v) > 0.0) out(v) = static_cast<float>(sum(v) / area(v));
  return out;
}

MatrixXfR vertex_compression_tensors(const Mesh& rest, const SurfaceStrain& strain) {
  require(strain.triangle_count() == fan_triangle_count(rest),
          "vertex_compression_tensors: the strain is not of this mesh's triangles");
  const Index nv = rest.vertex_count();
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(nv, 6);
  VectorXd area = VectorXd::Zero(nv);
  Index t = 0;
  for (Index f = 0; f < rest.face_count(); ++f) {
    for_each_fan_triangle(rest, f, [&](const std::array<Index, 3>& corners) {
      const Index i = t++;
      const double a = strain.rest_area[i];
      if (!(a > 0.0)) return;
      const double eps = strain.compressive_strain(i);
      const Eigen::Vector3d d = strain.compress_direction.row(i).cast<double>().transpose();
      const double c[6] = {d.x() * d.x(), d.y() * d.y(), d.z() * d.z(), d.x() * d.y(), d.x() * d.z(), d.y() * d.z()};
      for (const Index v : corner_vertices(rest, corners)) {
        area(v) += a;
        for (int j = 0; j < 6; ++j) sum(v, j) += a * eps * c[j];
      }
    });
  }
  MatrixXfR out = MatrixXfR::Zero(nv, 6);
  for (Index v = 0; v < nv; ++v) {
    if (area(v) > 0.0) out.row(v) = (sum.row(v) / area(v)).cast<float>();
  }
  return out;
}

float principal_compression(const float* m, Eigen::Vector3f& direction) {
  Eigen::Matrix3f T;
  T << m[0], m[3], m[4], m[3], m[1], m[5], m[4], m[5], m[2];
  if (T.isZero(0.0f)) {
    direction.setZero();
    return 0.0f;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f> eig;
  eig.computeDirect(T);
  direction = eig.eigenvectors().col(2);
  return eig.eigenvalues()(2);
}

}  // namespace furrow
