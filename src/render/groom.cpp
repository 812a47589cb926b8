#include <furrow/render/groom.h>

#include <furrow/core/detail/constants.h>
#include <furrow/core/error.h>
#include <furrow/core/hash.h>
#include <furrow/geometry/face_regions.h>
#include <furrow/geometry/normals.h>
#include <furrow/geometry/topology.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace furrow {
namespace {
using detail::kPi;
using Vec3 = Eigen::Vector3d;

double radians(double deg) { return deg * kPi / 180.0; }

// A uniform number in [0, 1) from (seed, stream, index).
double groom_uniform(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
  return static_cast<double>(splitmix64(seed ^ splitmix64(stream * 0x9E3779B97F4A7C15ull + index)) >> 11) *
         (1.0 / 9007199254740992.0);
}

// v rotated about unit axis a by angle t (Rodrigues).
Vec3 rotate_about(const Vec3& v, const Vec3& a, double t) {
  return v * std::cos(t) + a.cross(v) * std::sin(t) + a * a.dot(v) * (1 - std::cos(t));
}

// The root frame (T, B, N) from a point's normal and a reference edge direction.
bool root_frame(const Vec3& normal, const Vec3& edge, Eigen::Matrix3d& frame) {
  const double nn = normal.norm();
  if (!(nn > 0)) return false;
  const Vec3 n = normal / nn;
  Vec3 t = edge - n * n.dot(edge);
  const double tn = t.norm();
  if (!(tn > 1e-12)) return false;
  t /= tn;
  frame.col(0) = t;
  frame.col(1) = n.cross(t);
  frame.col(2) = n;
  return true;
}

// A strand root: a point of a rest triangle, its frame (T, B, N) and its number among its part's.
struct Root {
  std::array<Index, 3> v;
  Eigen::Vector3f bary;
  Vec3 p;
  Eigen::Matrix3d frame;
  std::uint64_t id = 0;
};

// Roots on the fan triangles of the faces `on` (empty = all) whose mean vertex weight is above
// `min_weight`: per triangle, area (mm^2) x density x min(1, weight / full_weight) on average (the
// fraction by a draw), uniform over it; fn(root) for each root that has a frame.
template <class Fn>
void for_each_root(const Mesh& rest, const MatrixX3fR& normals, const std::vector<std::uint8_t>& on,
                   const std::vector<float>& weight, double min_weight, double full_weight, double density_per_mm2,
                   double mm, std::uint64_t seed, std::uint64_t stream, Fn&& fn) {
  const auto P = [&](Index v) -> Vec3 { return rest.positions.row(v).cast<double>().transpose(); };
  const auto N = [&](Index v) -> Vec3 { return normals.row(v).cast<double>().transpose(); };
  std::uint64_t id = 0;
  for (Index f = 0; f < rest.face_count(); ++f) {
    if (!on.empty() && !on[static_cast<std::size_t>(f)]) continue;
    for_each_fan_triangle(rest, f, [&](const std::array<Index, 3>& c) {
      const std::array<Index, 3> v = corner_vertices(rest, c);
      const double w = (weight[v[0]] + weight[v[1]] + weight[v[2]]) / 3.0;
      if (w <= min_weight) return;
      const Vec3 p0 = P(v[0]), p1 = P(v[1]), p2 = P(v[2]);
      const double area_mm2 = 0.5 * (p1 - p0).cross(p2 - p0).norm() / (mm * mm);
      const double expected = area_mm2 * density_per_mm2 * std::min(1.0, w / full_weight);
      const std::uint64_t tri = static_cast<std::uint64_t>(f) * 4 + static_cast<std::uint64_t>(c[1] - c[0]);
      const int count = static_cast<int>(std::floor(expected + groom_uniform(seed, stream, 16 * tri)));
      for (int h = 0; h < count; ++h, ++id) {
        double r1 = groom_uniform(seed, stream + 1, 4 * id), r2 = groom_uniform(seed, stream + 1, 4 * id + 1);
        if (r1 + r2 > 1) {
          r1 = 1 - r1;
          r2 = 1 - r2;
        }
        Root r;
        r.v = v;
        r.bary = Eigen::Vector3f(static_cast<float>(1 - r1 - r2), static_cast<float>(r1), static_cast<float>(r2));
        r.p = r.bary[0] * p0 + r.bary[1] * p1 + r.bary[2] * p2;
        r.id = id;
        r.frame = Eigen::Matrix3d::Identity();
        if (!root_frame(r.bary[0] * N(v[0]) + r.bary[1] * N(v[1]) + r.bary[2] * N(v[2]), p1 - p0, r.frame)) continue;
        fn(r);
      }
    });
  }
}

void check_lash_row(const LashRowOptions& r, const std::string& w) {
  require(r.count >= 0 && r.count <= 1000, w + ": count must be 0 to 1000; found " + std::to_string(r.count));
  require(std::isfinite(r.length_mm) && r.length_mm > 0 && r.length_mm <= 50,
          w + ": length must be in (0, 50] mm; found " + std::to_string(r.length_mm));
  require(std::isfinite(r.curl_deg) && r.curl_deg >= 0 && r.curl_deg <= 120,
          w + ": curl must be 0 to 120 degrees; found " + std::to_string(r.curl_deg));
  require(std::isfinite(r.droop_deg) && r.droop_deg >= -45 && r.droop_deg <= 45,
          w + ": droop must be -45 to 45 degrees; found " + std::to_string(r.droop_deg));
  require(std::isfinite(r.start) && std::isfinite(r.end) && r.start >= 0 && r.start < r.end && r.end <= 1,
          w + ": start and end must satisfy 0 <= start < end <= 1");
}

void check_radii(double root, double tip, const std::string& w) {
  require(std::isfinite(root) && root > 0 && root <= 2, w + ": the root radius must be in (0, 2] mm");
  require(std::isfinite(tip) && tip > 0 && tip <= root, w + ": the tip radius must be in (0, root radius]");
}

// A strand's polyline from `root` (local origin) along unit directions dir(s), s in [0, 1], with
// radii from root to tip, appended to `out` in the frame `frame` (columns T, B, N) at rest.
template <class Dir>
void add_strand(Strands& out, const Eigen::Matrix3d& frame, const Vec3& start, double length, int segments,
                double root_radius, double tip_radius, Dir&& dir) {
  const Index first = out.point_count();
  out.points.conservativeResize(first + segments + 1, 3);
  out.radii.conservativeResize(first + segments + 1);
  Vec3 p = start;
  for (int k = 0; k <= segments; ++k) {
    const double s = static_cast<double>(k) / segments;
    const Vec3 local = frame.transpose() * p;
    out.points.row(first + k) = local.transpose().cast<float>();
    out.radii[first + k] = static_cast<float>(root_radius + (tip_radius - root_radius) * s);
    if (k < segments) {
      const double mid = (k + 0.5) / segments;
      p += dir(mid) * (length / segments);
    }
  }
  out.offsets.push_back(out.point_count());
}

// A strand that leaves the skin at root `r` along the tangent direction `dir` (unit), rising
// `elevation` (radians) off it and lying down along its length (elevation x (1 - fall x s)), added to
// `part` with its root's attachment and melanin scale.
void add_lying_strand(Groom::Part& part, const Root& r, const Vec3& dir, double elevation, double fall, double length,
                      int segments, double sink, double root_radius, double tip_radius, float melanin_scale) {
  const Vec3 n = r.frame.col(2);
  add_strand(part.local, r.frame, -n * sink, length, segments, root_radius, tip_radius, [&](double s) {
    const double e = elevation * (1 - fall * s);
    return Vec3(std::cos(e) * dir + std::sin(e) * n);
  });
  part.root_vertices.push_back(r.v);
  part.root_weights.push_back(r.bary);
  part.reference.push_back({r.v[0], r.v[1]});
  part.local.melanin_scale.push_back(melanin_scale);
}
}  // namespace

void validate(const GroomOptions& o) {
  check_lash_row(o.lashes.upper, "groom: upper lashes");
  check_lash_row(o.lashes.lower, "groom: lower lashes");
  check_radii(o.lashes.root_radius_mm, o.lashes.tip_radius_mm, "groom: lashes");
  const EyebrowOptions& b = o.brows;
  require(std::isfinite(b.density_per_mm2) && b.density_per_mm2 > 0 && b.density_per_mm2 <= 20,
          "groom: brow density must be in (0, 20] hairs per mm^2; found " + std::to_string(b.density_per_mm2));
  require(std::isfinite(b.length_mm) && b.length_mm > 0 && b.length_mm <= 50,
          "groom: brow length must be in (0, 50] mm; found " + std::to_string(b.length_mm));
  require(std::isfinite(b.head_angle_deg) && std::abs(b.head_angle_deg) <= 180 && std::isfinite(b.tail_angle_deg) &&
              std::abs(b.tail_angle_deg) <= 180,
          "groom: brow angles must be within +-180 degrees");
  require(std::isfinite(b.herringbone_deg) && b.herringbone_deg >= 0 && b.herringbone_deg <= 45,
          "groom: brow herringbone must be 0 to 45 degrees");
  require(std::isfinite(b.elevation_deg) && b.elevation_deg >= 0 && b.elevation_deg <= 60,
          "groom: brow elevation must be 0 to 60 degrees");
  check_radii(b.root_radius_mm, b.tip_radius_mm, "groom: brows");
  const ScalpHairOptions& h = o.scalp;
  require(h.strands >= 0 && h.strands <= 400000, "groom: scalp strands must be 0 to 400000; found " + std::to_string(h.strands));
  require(std::isfinite(h.length_mm) && h.length_mm > 0 && h.length_mm <= 120,
          "groom: scalp hair length must be in (0, 120] mm; found " + std::to_string(h.length_mm));
  require(std::isfinite(h.volume_mm) && h.volume_mm >= 0 && h.volume_mm <= 30, "groom: scalp hair volume must be 0 to 30 mm");
  require(std::isfinite(h.gravity) && h.gravity >= 0 && h.gravity <= 4, "groom: scalp hair gravity must be 0 to 4");
  require(std::isfinite(h.direction_jitter_deg) && h.direction_jitter_deg >= 0 && h.direction_jitter_deg <= 90,
          "groom: scalp hair direction jitter must be 0 to 90 degrees");
  require(std::isfinite(h.wave) && h.wave >= 0 && h.wave <= 1, "groom: scalp hair wave must be 0 to 1");
  check_radii(h.root_radius_mm, h.tip_radius_mm, "groom: scalp hair");
  require(std::isfinite(h.segment_mm) && h.segment_mm > 0 && h.segment_mm <= 50,
          "groom: scalp hair segment length must be in (0, 50] mm");
  const BeardOptions& bd = o.beard;
  require(std::isfinite(bd.density_per_mm2) && bd.density_per_mm2 > 0 && bd.density_per_mm2 <= 20,
          "groom: beard density must be in (0, 20] hairs per mm^2; found " + std::to_string(bd.density_per_mm2));
  require(std::isfinite(bd.length_mm) && bd.length_mm > 0 && bd.length_mm <= 60,
          "groom: beard length must be in (0, 60] mm; found " + std::to_string(bd.length_mm));
  require(std::isfinite(bd.elevation_deg) && bd.elevation_deg >= 0 && bd.elevation_deg <= 80,
          "groom: beard elevation must be 0 to 80 degrees");
  check_radii(bd.root_radius_mm, bd.tip_radius_mm, "groom: beard");
  require(std::isfinite(o.units_per_mm) && o.units_per_mm > 0,
          "groom: units per millimetre must be > 0 (0.1 for centimetre meshes)");
  require(std::isfinite(o.length_jitter) && o.length_jitter >= 0 && o.length_jitter <= 0.9,
          "groom: length jitter must be in [0, 0.9]");
  require(std::isfinite(o.melanin_variation) && o.melanin_variation >= 0 && o.melanin_variation <= 0.9,
          "groom: melanin variation must be in [0, 0.9]");
  require(o.segments >= 1 && o.segments <= 32, "groom: segments per strand must be 1 to 32");
  require(std::isfinite(o.sink_mm) && o.sink_mm >= 0 && o.sink_mm <= 5, "groom: the sink must be 0 to 5 mm");
}

Groom::Groom(const Mesh& rest, const std::vector<Index>& ibug68, const GroomOptions& o) {
  validate(o);
  validate(rest, "groom's rest mesh");
  require(ibug68.size() == 68,
          "groom: " + std::to_string(ibug68.size()) + " landmark vertices given; expected the 68 iBUG points");
  for (std::size_t k = 0; k < ibug68.size(); ++k)
    require(ibug68[k] >= 0 && ibug68[k] < rest.vertex_count(),
            "groom: landmark " + std::to_string(k) + " is vertex " + std::to_string(ibug68[k]) + "; the mesh has " +
                std::to_string(rest.vertex_count()) + " vertices");
  vertex_count_ = rest.vertex_count();
  const auto L = [&](int k) { return ibug68[static_cast<std::size_t>(k)]; };
  const auto P = [&](Index v) -> Vec3 { return rest.positions.row(v).cast<double>().transpose(); };
  const MatrixX3fR normals = angle_weighted_normals(rest, rest.positions);
  const auto N = [&](Index v) -> Vec3 { return normals.row(v).cast<double>().transpose(); };
  const double mm = o.units_per_mm;
  const double D = (P(L(36)) - P(L(45))).norm();
  require(D > 0 && std::isfinite(D), "groom: the outer eye corners (landmarks 36 and 45) coincide");
  std::vector<char> skin(static_cast<std::size_t>(rest.vertex_count()), o.skin_materials.empty() ? 1 : 0);
  if (!o.skin_materials.empty())
    for (Index v : material_vertices(rest, o.skin_materials)) skin[static_cast<std::size_t>(v)] = 1;
  const Vec3 up(0, 1, 0), forward(0, 0, 1);
  FacePartOptions head_parts;  // the face's skin and the other skin (the brows lie on the first alone)
  head_parts.face_materials = o.skin_materials;
  head_parts.other_skin_materials = o.other_skin_materials;
  const auto jitter = [&](std::uint64_t stream, std::uint64_t i, double amount) {
    return 1 + amount * (2 * groom_uniform(o.seed, stream, i) - 1);
  };

  if (o.lashes.enabled && (o.lashes.upper.count > 0 || o.lashes.lower.count > 0)) {
    Part part;
    part.material = o.lashes.material;
    const EdgeTopology topology = build_edge_topology(rest);
    // {inner corner, the lid's two middle landmarks, outer corner}, upper then lower, right eye then left
    struct Lid {
      int inner, m1, m2, outer;
      bool upper;
    };
    const Lid lids[4] = {{39, 38, 37, 36, true}, {39, 40, 41, 36, false}, {42, 43, 44, 45, true}, {42, 47, 46, 45, false}};
    std::uint64_t stream = 1;
    for (const Lid& lid : lids) {
      const LashRowOptions& row = lid.upper ? o.lashes.upper : o.lashes.lower;
      ++stream;
      if (row.count == 0) continue;
      const std::vector<Index> path = edge_path_through(rest.positions, topology, {L(lid.inner), L(lid.m1), L(lid.m2), L(lid.outer)}, skin);
      require(path.size() >= 2, "groom: the skin's edges do not join the lid landmarks " + std::to_string(lid.inner) + "-" +
                                    std::to_string(lid.m1) + "-" + std::to_string(lid.m2) + "-" + std::to_string(lid.outer));
      std::vector<double> arc{0.0};
      for (std::size_t i = 1; i < path.size(); ++i) arc.push_back(arc.back() + (P(path[i]) - P(path[i - 1])).norm());
      const double total = arc.back();
      require(total > 0, "groom: a lid margin has zero length");
      const Vec3 outward = (P(L(lid.outer)) - P(L(lid.inner))).normalized();  // towards the outer corner
      for (int i = 0; i < row.count; ++i) {
        const double share = row.start + (row.end - row.start) *
                                             (i + 0.5 + 0.2 * (groom_uniform(o.seed, stream, 2 * i) - 0.5)) / row.count;
        const double at = std::clamp(share, 0.0, 1.0) * total;
        std::size_t seg = static_cast<std::size_t>(std::upper_bound(arc.begin(), arc.end(), at) - arc.begin());
        seg = std::clamp<std::size_t>(seg, 1, path.size() - 1);
        const double t = std::clamp((at - arc[seg - 1]) / std::max(arc[seg] - arc[seg - 1], 1e-30), 0.0, 1.0);
        const Index va = path[seg - 1], vb = path[seg];
        Eigen::Matrix3d frame = Eigen::Matrix3d::Identity();
        if (!root_frame((1 - t) * N(va) + t * N(vb), P(vb) - P(va), frame)) continue;
        // leaves forward, fanned towards the nearer corner, drooping, then curls away from the eye
        const double fan = 0.5 * (share - 0.45);
        const double droop = radians(row.droop_deg) * (lid.upper ? -1 : 1);
        Vec3 d0 = (forward + fan * outward).normalized();
        d0 = (std::cos(droop) * d0 + std::sin(droop) * up).normalized();
        Vec3 axis = d0.cross(lid.upper ? up : Vec3(-up)).normalized();
        if (!axis.allFinite()) axis = Vec3(1, 0, 0);
        const double curl = radians(row.curl_deg);
        const double length = row.length_mm * mm * jitter(stream + 100, static_cast<std::uint64_t>(i), o.length_jitter) *
                              (1 - 0.35 * std::pow(std::abs(2 * share - 1 - 0.2), 3));  // shorter at the corners
        const Vec3 start = -frame.col(2) * (o.sink_mm * mm);
        add_strand(part.local, frame, start, length, o.segments, o.lashes.root_radius_mm * mm, o.lashes.tip_radius_mm * mm,
                   [&](double s) { return rotate_about(d0, axis, curl * s * s * (3 - 2 * s) * 0.5 + curl * 0.5 * s); });
        // the shape is stored relative to the root, in its frame
        part.root_vertices.push_back({va, vb, vb});
        part.root_weights.push_back(Eigen::Vector3f(static_cast<float>(1 - t), static_cast<float>(t), 0.0f));
        part.reference.push_back({va, vb});
        part.local.melanin_scale.push_back(static_cast<float>(jitter(stream + 200, static_cast<std::uint64_t>(i), o.melanin_variation)));
      }
    }
    lash_count_ = part.local.strand_count();
    if (part.local.strand_count() > 0) parts_.push_back(std::move(part));
  }

  if (o.brows.enabled) {
    const EyebrowOptions& b = o.brows;
    Part part;
    part.material = b.material;
    const FaceRegions parts = face_parts(rest, ibug68, head_parts);  // brows lie on the face's skin alone
    const std::vector<std::uint8_t> on_skin = material_faces(rest, o.skin_materials);
    struct Brow {
      const char* part;
      int tail, head;  // landmark range tail..head (17..21 right, 26..22 left)
    };
    const Brow brows[2] = {{"brow_right", 17, 21}, {"brow_left", 26, 22}};
    std::uint64_t stream = 10;
    for (const Brow& brow : brows) {
      stream += 10;  // each brow its own streams (for_each_root takes stream and stream + 1)
      const FaceRegion* region = parts.find(brow.part);
      require(region != nullptr, std::string("groom: the face has no ") + brow.part + " part");
      // the brow line B(x) from the five landmarks, head to tail
      std::vector<Vec3> line;
      const int step = brow.tail < brow.head ? -1 : 1;
      for (int k = brow.head;; k += step) {
        line.push_back(P(L(k)));
        if (k == brow.tail) break;
      }
      const double x_head = line.front().x(), x_tail = line.back().x();
      const double lateral_sign = x_tail > x_head ? 1.0 : -1.0;
      const Vec3 lateral(lateral_sign, 0, 0);
      const auto brow_y = [&](double x) {
        for (std::size_t i = 1; i < line.size(); ++i) {
          const double a = line[i - 1].x(), c = line[i].x();
          if ((x - a) * (x - c) <= 0 && a != c) return line[i - 1].y() + (line[i].y() - line[i - 1].y()) * (x - a) / (c - a);
        }
        return std::abs(x - x_head) < std::abs(x - x_tail) ? line.front().y() : line.back().y();
      };
      for_each_root(rest, normals, on_skin, region->weight, 0.05, 0.5, b.density_per_mm2, mm, o.seed, stream, [&](const Root& r) {
        const Vec3 n = r.frame.col(2);
        const double along = std::clamp((r.p.x() - x_head) / (x_tail - x_head), 0.0, 1.0);
        double angle = b.head_angle_deg + (b.tail_angle_deg - b.head_angle_deg) * std::sqrt(along);
        const double offset = (r.p.y() - brow_y(r.p.x())) / (0.05 * D);  // + above the line
        angle -= b.herringbone_deg * std::clamp(offset, -1.0, 1.0);
        Vec3 dir = std::cos(radians(angle)) * lateral + std::sin(radians(angle)) * up;
        dir -= n * n.dot(dir);
        if (!(dir.norm() > 1e-9)) return;
        dir.normalize();
        // rises off the skin, then lies back onto it
        add_lying_strand(part, r, dir, radians(b.elevation_deg), 1.4, b.length_mm * mm * jitter(stream + 100, r.id, o.length_jitter),
                         o.segments, o.sink_mm * mm, b.root_radius_mm * mm, b.tip_radius_mm * mm,
                         static_cast<float>(jitter(stream + 200, r.id, o.melanin_variation)));
      });
    }
    brow_count_ = part.local.strand_count();
    if (part.local.strand_count() > 0) parts_.push_back(std::move(part));
  }

  if (o.beard.enabled) {
    const BeardOptions& b = o.beard;
    Part part;
    part.material = b.material;
    const std::vector<float> beard = beard_area(rest, ibug68, head_parts);
    const std::vector<std::uint8_t> on_skin = material_faces(rest, o.skin_materials);
    const double x_mid = 0.5 * (P(L(21)).x() + P(L(22)).x());
    const std::uint64_t stream = 50;
    for_each_root(rest, normals, on_skin, beard, 0.02, 1.0, b.density_per_mm2, mm, o.seed, stream, [&](const Root& r) {
      const Vec3 n = r.frame.col(2);
      // down the face, towards the outline on the sides, jittered
      const double side = std::clamp((r.p.x() - x_mid) / (0.5 * D), -1.0, 1.0);
      Vec3 dir = rotate_about(Vec3(0.35 * side, -1, 0), n, radians(20) * (2 * groom_uniform(o.seed, stream + 2, r.id) - 1));
      dir -= n * n.dot(dir);
      if (!(dir.norm() > 1e-9)) return;
      dir.normalize();
      const int segments = std::max(2, std::min(o.segments, 1 + static_cast<int>(b.length_mm / 2)));
      add_lying_strand(part, r, dir, radians(b.elevation_deg), 1.3, b.length_mm * mm * jitter(stream + 3, r.id, o.length_jitter),
                       segments, o.sink_mm * mm, b.root_radius_mm * mm, b.tip_radius_mm * mm,
                       static_cast<float>(jitter(stream + 4, r.id, o.melanin_variation)));
    });
    beard_count_ = part.local.strand_count();
    if (part.local.strand_count() > 0) parts_.push_back(std::move(part));
  }

  if (o.scalp.enabled && o.scalp.strands > 0) {
    const ScalpHairOptions& h = o.scalp;
    Part part;
    part.material = h.material;
    const std::vector<float> scalp = scalp_area(rest, ibug68, head_parts);
    std::vector<std::string> head = o.skin_materials;
    head.insert(head.end(), o.other_skin_materials.begin(), o.other_skin_materials.end());
    const std::vector<std::uint8_t> on_head = material_faces(rest, o.skin_materials.empty() ? std::vector<std::string>{} : head);
    // the head's skin as a ray-cast scene, to keep the strands on it
    std::vector<SurfaceMaterial> materials;
    if (rest.material_names.empty()) {
      materials.emplace_back();
    } else {
      for (const std::string& name : rest.material_names) {
        SurfaceMaterial m;
        m.name = name;
        m.visible = o.skin_materials.empty() || std::find(head.begin(), head.end(), name) != head.end();
        materials.push_back(m);
      }
    }
    const RenderScene scene(rest, materials);
    const auto face_normal = [&](Index f) {
      Vec3 n = Vec3::Zero();
      const Index b = rest.face_offsets[f], e = rest.face_offsets[f + 1];
      for (Index c = b; c < e; ++c) {
        const Vec3 p = P(rest.face_vertices[c]), q = P(rest.face_vertices[c + 1 < e ? c + 1 : b]);
        n += Vec3((p.y() - q.y()) * (p.z() + q.z()), (p.z() - q.z()) * (p.x() + q.x()), (p.x() - q.x()) * (p.y() + q.y()));
      }
      return n.normalized();
    };
    // the crown: the scalp point nearest to 0.35 D behind the head's axis at the scalp's top
    double top = -1e300, z_axis = 0;
    for (Index v = 0; v < rest.vertex_count(); ++v)
      if (scalp[static_cast<std::size_t>(v)] > 0.5f) top = std::max(top, P(v).y());
    require(top > -1e300, "groom: the mesh has no scalp (scalp_area() is empty)");
    z_axis = 0.5 * (P(L(0)).z() + P(L(16)).z()) - 0.2 * D;
    const Vec3 crown_target(0.5 * (P(L(21)).x() + P(L(22)).x()), top, z_axis - 0.35 * D);
    Vec3 crown = crown_target;
    double best = 1e300;
    for (Index v = 0; v < rest.vertex_count(); ++v)
      if (scalp[static_cast<std::size_t>(v)] > 0.5f && (P(v) - crown_target).squaredNorm() < best) {
        best = (P(v) - crown_target).squaredNorm();
        crown = P(v);
      }
    // roots: per triangle, its weighted share of the strands
    struct Tri {
      std::array<Index, 3> v;
      double share;
    };
    std::vector<Tri> tris;
    double total = 0;
    for (Index f = 0; f < rest.face_count(); ++f) {
      if (!on_head.empty() && !on_head[static_cast<std::size_t>(f)]) continue;
      for_each_fan_triangle(rest, f, [&](const std::array<Index, 3>& c) {
        const std::array<Index, 3> v = corner_vertices(rest, c);
        const double w = (scalp[v[0]] + scalp[v[1]] + scalp[v[2]]) / 3.0;
        if (w <= 0.02) return;
        const double a = 0.5 * (P(v[1]) - P(v[0])).cross(P(v[2]) - P(v[0])).norm() * w;
        tris.push_back({v, a});
        total += a;
      });
    }
    require(total > 0, "groom: the scalp has no area");
    const std::uint64_t stream = 30;
    const int segments = std::clamp(static_cast<int>(std::ceil(h.length_mm / h.segment_mm)), 2, 64);
    const double step_len = h.length_mm * mm / segments;
    const double reach = 0.25 * D;  // how far above a step the projection's ray starts
    std::uint64_t id = 0;
    for (std::size_t t = 0; t < tris.size(); ++t) {
      const double expected = h.strands * tris[t].share / total;
      const int count = static_cast<int>(std::floor(expected + groom_uniform(o.seed, stream, 8 * t)));
      const auto& v = tris[t].v;
      for (int c = 0; c < count; ++c, ++id) {
        double r1 = groom_uniform(o.seed, stream + 1, 4 * id), r2 = groom_uniform(o.seed, stream + 1, 4 * id + 1);
        if (r1 + r2 > 1) {
          r1 = 1 - r1;
          r2 = 1 - r2;
        }
        const Eigen::Vector3f bary(static_cast<float>(1 - r1 - r2), static_cast<float>(r1), static_cast<float>(r2));
        const Vec3 root = bary[0] * P(v[0]) + bary[1] * P(v[1]) + bary[2] * P(v[2]);
        Eigen::Matrix3d frame = Eigen::Matrix3d::Identity();
        if (!root_frame(bary[0] * N(v[0]) + bary[1] * N(v[1]) + bary[2] * N(v[2]), P(v[1]) - P(v[0]), frame)) continue;
        const double jitter_angle = radians(h.direction_jitter_deg) * (2 * groom_uniform(o.seed, stream + 2, id) - 1);
        const double phase = 2 * kPi * groom_uniform(o.seed, stream + 3, id);
        const double lift = h.volume_mm * mm * (0.2 + 0.8 * groom_uniform(o.seed, stream + 4, id));
        // shorter towards the hairline (the root's scalp weight, soft over 0.02 D)
        const double w_root = bary[0] * scalp[v[0]] + bary[1] * scalp[v[1]] + bary[2] * scalp[v[2]];
        const double length_scale = jitter(stream + 5, id, o.length_jitter) * (0.4 + 0.6 * std::clamp(w_root, 0.0, 1.0));
        // walk along the head from the root
        std::vector<Vec3> points{root - frame.col(2) * (o.sink_mm * mm)};
        Vec3 surface = root, n = frame.col(2);
        for (int k = 1; k <= segments; ++k) {
          const double s = static_cast<double>(k) / segments;
          Vec3 d = (surface - crown).normalized() + h.gravity * Vec3(0, -1, 0);
          d -= n * n.dot(d);
          if (!(d.norm() > 1e-9)) d = frame.col(0);
          d.normalize();
          d = rotate_about(d, n, jitter_angle + h.wave * std::sin(2 * kPi * 1.5 * s + phase));
          const Vec3 q = surface + d * (step_len * length_scale);
          const RenderScene::Hit hit = scene.intersect(q + n * reach, -n, 0.0, 2 * reach);
          // a step that leaves the head (no skin under it) or jumps to other skin (an ear) ends the strand
          if (!hit.hit || std::abs(hit.t - reach) > step_len * length_scale) break;
          surface = q + n * reach - n * hit.t;
          const Vec3 fn = face_normal(scene.triangle_face(hit.triangle));
          if (fn.allFinite() && fn.dot(n) > 0.2) n = fn;
          points.push_back(surface + n * (lift * s * s * (3 - 2 * s) + 0.5 * h.root_radius_mm * mm));
        }
        if (points.size() < 2) continue;
        const Index first = part.local.point_count();
        part.local.points.conservativeResize(first + static_cast<Index>(points.size()), 3);
        part.local.radii.conservativeResize(first + static_cast<Index>(points.size()));
        for (std::size_t k = 0; k < points.size(); ++k) {
          const double s = static_cast<double>(k) / segments;
          part.local.points.row(first + static_cast<Index>(k)) = (frame.transpose() * (points[k] - root)).transpose().cast<float>();
          part.local.radii[first + static_cast<Index>(k)] =
              static_cast<float>((h.root_radius_mm + (h.tip_radius_mm - h.root_radius_mm) * s) * mm);
        }
        part.local.offsets.push_back(part.local.point_count());
        part.root_vertices.push_back(v);
        part.root_weights.push_back(bary);
        part.reference.push_back({v[0], v[1]});
        part.local.melanin_scale.push_back(static_cast<float>(jitter(stream + 6, id, o.melanin_variation)));
      }
    }
    scalp_count_ = part.local.strand_count();
    if (part.local.strand_count() > 0) parts_.push_back(std::move(part));
  }
}

std::vector<StrandGroup> Groom::pose(PositionsRef positions, const MatrixX3fR& normals) const {
  std::vector<StrandGroup> out;
  if (parts_.empty()) return out;
  validate_positions(positions, vertex_count_, "groom positions");
  require(normals.rows() == vertex_count_ && normals.allFinite(),
          "groom: " + std::to_string(normals.rows()) + " finite vertex normals expected for " + std::to_string(vertex_count_) +
              " vertices");
  const auto P = [&](Index v) -> Vec3 { return positions.row(v).cast<double>().transpose(); };
  const auto N = [&](Index v) -> Vec3 { return normals.row(v).cast<double>().transpose(); };
  for (const Part& part : parts_) {
    StrandGroup g;
    g.material = part.material;
    g.strands = part.local;
    for (Index k = 0; k < part.local.strand_count(); ++k) {
      const auto& v = part.root_vertices[static_cast<std::size_t>(k)];
      const Eigen::Vector3f& w = part.root_weights[static_cast<std::size_t>(k)];
      const Vec3 root = w[0] * P(v[0]) + w[1] * P(v[1]) + w[2] * P(v[2]);
      Eigen::Matrix3d frame = Eigen::Matrix3d::Identity();
      const auto& r = part.reference[static_cast<std::size_t>(k)];
      if (!root_frame(w[0] * N(v[0]) + w[1] * N(v[1]) + w[2] * N(v[2]), P(r[1]) - P(r[0]), frame))
        frame = Eigen::Matrix3d::Identity();  // a collapsed face: the strand keeps the world axes
      for (Index i = part.local.offsets[k]; i < part.local.offsets[k + 1]; ++i) {
        const Vec3 q = root + frame * part.local.points.row(i).cast<double>().transpose();
        g.strands.points.row(i) = q.transpose().cast<float>();
      }
    }
    out.push_back(std::move(g));
  }
  return out;
}

Index Groom::strand_count() const {
  Index n = 0;
  for (const Part& p : parts_) n += p.local.strand_count();
  return n;
}
}  // namespace furrow
