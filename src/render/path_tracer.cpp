#include <furrow/render/path_tracer.h>
#include <furrow/core/detail/constants.h>

#include <furrow/core/error.h>
#include <furrow/core/hash.h>
#include <furrow/geometry/displacement.h>
#include <furrow/geometry/normals.h>
#include <furrow/render/hair_bsdf.h>

#include <embree3/rtcore.h>
#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "../detail/embree_errors.h"

namespace furrow {
namespace {
using detail::kPi;
using Vec3 = Eigen::Vector3d;

// ---- random numbers: PCG32 (O'Neill), seeded per pixel by SplitMix64 --------------------------------

class Pcg32 {
public:
  Pcg32(std::uint64_t seed, std::uint64_t stream) : inc_((stream << 1u) | 1u) {
    next();
    state_ += seed;
    next();
  }
  std::uint32_t next() {
    const std::uint64_t old = state_;
    state_ = old * 6364136223846793005ull + inc_;
    const auto xorshifted = static_cast<std::uint32_t>(((old >> 18u) ^ old) >> 27u);
    const auto rot = static_cast<std::uint32_t>(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
  }
  double uniform() { return next() * (1.0 / 4294967296.0); }  // [0, 1)

private:
  std::uint64_t state_ = 0;
  std::uint64_t inc_;
};

// ---- quasi-random samples: Owen-scrambled Sobol (0,2)-sequence pairs, decorrelated per dimension
// pair by shuffling the sample index (Burley 2020, "Practical Hash-based Owen Scrambling") --------
std::uint32_t reverse_bits(std::uint32_t x) {
  x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
  x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
  x = ((x >> 4) & 0x0F0F0F0Fu) | ((x & 0x0F0F0F0Fu) << 4);
  x = ((x >> 8) & 0x00FF00FFu) | ((x & 0x00FF00FFu) << 8);
  return (x >> 16) | (x << 16);
}
std::uint32_t laine_karras(std::uint32_t x, std::uint32_t seed) {
  x += seed;
  x ^= x * 0x6c50b47cu;
  x ^= x * 0xb82f1e52u;
  x ^= x * 0xc7afe638u;
  x ^= x * 0x8d22f6e6u;
  return x;
}
std::uint32_t owen_scramble(std::uint32_t x, std::uint32_t seed) {
  return reverse_bits(laine_karras(reverse_bits(x), seed));
}
std::uint32_t sobol_dim1(std::uint32_t i) {  // the second Sobol dimension (direction numbers 1, 3, 5, 15, ...)
  std::uint32_t r = 0;
  for (std::uint32_t v = 1u << 31; i; i >>= 1, v ^= v >> 1)
    if (i & 1u) r ^= v;
  return r;
}
std::uint32_t hash32(std::uint64_t a, std::uint64_t b) { return static_cast<std::uint32_t>(splitmix64(a ^ splitmix64(b)) >> 32); }

// The scrambling seeds of one pixel's stratified pairs: three per pair (the index shuffle and one per
// coordinate), the same for every sample of the pixel, so computed once per pixel.
struct PixelScramble {
  static constexpr int kStratifiedBounces = 3;
  static constexpr int kPairs = 1 + 2 * kStratifiedBounces;
  explicit PixelScramble(std::uint64_t pixel_seed) : seed(pixel_seed) {
    for (int k = 0; k < 3 * kPairs; ++k) hashes[k] = hash32(pixel_seed, k);
  }
  std::uint64_t seed;
  std::array<std::uint32_t, 3 * kPairs> hashes{};
};

// The random numbers of one camera sample: stratified pairs for the pixel and the first bounces,
// PCG32 for the rest. Pure function of (pixel seed, sample index).
class Sampler {
public:
  Sampler(const PixelScramble& scramble, std::uint32_t index)
      : scramble_(scramble), index_(index), rng_(splitmix64(scramble.seed ^ (0xA5A5A5A5ull + index)), index) {}
  /// The pair `dim`: 0 = the pixel, then per bounce (for the first kStratifiedBounces) the light sample
  /// and the BSDF sample.
  void pair(int dim, double& a, double& b) {
    if (dim >= kPairs) {
      a = rng_.uniform();
      b = rng_.uniform();
      return;
    }
    const std::uint32_t* h = &scramble_.hashes[3 * dim];
    const std::uint32_t i = owen_scramble(index_, h[0]);
    a = owen_scramble(reverse_bits(i), h[1]) * (1.0 / 4294967296.0);
    b = owen_scramble(sobol_dim1(i), h[2]) * (1.0 / 4294967296.0);
  }
  double uniform() { return rng_.uniform(); }
  static constexpr int kPairs = PixelScramble::kPairs;

private:
  const PixelScramble& scramble_;
  std::uint32_t index_;
  Pcg32 rng_;
};

double luminance(const Vec3& c) { return 0.2126 * c.x() + 0.7152 * c.y() + 0.0722 * c.z(); }

// Exact dielectric Fresnel reflectance for cosine `cosi` and relative index `eta` (as Cycles computes it).
double fresnel_dielectric(double cosi, double eta) {
  const double c = std::abs(cosi);
  double g = eta * eta - 1 + c * c;
  if (g <= 0) return 1.0;
  g = std::sqrt(g);
  const double a = (g - c) / (g + c);
  const double b = (c * (g + c) - 1) / (c * (g - c) + 1);
  return 0.5 * a * a * (1 + b * b);
}

// Orthonormal basis around unit n (Duff et al. 2017).
void basis(const Vec3& n, Vec3& t, Vec3& b) {
  const double sign = std::copysign(1.0, n.z());
  const double a = -1.0 / (sign + n.z());
  const double bb = n.x() * n.y() * a;
  t = Vec3(1.0 + sign * n.x() * n.x() * a, sign * bb, -sign * n.x());
  b = Vec3(bb, sign + n.y() * n.y() * a, -n.y());
}

double ggx_d(double cos_h, double a2) {
  const double c2 = cos_h * cos_h;
  const double d = c2 * (a2 - 1) + 1;
  return a2 / (kPi * d * d);
}
double ggx_g1(double cos_v, double a2) {
  const double c2 = cos_v * cos_v;
  const double tan2 = std::max(0.0, 1 - c2) / std::max(c2, 1e-300);
  return 2.0 / (1.0 + std::sqrt(1.0 + a2 * tan2));
}

struct Shading {
  Vec3 p, ng, ns;     // point, geometric and BSDF normals (both facing the incoming ray's origin)
  bool front = true;  // the ray arrives on the side the triangle's winding faces (counter-clockwise)
  Vec3 n_truth;       // the interpolated normal facing the viewer: the ground-truth normal
  Vec3 albedo;
  double alpha2 = 0;  // GGX alpha^2
  double spec_weight = 0;  // w = specular x F(n.wo)
  double spec_prob = 0;    // probability of sampling the glossy lobe
};

// BSDF value (times nothing) and pdf of sampling wi from wo.
void eval_bsdf(const Shading& s, const Vec3& wo, const Vec3& wi, Vec3& f, double& pdf) {
  const double cos_o = s.ns.dot(wo), cos_i = s.ns.dot(wi);
  f.setZero();
  pdf = 0;
  if (cos_o <= 0 || cos_i <= 0) return;
  f = (1 - s.spec_weight) * s.albedo / kPi;
  double pdf_spec = 0;
  if (s.spec_weight > 0) {
    const Vec3 h = (wo + wi).normalized();
    const double cos_h = std::max(0.0, s.ns.dot(h));
    const double d = ggx_d(cos_h, s.alpha2);
    const double g1_o = ggx_g1(cos_o, s.alpha2);
    f += Vec3::Constant(s.spec_weight * d * g1_o * ggx_g1(cos_i, s.alpha2) / (4 * cos_o * cos_i));
    // visible normals (sample_bsdf): pdf(h) = G1(wo) max(0, wo.h) D(h) / cos_o, and dwi = 4 wo.h dh
    pdf_spec = g1_o * d / (4 * cos_o);
  }
  pdf = s.spec_prob * pdf_spec + (1 - s.spec_prob) * cos_i / kPi;
}

// Samples wi from one stratified pair (u1, u2): u1 picks the lobe and is stretched back over [0, 1)
// within it (as Cycles picks closures), so each lobe's directions keep the pair's stratification.
bool sample_bsdf(const Shading& s, const Vec3& wo, double u1, double u2, Vec3& wi, Vec3& f, double& pdf) {
  Vec3 t, b;
  basis(s.ns, t, b);
  const bool glossy = u1 < s.spec_prob;
  u1 = glossy ? u1 / s.spec_prob : (u1 - s.spec_prob) / (1 - s.spec_prob);
  u1 = std::clamp(u1, 0.0, 1.0 - 1e-12);
  if (glossy) {
    // GGX's distribution of visible normals (Heitz 2018), as Cycles samples it: f cos / pdf of the lobe
    // is then F G1(wi) <= F, where sampling D(h) cos(h) alone has G / cos_o, large at grazing views.
    const double alpha = std::sqrt(s.alpha2);
    const Vec3 vl(wo.dot(t), wo.dot(b), wo.dot(s.ns));
    const Vec3 vh = Vec3(alpha * vl.x(), alpha * vl.y(), vl.z()).normalized();
    const double lensq = vh.x() * vh.x() + vh.y() * vh.y();
    const Vec3 t1 = lensq > 0 ? Vec3(Vec3(-vh.y(), vh.x(), 0) / std::sqrt(lensq)) : Vec3(1, 0, 0);
    const Vec3 t2 = vh.cross(t1);
    const double r = std::sqrt(u1), phi = 2 * kPi * u2;
    const double p1 = r * std::cos(phi);
    const double sh = 0.5 * (1 + vh.z());
    const double p2 = (1 - sh) * std::sqrt(std::max(0.0, 1 - p1 * p1)) + sh * r * std::sin(phi);
    const Vec3 nh = p1 * t1 + p2 * t2 + std::sqrt(std::max(0.0, 1 - p1 * p1 - p2 * p2)) * vh;
    const Vec3 hl = Vec3(alpha * nh.x(), alpha * nh.y(), std::max(0.0, nh.z())).normalized();
    const Vec3 h = hl.x() * t + hl.y() * b + hl.z() * s.ns;
    wi = 2 * wo.dot(h) * h - wo;
  } else {
    const double r = std::sqrt(u1), phi = 2 * kPi * u2;
    wi = (r * std::cos(phi)) * t + (r * std::sin(phi)) * b + std::sqrt(std::max(0.0, 1 - u1)) * s.ns;
  }
  eval_bsdf(s, wo, wi, f, pdf);
  return pdf > 0;
}

// The shading normal the BSDF uses: `ns` bent towards `ng`, within their plane, just enough that the
// mirror reflection of `wo` leaves the surface at least min(0.9 ng.wo, 0.01) above it. This is Cycles'
// rule (ensure_valid_reflection, applied to every closure's normal): an interpolated normal at a
// grazing view would otherwise reflect into the surface and lose the rim's highlight.
Vec3 valid_reflection_normal(const Vec3& ng, const Vec3& wo, const Vec3& ns) {
  const double threshold = std::min(0.9 * ng.dot(wo), 0.01);
  if ((2 * ns.dot(wo) * ns - wo).dot(ng) >= threshold) return ns;
  // In the frame (x, z) with z = ng and ns in the x-z plane, a unit normal (sqrt(1 - nz^2), nz) whose
  // reflection of wo = (ix, iz) has height `threshold` satisfies a quadratic in nz^2.
  const Vec3 tangent = ns - ns.dot(ng) * ng;
  const double tlen = tangent.norm();
  if (tlen < 1e-12) return ng;
  const Vec3 x = tangent / tlen;
  const double ix = wo.dot(x), iz = wo.dot(ng);
  const double a = ix * ix + iz * iz;
  if (a <= 0) return ng;
  const double b = std::sqrt(std::max(0.0, ix * ix * (a - threshold * threshold)));
  const double c = iz * threshold + a;
  const double roots[2] = {0.5 * (c + b) / a, 0.5 * (c - b) / a};
  // Of the roots that are unit normals, the one whose reflection points up (the shallower if both do:
  // it is nearer the original normal); if neither reflection points up, the first unit root, as
  // Cycles keeps; if no root is a unit normal, ng.
  double best_nz2 = -1, best_height = 0, first_unit = -1;
  for (const double nz2 : roots) {
    if (!(nz2 > 1e-5 && nz2 <= 1 + 1e-5)) continue;
    if (first_unit < 0) first_unit = nz2;
    const double nx = std::sqrt(std::max(0.0, 1 - nz2)), nz = std::sqrt(std::min(nz2, 1.0));
    const double height = 2 * (nx * ix + nz * iz) * nz - iz;  // the reflection's z
    if (height >= 1e-5 && (best_nz2 < 0 || height < best_height)) {
      best_nz2 = nz2;
      best_height = height;
    }
  }
  if (best_nz2 < 0) best_nz2 = first_unit;
  if (best_nz2 < 0) return ng;
  const double nx = std::sqrt(std::max(0.0, 1 - best_nz2)), nz = std::sqrt(std::min(best_nz2, 1.0));
  return (nx * x + nz * ng).normalized();
}

Vec3 sample_texture(const ImageF& img, double u, double v) {
  const double fx = u * img.width - 0.5;
  const double fy = (1.0 - v) * img.height - 0.5;
  const double x0f = std::floor(fx), y0f = std::floor(fy);
  const double tx = fx - x0f, ty = fy - y0f;
  auto wrap = [](long long i, Index n) { return static_cast<Index>(((i % n) + n) % n); };
  const Index x0 = wrap(static_cast<long long>(x0f), img.width), x1 = wrap(static_cast<long long>(x0f) + 1, img.width);
  const Index y0 = wrap(static_cast<long long>(y0f), img.height), y1 = wrap(static_cast<long long>(y0f) + 1, img.height);
  auto px = [&](Index y, Index x) {
    return Vec3(img.at(y, x, 0), img.at(y, x, 1), img.at(y, x, 2));
  };
  return (1 - ty) * ((1 - tx) * px(y0, x0) + tx * px(y0, x1)) + ty * ((1 - tx) * px(y1, x0) + tx * px(y1, x1));
}

double power_heuristic(double a, double b) {
  const double a2 = a * a, b2 = b * b;
  return a2 + b2 > 0 ? a2 / (a2 + b2) : 0.0;
}
}  // namespace

const char* segment_class_name(SegmentClass c) {
  switch (c) {
    case SegmentClass::background: return "background";
    case SegmentClass::skin: return "skin";
    case SegmentClass::nose: return "nose";
    case SegmentClass::right_eye: return "right_eye";
    case SegmentClass::left_eye: return "left_eye";
    case SegmentClass::right_brow: return "right_brow";
    case SegmentClass::left_brow: return "left_brow";
    case SegmentClass::right_ear: return "right_ear";
    case SegmentClass::left_ear: return "left_ear";
    case SegmentClass::mouth_interior: return "mouth_interior";
    case SegmentClass::top_lip: return "top_lip";
    case SegmentClass::bottom_lip: return "bottom_lip";
    case SegmentClass::neck: return "neck";
    case SegmentClass::hair: return "hair";
    case SegmentClass::beard: return "beard";
    case SegmentClass::clothing: return "clothing";
    case SegmentClass::glasses: return "glasses";
    case SegmentClass::headwear: return "headwear";
    case SegmentClass::facewear: return "facewear";
    case SegmentClass::ignore: return "ignore";
  }
  return "unknown";
}

namespace {
// Embree's occlusion filter of the transmissive geometry: shadow rays pass through it.
void pass_shadow_rays(const RTCFilterFunctionNArguments* args) {
  for (unsigned i = 0; i < args->N; ++i) args->valid[i] = 0;
}

// Which strands a query meets: none (the public queries), all (a path's rays) or those of materials
// in the ground truth (StrandMaterial::ground_truth: the per-pixel ground truth and landmark visibility).
enum class StrandMode : std::uint8_t { none, all, ground_truth };

// The context of a query, passed to the strands' filter: the mode and the strand a path's ray leaves,
// which it does not meet again. `base` first: Embree hands the filter the base's address.
struct StrandContext {
  RTCIntersectContext base;
  StrandMode mode = StrandMode::none;
  Index skip_strand = -1;
};

// Ray masks: where Embree supports them (Debian's does), a query skips the geometries it does not
// meet without calling the filter; the filter below gives the same answer without them.
constexpr unsigned kSurfaceMask = 0x1, kStrandMask = 0x2, kTruthMask = 0x4;
unsigned ray_mask(StrandMode m) {
  switch (m) {
    case StrandMode::none: return kSurfaceMask;
    case StrandMode::ground_truth: return kSurfaceMask | kTruthMask;
    case StrandMode::all: break;
  }
  return kSurfaceMask | kStrandMask | kTruthMask;
}

}  // namespace

// The strands' filter's data (one per strand geometry): per segment (its primitive ID) its strand,
// per strand whether it is in the ground truth. (Outside the anonymous namespace: RenderScene::Impl
// holds it.)
struct StrandFilterData {
  const Index* segment_strand = nullptr;
  const std::uint8_t* strand_ground_truth = nullptr;
};

namespace {
void filter_strands(const RTCFilterFunctionNArguments* args) {
  const auto* ctx = reinterpret_cast<const StrandContext*>(args->context);
  const auto* data = static_cast<const StrandFilterData*>(args->geometryUserPtr);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    const Index strand = data->segment_strand[RTCHitN_primID(args->hit, args->N, i)];
    const bool keep = ctx->mode == StrandMode::all ||
                      (ctx->mode == StrandMode::ground_truth && data->strand_ground_truth[strand] != 0);
    if (!keep || strand == ctx->skip_strand) args->valid[i] = 0;
  }
}
}  // namespace

struct RenderScene::Impl {
  detail::EmbreeErrors errors;  // before the device: outlives it
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<std::array<Index, 3>> tri_vertices;
  std::vector<std::array<Index, 3>> tri_corners;
  std::vector<Index> tri_face;
  std::vector<Index> tri_material;
  std::vector<SegmentClass> tri_segment;
  MatrixX3fR positions;
  MatrixX3fR normals;
  MatrixX2fR uvs;
  std::vector<Index> face_uvs;
  std::vector<SurfaceMaterial> materials;
  double extent = 1.0;
  // Triangles [0, opaque) are Embree geometry 0; [opaque, size) the transmissive ones, geometry 1,
  // which shadow rays pass through (its occlusion filter rejects every hit).
  std::size_t opaque = 0;
  // Strands, Embree geometry 2: every group's points (x, y, z, radius), per segment its first point,
  // its strand (over all groups) and per strand its group and absorption sigma_a.
  Eigen::Matrix<float, Eigen::Dynamic, 4, Eigen::RowMajor> strand_points;
  std::vector<Index> segment_point, segment_strand;
  std::vector<Index> strand_group;
  std::vector<Eigen::Vector3d> strand_sigma_a;
  std::vector<StrandMaterial> strand_materials;
  std::vector<HairBsdfParameters> strand_params;  // per group: its BSDF with the group's sigma_a
  std::vector<std::uint8_t> strand_ground_truth;
  std::size_t truth_segments_begin = 0;  // segments [0, begin) are geometry 2, [begin, size) geometry 3
  StrandFilterData filter_data[2];

  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

RenderScene::RenderScene(const Mesh& mesh, std::vector<SurfaceMaterial> materials, const MatrixX3fR& vertex_normals,
                         std::vector<SegmentClass> face_segments, std::vector<StrandGroup> strands)
    : impl_(std::make_unique<Impl>()) {
  validate(mesh, "render mesh");
  const std::size_t expected = mesh.material_names.empty() ? 1 : mesh.material_names.size();
  require(materials.size() == expected, "render scene: the mesh has " + std::to_string(expected) +
                                            " material(s), " + std::to_string(materials.size()) + " given");
  for (const SurfaceMaterial& m : materials) {
    const std::string what = "render material '" + m.name + "'";
    require(m.albedo.allFinite() && m.albedo.minCoeff() >= 0 && m.albedo.maxCoeff() <= 1,
            what + ": albedo must be in [0, 1]");
    require(std::isfinite(m.roughness) && m.roughness >= 0 && m.roughness <= 1, what + ": roughness must be in [0, 1]");
    require(std::isfinite(m.ior) && m.ior > 1 && m.ior < 10, what + ": ior must be in (1, 10)");
    require(std::isfinite(m.specular) && m.specular >= 0 && m.specular <= 1, what + ": specular must be in [0, 1]");
    if (m.albedo_map) {
      require(!m.albedo_map->empty() && (m.albedo_map->channels == 3 || m.albedo_map->channels == 4),
              what + ": the albedo map must be a non-empty RGB or RGBA image");
      require(m.albedo_map->color_space == ColorSpace::linear, what + ": the albedo map must be linear RGB");
      require(mesh.has_uvs(), what + ": has an albedo map but the mesh has no UVs");
    }
    if (m.bump_map) {
      validate_height_map(*m.bump_map, what + "'s bump map");
      require(std::isfinite(m.bump_scale), what + ": the bump scale must be finite");
      require(mesh.has_uvs(), what + ": has a bump map but the mesh has no UVs");
    }
  }
  require(face_segments.empty() || face_segments.size() == static_cast<std::size_t>(mesh.face_count()),
          "render scene: " + std::to_string(face_segments.size()) + " face classes given for " +
              std::to_string(mesh.face_count()) + " faces");
  Impl& s = *impl_;
  s.materials = std::move(materials);
  s.positions = mesh.positions;
  if (vertex_normals.rows() == 0) {
    s.normals = angle_weighted_normals(mesh, mesh.positions);
  } else {
    require(vertex_normals.rows() == mesh.vertex_count(), "render scene: " + std::to_string(vertex_normals.rows()) +
                                                              " vertex normals for " +
                                                              std::to_string(mesh.vertex_count()) + " vertices");
    require(vertex_normals.allFinite(), "render scene: vertex normals must be finite");
    s.normals = vertex_normals;
  }
  s.uvs = mesh.uvs;
  s.face_uvs = mesh.face_uvs;

  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  std::vector<Index> opaque_faces, transmissive_faces;
  for (Index f = 0; f < mesh.face_count(); ++f) {
    const Index mat = mesh.face_materials.empty() ? 0 : mesh.face_materials[f];
    require(mat >= 0 && static_cast<std::size_t>(mat) < s.materials.size(),
            [&] { return "render scene: face " + std::to_string(f) + " has material " + std::to_string(mat); });
    if (!s.materials[mat].visible) continue;
    (s.materials[mat].transmissive ? transmissive_faces : opaque_faces).push_back(f);
    for (Index c = mesh.face_offsets[f]; c < mesh.face_offsets[f + 1]; ++c) {
      const Eigen::Vector3d p = mesh.positions.row(mesh.face_vertices[c]).cast<double>();
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  const auto add_triangles = [&](const std::vector<Index>& faces) {
    for (const Index f : faces) {
      const Index mat = mesh.face_materials.empty() ? 0 : mesh.face_materials[f];
      const SegmentClass seg = face_segments.empty() ? s.materials[mat].segment : face_segments[f];
      for_each_fan_triangle(mesh, f, [&](const std::array<Index, 3>& c) {
        s.tri_vertices.push_back(corner_vertices(mesh, c));
        s.tri_corners.push_back(c);
        s.tri_face.push_back(f);
        s.tri_material.push_back(mat);
        s.tri_segment.push_back(seg);
      });
    }
  };
  add_triangles(opaque_faces);
  s.opaque = s.tri_vertices.size();
  add_triangles(transmissive_faces);
  require(!s.tri_vertices.empty(), "render scene: no visible faces");
  s.extent = std::max((hi - lo).norm(), 1e-12);

  Index point_total = 0;
  for (std::size_t g = 0; g < strands.size(); ++g) {
    const StrandGroup& group = strands[g];
    const std::string what = "render strands '" + group.material.name + "'";
    validate(group.strands, what);
    const StrandMaterial& m = group.material;
    HairBsdfParameters hp;
    hp.beta_m = m.roughness;
    hp.beta_n = m.radial_roughness;
    hp.alpha_deg = m.offset_deg;
    hp.eta = m.ior;
    try {
      hp.sigma_a = hair_absorption_from_melanin(m.eumelanin, m.pheomelanin);
      validate(hp);
    } catch (const InvalidInput& e) {
      throw InvalidInput(what + ": " + e.what());
    }
    s.strand_params.push_back(hp);
    point_total += group.strands.point_count();
  }
  s.strand_points.resize(point_total, 4);
  Index p0 = 0;
  for (const StrandGroup& group : strands) s.strand_materials.push_back(group.material);
  // the segments of strands outside the ground truth first, then those in it (two Embree geometries
  // with their own ray masks)
  for (const bool truth : {false, true}) {
    if (truth) s.truth_segments_begin = s.segment_point.size();
    for (std::size_t g = 0; g < strands.size(); ++g) {
      const StrandGroup& group = strands[g];
      if (group.material.ground_truth != truth) continue;
      const Strands& st = group.strands;
      const Eigen::Vector3d& sigma = s.strand_params[g].sigma_a;
      for (Index i = 0; i < st.point_count(); ++i)
        s.strand_points.row(p0 + i) << st.points(i, 0), st.points(i, 1), st.points(i, 2), st.radii[i];
      for (Index k = 0; k < st.strand_count(); ++k) {
        const Index id = static_cast<Index>(s.strand_group.size());
        s.strand_group.push_back(static_cast<Index>(g));
        s.strand_ground_truth.push_back(truth ? 1 : 0);
        s.strand_sigma_a.push_back(sigma * (st.melanin_scale.empty() ? 1.0 : static_cast<double>(st.melanin_scale[k])));
        for (Index i = st.offsets[k]; i + 1 < st.offsets[k + 1]; ++i) {
          s.segment_point.push_back(p0 + i);
          s.segment_strand.push_back(id);
        }
      }
      p0 += st.point_count();
    }
  }

  s.device = rtcNewDevice(nullptr);
  if (!s.device)
    throw IoError("render scene: Embree could not create a device (" +
                  std::string(detail::EmbreeErrors::name(rtcGetDeviceError(nullptr))) + ")");
  s.errors.attach(s.device);
  s.scene = rtcNewScene(s.device);
  rtcSetSceneFlags(s.scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(s.scene, RTC_BUILD_QUALITY_HIGH);
  const auto attach = [&](std::size_t begin, std::size_t end, unsigned id) {
    RTCGeometry geom = rtcNewGeometry(s.device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                           3 * sizeof(float), mesh.vertex_count()));
    std::copy(mesh.positions.data(), mesh.positions.data() + 3 * static_cast<std::size_t>(mesh.vertex_count()), vb);
    auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                              3 * sizeof(unsigned), end - begin));
    for (std::size_t t = begin; t < end; ++t)
      for (int k = 0; k < 3; ++k) ib[3 * (t - begin) + k] = static_cast<unsigned>(s.tri_vertices[t][k]);
    if (id == 1) rtcSetGeometryOccludedFilterFunction(geom, pass_shadow_rays);
    rtcSetGeometryMask(geom, kSurfaceMask);
    rtcCommitGeometry(geom);
    rtcAttachGeometryByID(s.scene, geom, id);
    rtcReleaseGeometry(geom);
  };
  if (s.opaque > 0) attach(0, s.opaque, 0);
  if (s.opaque < s.tri_vertices.size()) attach(s.opaque, s.tri_vertices.size(), 1);
  // strands: geometry 2 (outside the ground truth, ray mask kStrandMask) and 3 (in it, kTruthMask)
  const auto attach_strands = [&](std::size_t begin, std::size_t end, unsigned id) {
    if (begin == end) return;
    RTCGeometry geom = rtcNewGeometry(s.device, RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE);
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4,
                                                           4 * sizeof(float), s.strand_points.rows()));
    std::copy(s.strand_points.data(), s.strand_points.data() + s.strand_points.size(), vb);
    auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT,
                                                              sizeof(unsigned), end - begin));
    auto* fb = static_cast<unsigned char*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_FLAGS, 0, RTC_FORMAT_UCHAR,
                                                                   sizeof(unsigned char), end - begin));
    for (std::size_t k = begin; k < end; ++k) {
      ib[k - begin] = static_cast<unsigned>(s.segment_point[k]);
      unsigned char flags = 0;
      if (k > begin && s.segment_strand[k - 1] == s.segment_strand[k]) flags |= RTC_CURVE_FLAG_NEIGHBOR_LEFT;
      if (k + 1 < end && s.segment_strand[k + 1] == s.segment_strand[k]) flags |= RTC_CURVE_FLAG_NEIGHBOR_RIGHT;
      fb[k - begin] = flags;
    }
    StrandFilterData& data = s.filter_data[id - 2];
    data = {s.segment_strand.data() + begin, s.strand_ground_truth.data()};
    rtcSetGeometryUserData(geom, &data);
    rtcSetGeometryIntersectFilterFunction(geom, filter_strands);
    rtcSetGeometryOccludedFilterFunction(geom, filter_strands);
    rtcSetGeometryMask(geom, id == 2 ? kStrandMask : kTruthMask);
    rtcCommitGeometry(geom);
    rtcAttachGeometryByID(s.scene, geom, id);
    rtcReleaseGeometry(geom);
  };
  attach_strands(0, s.truth_segments_begin, 2);
  attach_strands(s.truth_segments_begin, s.segment_point.size(), 3);
  rtcCommitScene(s.scene);
  s.errors.check(s.device, "render scene of " + std::to_string(s.tri_vertices.size()) + " triangles");
}

RenderScene::~RenderScene() = default;
RenderScene::RenderScene(RenderScene&&) noexcept = default;
RenderScene& RenderScene::operator=(RenderScene&&) noexcept = default;

namespace {
// A hit of a path's ray: on a surface (hit.triangle) or on strand segment `segment`.
struct TraceHit {
  RenderScene::Hit hit;
  Index segment = -1;
};

// The query's context (which strands it meets, the strand it leaves) and its ray.
StrandContext strand_context(StrandMode strands, Index skip_strand) {
  StrandContext ctx;
  rtcInitIntersectContext(&ctx.base);
  ctx.mode = strands;
  ctx.skip_strand = skip_strand;
  return ctx;
}
void set_ray(RTCRay& r, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min, double t_max, StrandMode strands) {
  r.org_x = static_cast<float>(o.x());
  r.org_y = static_cast<float>(o.y());
  r.org_z = static_cast<float>(o.z());
  r.dir_x = static_cast<float>(d.x());
  r.dir_y = static_cast<float>(d.y());
  r.dir_z = static_cast<float>(d.z());
  r.tnear = static_cast<float>(t_min);
  r.tfar = static_cast<float>(std::min(t_max, 1e30));
  r.mask = ray_mask(strands);
  r.flags = 0;
  r.time = 0;
}

TraceHit intersect_with(const RenderScene::Impl& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min,
                        double t_max, StrandMode strands, Index skip_strand) {
  StrandContext ctx = strand_context(strands, skip_strand);
  RTCRayHit rh;
  set_ray(rh.ray, o, d, t_min, t_max, strands);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(s.scene, &ctx.base, &rh);
  TraceHit th;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return th;
  th.hit.hit = true;
  th.hit.t = rh.ray.tfar;
  if (rh.hit.geomID >= 2) {
    th.segment = static_cast<Index>(rh.hit.primID) + (rh.hit.geomID == 3 ? static_cast<Index>(s.truth_segments_begin) : 0);
    return th;
  }
  th.hit.triangle = static_cast<Index>(rh.hit.primID) + (rh.hit.geomID == 1 ? static_cast<Index>(s.opaque) : 0);
  th.hit.b1 = rh.hit.u;
  th.hit.b2 = rh.hit.v;
  return th;
}

bool occluded_with(const RenderScene::Impl& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min,
                   double t_max, StrandMode strands, Index skip_strand) {
  StrandContext ctx = strand_context(strands, skip_strand);
  RTCRay r;
  set_ray(r, o, d, t_min, t_max, strands);
  rtcOccluded1(s.scene, &ctx.base, &r);
  return r.tfar < 0;
}
// Where point p (on or near strand segment `segment`) lies along the fibre: the nearest point of
// the segment's axis, the segment's unit direction (root to tip) and length.
struct FibrePoint {
  Eigen::Vector3d axis_point, tangent;
  double length = 0;
};
FibrePoint fibre_point(const RenderScene::Impl& s, Index segment, const Eigen::Vector3d& p) {
  const Index first = s.segment_point[segment];
  const Eigen::Vector3d a = s.strand_points.row(first).head<3>().cast<double>();
  const Eigen::Vector3d b = s.strand_points.row(first + 1).head<3>().cast<double>();
  FibrePoint f;
  f.length = (b - a).norm();
  f.tangent = f.length > 0 ? Eigen::Vector3d((b - a) / f.length) : Eigen::Vector3d::Zero();
  f.axis_point = a + (f.length > 0 ? std::clamp((p - a).dot(f.tangent) / f.length, 0.0, 1.0) : 0.0) * (b - a);
  return f;
}
}  // namespace

RenderScene::Hit RenderScene::intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min,
                                        double t_max) const {
  return intersect_with(*impl_, o, d, t_min, t_max, StrandMode::none, -1).hit;
}

bool RenderScene::occluded(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min, double t_max) const {
  return occluded_with(*impl_, o, d, t_min, t_max, StrandMode::none, -1);
}

Index RenderScene::triangle_count() const { return static_cast<Index>(impl_->tri_vertices.size()); }
Index RenderScene::triangle_face(Index t) const { return impl_->tri_face.at(t); }
const SurfaceMaterial& RenderScene::triangle_material(Index t) const {
  return impl_->materials.at(impl_->tri_material.at(t));
}
SegmentClass RenderScene::triangle_segment(Index t) const { return impl_->tri_segment.at(t); }
Index RenderScene::strand_count() const { return static_cast<Index>(impl_->strand_group.size()); }
Index RenderScene::strand_segment_count() const { return static_cast<Index>(impl_->segment_point.size()); }
double RenderScene::extent() const { return impl_->extent; }

namespace {
// The normal `n` (unit) at hit `h` bent by a bump map (SurfaceMaterial::bump_map): n - grad h, with
// grad h = h_u g_u + h_v g_v, where h_u, h_v are the height's derivatives in UV (central differences
// one texel apart) and g_u = (P_v x n) / (n . (P_u x P_v)), g_v = (n x P_u) / (n . (P_u x P_v)) the
// surface gradients of u and v from the triangle's Jacobian [P_u P_v] = [e1 e2] [duv1 duv2]^-1.
// A triangle without a UV area keeps n.
// `t0`, `t1`, `t2` are the triangle's UVs, `uv` the hit's.
Vec3 bumped_normal(const ImageF& map, float scale, const Eigen::Vector2d& t0, const Eigen::Vector2d& t1,
                   const Eigen::Vector2d& t2, const Eigen::Vector2d& uv, const Vec3& e1, const Vec3& e2, const Vec3& n) {
  const Eigen::Vector2d d1 = t1 - t0, d2 = t2 - t0;
  const double det = d1.x() * d2.y() - d2.x() * d1.y();
  if (!(std::abs(det) > 1e-20)) return n;
  const Vec3 pu = (e1 * d2.y() - e2 * d1.y()) / det, pv = (e2 * d1.x() - e1 * d2.x()) / det;
  const double denom = n.dot(pu.cross(pv));
  if (!(std::abs(denom) > 1e-30)) return n;
  const double du = 1.0 / static_cast<double>(map.width), dv = 1.0 / static_cast<double>(map.height);
  const auto height = [&](double u, double v) {
    return static_cast<double>(sample_height(map, static_cast<float>(u), static_cast<float>(v)));
  };
  const double hu = scale * (height(uv.x() + du, uv.y()) - height(uv.x() - du, uv.y())) / (2 * du);
  const double hv = scale * (height(uv.x(), uv.y() + dv) - height(uv.x(), uv.y() - dv)) / (2 * dv);
  const Vec3 grad = (hu * pv.cross(n) + hv * n.cross(pu)) / denom;
  const Vec3 bent = n - grad;
  const double len = bent.norm();
  return len > 0 && std::isfinite(len) ? Vec3(bent / len) : n;
}

// The shading frame at a hit, with normals turned to face `wo` (towards where the ray came from).
Shading shade(const RenderScene::Impl& s, const RenderScene::Hit& h, const Vec3& wo) {
  Shading sh;
  const auto& tv = s.tri_vertices[h.triangle];
  const double b0 = 1 - h.b1 - h.b2;
  const Vec3 p0 = s.positions.row(tv[0]).cast<double>(), p1 = s.positions.row(tv[1]).cast<double>(),
             p2 = s.positions.row(tv[2]).cast<double>();
  sh.p = b0 * p0 + h.b1 * p1 + h.b2 * p2;
  Vec3 ng = (p1 - p0).cross(p2 - p0);
  const double len = ng.norm();
  ng = len > 0 ? Vec3(ng / len) : wo;
  Vec3 ns = b0 * s.normals.row(tv[0]).cast<double>() + h.b1 * s.normals.row(tv[1]).cast<double>() +
            h.b2 * s.normals.row(tv[2]).cast<double>();
  const double nlen = ns.norm();
  ns = nlen > 0 ? Vec3(ns / nlen) : ng;
  const SurfaceMaterial& m = s.materials[s.tri_material[h.triangle]];
  // the hit's UVs, for the maps
  Eigen::Vector2d t0, t1, t2, uv;
  if (m.albedo_map || m.bump_map) {
    const auto& tc = s.tri_corners[h.triangle];
    t0 = s.uvs.row(s.face_uvs[tc[0]]).cast<double>();
    t1 = s.uvs.row(s.face_uvs[tc[1]]).cast<double>();
    t2 = s.uvs.row(s.face_uvs[tc[2]]).cast<double>();
    uv = b0 * t0 + h.b1 * t1 + h.b2 * t2;
  }
  if (m.bump_map) ns = bumped_normal(*m.bump_map, m.bump_scale, t0, t1, t2, uv, p1 - p0, p2 - p0, ns);
  sh.front = ng.dot(wo) >= 0;
  if (!sh.front) ng = -ng;
  if (ns.dot(ng) < 0) ns = -ns;
  const Vec3 ns_fresnel = ns;    // Cycles' Fresnel node reads the interpolated normal as it is
  sh.ns = valid_reflection_normal(ng, wo, ns);
  if (ns.dot(wo) <= 0) ns = ng;  // ground truth: a shading normal turned away from the viewer falls back
  sh.ng = ng;
  sh.n_truth = ns;
  if (m.eye) {
    sh.albedo = m.eye->albedo(sh.p).cast<double>();
  } else if (m.albedo_map) {
    sh.albedo = sample_texture(*m.albedo_map, uv.x(), uv.y()).cwiseMax(0.0).cwiseMin(1.0);
  } else {
    sh.albedo = m.albedo.cast<double>();
  }
  const double alpha = std::max(static_cast<double>(m.roughness) * m.roughness, 1e-3);
  sh.alpha2 = alpha * alpha;
  sh.spec_weight = m.specular * fresnel_dielectric(ns_fresnel.dot(wo), m.ior);
  if (sh.spec_weight > 0) {
    const double diffuse = (1 - sh.spec_weight) * luminance(sh.albedo);
    sh.spec_prob = std::clamp(sh.spec_weight / (sh.spec_weight + diffuse), 0.1, 0.9);
  }
  return sh;
}

}  // namespace

Eigen::Vector3f EyeShading::albedo(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d v = p - centre;
  const double along = v.dot(axis);
  const Eigen::Vector3d perp = v - along * axis;
  const double phi = std::atan2(perp.norm(), along);
  const double theta = std::atan2(perp.dot(axis.cross(reference)), perp.dot(reference));
  const double limbus = texture.iris_angle_deg * kPi / 180;
  if (part == Part::iris && phi < limbus) return iris_albedo(std::tan(phi) / std::tan(limbus), theta, texture);
  return sclera_albedo((phi - limbus) / (0.5 * kPi - limbus), theta, texture);
}

namespace {

struct PathSample {
  Vec3 radiance = Vec3::Zero();
  bool hit = false;
  Index first_group = -1;  // the strand group the camera ray meets first, when it is in the ground truth
};

PathSample trace_path(const RenderScene& scene, const Environment& env, const RenderOptions& opt, Vec3 o, Vec3 d,
                      Sampler& rng) {
  const RenderScene::Impl& s = scene.impl();
  const double eps = 1e-6 * s.extent;
  PathSample out;
  Vec3 throughput = Vec3::Ones();
  double bsdf_pdf = 0;  // of the ray being traced, 0 for the camera ray
  bool specular = false;  // the ray being traced left a dielectric
  bool diffuse_seen = false;  // the path has bounced off a non-dielectric surface
  Index leaving_strand = -1;  // the strand the ray being traced leaves
  for (int bounce = 0;; ++bounce) {
    const TraceHit th = intersect_with(s, o, d, bounce == 0 ? 0.0 : eps, std::numeric_limits<double>::infinity(),
                                       StrandMode::all, leaving_strand);
    const RenderScene::Hit& h = th.hit;
    leaving_strand = -1;
    if (!h.hit) {
      if (bounce == 0) {
        if (!opt.transparent_background) out.radiance += env.eval(d).cast<double>();
      } else if (specular) {  // after a dielectric: no light sample could have found this direction
        out.radiance += throughput.cwiseProduct(env.eval(d).cast<double>());
      } else {
        double env_pdf = 0;
        const Eigen::Vector3f radiance = env.eval_with_pdf(d, env_pdf);
        out.radiance += throughput.cwiseProduct(radiance.cast<double>()) * power_heuristic(bsdf_pdf, env_pdf);
      }
      break;
    }
    if (bounce == 0) {
      out.hit = true;
      if (th.segment >= 0) {
        const Index g = s.strand_group[s.segment_strand[th.segment]];
        if (s.strand_materials[g].ground_truth) out.first_group = g;
      }
    }
    if (bounce > opt.max_bounces) break;
    const Vec3 wo = -d;
    if (th.segment >= 0) {
      // A strand: Chiang et al.'s BSDF in the fibre's frame at the hit (x along the fibre, z towards
      // wo across it, y = z x x; h the hit's offset along y over the radius).
      const Index strand = s.segment_strand[th.segment];
      const Vec3 p = o + h.t * d;
      const FibrePoint fp = fibre_point(s, th.segment, p);
      const Vec3& x = fp.tangent;
      Vec3 z = wo - x * wo.dot(x);
      if (!(fp.length > 0) || !(z.norm() > 1e-9)) break;  // a degenerate segment or a view along the fibre
      z.normalize();
      const Vec3 y = z.cross(x);
      const Vec3 radial = p - fp.axis_point;
      const double rn = radial.norm();
      const double hh = rn > 0 ? std::clamp(radial.dot(y) / rn, -1.0, 1.0) : 0.0;
      HairBsdfParameters hp = s.strand_params[static_cast<std::size_t>(s.strand_group[strand])];
      hp.sigma_a = s.strand_sigma_a[strand];
      const HairBsdf bsdf(hp, hh);
      const auto local = [&](const Vec3& v) { return Vec3(v.dot(x), v.dot(y), v.dot(z)); };
      const Vec3 wo_l = local(wo);
      specular = false;
      diffuse_seen = true;
      {
        double u1, u2;
        rng.pair(1 + 2 * bounce, u1, u2);
        const EnvironmentSample es = env.sample(u1, u2);
        if (es.pdf > 0 && es.radiance.maxCoeff() > 0) {
          const Vec3 wi_l = local(es.direction.cast<double>());
          Vec3 f = Vec3::Zero();
          double pdf_b = 0;
          bsdf.eval_pdf(wo_l, wi_l, f, pdf_b);
          if (f.maxCoeff() > 0 && pdf_b > 0 &&
              !occluded_with(s, p, es.direction.cast<double>(), eps, std::numeric_limits<double>::infinity(),
                             StrandMode::all, strand)) {
            out.radiance += throughput.cwiseProduct(f).cwiseProduct(es.radiance.cast<double>()) *
                            (power_heuristic(es.pdf, pdf_b) / es.pdf);
          }
        }
      }
      double u1, u2;
      rng.pair(2 + 2 * bounce, u1, u2);
      const double u3 = rng.uniform(), u4 = rng.uniform();
      const HairBsdf::Sample hs = bsdf.sample(wo_l, u1, u2, u3, u4);
      if (!hs.valid || !(hs.pdf > 0)) break;
      throughput = throughput.cwiseProduct(hs.weight);
      if (bounce >= 3) {
        const double q = std::max(0.05, 1 - throughput.maxCoeff());
        if (rng.uniform() < q) break;
        throughput /= 1 - q;
      }
      bsdf_pdf = hs.pdf;
      o = p;
      d = (hs.wi.x() * x + hs.wi.y() * y + hs.wi.z() * z).normalized();
      leaving_strand = strand;
      continue;
    }
    const Shading sh = shade(s, h, wo);
    if (s.materials[s.tri_material[h.triangle]].transmissive && diffuse_seen) {
      // After a diffuse or glossy bounce a dielectric is passed straight through, as the light
      // samples' shadow rays pass it: the two estimators of that light then agree, and MIS weighs
      // them (the cornea refracts what the camera sees, not the light reaching the iris).
      o = sh.p - sh.ng * (4 * eps);
      continue;
    }
    if (s.materials[s.tri_material[h.triangle]].transmissive) {
      // A smooth dielectric seen from the camera, directly or through other dielectrics. The reflection is split off: where its ray leaves the scene it adds the
      // environment exactly (a delta lobe: no light sample can find it, so no MIS) and the path goes on
      // refracted with weight 1 - F; where it hits the scene, reflection or refraction is chosen with
      // probability F.
      const double ior = s.materials[s.tri_material[h.triangle]].ior;
      const double eta = sh.front ? ior : 1.0 / ior;  // n_t / n_i
      const double cos_i = std::clamp(sh.ns.dot(wo), 0.0, 1.0);
      const double F = fresnel_dielectric(cos_i, eta);
      const Vec3 reflected = 2 * cos_i * sh.ns - wo;
      const double sin2_t = (1 - cos_i * cos_i) / (eta * eta);
      const Vec3 refl_origin = sh.p + sh.ng * (4 * eps), refr_origin = sh.p - sh.ng * (4 * eps);
      bool reflect = sin2_t >= 1 || F >= 1;  // total internal reflection
      if (!reflect) {
        const bool reflected_escapes =
            F > 0 && reflected.dot(sh.ng) > 0 &&
            !intersect_with(s, refl_origin, reflected, 0.0, std::numeric_limits<double>::infinity(), StrandMode::all, -1).hit.hit;
        if (reflected_escapes) {
          out.radiance += throughput.cwiseProduct(env.eval(reflected).cast<double>()) * F;
          throughput *= 1 - F;
        } else {
          reflect = rng.uniform() < F;
        }
      }
      if (reflect) {
        o = refl_origin;
        d = reflected;
      } else {
        const double cos_t = std::sqrt(std::max(0.0, 1 - sin2_t));
        o = refr_origin;
        d = (-wo / eta + (cos_i / eta - cos_t) * sh.ns).normalized();
      }
      specular = true;
      continue;
    }
    specular = false;
    diffuse_seen = true;
    const Vec3 origin = sh.p + sh.ng * (4 * eps);
    // next-event estimation of the environment
    {
      double u1, u2;
      rng.pair(1 + 2 * bounce, u1, u2);
      const EnvironmentSample es = env.sample(u1, u2);
      if (es.pdf > 0 && es.direction.dot(sh.ng) > 0 && es.radiance.maxCoeff() > 0) {
        Vec3 f;
        double pdf_b;
        eval_bsdf(sh, wo, es.direction, f, pdf_b);
        if (pdf_b > 0 &&
            !occluded_with(s, origin, es.direction, 0.0, std::numeric_limits<double>::infinity(), StrandMode::all, -1)) {
          const double w = power_heuristic(es.pdf, pdf_b);
          out.radiance += throughput.cwiseProduct(f).cwiseProduct(es.radiance.cast<double>()) *
                          (sh.ns.dot(es.direction) * w / es.pdf);
        }
      }
    }
    // continue by sampling the BSDF
    Vec3 wi, f;
    double pdf;
    double u1, u2;
    rng.pair(2 + 2 * bounce, u1, u2);
    if (!sample_bsdf(sh, wo, u1, u2, wi, f, pdf)) break;
    if (wi.dot(sh.ng) <= 0) break;
    throughput = throughput.cwiseProduct(f) * (sh.ns.dot(wi) / pdf);
    if (bounce >= 3) {
      const double q = std::max(0.05, 1 - throughput.maxCoeff());
      if (rng.uniform() < q) break;
      throughput /= 1 - q;
    }
    bsdf_pdf = pdf;
    o = origin;
    d = wi;
  }
  return out;
}

void validate(const RenderOptions& o) {
  require(o.min_samples >= 1 && o.min_samples <= (1 << 20), "render: min_samples must be in [1, 2^20]");
  require(o.max_samples >= o.min_samples && o.max_samples <= (1 << 20),
          "render: max_samples must be in [min_samples, 2^20]");
  require(std::isfinite(o.noise_target) && o.noise_target >= 0, "render: noise_target must be finite and >= 0");
  require(o.max_bounces >= 0 && o.max_bounces <= 64, "render: max_bounces must be in [0, 64]");
}
}  // namespace

RenderResult render(const RenderScene& scene, const Camera& camera, const Environment& env, const RenderOptions& opt) {
  validate(camera);
  validate(opt);
  const auto start = std::chrono::steady_clock::now();
  const Index w = camera.width, h = camera.height;
  RenderResult r;
  r.color = ImageF(h, w, 4, ColorSpace::linear);
  r.normals = ImageF(h, w, 3, ColorSpace::data);
  r.depth = ImageF(h, w, 1, ColorSpace::data);
  r.segmentation = Image8(h, w, 1, ColorSpace::data);
  r.samples = ImageF(h, w, 1, ColorSpace::data);
  r.triangles.assign(static_cast<std::size_t>(w) * h, -1);
  const Vec3 eye = camera.center();
  const RenderScene::Impl& s = scene.impl();
  const bool has_truth_strands =
      std::find(s.strand_ground_truth.begin(), s.strand_ground_truth.end(), std::uint8_t{1}) != s.strand_ground_truth.end();

  std::atomic<std::int64_t> nonfinite_samples{0};
  tbb::parallel_for(tbb::blocked_range2d<Index>(0, h, 16, 0, w, 16), [&](const tbb::blocked_range2d<Index>& range) {
    for (Index y = range.rows().begin(); y != range.rows().end(); ++y) {
      for (Index x = range.cols().begin(); x != range.cols().end(); ++x) {
        const std::uint64_t pixel = static_cast<std::uint64_t>(y) * w + x;
        // ground truth: the ray through the pixel centre
        {
          const Vec3 d = camera.ray_direction(x + 0.5, y + 0.5);
          const RenderScene::Hit hit = scene.intersect(eye, d, 0.0, std::numeric_limits<double>::infinity());
          if (hit.hit) {
            const Shading sh = shade(s, hit, -d);
            const Vec3 n_cam = camera.rotation * sh.n_truth;
            const Vec3 p_cam = camera.to_camera(sh.p);
            for (int c = 0; c < 3; ++c) r.normals.at(y, x, c) = static_cast<float>(n_cam[c]);
            r.depth.at(y, x, 0) = static_cast<float>(p_cam.z());
            r.segmentation.at(y, x, 0) = static_cast<std::uint8_t>(scene.triangle_segment(hit.triangle));
            r.triangles[pixel] = hit.triangle;
          }
          if (has_truth_strands) {
            const TraceHit th = intersect_with(s, eye, d, 0.0, std::numeric_limits<double>::infinity(),
                                               StrandMode::ground_truth, -1);
            if (th.segment >= 0) {  // the fibre's normal at the hit, facing the viewer, and its depth
              const Vec3 p = eye + th.hit.t * d;
              Vec3 n = p - fibre_point(s, th.segment, p).axis_point;
              if (!(n.norm() > 0)) n = -d;
              n.normalize();
              if (n.dot(d) > 0) n = -n;
              const Vec3 n_cam = camera.rotation * n;
              for (int c = 0; c < 3; ++c) r.normals.at(y, x, c) = static_cast<float>(n_cam[c]);
              r.depth.at(y, x, 0) = static_cast<float>(camera.to_camera(p).z());
            }
          }
        }
        const PixelScramble scramble(splitmix64(opt.seed ^ splitmix64(pixel)));
        std::int64_t nonfinite = 0;
        Vec3 sum = Vec3::Zero();
        double lum_sum = 0, lum_sq = 0, hits = 0;
        int n = 0;
        std::vector<int> group_hits;  // camera samples meeting each ground-truth strand group first
        while (n < opt.max_samples) {
          const int batch_end = n < opt.min_samples ? opt.min_samples : std::min(opt.max_samples, n + 8);
          for (; n < batch_end; ++n) {
            Sampler rng(scramble, static_cast<std::uint32_t>(n));
            double jx, jy;
            rng.pair(0, jx, jy);
            const Vec3 d = camera.ray_direction(x + jx, y + jy);
            const PathSample ps = trace_path(scene, env, opt, eye, d, rng);
            Vec3 v = ps.radiance;
            if (!v.allFinite()) {  // counted and reported (RenderResult::nonfinite_samples), not averaged in
              v.setZero();
              ++nonfinite;
            }
            sum += v;
            const double l = luminance(v);
            lum_sum += l;
            lum_sq += l * l;
            hits += ps.hit ? 1.0 : 0.0;
            if (ps.first_group >= 0) {
              if (group_hits.empty()) group_hits.assign(s.strand_materials.size(), 0);
              ++group_hits[static_cast<std::size_t>(ps.first_group)];
            }
          }
          if (opt.noise_target <= 0) continue;
          const double mean = lum_sum / n;
          const double var = std::max(0.0, (lum_sq / n - mean * mean)) * n / std::max(n - 1, 1);
          const double err = std::sqrt(var / n);
          if (err <= opt.noise_target * std::max(mean, 0.05)) break;
        }
        for (int c = 0; c < 3; ++c) r.color.at(y, x, c) = static_cast<float>(sum[c] / n);
        r.color.at(y, x, 3) = opt.transparent_background ? static_cast<float>(hits / n) : 1.0f;
        r.samples.at(y, x, 0) = static_cast<float>(n);
        if (!group_hits.empty()) {  // covered by ground-truth strands in at least half of its samples
          const auto most = std::max_element(group_hits.begin(), group_hits.end());
          if (2 * *most >= n)
            r.segmentation.at(y, x, 0) = static_cast<std::uint8_t>(s.strand_materials[static_cast<std::size_t>(most - group_hits.begin())].segment);
        }
        if (nonfinite > 0) nonfinite_samples.fetch_add(nonfinite, std::memory_order_relaxed);
      }
    }
  });
  r.nonfinite_samples = nonfinite_samples.load();
  double total = 0;
  for (float v : r.samples.pixels) total += v;
  r.mean_samples = total / (static_cast<double>(w) * h);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

ProjectedPoints project_points(const RenderScene& scene, const Camera& camera, const MatrixX3dR& points,
                               double relative_tolerance) {
  validate(camera);
  require(points.allFinite(), "project points: points must be finite");
  require(std::isfinite(relative_tolerance) && relative_tolerance >= 0, "project points: tolerance must be >= 0");
  const Index n = static_cast<Index>(points.rows());
  ProjectedPoints out;
  out.pixels.resize(n, 2);
  out.depth.resize(n);
  out.visible.assign(n, 0);
  const Vec3 eye = camera.center();
  tbb::parallel_for(Index(0), n, [&](Index i) {
    const Vec3 p = points.row(i).transpose();
    const Vec3 uvz = camera.project(p);
    out.pixels(i, 0) = uvz.x();
    out.pixels(i, 1) = uvz.y();
    out.depth[i] = uvz.z();
    if (uvz.z() <= 0 || uvz.x() < 0 || uvz.y() < 0 || uvz.x() >= camera.width || uvz.y() >= camera.height) return;
    const Vec3 to = p - eye;
    const double dist = to.norm();
    const double tol = std::max(relative_tolerance * dist, 1e-6 * scene.extent());
    const Vec3 d = to / dist;
    double t0 = 0.0;
    for (int guard = 0; guard < 64; ++guard) {
      const TraceHit th = intersect_with(scene.impl(), eye, d, t0, std::numeric_limits<double>::infinity(),
                                         StrandMode::ground_truth, -1);
      const RenderScene::Hit& hit = th.hit;
      if (!hit.hit || hit.t >= dist - tol) {
        out.visible[i] = 1;
        return;
      }
      if (th.segment >= 0 || scene.triangle_material(hit.triangle).occludes_points) return;
      t0 = hit.t * (1 + 1e-7) + 1e-9 * scene.extent();  // pass through a non-occluder
    }
  });
  return out;
}

}  // namespace furrow
