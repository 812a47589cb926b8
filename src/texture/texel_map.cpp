#include <furrow/core/error.h>
#include <furrow/texture/texel_map.h>

#include <furrow/core/detail/bilinear.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>

namespace furrow {
namespace {

constexpr Index kTile = 64;

struct UvTriangle {
  Index id;
  double x[3], y[3];  // pixel coordinates of the corners
};

}  // namespace

TexelMap::TexelMap(const Mesh& mesh, Index width, Index height, const TexelMapOptions& options)
    : width_(width), height_(height), vertex_count_(mesh.vertex_count()) {
  validate(mesh, "mesh for the texel map");
  require(mesh.has_uvs(), "the mesh has no texture coordinates; a texel map needs a UV layout");
  require(width >= 1 && height >= 1 && width <= 32768 && height <= 32768,
          "texture size must be 1 to 32768 texels per side; got " + std::to_string(width) + " x " + std::to_string(height));
  require(options.gutter >= 0, "gutter must be >= 0; got " + std::to_string(options.gutter));

  const std::vector<std::uint8_t> selected = material_faces(mesh, options.materials);

  // Fan triangulation of the selected faces, in UV pixel coordinates.
  std::vector<UvTriangle> uv;
  for (Index f = 0; f < mesh.face_count(); ++f) {
    if (!selected[static_cast<std::size_t>(f)]) continue;
    for_each_fan_triangle(mesh, f, [&](const std::array<Index, 3>& corners) {
      UvTriangle t;
      t.id = static_cast<Index>(triangles_.size());
      for (int k = 0; k < 3; ++k) {
        const Index uvi = mesh.face_uvs[corners[k]];
        t.x[k] = double(mesh.uvs(uvi, 0)) * width;
        t.y[k] = (1.0 - double(mesh.uvs(uvi, 1))) * height;
      }
      triangles_.push_back(corner_vertices(mesh, corners));
      corners_.push_back(corners);
      faces_.push_back(f);
      uv.push_back(t);
    });
  }

  const std::size_t n = static_cast<std::size_t>(width) * height;
  texels_.assign(n, TexelRef{-1, 0.0f, 0.0f});
  coverage_.assign(n, empty);

  // Bin triangles into tiles, then rasterise tiles in parallel; inside a tile triangles go in index
  // order and the first to cover a texel keeps it, so the result does not depend on scheduling.
  const Index tiles_x = (width + kTile - 1) / kTile, tiles_y = (height + kTile - 1) / kTile;
  std::vector<std::vector<Index>> bins(static_cast<std::size_t>(tiles_x) * tiles_y);
  for (const UvTriangle& t : uv) {
    const double xmin = std::min({t.x[0], t.x[1], t.x[2]}), xmax = std::max({t.x[0], t.x[1], t.x[2]});
    const double ymin = std::min({t.y[0], t.y[1], t.y[2]}), ymax = std::max({t.y[0], t.y[1], t.y[2]});
    if (xmax < 0 || ymax < 0 || xmin > width || ymin > height) continue;
    const Index tx0 = std::clamp<Index>(static_cast<Index>(std::floor(xmin / kTile)), 0, tiles_x - 1);
    const Index tx1 = std::clamp<Index>(static_cast<Index>(std::floor(xmax / kTile)), 0, tiles_x - 1);
    const Index ty0 = std::clamp<Index>(static_cast<Index>(std::floor(ymin / kTile)), 0, tiles_y - 1);
    const Index ty1 = std::clamp<Index>(static_cast<Index>(std::floor(ymax / kTile)), 0, tiles_y - 1);
    for (Index ty = ty0; ty <= ty1; ++ty)
      for (Index tx = tx0; tx <= tx1; ++tx) bins[static_cast<std::size_t>(ty) * tiles_x + tx].push_back(t.id);
  }
  tbb::parallel_for(std::size_t{0}, bins.size(), [&](std::size_t tile) {
    const Index tx = static_cast<Index>(tile % tiles_x), ty = static_cast<Index>(tile / tiles_x);
    const Index x_lo = tx * kTile, x_hi = std::min(width, x_lo + kTile);
    const Index y_lo = ty * kTile, y_hi = std::min(height, y_lo + kTile);
    for (Index id : bins[tile]) {
      const UvTriangle& t = uv[id];
      const double area = (t.x[1] - t.x[0]) * (t.y[2] - t.y[0]) - (t.x[2] - t.x[0]) * (t.y[1] - t.y[0]);
      if (!(std::abs(area) > 1e-18)) continue;  // zero-area UV triangle: covers nothing
      const double inv = 1.0 / area;
      const double xmin = std::min({t.x[0], t.x[1], t.x[2]}), xmax = std::max({t.x[0], t.x[1], t.x[2]});
      const double ymin = std::min({t.y[0], t.y[1], t.y[2]}), ymax = std::max({t.y[0], t.y[1], t.y[2]});
      const Index x0 = std::max<Index>(x_lo, static_cast<Index>(std::ceil(xmin - 0.5)));
      const Index x1 = std::min<Index>(x_hi - 1, static_cast<Index>(std::floor(xmax - 0.5)));
      const Index y0 = std::max<Index>(y_lo, static_cast<Index>(std::ceil(ymin - 0.5)));
      const Index y1 = std::min<Index>(y_hi - 1, static_cast<Index>(std::floor(ymax - 0.5)));
      for (Index y = y0; y <= y1; ++y) {
        const double py = y + 0.5;
        for (Index x = x0; x <= x1; ++x) {
          const std::size_t i = static_cast<std::size_t>(y) * width + x;
          if (texels_[i].triangle >= 0) continue;
          const double px = x + 0.5;
          // Barycentric coordinates of the texel centre.
          const double l1 = ((px - t.x[0]) * (t.y[2] - t.y[0]) - (t.x[2] - t.x[0]) * (py - t.y[0])) * inv;
          const double l2 = ((t.x[1] - t.x[0]) * (py - t.y[0]) - (px - t.x[0]) * (t.y[1] - t.y[0])) * inv;
          const double l0 = 1.0 - l1 - l2;
          constexpr double eps = -1e-9;
          if (l0 < eps || l1 < eps || l2 < eps) continue;
          texels_[i] = TexelRef{id, static_cast<float>(l1), static_cast<float>(l2)};
          coverage_[i] = inside;
        }
      }
    }
  });
  for (std::uint8_t c : coverage_) inside_count_ += c == inside;

  // Gutter: breadth-first from the islands, ring by ring; a gutter texel copies the surface point
  // of the texel that reached it (its nearest covered texel in 8-neighbour steps).
  if (options.gutter > 0) {
    std::vector<std::size_t> frontier;
    for (std::size_t i = 0; i < n; ++i) {
      if (coverage_[i] == inside) {
        const Index x = static_cast<Index>(i % width), y = static_cast<Index>(i / width);
        bool border = false;
        for (int dy = -1; dy <= 1 && !border; ++dy)
          for (int dx = -1; dx <= 1 && !border; ++dx) {
            const Index xx = x + dx, yy = y + dy;
            if (xx >= 0 && yy >= 0 && xx < width && yy < height &&
                coverage_[static_cast<std::size_t>(yy) * width + xx] == empty)
              border = true;
          }
        if (border) frontier.push_back(i);
      }
    }
    std::vector<std::size_t> next;
    for (Index ring = 0; ring < options.gutter && !frontier.empty(); ++ring) {
      next.clear();
      for (std::size_t i : frontier) {
        const Index x = static_cast<Index>(i % width), y = static_cast<Index>(i / width);
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const Index xx = x + dx, yy = y + dy;
            if (xx < 0 || yy < 0 || xx >= width || yy >= height) continue;
            const std::size_t j = static_cast<std::size_t>(yy) * width + xx;
            if (coverage_[j] != empty) continue;
            coverage_[j] = gutter;
            texels_[j] = texels_[i];
            next.push_back(j);
          }
      }
      frontier.swap(next);
    }
  }
  build_chunks();
}

void TexelMap::build_chunks() {
  const std::size_t n = texels_.size();
  const std::size_t chunks = (n + kChunkTexels - 1) / kChunkTexels;
  std::vector<std::vector<Index>> lists(chunks);
  tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
    auto& l = lists[c];
    const std::size_t begin = c * kChunkTexels, end = std::min(n, begin + kChunkTexels);
    Index last = -1;
    for (std::size_t i = begin; i < end; ++i) {
      if (texels_[i].triangle >= 0 && texels_[i].triangle != last) l.push_back(last = texels_[i].triangle);
    }
    std::sort(l.begin(), l.end());
    l.erase(std::unique(l.begin(), l.end()), l.end());
  });
  chunk_offsets_.assign(1, 0);
  chunk_triangles_.clear();
  for (const auto& l : lists) {
    chunk_triangles_.insert(chunk_triangles_.end(), l.begin(), l.end());
    chunk_offsets_.push_back(static_cast<Index>(chunk_triangles_.size()));
  }
}

void TexelMap::bake_scalar(const float* values, float* out, float fill) const {
  const std::size_t n = texels_.size();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 14), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      const Index t = texels_[i].triangle;
      if (t < 0) {
        out[i] = fill;
        continue;
      }
      const auto& v = triangles_[t];
      const float a = values[v[0]];
      out[i] = a + texels_[i].b1 * (values[v[1]] - a) + texels_[i].b2 * (values[v[2]] - a);
    }
  });
}

ImageF TexelMap::bake(const Eigen::Ref<const MatrixXfR>& values, float fill) const {
  require(values.rows() == vertex_count_, "bake: got values for " + std::to_string(values.rows()) +
                                              " vertices; the mesh has " + std::to_string(vertex_count_));
  require(values.cols() >= 1, "bake: values need at least one column");
  const Index C = static_cast<Index>(values.cols());
  ImageF img(height_, width_, C, ColorSpace::data);
  const std::size_t n = texels_.size();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 14), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      const Index t = texels_[i].triangle;
      float* o = img.pixels.data() + i * C;
      if (t < 0) {
        for (Index c = 0; c < C; ++c) o[c] = fill;
        continue;
      }
      const auto& v = triangles_[t];
      const float w1 = texels_[i].b1, w2 = texels_[i].b2;
      for (Index c = 0; c < C; ++c) {
        const float a = values(v[0], c);
        o[c] = a + w1 * (values(v[1], c) - a) + w2 * (values(v[2], c) - a);
      }
    }
  });
  return img;
}

std::size_t TexelMap::memory_bytes() const {
  return texels_.size() * (sizeof(TexelRef) + 1) + triangles_.size() * (2 * sizeof(std::array<Index, 3>) + sizeof(Index)) +
         (chunk_offsets_.size() + chunk_triangles_.size()) * sizeof(Index);
}

void sample_bilinear(const ImageF& image, float u, float v, float* out) {
  require(!image.empty(), "cannot sample an empty image");
  const detail::BilinearFootprint f = detail::bilinear_footprint(image.width, image.height, u, v);
  for (Index c = 0; c < image.channels; ++c) {
    const double a = image.at(f.y0, f.x0, c), b = image.at(f.y0, f.x1, c);
    const double cc = image.at(f.y1, f.x0, c), d = image.at(f.y1, f.x1, c);
    out[c] = static_cast<float>((a * (1 - f.tx) + b * f.tx) * (1 - f.ty) + (cc * (1 - f.tx) + d * f.tx) * f.ty);
  }
}

}  // namespace furrow
