#include <furrow/core/error.h>
#include <furrow/geometry/normals.h>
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
  require(std::isfinite(options.boundary_margin) && options.boundary_margin >= 0,
          "texture transfer: boundary margin must be finite and >= 0");
  const MatrixX3fR normals = area_weighted_normals(fitted, fitted.positions);
  require(std::isfinite(options.hole_perimeter) && options.hole_perimeter >= 0,
          "texture transfer: hole perimeter must be finite and >= 0");
  const std::vector<float> to_boundary =
      options.boundary_margin > 0 ? scan.boundary_distances(static_cast<float>(options.hole_perimeter)) : std::vector<float>();
  TexelProjection p;
  p.width = map.width();
  p.height = map.height();
  const std::size_t count = static_cast<std::size_t>(p.width) * p.height;
  p.points.assign(count, SurfacePoint{});
  const double cos_max = std::cos(options.max_normal_angle_deg * M_PI / 180.0);
  std::vector<std::uint8_t> rejected(count, 0);  // 1: reject_point, 2: within the boundary margin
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
      if (!to_boundary.empty()) {
        const auto& sv = scan.triangle_vertices(s.triangle);
        const float d = (1 - s.b1 - s.b2) * to_boundary[sv[0]] + s.b1 * to_boundary[sv[1]] + s.b2 * to_boundary[sv[2]];
        if (d < options.boundary_margin) {
          rejected[i] = 2;
          continue;
        }
      }
      const Eigen::Vector3f ns = scan.normal_at(s);
      if (n.norm() > 0 && ns.norm() > 0 && n.normalized().dot(ns) < cos_max) continue;
      p.points[i] = s;
    }
  });
  for (std::size_t i = 0; i < count; ++i) {
    p.projected_texels += p.points[i].found;
    p.layout_texels += map.triangle(i) >= 0;
    p.rejected_texels += rejected[i] == 1;
    p.margin_texels += rejected[i] == 2;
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
  // Beyond the fill radius: pull-push (Gortler et al. 1996). The sampled and filled texels are
  // averaged over ever coarser 2 x 2 blocks; each empty texel then takes the bilinear interpolation
  // of the first coarser level that has a value around it, so a large hole (a neck beyond the scan,
  // a rim left out by the boundary margin) takes the colour of the skin nearest to it, smoothly,
  // instead of one flat mean.
  if (out.sampled + out.filled < static_cast<Index>(out.source.size())) {
    struct Level {
      Index w = 0, h = 0;
      std::vector<float> v;   // premultiplied by weight
      std::vector<float> wt;  // 0 (empty) .. 1
    };
    std::vector<Level> levels(1);
    levels[0].w = W;
    levels[0].h = H;
    levels[0].v.assign(static_cast<std::size_t>(W) * H * C, 0.0f);
    levels[0].wt.assign(static_cast<std::size_t>(W) * H, 0.0f);
    for (std::size_t i = 0; i < out.source.size(); ++i) {
      if (out.source[i] == 0) continue;
      levels[0].wt[i] = 1;
      for (Index c = 0; c < C; ++c) levels[0].v[i * C + c] = out.image.pixels[i * C + c];
    }
    while (levels.back().w > 1 || levels.back().h > 1) {
      const Level& f = levels.back();
      Level g;
      g.w = (f.w + 1) / 2;
      g.h = (f.h + 1) / 2;
      g.v.assign(static_cast<std::size_t>(g.w) * g.h * C, 0.0f);
      g.wt.assign(static_cast<std::size_t>(g.w) * g.h, 0.0f);
      for (Index y = 0; y < f.h; ++y)
        for (Index x = 0; x < f.w; ++x) {
          const std::size_t i = static_cast<std::size_t>(y) * f.w + x, j = static_cast<std::size_t>(y / 2) * g.w + x / 2;
          g.wt[j] += f.wt[i];
          for (Index c = 0; c < C; ++c) g.v[j * C + c] += f.v[i * C + c];
        }
      for (std::size_t j = 0; j < g.wt.size(); ++j) {  // a block is as full as its fullest share allows
        if (g.wt[j] <= 0) continue;
        const float s = std::min(1.0f, g.wt[j]) / g.wt[j];
        g.wt[j] *= s;
        for (Index c = 0; c < C; ++c) g.v[j * C + c] *= s;
      }
      levels.push_back(std::move(g));
    }
    // Push: from the coarsest level down, each texel short of full weight takes the rest from the
    // coarser level, interpolated bilinearly between its texel centres.
    for (std::size_t l = levels.size() - 1; l-- > 0;) {
      Level& f = levels[l];
      const Level& g = levels[l + 1];
      for (Index y = 0; y < f.h; ++y)
        for (Index x = 0; x < f.w; ++x) {
          const std::size_t i = static_cast<std::size_t>(y) * f.w + x;
          if (f.wt[i] >= 1) continue;
          const float gx = std::clamp((x + 0.5f) / 2 - 0.5f, 0.0f, static_cast<float>(g.w - 1));
          const float gy = std::clamp((y + 0.5f) / 2 - 0.5f, 0.0f, static_cast<float>(g.h - 1));
          const Index x0 = static_cast<Index>(gx), y0 = static_cast<Index>(gy);
          const Index x1 = std::min<Index>(x0 + 1, g.w - 1), y1 = std::min<Index>(y0 + 1, g.h - 1);
          const float ax = gx - x0, ay = gy - y0;
          const std::size_t q[4] = {static_cast<std::size_t>(y0) * g.w + x0, static_cast<std::size_t>(y0) * g.w + x1,
                                    static_cast<std::size_t>(y1) * g.w + x0, static_cast<std::size_t>(y1) * g.w + x1};
          const float a[4] = {(1 - ax) * (1 - ay), ax * (1 - ay), (1 - ax) * ay, ax * ay};
          float wsum = 0;
          float v[4] = {0, 0, 0, 0};
          for (int k = 0; k < 4; ++k) {
            wsum += a[k] * g.wt[q[k]];
            for (Index c = 0; c < C && c < 4; ++c) v[c] += a[k] * g.v[q[k] * C + c];
          }
          if (wsum <= 0) continue;
          const float rest = 1 - f.wt[i];
          for (Index c = 0; c < C && c < 4; ++c) f.v[i * C + c] += rest * v[c] / wsum;
          f.wt[i] = 1;
        }
    }
    for (std::size_t i = 0; i < out.source.size(); ++i) {
      if (out.source[i] != 0) continue;
      for (Index c = 0; c < C; ++c)
        out.image.pixels[i * C + c] = C <= 4 && levels[0].wt[i] > 0 ? levels[0].v[i * C + c] : static_cast<float>(mean[c]);
      out.source[i] = 3;
      ++out.mean_filled;
    }
  }
  return out;
}

}  // namespace furrow
