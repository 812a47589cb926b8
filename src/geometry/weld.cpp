#include <furrow/core/error.h>
#include <furrow/geometry/weld.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <unordered_map>

namespace furrow {
namespace {

struct KeyHash {
  std::size_t operator()(const std::array<std::int64_t, 3>& k) const {
    std::uint64_t h = 1469598103934665603ull;
    for (std::int64_t x : k) h = (h ^ static_cast<std::uint64_t>(x)) * 1099511628211ull;
    return static_cast<std::size_t>(h);
  }
};

std::int64_t float_key(float x) {
  x += 0.0f;  // -0.0 -> +0.0
  return static_cast<std::int64_t>(std::bit_cast<std::uint32_t>(x));
}

template <typename Vec>
Vec unweld_impl(const WeldResult& weld, const Vec& welded) {
  require(welded.size() == static_cast<Eigen::Index>(weld.representative.size()),
          "welded values have " + std::to_string(welded.size()) + " entries; the welded mesh has " +
              std::to_string(weld.representative.size()) + " vertices");
  Vec out(weld.original_vertex_count());
  for (Index v = 0; v < weld.original_vertex_count(); ++v) out[v] = welded[weld.to_welded[v]];
  return out;
}

}  // namespace

WeldResult weld_by_position(const Mesh& mesh, float tolerance) {
  validate(mesh, "mesh to weld");
  require(std::isfinite(tolerance) && tolerance >= 0.0f,
          "weld tolerance must be finite and >= 0; found " + std::to_string(tolerance));
  const Index nv = mesh.vertex_count();
  WeldResult r;
  r.to_welded.resize(nv);
  std::unordered_map<std::array<std::int64_t, 3>, std::vector<Index>, KeyHash> cells;
  cells.reserve(static_cast<std::size_t>(nv));

  for (Index v = 0; v < nv; ++v) {
    const float x = mesh.positions(v, 0), y = mesh.positions(v, 1), z = mesh.positions(v, 2);
    Index found = -1;
    if (tolerance == 0.0f) {
      auto& bucket = cells[{float_key(x), float_key(y), float_key(z)}];
      if (!bucket.empty()) found = bucket.front();
      else bucket.push_back(static_cast<Index>(r.representative.size()));
    } else {
      const std::array<std::int64_t, 3> c = {static_cast<std::int64_t>(std::floor(x / tolerance)),
                                             static_cast<std::int64_t>(std::floor(y / tolerance)),
                                             static_cast<std::int64_t>(std::floor(z / tolerance))};
      const double tol2 = double(tolerance) * tolerance;
      for (int dx = -1; dx <= 1 && found < 0; ++dx)
        for (int dy = -1; dy <= 1 && found < 0; ++dy)
          for (int dz = -1; dz <= 1 && found < 0; ++dz) {
            auto it = cells.find({c[0] + dx, c[1] + dy, c[2] + dz});
            if (it == cells.end()) continue;
            for (Index w : it->second) {
              const Index o = r.representative[w];
              const double ex = double(mesh.positions(o, 0)) - x, ey = double(mesh.positions(o, 1)) - y,
                           ez = double(mesh.positions(o, 2)) - z;
              if (ex * ex + ey * ey + ez * ez <= tol2 && (found < 0 || w < found)) found = w;
            }
          }
      if (found < 0) cells[c].push_back(static_cast<Index>(r.representative.size()));
    }
    if (found < 0) {
      found = static_cast<Index>(r.representative.size());
      r.representative.push_back(v);
    }
    r.to_welded[v] = found;
  }

  r.mesh = mesh;
  r.mesh.positions.resize(static_cast<Eigen::Index>(r.representative.size()), 3);
  for (std::size_t w = 0; w < r.representative.size(); ++w) {
    r.mesh.positions.row(static_cast<Eigen::Index>(w)) = mesh.positions.row(r.representative[w]);
  }
  for (Index& c : r.mesh.face_vertices) c = r.to_welded[c];
  return r;
}

MatrixX3fR weld_positions(const WeldResult& weld, PositionsRef original) {
  require(original.rows() == weld.original_vertex_count(),
          "frame has " + std::to_string(original.rows()) + " vertices; the unwelded mesh has " +
              std::to_string(weld.original_vertex_count()));
  MatrixX3fR out(static_cast<Eigen::Index>(weld.representative.size()), 3);
  for (std::size_t w = 0; w < weld.representative.size(); ++w) {
    out.row(static_cast<Eigen::Index>(w)) = original.row(weld.representative[w]);
  }
  return out;
}

VectorXd unweld_values(const WeldResult& weld, const VectorXd& welded) { return unweld_impl(weld, welded); }

TensionResult unweld_tension(const WeldResult& weld, const TensionResult& w) {
  TensionResult r;
  r.tension = unweld_impl(weld, w.tension);
  r.stretch = unweld_impl(weld, w.stretch);
  r.compress = unweld_impl(weld, w.compress);
  r.merged = unweld_impl(weld, w.merged);
  r.w_stretch = unweld_impl(weld, w.w_stretch);
  r.w_compress = unweld_impl(weld, w.w_compress);
  r.in_stretch = unweld_impl(weld, w.in_stretch);
  r.in_compress = unweld_impl(weld, w.in_compress);
  r.in_mask = unweld_impl(weld, w.in_mask);
  return r;
}

std::vector<Index> weld_vertex_mask(const WeldResult& weld, const std::vector<Index>& original_mask) {
  std::vector<char> in(weld.representative.size(), 0);
  for (std::size_t k = 0; k < original_mask.size(); ++k) {
    const Index v = original_mask[k];
    require(v >= 0 && v < weld.original_vertex_count(), [&] {
      return "vertex mask entry " + std::to_string(k) + " is vertex " + std::to_string(v) + "; the mesh has " +
             std::to_string(weld.original_vertex_count()) + " vertices";
    });
    in[weld.to_welded[v]] = 1;
  }
  std::vector<Index> out;
  for (std::size_t w = 0; w < in.size(); ++w) {
    if (in[w]) out.push_back(static_cast<Index>(w));
  }
  return out;
}
VectorXf unweld_values(const WeldResult& weld, const VectorXf& welded) { return unweld_impl(weld, welded); }

}  // namespace furrow
