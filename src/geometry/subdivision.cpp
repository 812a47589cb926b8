#include <furrow/core/error.h>
#include <furrow/geometry/normals.h>
#include <furrow/geometry/subdivision.h>
#include <furrow/geometry/topology.h>

#include <Eigen/Geometry>
#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <string>

namespace furrow {

namespace osd = OpenSubdiv::Far;
namespace sdc = OpenSubdiv::Sdc;

namespace {

// OpenSubdiv reports errors through process-wide callbacks (Far::SetErrorCallback), which Blender
// and other hosts own; furrow leaves them alone. It checks instead what OpenSubdiv's factory would
// reject (vertex and face valences above Vtr's limit; a mesh without vertices or faces is refused by
// validate()), so a refused topology is an InvalidInput naming the vertex or face.
constexpr int kOsdValenceLimit = (1 << 16) - 1;  // OpenSubdiv::Vtr::VALENCE_LIMIT

void check_osd_limits(const Mesh& base) {
  std::vector<int> faces_at(static_cast<std::size_t>(base.vertex_count()), 0);
  for (Index f = 0; f < base.face_count(); ++f) {
    const Index n = base.face_size(f);
    if (n > kOsdValenceLimit)
      throw InvalidInput("mesh to subdivide: face " + std::to_string(f) + " has " + std::to_string(n) +
                         " vertices; OpenSubdiv takes at most " + std::to_string(kOsdValenceLimit));
    for (Index k = 0; k < n; ++k) ++faces_at[static_cast<std::size_t>(base.face_vertices[base.face_offsets[f] + k])];
  }
  // A vertex has at most twice as many edges as faces (each face adds two edges at it).
  for (std::size_t v = 0; v < faces_at.size(); ++v) {
    if (2 * faces_at[v] > kOsdValenceLimit)
      throw InvalidInput("mesh to subdivide: vertex " + std::to_string(v) + " is in " + std::to_string(faces_at[v]) +
                         " faces; OpenSubdiv takes vertices of at most " + std::to_string(kOsdValenceLimit / 2));
  }
}

// Primvar types for Far::PrimvarRefiner: accumulate in double, store float32 at the end.
struct Point3 {
  double p[3];
  void Clear(void* = nullptr) { p[0] = p[1] = p[2] = 0.0; }
  void AddWithWeight(const Point3& s, float w) {
    p[0] += w * s.p[0];
    p[1] += w * s.p[1];
    p[2] += w * s.p[2];
  }
};
struct Point2 {
  double p[2];
  void Clear(void* = nullptr) { p[0] = p[1] = 0.0; }
  void AddWithWeight(const Point2& s, float w) {
    p[0] += w * s.p[0];
    p[1] += w * s.p[1];
  }
};

sdc::Options::VtxBoundaryInterpolation to_osd(BoundaryInterpolation b) {
  switch (b) {
    case BoundaryInterpolation::edges_only: return sdc::Options::VTX_BOUNDARY_EDGE_ONLY;
    case BoundaryInterpolation::edges_and_corners: return sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER;
  }
  throw InvalidInput("unknown boundary interpolation");
}

sdc::Options::FVarLinearInterpolation to_osd(UvInterpolation u) {
  switch (u) {
    case UvInterpolation::smooth: return sdc::Options::FVAR_LINEAR_NONE;
    case UvInterpolation::corners_only: return sdc::Options::FVAR_LINEAR_CORNERS_ONLY;
    case UvInterpolation::corners_plus1: return sdc::Options::FVAR_LINEAR_CORNERS_PLUS1;
    case UvInterpolation::corners_plus2: return sdc::Options::FVAR_LINEAR_CORNERS_PLUS2;
    case UvInterpolation::boundaries: return sdc::Options::FVAR_LINEAR_BOUNDARIES;
    case UvInterpolation::linear: return sdc::Options::FVAR_LINEAR_ALL;
  }
  throw InvalidInput("unknown UV interpolation");
}

struct NamedBoundary {
  const char* name;
  BoundaryInterpolation value;
};
constexpr NamedBoundary kBoundaryNames[] = {{"edges-only", BoundaryInterpolation::edges_only},
                                            {"edges-and-corners", BoundaryInterpolation::edges_and_corners}};
struct NamedUv {
  const char* name;
  UvInterpolation value;
};
constexpr NamedUv kUvNames[] = {{"smooth", UvInterpolation::smooth},
                                {"corners-only", UvInterpolation::corners_only},
                                {"corners-plus1", UvInterpolation::corners_plus1},
                                {"corners-plus2", UvInterpolation::corners_plus2},
                                {"boundaries", UvInterpolation::boundaries},
                                {"linear", UvInterpolation::linear}};

}  // namespace

BoundaryInterpolation parse_boundary_interpolation(const std::string& name) {
  for (const auto& n : kBoundaryNames) {
    if (name == n.name) return n.value;
  }
  if (name == "all") return BoundaryInterpolation::edges_only;            // Blender's name
  if (name == "keep-corners") return BoundaryInterpolation::edges_and_corners;  // Blender's name
  throw InvalidInput("unknown boundary interpolation '" + name +
                     "' (expected edges-only or edges-and-corners; Blender's all or keep-corners)");
}

const char* boundary_interpolation_name(BoundaryInterpolation b) {
  for (const auto& n : kBoundaryNames) {
    if (n.value == b) return n.name;
  }
  return "?";
}

UvInterpolation parse_uv_interpolation(const std::string& name) {
  for (const auto& n : kUvNames) {
    if (name == n.name) return n.value;
  }
  throw InvalidInput("unknown UV interpolation '" + name +
                     "' (expected smooth, corners-only, corners-plus1, corners-plus2, boundaries or linear)");
}

const char* uv_interpolation_name(UvInterpolation u) {
  for (const auto& n : kUvNames) {
    if (n.value == u) return n.name;
  }
  return "?";
}

void validate(const SubdivisionOptions& options) {
  require(options.level >= 0 && options.level <= kMaxSubdivisionLevel,
          "subdivision level " + std::to_string(options.level) + " is outside 0.." +
              std::to_string(kMaxSubdivisionLevel));
  bool known_b = false, known_u = false;
  for (const auto& n : kBoundaryNames) known_b |= n.value == options.boundary;
  for (const auto& n : kUvNames) known_u |= n.value == options.uv_interpolation;
  require(known_b, "subdivision boundary interpolation is not one of the enum's values");
  require(known_u, "subdivision UV interpolation is not one of the enum's values");
}

SubdivisionCounts subdivision_counts(const Mesh& mesh, int level) {
  validate(mesh);
  require(level >= 0 && level <= kMaxSubdivisionLevel,
          "subdivision level " + std::to_string(level) + " is outside 0.." + std::to_string(kMaxSubdivisionLevel));
  long long v = mesh.vertex_count(), f = mesh.face_count(), c = mesh.corner_count();
  long long e = build_edge_topology(mesh).edge_count();
  for (int l = 0; l < level; ++l) {
    const long long v1 = v + e + f;
    const long long e1 = 2 * e + c;  // each edge splits in two; an n-gon adds n inner edges
    const long long f1 = c;          // an n-gon becomes n quads
    v = v1;
    e = e1;
    f = f1;
    c = 4 * f1;
  }
  return {v, f, c};
}

struct Subdivider::Impl {
  std::unique_ptr<osd::TopologyRefiner> refiner;
  int level = 0;
  bool has_uvs = false;
};

Subdivider::~Subdivider() = default;
Subdivider::Subdivider(Subdivider&&) noexcept = default;
Subdivider& Subdivider::operator=(Subdivider&&) noexcept = default;

Subdivider::Subdivider(const Mesh& base, const SubdivisionOptions& options) : options_(options) {
  validate(base, "mesh to subdivide");
  validate(options);
  check_osd_limits(base);
  const SubdivisionCounts counts = subdivision_counts(base, options.level);
  constexpr long long kLimit = std::numeric_limits<Index>::max();
  if (counts.corners > kLimit || counts.vertices > kLimit) {
    throw InvalidInput("subdividing " + std::to_string(base.face_count()) + " faces " + std::to_string(options.level) +
                       " times makes " + std::to_string(counts.corners) +
                       " corners; furrow meshes hold fewer than 2^31 (choose a lower level)");
  }
  base_vertex_count_ = base.vertex_count();
  impl_ = std::make_unique<Impl>();
  impl_->level = options.level;
  impl_->has_uvs = base.has_uvs();

  std::vector<int> sizes(base.face_count());
  for (Index f = 0; f < base.face_count(); ++f) sizes[f] = base.face_size(f);
  osd::TopologyDescriptor desc;
  desc.numVertices = base.vertex_count();
  desc.numFaces = base.face_count();
  desc.numVertsPerFace = sizes.data();
  desc.vertIndicesPerFace = base.face_vertices.data();
  osd::TopologyDescriptor::FVarChannel uv_channel;
  if (base.has_uvs()) {
    uv_channel.numValues = static_cast<int>(base.uvs.rows());
    uv_channel.valueIndices = base.face_uvs.data();
    desc.numFVarChannels = 1;
    desc.fvarChannels = &uv_channel;
  }
  sdc::Options sdc_options;
  sdc_options.SetVtxBoundaryInterpolation(to_osd(options.boundary));
  sdc_options.SetFVarLinearInterpolation(to_osd(options.uv_interpolation));
  sdc_options.SetCreasingMethod(sdc::Options::CREASE_UNIFORM);
  sdc_options.SetTriangleSubdivision(sdc::Options::TRI_SUB_CATMARK);
  using Factory = osd::TopologyRefinerFactory<osd::TopologyDescriptor>;
  impl_->refiner.reset(Factory::Create(desc, Factory::Options(sdc::SCHEME_CATMARK, sdc_options)));
  if (!impl_->refiner) {
    // Not reached for a mesh check_osd_limits accepts; OpenSubdiv's own callback reported why.
    throw InvalidInput("OpenSubdiv rejects the mesh's topology (its error callback has the reason)");
  }
  if (options.level > 0) {
    osd::TopologyRefiner::UniformOptions uniform(options.level);
    uniform.orderVerticesFromFacesFirst = false;  // base vertex i stays vertex i
    uniform.fullTopologyInLastLevel = true;       // Limit() needs the last level's full topology
    impl_->refiner->RefineUniform(uniform);
  }

  // Faces, parents and materials of the last level.
  const osd::TopologyLevel& last = impl_->refiner->GetLevel(options.level);
  const Index nf = last.GetNumFaces();
  refined_.face_offsets.assign(1, 0);
  refined_.face_offsets.reserve(nf + 1);
  refined_.face_vertices.clear();
  refined_.face_vertices.reserve(static_cast<std::size_t>(counts.corners));
  for (Index f = 0; f < nf; ++f) {
    const auto fv = last.GetFaceVertices(f);
    for (int k = 0; k < fv.size(); ++k) refined_.face_vertices.push_back(fv[k]);
    refined_.face_offsets.push_back(static_cast<Index>(refined_.face_vertices.size()));
  }
  face_parent_.resize(nf);
  for (Index f = 0; f < nf; ++f) face_parent_[f] = f;
  for (int l = options.level; l >= 1; --l) {
    const osd::TopologyLevel& lv = impl_->refiner->GetLevel(l);
    for (Index f = 0; f < nf; ++f) face_parent_[f] = lv.GetFaceParentFace(face_parent_[f]);
  }
  if (!base.face_materials.empty()) {
    refined_.face_materials.resize(nf);
    for (Index f = 0; f < nf; ++f) refined_.face_materials[f] = base.face_materials[face_parent_[f]];
  }
  refined_.material_names = base.material_names;

  // Face-varying UVs, refined level by level (and moved to their limit when asked).
  if (base.has_uvs()) {
    const osd::PrimvarRefiner primvar(*impl_->refiner);
    std::vector<Point2> src(base.uvs.rows()), dst;
    for (Index i = 0; i < base.uvs.rows(); ++i) src[i] = {{base.uvs(i, 0), base.uvs(i, 1)}};
    for (int l = 1; l <= options.level; ++l) {
      dst.resize(impl_->refiner->GetLevel(l).GetNumFVarValues(0));
      Point2* d = dst.data();
      primvar.InterpolateFaceVarying(l, src.data(), d, 0);
      src.swap(dst);
    }
    if (options.limit_surface && options.level > 0) {
      dst.resize(src.size());
      Point2* d = dst.data();
      primvar.LimitFaceVarying(src.data(), d, 0);
      src.swap(dst);
    }
    refined_.uvs.resize(static_cast<Index>(src.size()), 2);
    for (std::size_t i = 0; i < src.size(); ++i) {
      refined_.uvs(static_cast<Index>(i), 0) = static_cast<float>(src[i].p[0]);
      refined_.uvs(static_cast<Index>(i), 1) = static_cast<float>(src[i].p[1]);
    }
    refined_.face_uvs.clear();
    refined_.face_uvs.reserve(refined_.face_vertices.size());
    for (Index f = 0; f < nf; ++f) {
      const auto fu = last.GetFaceFVarValues(f, 0);
      for (int k = 0; k < fu.size(); ++k) refined_.face_uvs.push_back(fu[k]);
    }
  }
  refined_.positions.resize(last.GetNumVertices(), 3);
  if (options.level == 0) refined_.positions = base.positions;
}

SubdividedMesh Subdivider::evaluate(PositionsRef positions) const {
  SubdividedMesh out;
  evaluate(positions, out);
  return out;
}

void Subdivider::evaluate(PositionsRef positions, SubdividedMesh& out) const {
  validate_positions(positions, base_vertex_count_, "positions to subdivide");
  const osd::TopologyRefiner& refiner = *impl_->refiner;
  const osd::PrimvarRefiner primvar(refiner);
  const int level = impl_->level;
  std::vector<Point3> src(positions.rows()), dst;
  for (Index i = 0; i < positions.rows(); ++i) src[i] = {{positions(i, 0), positions(i, 1), positions(i, 2)}};
  for (int l = 1; l <= level; ++l) {
    dst.resize(refiner.GetLevel(l).GetNumVertices());
    Point3* d = dst.data();
    primvar.Interpolate(l, src.data(), d);
    src.swap(dst);
  }
  const Index nv = static_cast<Index>(src.size());
  // Limit masks need quads (the refined levels); level 0 is the base mesh as it is.
  std::vector<Point3> limit, du, dv;
  if (level > 0) {
    limit.resize(nv);
    du.resize(nv);
    dv.resize(nv);
    Point3 *lp = limit.data(), *t1 = du.data(), *t2 = dv.data();
    primvar.Limit(src.data(), lp, t1, t2);
  }
  const std::vector<Point3>& final_points = (options_.limit_surface && level > 0) ? limit : src;

  // The topology is this subdivider's; only the positions and normals are new.
  out.mesh.face_offsets = refined_.face_offsets;
  out.mesh.face_vertices = refined_.face_vertices;
  out.mesh.uvs = refined_.uvs;
  out.mesh.face_uvs = refined_.face_uvs;
  out.mesh.face_materials = refined_.face_materials;
  out.mesh.material_names = refined_.material_names;
  out.face_parent = face_parent_;
  out.mesh.positions.resize(nv, 3);
  tbb::parallel_for(tbb::blocked_range<Index>(0, nv, 8192), [&](const tbb::blocked_range<Index>& r) {
    for (Index i = r.begin(); i < r.end(); ++i) {
      for (int k = 0; k < 3; ++k) out.mesh.positions(i, k) = static_cast<float>(final_points[i].p[k]);
    }
  });
  if (level == 0) {
    out.normals = angle_weighted_normals(out.mesh, out.mesh.positions);
    return;
  }
  // Limit normals: du x dv. OpenSubdiv's tangents follow the face's parametrisation, so for a
  // counter-clockwise face the cross product points out of its front side (tested on the cube and
  // the sphere). Where they degenerate, the angle-weighted normal of the refined faces takes over.
  out.normals.resize(nv, 3);
  std::atomic<bool> degenerate{false};
  tbb::parallel_for(tbb::blocked_range<Index>(0, nv, 8192), [&](const tbb::blocked_range<Index>& r) {
    for (Index i = r.begin(); i < r.end(); ++i) {
      const Eigen::Vector3d a(du[i].p[0], du[i].p[1], du[i].p[2]), b(dv[i].p[0], dv[i].p[1], dv[i].p[2]);
      const Eigen::Vector3d n = a.cross(b);
      const double len = n.norm();
      if (std::isfinite(len) && len > 0 && len > 1e-12 * (a.squaredNorm() + b.squaredNorm())) {
        out.normals.row(i) = (n / len).cast<float>().transpose();
      } else {
        out.normals.row(i).setConstant(std::numeric_limits<float>::quiet_NaN());
        degenerate = true;
      }
    }
  });
  if (degenerate) {
    const MatrixX3fR fallback = angle_weighted_normals(out.mesh, out.mesh.positions);
    for (Index i = 0; i < nv; ++i) {
      if (std::isnan(out.normals(i, 0))) out.normals.row(i) = fallback.row(i);
    }
  }
}

SubdividedMesh subdivide(const Mesh& mesh, const SubdivisionOptions& options) {
  return Subdivider(mesh, options).evaluate(mesh.positions);
}

namespace {

// The median, the mean of the two middle values for an even count; `values` is reordered.
double median_of(std::vector<double>& values) {
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  double median = values[mid];
  if (values.size() % 2 == 0) median = 0.5 * (median + *std::max_element(values.begin(), values.begin() + mid));
  return median;
}

}  // namespace

AutoLevel auto_subdivision_level(const Mesh& mesh, Index map_width, Index map_height, const AutoLevelOptions& options) {
  validate(mesh, "mesh");
  require(mesh.has_uvs(), "the mesh has no UVs: the subdivision level cannot follow a texture's density");
  require(map_width > 0 && map_height > 0, "map size " + std::to_string(map_width) + " x " +
                                               std::to_string(map_height) + " is not positive");
  require(std::isfinite(options.texels_per_edge) && options.texels_per_edge > 0,
          "texels per edge must be a positive number");
  require(options.max_level >= 0 && options.max_level <= kMaxSubdivisionLevel,
          "maximum subdivision level " + std::to_string(options.max_level) + " is outside 0.." +
              std::to_string(kMaxSubdivisionLevel));
  std::vector<char> selected(mesh.face_count(), options.materials.empty() ? 1 : 0);
  for (const std::string& name : options.materials) {
    const auto it = std::find(mesh.material_names.begin(), mesh.material_names.end(), name);
    require(it != mesh.material_names.end(), "material '" + name + "' is not in the mesh");
    const Index m = static_cast<Index>(it - mesh.material_names.begin());
    for (Index f = 0; f < mesh.face_count(); ++f) {
      if (!mesh.face_materials.empty() && mesh.face_materials[f] == m) selected[f] = 1;
    }
  }
  std::vector<double> lengths, lengths_3d;
  lengths.reserve(mesh.corner_count());
  lengths_3d.reserve(mesh.corner_count());
  for (Index f = 0; f < mesh.face_count(); ++f) {
    if (!selected[f]) continue;
    const Index b = mesh.face_offsets[f], n = mesh.face_size(f);
    for (Index k = 0; k < n; ++k) {
      const Index c0 = mesh.face_uvs[b + k], c1 = mesh.face_uvs[b + (k + 1) % n];
      const double du = (double(mesh.uvs(c1, 0)) - mesh.uvs(c0, 0)) * map_width;
      const double dv = (double(mesh.uvs(c1, 1)) - mesh.uvs(c0, 1)) * map_height;
      const double len = std::sqrt(du * du + dv * dv);
      if (len > 0) {
        lengths.push_back(len);
        const Index v0 = mesh.face_vertices[b + k], v1 = mesh.face_vertices[b + (k + 1) % n];
        lengths_3d.push_back((mesh.positions.row(v1) - mesh.positions.row(v0)).cast<double>().norm());
      }
    }
  }
  require(!lengths.empty(), "no face side of the selected faces has a non-zero UV length");
  const double median = median_of(lengths);
  AutoLevel r;
  r.median_edge_texels = median;
  r.median_edge_length = median_of(lengths_3d);
  r.sides_measured = static_cast<Index>(lengths.size());
  int level = 0;
  while (median / std::ldexp(1.0, level) > options.texels_per_edge && level < options.max_level) ++level;
  r.level = level;
  r.subdivided_edge_texels = median / std::ldexp(1.0, level);
  r.capped = r.subdivided_edge_texels > options.texels_per_edge;
  return r;
}

int image_subdivision_level(double edge_length, double pixels_per_unit, double pixels_per_edge, int max_level) {
  require(std::isfinite(edge_length) && edge_length > 0, "the edge length must be a positive number; found " + std::to_string(edge_length));
  require(std::isfinite(pixels_per_unit) && pixels_per_unit > 0,
          "the image's pixels per mesh unit must be a positive number; found " + std::to_string(pixels_per_unit));
  require(std::isfinite(pixels_per_edge) && pixels_per_edge > 0,
          "pixels per edge must be a positive number; found " + std::to_string(pixels_per_edge));
  require(max_level >= 0 && max_level <= kMaxSubdivisionLevel,
          "maximum subdivision level " + std::to_string(max_level) + " is outside 0.." + std::to_string(kMaxSubdivisionLevel));
  const double pixels = edge_length * pixels_per_unit;
  int level = 0;
  while (pixels / std::ldexp(1.0, level) > pixels_per_edge && level < max_level) ++level;
  return level;
}

}  // namespace furrow
