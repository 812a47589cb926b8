#include <furrow/core/error.h>
#include <furrow/geometry/displacement.h>

#include <furrow/core/detail/bilinear.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <string>

namespace furrow {

namespace {

std::vector<char> selected_faces(const Mesh& mesh, const std::vector<std::string>& materials) {
  std::vector<char> selected(mesh.face_count(), materials.empty() ? 1 : 0);
  for (const std::string& name : materials) {
    const auto it = std::find(mesh.material_names.begin(), mesh.material_names.end(), name);
    require(it != mesh.material_names.end(), "material '" + name + "' is not in the mesh");
    const Index m = static_cast<Index>(it - mesh.material_names.begin());
    for (Index f = 0; f < mesh.face_count(); ++f) {
      if (!mesh.face_materials.empty() && mesh.face_materials[f] == m) selected[f] = 1;
    }
  }
  return selected;
}

constexpr std::size_t kGrain = 4096;

}  // namespace

SeamRule parse_seam_rule(const std::string& name) {
  if (name == "mean") return SeamRule::mean;
  if (name == "first-corner") return SeamRule::first_corner;
  throw InvalidInput("unknown seam rule '" + name + "' (expected mean or first-corner)");
}

const char* seam_rule_name(SeamRule rule) { return rule == SeamRule::mean ? "mean" : "first-corner"; }

void validate(const DisplacementOptions& options) {
  require(std::isfinite(options.mid_level), "displacement mid-level must be finite");
  require(std::isfinite(options.scale), "displacement scale must be finite");
  require(options.seam_rule == SeamRule::mean || options.seam_rule == SeamRule::first_corner,
          "displacement seam rule is not one of the enum's values");
}

float sample_height(const ImageF& map, float u, float v) {
  const detail::BilinearFootprint f = detail::bilinear_footprint(map.width, map.height, u, v);
  const double a = map.at(f.y0, f.x0, 0), b = map.at(f.y0, f.x1, 0);
  const double c = map.at(f.y1, f.x0, 0), d = map.at(f.y1, f.x1, 0);
  return static_cast<float>((a * (1 - f.tx) + b * f.tx) * (1 - f.ty) + (c * (1 - f.tx) + d * f.tx) * f.ty);
}

void validate_height_map(const ImageF& map, const std::string& what) {
  require(!map.empty() && map.width > 0 && map.height > 0, what + " is empty");
  require(map.channels == 1, what + " has " + std::to_string(map.channels) + " channels; a height map has 1");
  require(map.pixels.size() == static_cast<std::size_t>(map.width) * map.height,
          what + " holds " + std::to_string(map.pixels.size()) + " values for " + std::to_string(map.width) + " x " +
              std::to_string(map.height) + " texels");
  // The first non-finite texel (lowest index), found in parallel.
  std::atomic<std::size_t> first_bad{map.pixels.size()};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, map.pixels.size(), 1 << 16),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i < r.end(); ++i) {
                        if (!std::isfinite(map.pixels[i])) {
                          std::size_t seen = first_bad.load();
                          while (i < seen && !first_bad.compare_exchange_weak(seen, i)) {
                          }
                          return;
                        }
                      }
                    });
  const std::size_t i = first_bad.load();
  if (i < map.pixels.size()) {
    throw InvalidInput(what + " texel (x " + std::to_string(i % map.width) + ", y " + std::to_string(i / map.width) +
                       ") is " + (std::isnan(map.pixels[i]) ? "NaN" : "infinite"));
  }
}

namespace {

void check_inputs(const Mesh& mesh, const ImageF& map, const DisplacementOptions& options) {
  validate(mesh, "mesh to displace");
  require(mesh.has_uvs(), "the mesh to displace has no UVs: the displacement map cannot be placed on it");
  validate_height_map(map);
  validate(options);
}

// vertex_heights on checked inputs.
VectorXf heights_of(const Mesh& mesh, const ImageF& map, const DisplacementOptions& options) {
  const std::vector<char> selected = selected_faces(mesh, options.materials);
  // Per vertex, its distinct corner UVs (a seam vertex has several; corners that share a UV index
  // count once). CSR built in corner order, so the first entry is the first corner's UV.
  const Index nv = mesh.vertex_count();
  std::vector<Index> count(nv + 1, 0);
  for (Index f = 0; f < mesh.face_count(); ++f) {
    if (!selected[f]) continue;
    for (Index c = mesh.face_offsets[f]; c < mesh.face_offsets[f + 1]; ++c) ++count[mesh.face_vertices[c] + 1];
  }
  for (Index v = 0; v < nv; ++v) count[v + 1] += count[v];
  std::vector<Index> uv_of(count[nv]), fill(count.begin(), count.end() - 1);
  for (Index f = 0; f < mesh.face_count(); ++f) {
    if (!selected[f]) continue;
    for (Index c = mesh.face_offsets[f]; c < mesh.face_offsets[f + 1]; ++c) uv_of[fill[mesh.face_vertices[c]]++] = mesh.face_uvs[c];
  }
  VectorXf heights(nv);
  const double mid = options.mid_level, scale = options.scale;
  const bool first_only = options.seam_rule == SeamRule::first_corner;
  tbb::parallel_for(tbb::blocked_range<Index>(0, nv, kGrain), [&](const tbb::blocked_range<Index>& r) {
    for (Index v = r.begin(); v < r.end(); ++v) {
      const Index b = count[v], e = count[v + 1];
      if (b == e) {
        heights[v] = 0.0f;
        continue;
      }
      double sum = 0;
      int n = 0;
      for (Index k = b; k < (first_only ? b + 1 : e); ++k) {
        const Index uv = uv_of[k];
        bool seen = false;
        for (Index j = b; j < k && !seen; ++j) seen = uv_of[j] == uv;
        if (seen) continue;
        sum += sample_height(map, mesh.uvs(uv, 0), mesh.uvs(uv, 1));
        ++n;
      }
      heights[v] = static_cast<float>((sum / n - mid) * scale);
    }
  });
  return heights;
}

}  // namespace

VectorXf vertex_heights(const Mesh& mesh, const ImageF& map, const DisplacementOptions& options) {
  check_inputs(mesh, map, options);
  return heights_of(mesh, map, options);
}

DisplacedMesh displace(const Mesh& mesh, PositionsRef normals, const ImageF& map, const DisplacementOptions& options) {
  check_inputs(mesh, map, options);
  require(normals.rows() == mesh.vertex_count(), "displacement needs one normal per vertex: the mesh has " +
                                                     std::to_string(mesh.vertex_count()) + " vertices, " +
                                                     std::to_string(normals.rows()) + " normals were given");
  for (Index v = 0; v < normals.rows(); ++v) {
    if (!normals.row(v).allFinite()) throw InvalidInput("normal of vertex " + std::to_string(v) + " is not finite");
  }
  DisplacedMesh out;
  out.heights = heights_of(mesh, map, options);
  out.mesh = mesh;
  const Index nv = mesh.vertex_count();
  tbb::parallel_for(tbb::blocked_range<Index>(0, nv, kGrain), [&](const tbb::blocked_range<Index>& r) {
    for (Index v = r.begin(); v < r.end(); ++v) {
      for (int k = 0; k < 3; ++k) {
        out.mesh.positions(v, k) =
            static_cast<float>(double(mesh.positions(v, k)) + double(out.heights[v]) * double(normals(v, k)));
      }
    }
  });
  for (Index v = 0; v < nv; ++v) {
    if (!out.mesh.positions.row(v).allFinite()) {
      throw InvalidInput("displaced vertex " + std::to_string(v) + " is not finite (height " +
                         std::to_string(out.heights[v]) + ")");
    }
  }
  out.normals = angle_weighted_normals(out.mesh, out.mesh.positions);
  return out;
}

DisplacedMesh displace(const SubdividedMesh& subdivided, const ImageF& map, const DisplacementOptions& options) {
  return displace(subdivided.mesh, subdivided.normals, map, options);
}

}  // namespace furrow
