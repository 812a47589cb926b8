#include <furrow/core/error.h>
#include <furrow/fit/texture_transfer.h>

#include <tbb/parallel_for.h>

#include <cmath>
#include <deque>
#include <string>

namespace furrow {

TexelProjection project_texels(const TexelMap& map, const Mesh& fitted, const SurfaceQuery& scan,
                               const TextureTransferOptions& options) {
  require(map.vertex_count() == fitted.vertex_count(),
          "texture transfer: the texel map was built for " + std::to_string(map.vertex_count()) +
              " vertices; the fitted mesh has " + std::to_string(fitted.vertex_count()));
  require(!(options.max_distance <= 0) && !std::isnan(options.max_distance), "texture transfer: max distance must be > 0");
  require(options.max_normal_angle_deg > 0 && options.max_normal_angle_deg <= 180,
          "texture transfer: max normal angle must be in (0, 180] degrees");
  require(options.fill_radius >= 0, "texture transfer: fill radius must be >= 0");
  const MatrixX3fR normals = area_weighted_normals(fitted, fitted.positions);
  TexelProjection p;
  p.width = map.width();
  p.height = map.height();
  const std::size_t count = static_cast<std::size_t>(p.width) * p.height;
  p.points.assign(count, SurfacePoint{});
  const double cos_max = std::cos(options.max_normal_angle_deg * M_PI / 180.0);
  std::vector<std::uint8_t> rejected(count, 0);
  const float max_d = std::isfinite(options.max_distance) ? float(options.max_distance) : std::numeric_limits<float>::infinity();
  tbb::parallel_for(Index(0), p.height, [&](Index y) {
    for (Index x = 0; x < p.width; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * p.width + x;
      const Index t = map.triangle(i);
      if (t < 0) continue;
      const auto& tv = map.triangle_vertices(t);
      const float b1 = map.b1(i), b2 = map.b2(i), b0 = 1 - b1 - b2;
      const Eigen::Vector3f q = b0 * fitted.positions.row(tv[0]).transpose() + b1 * fitted.positions.row(tv[1]).transpose() +
                                b2 * fitted.positions.row(tv[2]).transpose();
      Eigen::Vector3f n = b0 * normals.row(tv[0]).transpose() + b1 * normals.row(tv[1]).transpose() +
                          b2 * normals.row(tv[2]).transpose();
      const SurfacePoint s = scan.closest_point(q, max_d);
      if (!s.found || (options.reject_boundary && s.on_boundary)) continue;
      if (options.reject_point && options.reject_point(s.point)) {
        rejected[i] = 1;
        continue;
      }
      const Eigen::Vector3f ns = scan.normal_at(s);
      if (n.norm() > 0 && ns.norm() > 0 && n.normalized().dot(ns) < cos_max) continue;
      p.points[i] = s;
    }
  });
  for (std::size_t i = 0; i < count; ++i) {
    p.projected_texels += p.points[i].found;
    p.layout_texels += map.triangle(i) >= 0;
    p.rejected_texels += rejected[i];
  }
  return p;
}

TransferredTexture transfer_texture(const TexelProjection& projection, const SurfaceQuery& scan, const Mesh& scan_mesh,
                                    const ImageF& texture, const TextureTransferOptions& options) {
  require(scan_mesh.has_uvs(), "texture transfer: the scan has no UVs, so its texture cannot be sampled");
  require(!texture.empty() && texture.channels >= 1, "texture transfer: the scan texture is empty");
  require(projection.projected_texels > 0,
          "texture transfer: no texel of the layout found a point on the scan (is the fit on the scan?)");
  require(options.fill_radius >= 0, "texture transfer: fill radius must be >= 0");
  const Index W = projection.width, H = projection.height, C = texture.channels;
  TransferredTexture out;
  out.image = ImageF(H, W, C, texture.color_space);
  out.source.assign(static_cast<std::size_t>(W) * H, 0);
  tbb::parallel_for(Index(0), H, [&](Index y) {
    for (Index x = 0; x < W; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * W + x;
      const SurfacePoint& s = projection.points[i];
      if (!s.found) continue;
      const auto& corners = scan.triangle_corners(s.triangle);
      const float b0 = 1 - s.b1 - s.b2;
      const Eigen::RowVector2f uv = b0 * scan_mesh.uvs.row(scan_mesh.face_uvs[corners[0]]) +
                                    s.b1 * scan_mesh.uvs.row(scan_mesh.face_uvs[corners[1]]) +
                                    s.b2 * scan_mesh.uvs.row(scan_mesh.face_uvs[corners[2]]);
      sample_bilinear(texture, uv[0], uv[1], &out.image.pixels[i * C]);
      out.source[i] = 1;
    }
  });
  std::vector<double> mean(C, 0.0);
  for (std::size_t i = 0; i < out.source.size(); ++i) {
    if (out.source[i] != 1) continue;
    ++out.sampled;
    for (Index c = 0; c < C; ++c) mean[c] += out.image.pixels[i * C + c];
  }
  for (auto& m : mean) m /= std::max<Index>(out.sampled, 1);
  // Multi-source breadth-first fill (8-neighbour steps) from the sampled texels, up to fill_radius.
  std::vector<Index> dist(out.source.size(), -1);
  std::deque<std::size_t> queue;
  for (std::size_t i = 0; i < out.source.size(); ++i) {
    if (out.source[i] == 1) {
      dist[i] = 0;
      queue.push_back(i);
    }
  }
  while (!queue.empty()) {
    const std::size_t i = queue.front();
    queue.pop_front();
    if (dist[i] >= options.fill_radius) continue;
    const Index y = static_cast<Index>(i / W), x = static_cast<Index>(i % W);
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const Index yy = y + dy, xx = x + dx;
        if (yy < 0 || yy >= H || xx < 0 || xx >= W) continue;
        const std::size_t j = static_cast<std::size_t>(yy) * W + xx;
        if (dist[j] >= 0) continue;
        dist[j] = dist[i] + 1;
        for (Index c = 0; c < C; ++c) out.image.pixels[j * C + c] = out.image.pixels[i * C + c];
        out.source[j] = 2;
        ++out.filled;
        queue.push_back(j);
      }
    }
  }
  // Relax the filled texels (Jacobi: each the mean of its sampled or filled 4-neighbours; images of
  // up to 4 channels, which are all furrow reads).
  if (options.smooth_fill_iterations > 0 && out.filled > 0 && C <= 4) {
    std::vector<std::size_t> fill;
    for (std::size_t i = 0; i < out.source.size(); ++i)
      if (out.source[i] == 2) fill.push_back(i);
    std::vector<float> next(fill.size() * static_cast<std::size_t>(C));
    for (Index it = 0; it < options.smooth_fill_iterations; ++it) {
      tbb::parallel_for(std::size_t{0}, fill.size(), [&](std::size_t k) {
        const std::size_t i = fill[k];
        const Index y = static_cast<Index>(i / W), x = static_cast<Index>(i % W);
        float acc[4] = {0, 0, 0, 0};
        int n = 0;
        const Index nx[4] = {x - 1, x + 1, x, x}, ny[4] = {y, y, y - 1, y + 1};
        for (int q = 0; q < 4; ++q) {
          if (nx[q] < 0 || nx[q] >= W || ny[q] < 0 || ny[q] >= H) continue;
          const std::size_t j = static_cast<std::size_t>(ny[q]) * W + nx[q];
          if (out.source[j] != 1 && out.source[j] != 2) continue;
          for (Index c = 0; c < C; ++c) acc[c] += out.image.pixels[j * C + c];
          ++n;
        }
        for (Index c = 0; c < C; ++c)
          next[k * C + c] = n > 0 ? acc[c] / static_cast<float>(n) : out.image.pixels[i * C + c];
      });
      for (std::size_t k = 0; k < fill.size(); ++k)
        for (Index c = 0; c < C; ++c) out.image.pixels[fill[k] * C + c] = next[k * C + c];
    }
  }
  for (std::size_t i = 0; i < out.source.size(); ++i) {
    if (out.source[i] != 0) continue;
    for (Index c = 0; c < C; ++c) out.image.pixels[i * C + c] = static_cast<float>(mean[c]);
    out.source[i] = 3;
    ++out.mean_filled;
  }
  return out;
}

}  // namespace furrow
