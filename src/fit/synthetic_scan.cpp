#include <furrow/core/error.h>
#include <furrow/fit/fit_scan.h>
#include <furrow/fit/surface_query.h>
#include <furrow/fit/synthetic_scan.h>
#include <furrow/geometry/normals.h>
#include <furrow/model/sampling.h>
#include <furrow/texture/texel_map.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace furrow {

namespace {

// The frame of triangle (a, b, c): unit edge a->b, the in-plane direction across it, the unit normal.
struct SyntheticScanFrame {
  Eigen::Vector3f e1, e2;
};

SyntheticScanFrame synthetic_scan_frame(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
                                        const Eigen::Vector3f& n) {
  // An orthonormal frame around the (interpolated) normal n: the edge a->b projected across n.
  Eigen::Vector3f e1 = b - a;
  e1 -= n * n.dot(e1);
  if (e1.squaredNorm() < 1e-20f) {
    e1 = c - a;
    e1 -= n * n.dot(e1);
  }
  e1 = e1.squaredNorm() >= 1e-20f ? e1.normalized() : n.unitOrthogonal();
  return {e1, n.cross(e1)};
}

}  // namespace

SurfaceAttachment::SurfaceAttachment(const Mesh& surface, PositionsRef points) : surface_(surface) {
  validate(surface, "attachment surface");
  require(points.allFinite(), "attachment: a point is not finite");
  const SurfaceQuery query(surface);
  const MatrixX3fR normals = area_weighted_normals(surface, surface.positions);
  attachments_.resize(static_cast<std::size_t>(points.rows()));
  std::vector<float> offsets(attachments_.size(), 0.0f);
  tbb::parallel_for(Eigen::Index(0), points.rows(), [&](Eigen::Index i) {
    const Eigen::Vector3f p = points.row(i).transpose();
    const SurfacePoint s = query.closest_point(p);
    const auto& t = query.triangle_vertices(s.triangle);
    const float b0 = 1 - s.b1 - s.b2;
    Eigen::Vector3f n = b0 * normals.row(t[0]).transpose() + s.b1 * normals.row(t[1]).transpose() + s.b2 * normals.row(t[2]).transpose();
    n = n.squaredNorm() > 0 ? n.normalized() : Eigen::Vector3f::UnitZ();
    const SyntheticScanFrame f = synthetic_scan_frame(surface.positions.row(t[0]).transpose(), surface.positions.row(t[1]).transpose(),
                                                      surface.positions.row(t[2]).transpose(), n);
    const Eigen::Vector3f d = p - s.point;
    attachments_[static_cast<std::size_t>(i)] = Attachment{t, query.triangle_face(s.triangle), s.b1, s.b2, d.dot(f.e1), d.dot(f.e2), d.dot(n)};
    offsets[static_cast<std::size_t>(i)] = d.norm();
  });
  for (float o : offsets) max_offset_ = std::max(max_offset_, double(o));
}

MatrixX3fR SurfaceAttachment::carry(PositionsRef deformed) const {
  validate_positions(deformed, surface_.vertex_count(), "deformed surface");
  const MatrixX3fR normals = area_weighted_normals(surface_, deformed);
  MatrixX3fR out(static_cast<Eigen::Index>(attachments_.size()), 3);
  tbb::parallel_for(std::size_t(0), attachments_.size(), [&](std::size_t i) {
    const Attachment& a = attachments_[i];
    const Eigen::Vector3f p0 = deformed.row(a.vertices[0]).transpose(), p1 = deformed.row(a.vertices[1]).transpose(),
                          p2 = deformed.row(a.vertices[2]).transpose();
    const float b0 = 1 - a.b1 - a.b2;
    Eigen::Vector3f n = b0 * normals.row(a.vertices[0]).transpose() + a.b1 * normals.row(a.vertices[1]).transpose() +
                        a.b2 * normals.row(a.vertices[2]).transpose();
    n = n.squaredNorm() > 0 ? n.normalized() : Eigen::Vector3f::UnitZ();
    const SyntheticScanFrame f = synthetic_scan_frame(p0, p1, p2, n);
    out.row(static_cast<Eigen::Index>(i)) = (b0 * p0 + a.b1 * p1 + a.b2 * p2 + a.along * f.e1 + a.across * f.e2 + a.normal * n).transpose();
  });
  return out;
}

MatrixXfR SurfaceAttachment::interpolate(const Eigen::Ref<const MatrixXfR>& values) const {
  require(values.rows() == surface_.vertex_count(), "attachment: " + std::to_string(values.rows()) +
                                                         " rows of values for a surface of " +
                                                         std::to_string(surface_.vertex_count()) + " vertices");
  MatrixXfR out(static_cast<Eigen::Index>(attachments_.size()), values.cols());
  for (std::size_t i = 0; i < attachments_.size(); ++i) {
    const Attachment& a = attachments_[i];
    out.row(static_cast<Eigen::Index>(i)) =
        (1 - a.b1 - a.b2) * values.row(a.vertices[0]) + a.b1 * values.row(a.vertices[1]) + a.b2 * values.row(a.vertices[2]);
  }
  return out;
}

std::vector<std::uint8_t> SurfaceAttachment::covered(PositionsRef deformed, const std::vector<std::string>& covering,
                                                     double max_distance) const {
  require(max_distance > 0, "attachment: the covering distance must be > 0");
  const MatrixX3fR points = carry(deformed);
  const std::vector<std::uint8_t> cover = material_faces(surface_, covering);
  Mesh front;
  front.positions = deformed;
  for (Index f = 0; f < surface_.face_count(); ++f) {
    if (!cover[static_cast<std::size_t>(f)]) continue;
    for (Index c = surface_.face_offsets[f]; c < surface_.face_offsets[f + 1]; ++c) front.face_vertices.push_back(surface_.face_vertices[c]);
    front.face_offsets.push_back(static_cast<Index>(front.face_vertices.size()));
  }
  std::vector<std::uint8_t> out(attachments_.size(), 0);
  if (front.face_count() == 0) return out;
  const SurfaceQuery query(front);
  const MatrixX3fR normals = area_weighted_normals(surface_, deformed);
  tbb::parallel_for(std::size_t(0), attachments_.size(), [&](std::size_t i) {
    const Attachment& a = attachments_[i];
    if (cover[static_cast<std::size_t>(a.face)]) return;
    const float b0 = 1 - a.b1 - a.b2;
    Eigen::Vector3f n = b0 * normals.row(a.vertices[0]).transpose() + a.b1 * normals.row(a.vertices[1]).transpose() +
                        a.b2 * normals.row(a.vertices[2]).transpose();
    if (n.squaredNorm() == 0) return;
    const SurfacePoint hit = query.intersect(points.row(static_cast<Eigen::Index>(i)).transpose(), n.normalized(), 0.0f,
                                             static_cast<float>(max_distance));
    out[i] = hit.found ? 1 : 0;
  });
  return out;
}

void validate(const SensorNoiseOptions& o) {
  require(std::isfinite(o.normal_sigma) && o.normal_sigma >= 0, "sensor noise: normal sigma must be finite and >= 0");
  require(std::isfinite(o.hole_fraction) && o.hole_fraction >= 0 && o.hole_fraction <= 0.5,
          "sensor noise: hole fraction must be in [0, 0.5], got " + std::to_string(o.hole_fraction));
  require(std::isfinite(o.hole_radius) && o.hole_radius > 0, "sensor noise: hole radius must be finite and > 0");
}

SensorNoiseResult perturb_like_a_sensor(const Mesh& mesh, const SensorNoiseOptions& o, const std::vector<std::uint8_t>& hidden) {
  validate(mesh, "scan");
  validate(o);
  require(hidden.empty() || hidden.size() == static_cast<std::size_t>(mesh.vertex_count()),
          "sensor noise: " + std::to_string(hidden.size()) + " hidden flags for a mesh of " + std::to_string(mesh.vertex_count()) +
              " vertices");
  Rng rng = Rng::for_stream(o.seed, 0x5ca9, 0);
  MatrixX3fR p = mesh.positions;
  const MatrixX3fR normals = area_weighted_normals(mesh, mesh.positions);
  for (Index v = 0; v < mesh.vertex_count(); ++v) p.row(v) += static_cast<float>(o.normal_sigma * rng.normal()) * normals.row(v);

  // Face areas and centroids (fan triangles), a CDF for area-uniform hole centres.
  const Index nf = mesh.face_count();
  std::vector<double> area(static_cast<std::size_t>(nf), 0.0), cdf(static_cast<std::size_t>(nf), 0.0);
  std::vector<Eigen::Vector3f> centroid(static_cast<std::size_t>(nf));
  double total = 0;
  for (Index f = 0; f < nf; ++f) {
    Eigen::Vector3f c = Eigen::Vector3f::Zero();
    for (Index k = mesh.face_offsets[f]; k < mesh.face_offsets[f + 1]; ++k) c += mesh.positions.row(mesh.face_vertices[k]).transpose();
    centroid[static_cast<std::size_t>(f)] = c / static_cast<float>(mesh.face_size(f));
    double a = 0;
    for_each_fan_triangle(mesh, f, [&](const std::array<Index, 3>& corners) {
      const auto t = corner_vertices(mesh, corners);
      const Eigen::Vector3d p0 = mesh.positions.row(t[0]).cast<double>().transpose();
      a += 0.5 * (mesh.positions.row(t[1]).cast<double>().transpose() - p0)
                     .cross(mesh.positions.row(t[2]).cast<double>().transpose() - p0)
                     .norm();
    });
    area[static_cast<std::size_t>(f)] = a;
    total += a;
    cdf[static_cast<std::size_t>(f)] = total;
  }
  SensorNoiseResult r;
  std::vector<char> removed(static_cast<std::size_t>(nf), 0);
  if (!hidden.empty()) {
    for (Index f = 0; f < nf; ++f)
      for (Index k = mesh.face_offsets[f]; k < mesh.face_offsets[f + 1]; ++k)
        if (hidden[static_cast<std::size_t>(mesh.face_vertices[k])]) removed[static_cast<std::size_t>(f)] = 1;
    for (char x : removed) r.hidden_faces += x ? 1 : 0;
  }
  double removed_area = 0;
  const float r2 = static_cast<float>(o.hole_radius * o.hole_radius);
  for (int attempt = 0; total > 0 && removed_area < o.hole_fraction * total && attempt < 100000; ++attempt) {
    const double u = rng.uniform() * total;
    const std::size_t f = static_cast<std::size_t>(std::lower_bound(cdf.begin(), cdf.end(), u) - cdf.begin());
    const Eigen::Vector3f c = centroid[std::min(f, cdf.size() - 1)];
    bool any = false;
    for (std::size_t g = 0; g < removed.size(); ++g) {
      if (removed[g] || (centroid[g] - c).squaredNorm() > r2) continue;
      removed[g] = 1;
      removed_area += area[g];
      any = true;
    }
    r.holes += any ? 1 : 0;
  }
  r.removed_area_fraction = total > 0 ? removed_area / total : 0.0;

  std::vector<std::uint8_t> kept(static_cast<std::size_t>(nf));
  for (std::size_t f = 0; f < kept.size(); ++f) kept[f] = removed[f] ? 0 : 1;
  require(std::find(kept.begin(), kept.end(), 1) != kept.end(), "sensor noise: the holes removed every face");
  r.mesh = submesh(mesh, kept, r.kept_vertices);
  for (std::size_t k = 0; k < r.kept_vertices.size(); ++k) r.mesh.positions.row(static_cast<Eigen::Index>(k)) = p.row(r.kept_vertices[k]);
  return r;
}

void validate(const SmoothDeformationOptions& o) {
  require(std::isfinite(o.amplitude) && o.amplitude >= 0, "smooth deformation: amplitude must be finite and >= 0");
  require(std::isfinite(o.radius) && o.radius > 0, "smooth deformation: radius must be finite and > 0");
  require(o.bumps >= 0 && o.bumps <= 10000, "smooth deformation: bumps must be 0 to 10000");
}

MatrixX3fR smooth_normal_deformation(const Mesh& mesh, PositionsRef positions, const SmoothDeformationOptions& o) {
  validate(mesh, "deformed mesh");
  validate_positions(positions, mesh.vertex_count(), "deformed mesh positions");
  validate(o);
  std::vector<Index> moving = material_vertices(mesh, o.materials);
  const std::vector<Index> centres = material_vertices(mesh, o.centre_materials);
  MatrixX3fR out = MatrixX3fR::Zero(mesh.vertex_count(), 3);
  if (centres.empty() || o.bumps == 0) return out;
  Rng rng = Rng::for_stream(o.seed, 0xb0b5, 0);
  std::vector<Eigen::Vector3f> c(static_cast<std::size_t>(o.bumps));
  std::vector<float> h(static_cast<std::size_t>(o.bumps));
  for (Index b = 0; b < o.bumps; ++b) {
    const std::size_t k = std::min(centres.size() - 1, static_cast<std::size_t>(rng.uniform() * double(centres.size())));
    c[static_cast<std::size_t>(b)] = positions.row(centres[k]).transpose();
    h[static_cast<std::size_t>(b)] = static_cast<float>(o.amplitude * rng.normal());
  }
  const MatrixX3fR normals = area_weighted_normals(mesh, positions);
  const float inv = static_cast<float>(1.0 / (2.0 * o.radius * o.radius));
  tbb::parallel_for(std::size_t(0), moving.size(), [&](std::size_t i) {
    const Index v = moving[i];
    const Eigen::Vector3f x = positions.row(v).transpose();
    float s = 0;
    for (std::size_t b = 0; b < c.size(); ++b) s += h[b] * std::exp(-(x - c[b]).squaredNorm() * inv);
    out.row(v) = s * normals.row(v);
  });
  return out;
}

void validate(const PaintedWrinkleOptions& o) {
  require(std::isfinite(o.period) && o.period > 0, "painted wrinkles: period must be > 0");
  require(std::isfinite(o.full_weight) && o.full_weight > 0, "painted wrinkles: full_weight must be > 0");
  require(std::isfinite(o.darken) && o.darken >= 0 && o.darken <= 1, "painted wrinkles: darken must be in [0, 1]");
  require(std::isfinite(o.lighten) && o.lighten >= 0, "painted wrinkles: lighten must be >= 0");
}

ImageF paint_tension_wrinkles(const Mesh& scan, const ImageF& texture, const VectorXf& w_compress, const VectorXf& w_stretch,
                              const PaintedWrinkleOptions& o) {
  validate(o);
  require(scan.has_uvs(), "painted wrinkles: the scan has no UVs");
  require(w_compress.size() == scan.vertex_count() && w_stretch.size() == scan.vertex_count(),
          "painted wrinkles: " + std::to_string(w_compress.size()) + " / " + std::to_string(w_stretch.size()) +
              " weights for a scan of " + std::to_string(scan.vertex_count()) + " vertices");
  require(texture.channels >= 3 && !texture.empty(), "painted wrinkles: the texture needs 3 or 4 channels");
  MatrixXfR w(scan.vertex_count(), 2);
  w.col(0) = w_compress;
  w.col(1) = w_stretch;
  const ImageF cw = TexelMap(scan, texture.width, texture.height).bake(w);
  ImageF painted = texture;
  const float two_pi = 2.0f * static_cast<float>(M_PI), period = static_cast<float>(o.period);
  const float full = static_cast<float>(o.full_weight), darken = static_cast<float>(o.darken), lighten = static_cast<float>(o.lighten);
  const std::size_t ch = static_cast<std::size_t>(texture.channels);
  tbb::parallel_for(Index(0), texture.height, [&](Index y) {
    const float g = 0.5f + 0.5f * std::sin(two_pi * float(y) / period);
    for (Index x = 0; x < texture.width; ++x) {
      const std::size_t p = static_cast<std::size_t>(y * texture.width + x);
      const float c = std::min(1.0f, cw.pixels[2 * p] / full), e = std::min(1.0f, cw.pixels[2 * p + 1] / full);
      const float k = (1 - darken * c * g) * (1 + lighten * e * (1 - g));
      for (std::size_t j = 0; j < 3; ++j) painted.pixels[ch * p + j] = std::min(1.0f, painted.pixels[ch * p + j] * k);
    }
  });
  return painted;
}

}  // namespace furrow
