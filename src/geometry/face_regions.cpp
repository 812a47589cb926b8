#include <furrow/core/error.h>
#include <furrow/geometry/normals.h>
#include <furrow/geometry/face_regions.h>
#include <furrow/geometry/topology.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>

namespace furrow {
namespace {

using Vec2 = Eigen::Vector2d;

// Margin of every soft constraint, in units of D.
constexpr double kMargin = 0.03;
// The lid creases' lines (docs/regions.md), in D: the upper crease's height above the upper lid's
// margin along the skin (6.7 mm at D = 89 mm; 6.4 +- 1.2 mm measured, Cartwright et al. 1994), the
// lower crease's distance below the lower lid's margin in the frontal plane (5 to 7 mm), and the
// half-width of their bands.
constexpr double kUpperCreaseHeight = 0.075;
constexpr double kLowerCreaseDrop = 0.06;
constexpr double kCreaseBand = 0.04;
// The glabellar ("11") lines, in D: each runs up from kGlabellarLineBottom below the inner brow end's
// height (landmarks 21, 22: the brow's upper edge) to kGlabellarLineTop above it, at
// kGlabellarLineInset of the way from the inner brow end to the midline, kGlabellarLineSpread further
// out at its top; the band is kGlabellarLineBand either side. The lines lie between the brows' heads,
// where the corrugators insert into the skin just above the inner brow, and are 1 to 1.5 cm long
// (docs/regions.md).
constexpr double kGlabellarLineBottom = 0.08;
constexpr double kGlabellarLineTop = 0.10;
constexpr double kGlabellarLineInset = 0.4;
constexpr double kGlabellarLineSpread = 0.015;
constexpr double kGlabellarLineBand = 0.03;

// 0 below lo, 1 above hi, a cubic smooth step between.
double smooth(double x, double lo, double hi) {
  if (x <= lo) return 0.0;
  if (x >= hi) return 1.0;
  const double t = (x - lo) / (hi - lo);
  return t * t * (3 - 2 * t);
}
// Soft x >= a (full weight from a, zero at a - m); soft x <= b likewise.
double above(double x, double a, double m) { return smooth(x, a - m, a); }
double below(double x, double b, double m) { return smooth(-x, -b - m, -b); }
double between(double x, double a, double b, double m) { return above(x, a, m) * below(x, b, m); }

// A polyline y(x) through landmark points (sorted by x), held constant beyond its ends.
struct Polyline {
  std::vector<Vec2> p;
  double at(double x) const {
    if (x <= p.front().x()) return p.front().y();
    if (x >= p.back().x()) return p.back().y();
    for (std::size_t k = 1; k < p.size(); ++k) {
      if (x <= p[k].x()) {
        const double t = (x - p[k - 1].x()) / std::max(p[k].x() - p[k - 1].x(), 1e-12);
        return p[k - 1].y() + t * (p[k].y() - p[k - 1].y());
      }
    }
    return p.back().y();
  }
};

Polyline polyline(const std::vector<Vec2>& points) {
  Polyline l{points};
  std::sort(l.p.begin(), l.p.end(), [](const Vec2& a, const Vec2& b) { return a.x() < b.x(); });
  return l;
}


// Signed distance from q to the segment ab (positive to the left of a -> b), and the segment
// parameter of the closest point (unclamped).
double segment_offset(const Vec2& q, const Vec2& a, const Vec2& b, double* t_out) {
  const Vec2 ab = b - a;
  const double t = (q - a).dot(ab) / std::max(ab.squaredNorm(), 1e-24);
  *t_out = t;
  const double cross = ab.x() * (q - a).y() - ab.y() * (q - a).x();
  const double d = (q - (a + std::clamp(t, 0.0, 1.0) * ab)).norm();
  return cross < 0 ? -d : d;
}

const std::map<std::string, std::vector<std::string>>& groups() {
  static const std::map<std::string, std::vector<std::string>> g = {
      {"forehead", {"forehead"}},
      {"glabella", {"glabella"}},
      {"crows_feet", {"crows_feet_right", "crows_feet_left"}},
      {"eyelids", {"upper_eyelid_right", "upper_eyelid_left", "lower_eyelid_right", "lower_eyelid_left"}},
      {"upper_eyelids", {"upper_eyelid_right", "upper_eyelid_left"}},
      {"lower_eyelids", {"lower_eyelid_right", "lower_eyelid_left"}},
      {"bunny_lines", {"bunny_right", "bunny_left"}},
      {"nasolabial", {"nasolabial_right", "nasolabial_left"}},
      {"marionette", {"marionette_right", "marionette_left"}},
      {"upper_lid_creases", {"upper_lid_crease_right", "upper_lid_crease_left"}},
      {"lower_lid_creases", {"lower_lid_crease_right", "lower_lid_crease_left"}},
      {"glabellar_lines", {"glabellar_line_right", "glabellar_line_left"}},
  };
  return g;
}

}  // namespace

const std::vector<std::string>& face_region_names() {
  static const std::vector<std::string> n = {
      "forehead",          "glabella",         "crows_feet_right",   "crows_feet_left",  "upper_eyelid_right",
      "upper_eyelid_left", "lower_eyelid_right", "lower_eyelid_left", "bunny_right",      "bunny_left",
      "nasolabial_right",  "nasolabial_left",  "marionette_right",   "marionette_left",  "upper_lid_crease_right",
      "upper_lid_crease_left", "lower_lid_crease_right", "lower_lid_crease_left", "glabellar_line_right",
      "glabellar_line_left"};
  return n;
}

const std::vector<std::string>& face_region_groups() {
  static const std::vector<std::string> g = {"forehead",      "glabella",    "crows_feet", "eyelids",
                                             "upper_eyelids", "lower_eyelids", "bunny_lines", "nasolabial",
                                             "marionette",    "upper_lid_creases", "lower_lid_creases",
                                             "glabellar_lines"};
  return g;
}

const std::vector<std::string>& face_region_group_members(const std::string& group) {
  const auto it = groups().find(group);
  if (it == groups().end()) {
    std::string list;
    for (const std::string& g : face_region_groups()) list += (list.empty() ? "" : ", ") + g;
    throw InvalidInput("unknown face region group '" + group + "' (groups: " + list + ")");
  }
  return it->second;
}

const FaceRegion* FaceRegions::find(const std::string& name) const {
  for (const FaceRegion& r : regions)
    if (r.name == name) return &r;
  return nullptr;
}

std::vector<float> FaceRegions::group_weight(const std::string& group) const {
  const std::vector<std::string>& members = face_region_group_members(group);
  std::vector<float> w;
  for (const std::string& name : members) {
    const FaceRegion* r = find(name);
    if (!r) continue;
    if (w.empty()) w.assign(r->weight.size(), 0.0f);
    for (std::size_t v = 0; v < w.size(); ++v) w[v] = std::max(w[v], r->weight[v]);
  }
  return w;
}

namespace {

// A face mesh's 68 landmarks, checked (`what` names the caller), with what both region sets
// measure from them: D, the midline between the brows' heads, the brow polyline B(x).
struct FaceLandmarks {
  const Mesh& mesh;
  const std::vector<Index>& ibug68;
  double D = 0;
  double x_mid = 0;
  Polyline brow;
  Polyline jaw, jaw_depth;  ///< the jaw line J(x) from one jaw angle to the other (4-12), in the frontal plane and in depth

  FaceLandmarks(const Mesh& m, const std::vector<Index>& l, const std::string& what) : mesh(m), ibug68(l) {
    validate(mesh, "face mesh");
    require(ibug68.size() == 68, what + ": " + std::to_string(ibug68.size()) +
                                     " landmark vertices given; expected the 68 iBUG points");
    const Index nv = mesh.vertex_count();
    for (std::size_t k = 0; k < ibug68.size(); ++k)
      require(ibug68[k] >= 0 && ibug68[k] < nv, what + ": landmark " + std::to_string(k) + " is vertex " +
                                                    std::to_string(ibug68[k]) + "; the mesh has " + std::to_string(nv) +
                                                    " vertices");
    D = (at(36) - at(45)).norm();
    require(D > 0 && std::isfinite(D), what + ": the outer eye corners (landmarks 36 and 45) coincide");
    x_mid = 0.5 * (at(21).x() + at(22).x());
    std::vector<Vec2> points;
    for (int k = 17; k <= 26; ++k) points.push_back(xy(k));
    brow = polyline(points);
    std::vector<Vec2> jaw_y, jaw_z;
    for (int k = 4; k <= 12; ++k) {
      jaw_y.push_back(xy(k));
      jaw_z.push_back({at(k).x(), at(k).z()});
    }
    jaw = polyline(jaw_y);
    jaw_depth = polyline(jaw_z);
  }
  Eigen::Vector3d at(int k) const { return mesh.positions.row(ibug68[static_cast<std::size_t>(k)]).cast<double>().transpose(); }
  Vec2 xy(int k) const { return at(k).head<2>(); }
  /// +1 where landmark k lies on the +x side of the midline (the subject's left in ICT-FaceKit), else -1.
  double out_dir(int k) const { return at(k).x() > x_mid ? 1.0 : -1.0; }
};

const FaceRegion& named_part(const FaceRegions& r, const std::string& name) {
  const FaceRegion* x = r.find(name);
  if (!x) throw std::logic_error("face part " + name);
  return *x;
}

// The region `name` of `r` (one of the names it was made with).
FaceRegion& named(FaceRegions& r, const std::string& name) {
  for (FaceRegion& x : r.regions)
    if (x.name == name) return x;
  throw std::logic_error("face region " + name);
}

}  // namespace

FaceRegions face_regions(const Mesh& mesh, const std::vector<Index>& ibug68, const FaceRegionOptions& options) {
  const FaceLandmarks lm(mesh, ibug68, "face regions");
  const double D = lm.D, x_mid = lm.x_mid;
  const Polyline& brow = lm.brow;
  const Index nv = mesh.vertex_count();
  const auto L = [&](int k) { return lm.at(k); };
  const auto L2 = [&](int k) { return lm.xy(k); };
  const auto out_dir = [&](int k) { return lm.out_dir(k); };
  const double m = kMargin * D;

  // Candidate vertices and their normals.
  std::vector<char> candidate(static_cast<std::size_t>(nv), 0);
  for (Index v : material_vertices(mesh, options.materials)) candidate[static_cast<std::size_t>(v)] = 1;
  const MatrixX3fR normals = angle_weighted_normals(mesh, mesh.positions);

  // The eyes (iBUG: the subject's right 36-41, left 42-47): outer and inner corner, upper and lower lid.
  struct Eye {
    const char* side;
    int outer, inner;
    Polyline upper, lower;
  };
  const Eye eyes[2] = {{"right", 36, 39, polyline({L2(36), L2(37), L2(38), L2(39)}), polyline({L2(36), L2(41), L2(40), L2(39)})},
                       {"left", 45, 42, polyline({L2(42), L2(43), L2(44), L2(45)}), polyline({L2(42), L2(47), L2(46), L2(45)})}};
  // The sides of the nose and mouth: the subject's right alar landmark 31 and mouth corner 48, left 35, 54.
  struct Side {
    const char* side;
    int alar, corner;
  };
  const Side sides[2] = {{"right", 31, 48}, {"left", 35, 54}};
  // +1 where a side's landmarks have larger x than the midline (the subject's left in ICT-FaceKit)

  FaceRegions out;
  out.unit = D;
  for (const std::string& name : face_region_names()) {
    FaceRegion r;
    r.name = name;
    r.weight.assign(static_cast<std::size_t>(nv), 0.0f);
    if (name.rfind("nasolabial", 0) == 0 || name.rfind("marionette", 0) == 0 || name.find("_lid_crease_") != std::string::npos ||
        name.rfind("glabellar_line", 0) == 0)
      r.centerline_offset.assign(static_cast<std::size_t>(nv), 0.0f);
    out.regions.push_back(std::move(r));
  }
  auto region = [&](const std::string& name) -> FaceRegion& { return named(out, name); };

  const double x17 = L(17).x(), x26 = L(26).x();
  const double forehead_x_lo = std::min(x17, x26) - 0.05 * D, forehead_x_hi = std::max(x17, x26) + 0.05 * D;
  const double glabella_half = 0.5 * std::abs(L(22).x() - L(21).x()) + 0.04 * D;
  for (Index v = 0; v < nv; ++v) {
    if (!candidate[static_cast<std::size_t>(v)]) continue;
    const Eigen::Vector3d p = mesh.positions.row(v).cast<double>().transpose();
    const Vec2 q = p.head<2>();
    const double nz = normals(v, 2);
    const double by = brow.at(q.x());
    const auto set = [&](const std::string& name, double w) {
      if (w > 0) region(name).weight[static_cast<std::size_t>(v)] = static_cast<float>(w);
    };

    set("forehead", between(q.y() - by, 0.08 * D, 0.55 * D, m) * between(q.x(), forehead_x_lo, forehead_x_hi, m) *
                        above(nz, 0.35, 0.15));
    set("glabella", below(std::abs(q.x() - x_mid), glabella_half, m) *
                        between(q.y(), L(27).y() - 0.05 * D, brow.at(x_mid) + 0.12 * D, m) * above(nz, 0.2, 0.15));

    for (const Eye& eye : eyes) {
      const std::string side = eye.side;
      const Vec2 rel = q - L2(eye.outer);
      const double lateral = rel.x() * out_dir(eye.outer);  // > 0 away from the nose
      const double dist = rel.norm();
      const double angle = std::atan2(std::abs(rel.y()), std::max(lateral, 1e-12)) * 180.0 / std::numbers::pi;
      set("crows_feet_" + side, above(lateral, 0.0, m) * between(dist, 0.03 * D, 0.33 * D, m) *
                                    below(angle, 55.0, 10.0) * below(q.y(), by - 0.02 * D, m));
      const double x_lo = std::min(L(eye.outer).x(), L(eye.inner).x());
      const double x_hi = std::max(L(eye.outer).x(), L(eye.inner).x());
      set("upper_eyelid_" + side, between(q.x(), x_lo, x_hi, m) *
                                      between(q.y(), eye.upper.at(q.x()), by - 0.03 * D, m) * above(nz, 0.0, 0.2));
      set("lower_eyelid_" + side, between(q.x(), x_lo - 0.03 * D, x_hi + 0.03 * D, m) *
                                      between(q.y(), eye.lower.at(q.x()) - 0.17 * D, eye.lower.at(q.x()), m) *
                                      above(nz, 0.0, 0.2));
      // The lower lid's crease (infratarsal), as a line kLowerCreaseDrop below W(x); the upper one is
      // measured along the skin, after this loop.
      const double dl = q.y() - (eye.lower.at(q.x()) - kLowerCreaseDrop * D);
      FaceRegion& lc = region("lower_lid_crease_" + side);
      lc.centerline_offset[static_cast<std::size_t>(v)] = static_cast<float>(dl);
      set(lc.name, between(q.x(), x_lo, x_hi, m) * above(nz, 0.0, 0.2) * below(std::abs(dl), kCreaseBand * D, m));
    }
    for (const Side& sd : sides) {
      const std::string side = sd.side;
      const double o = out_dir(sd.alar);
      const double dx = (q.x() - x_mid) * o;  // > 0 on this side of the midline
      set("bunny_" + side, between(dx, 0.03 * D, 0.16 * D, m) * between(q.y(), L(30).y() + 0.08 * D, L(27).y() + 0.03 * D, m));
      double t = 0;
      const Vec2 a = L2(sd.alar) + Vec2(0.09 * D * o, 0.06 * D);
      const Vec2 b = L2(sd.corner) + Vec2(0.08 * D * o, -0.03 * D);
      double d = segment_offset(q, a, b, &t);
      FaceRegion& nl = region("nasolabial_" + side);
      nl.centerline_offset[static_cast<std::size_t>(v)] = static_cast<float>(d);
      set(nl.name, below(std::abs(d), 0.08 * D, m) * between(t, 0.0, 1.0, 0.15) * above(nz, 0.0, 0.2));
      const Vec2 c0 = L2(sd.corner) + Vec2(0.02 * D * o, -0.04 * D);
      const Vec2 c1 = c0 + Vec2(0.01 * D * o, -0.28 * D);
      d = segment_offset(q, c0, c1, &t);
      FaceRegion& mr = region("marionette_" + side);
      mr.centerline_offset[static_cast<std::size_t>(v)] = static_cast<float>(d);
      set(mr.name, below(std::abs(d), 0.05 * D, m) * between(t, 0.0, 1.0, 0.15) * above(nz, 0.0, 0.2));
      // The glabellar line of this side, from the inner brow end (21 right, 22 left) towards the
      // midline, upwards.
      const int brow_head = o * (L(22).x() - L(21).x()) > 0 ? 22 : 21;
      const double head_dx = (L(brow_head).x() - x_mid) * o;
      const Vec2 g0(x_mid + o * (1.0 - kGlabellarLineInset) * head_dx, L(brow_head).y() - kGlabellarLineBottom * D);
      const Vec2 g1(g0.x() + o * kGlabellarLineSpread * D, L(brow_head).y() + kGlabellarLineTop * D);
      d = segment_offset(q, g0, g1, &t);
      FaceRegion& gl = region("glabellar_line_" + side);
      gl.centerline_offset[static_cast<std::size_t>(v)] = static_cast<float>(d);
      set(gl.name, below(std::abs(d), kGlabellarLineBand * D, m) * between(t, 0.0, 1.0, 0.15) * above(nz, 0.2, 0.15));
    }
  }

  // The upper lid's crease lies kUpperCreaseHeight above the lid margin along the skin, not in the
  // frontal plane: on an open eye the skin between them folds back under the skin above, so a
  // height in the plane would cross the fold twice. Distances are shortest paths over the mesh's
  // edges inside the upper lid's region, from the margin (the edge paths joining the lid's
  // landmarks, e.g. 36-37-38-39).
  const EdgeTopology topology = build_edge_topology(mesh);
  for (const Eye& eye : eyes) {
    const std::string side = eye.side;
    const FaceRegion& lid = region("upper_eyelid_" + side);
    FaceRegion& crease = region("upper_lid_crease_" + side);
    std::vector<char> allowed(static_cast<std::size_t>(nv), 0);
    for (Index v = 0; v < nv; ++v) allowed[static_cast<std::size_t>(v)] = lid.weight[static_cast<std::size_t>(v)] > 0;
    const int first = eye.outer < eye.inner ? eye.outer : eye.inner;  // 36..39 or 42..45
    std::vector<Index> landmarks;
    for (int k = first; k < first + 4; ++k) {
      landmarks.push_back(ibug68[static_cast<std::size_t>(k)]);
      allowed[static_cast<std::size_t>(landmarks.back())] = 1;
    }
    const std::vector<Index> margin = edge_path_through(mesh.positions, topology, landmarks, allowed);
    const std::vector<double> along = edge_distances(mesh.positions, topology, margin, allowed);
    const double x_lo = std::min(L(eye.outer).x(), L(eye.inner).x());
    const double x_hi = std::max(L(eye.outer).x(), L(eye.inner).x());
    for (Index v = 0; v < nv; ++v) {
      const double g = along[static_cast<std::size_t>(v)];
      if (!candidate[static_cast<std::size_t>(v)] || !std::isfinite(g)) {
        crease.centerline_offset[static_cast<std::size_t>(v)] = static_cast<float>(D);
        continue;
      }
      const double d = g - kUpperCreaseHeight * D;
      crease.centerline_offset[static_cast<std::size_t>(v)] = static_cast<float>(d);
      const double w = between(mesh.positions(v, 0), x_lo, x_hi, m) * above(normals(v, 2), 0.0, 0.2) *
                       below(std::abs(d), kCreaseBand * D, m);
      if (w > 0) crease.weight[static_cast<std::size_t>(v)] = static_cast<float>(w);
    }
  }
  return out;
}

// ---- Parts for segmentation (docs/regions.md#parts) ----

namespace {

// Margin of the parts' soft constraints, in D: a vertex belongs to a part at weight 0.5, half a
// margin outside each constraint.
constexpr double kPartMargin = 0.02;

// A piecewise-linear function through (x, y) knots sorted by x, constant beyond its ends.
double piecewise(const std::vector<Vec2>& knots, double x) {
  if (x <= knots.front().x()) return knots.front().y();
  for (std::size_t k = 1; k < knots.size(); ++k)
    if (x <= knots[k].x()) {
      const double t = (x - knots[k - 1].x()) / std::max(knots[k].x() - knots[k - 1].x(), 1e-12);
      return knots[k - 1].y() + t * (knots[k].y() - knots[k - 1].y());
    }
  return knots.back().y();
}

// Signed distance from q to the closed polygon `ring`: positive inside (even-odd rule).
double polygon_signed_distance(const Vec2& q, const std::vector<Vec2>& ring) {
  bool inside = false;
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
    const Vec2& a = ring[i];
    const Vec2& b = ring[j];
    if ((a.y() > q.y()) != (b.y() > q.y()) && q.x() < (b.x() - a.x()) * (q.y() - a.y()) / (b.y() - a.y()) + a.x())
      inside = !inside;
    double t = 0;
    d = std::min(d, std::abs(segment_offset(q, a, b, &t)));
  }
  return inside ? d : -d;
}

}  // namespace

const std::vector<std::string>& face_part_names() {
  static const std::vector<std::string> n = {"nose",     "top_lip",  "bottom_lip",     "brow_right", "brow_left",
                                             "ear_right", "ear_left", "mouth_interior", "neck"};
  return n;
}

FaceRegions face_parts(const Mesh& mesh, const std::vector<Index>& ibug68, const FacePartOptions& options) {
  const FaceLandmarks lm(mesh, ibug68, "face parts");
  const double D = lm.D, x_mid = lm.x_mid;
  const Polyline& brow = lm.brow;
  const Index nv = mesh.vertex_count();
  const auto L = [&](int k) { return lm.at(k); };
  const auto L2 = [&](int k) { return lm.xy(k); };
  const auto out_dir = [&](int k) { return lm.out_dir(k); };
  const double m = kPartMargin * D;
  // 1: the face's skin; 2: other skin (a vertex on both is the face's)
  std::vector<char> candidate(static_cast<std::size_t>(nv), 0);
  if (!options.other_skin_materials.empty())
    for (Index v : material_vertices(mesh, options.other_skin_materials)) candidate[static_cast<std::size_t>(v)] = 2;
  for (Index v : material_vertices(mesh, options.face_materials)) candidate[static_cast<std::size_t>(v)] = 1;

  // The mouth socket's box.
  const double socket_half = 0.5 * std::abs(L(54).x() - L(48).x()) + 0.15 * D;
  double lips_front = -std::numeric_limits<double>::infinity();
  for (int k = 48; k <= 67; ++k) lips_front = std::max(lips_front, L(k).z());
  const double socket_back = 0.5 * (L(0).z() + L(16).z()) - 0.5 * D;
  // The nose: its base, and its half-width as a function of height.
  const Polyline nose_base = polyline({L2(31), L2(32), L2(33), L2(34), L2(35)});
  const double alar = 0.5 * std::abs(L(35).x() - L(31).x()) + 0.06 * D;
  const double nose_top = L(27).y() + 0.06 * D;
  std::vector<Vec2> nose_width = {{std::min(L(31).y(), L(35).y()) - 0.1 * D, alar}, {L(30).y(), alar},
                                  {L(28).y(), 0.13 * D}, {nose_top, 0.07 * D}};
  std::sort(nose_width.begin(), nose_width.end(), [](const Vec2& a, const Vec2& b) { return a.x() < b.x(); });
  // The lips: the outer contour, and the mouth line between them.
  std::vector<Vec2> lips;
  for (int k = 48; k <= 59; ++k) lips.push_back(L2(k));
  const Polyline mouth = polyline({L2(48), L2(60), 0.5 * (L2(61) + L2(67)), 0.5 * (L2(62) + L2(66)),
                                   0.5 * (L2(63) + L2(65)), L2(64), L2(54)});
  // The jaw line from one jaw angle to the other (4-12), in the frontal plane and in depth.
  const Polyline& jaw = lm.jaw;
  const Polyline& jaw_depth = lm.jaw_depth;
  const double jaw_angle_y = 0.5 * (L(4).y() + L(12).y());
  struct Side {
    const char* side;
    int head, tail, jaw_top;
  };
  const Side sides[2] = {{"right", 21, 17, 0}, {"left", 22, 26, 16}};

  FaceRegions out;
  out.unit = D;
  for (const std::string& name : face_part_names()) out.regions.push_back({name, std::vector<float>(static_cast<std::size_t>(nv), 0.0f), {}});
  auto part = [&](const std::string& name) -> FaceRegion& { return named(out, name); };

  for (Index v = 0; v < nv; ++v) {
    if (!candidate[static_cast<std::size_t>(v)]) continue;
    const Eigen::Vector3d p = mesh.positions.row(v).cast<double>().transpose();
    const Vec2 q = p.head<2>();
    const auto set = [&](const std::string& name, double w) {
      if (w > 0) part(name).weight[static_cast<std::size_t>(v)] = static_cast<float>(w);
    };
    // The neck: below the jaw line at the front; behind it the boundary rises to the jaw angles'
    // height, over 0.25 D of depth.
    const double behind = smooth(jaw_depth.at(q.x()) - p.z(), 0.0, 0.25 * D);
    set("neck", below(q.y(), jaw.at(q.x()) + behind * (jaw_angle_y - jaw.at(q.x())), m));
    if (candidate[static_cast<std::size_t>(v)] == 2) {
      set("mouth_interior", below(std::abs(q.x() - x_mid), socket_half, m) *
                                between(q.y(), L(57).y() - 0.25 * D, L(51).y() + 0.3 * D, m) *
                                between(p.z(), socket_back, lips_front, m));
      continue;
    }
    set("nose", between(q.y(), nose_base.at(q.x()) - 0.01 * D, nose_top, m) *
                    below(std::abs(q.x() - x_mid), piecewise(nose_width, q.y()), m));
    const double lip = above(polygon_signed_distance(q, lips), 0.0, m);
    const double up = smooth(q.y() - mouth.at(q.x()), -0.005 * D, 0.005 * D);
    set("top_lip", lip * up);
    set("bottom_lip", lip * (1 - up));
    for (const Side& sd : sides) {
      const std::string side = sd.side;
      const double o = out_dir(sd.tail);
      const double along = (q.x() - L(sd.head).x()) * o;  // from the brow's head towards its tail
      const double length = std::max((L(sd.tail).x() - L(sd.head).x()) * o, 1e-12);
      const double thickness = (0.09 + (0.035 - 0.09) * std::clamp(along / length, 0.0, 1.0)) * D;
      const double by = brow.at(q.x());
      set("brow_" + side, between(along, -0.02 * D, length + 0.02 * D, m) *
                              between(q.y(), by - thickness, by + 0.01 * D, m));
      const Eigen::Vector3d j = L(sd.jaw_top);
      set("ear_" + side, between(j.z() - p.z(), 0.24 * D, 0.7 * D, m) *
                             between(q.y() - j.y(), -0.64 * D, 0.04 * D, m) *
                             above((q.x() - x_mid) * o, 0.85 * (j.x() - x_mid) * o, m));
    }
  }
  return out;
}

// Per vertex, the largest weight of the parts `names` of `parts`.
std::vector<float> largest_part_weight(const FaceRegions& parts, std::initializer_list<const char*> names) {
  std::vector<float> w;
  for (const char* name : names) {
    const std::vector<float>& e = named_part(parts, name).weight;
    if (w.empty()) w.assign(e.size(), 0.0f);
    for (std::size_t i = 0; i < w.size(); ++i) w[i] = std::max(w[i], e[i]);
  }
  return w;
}

std::vector<float> expression_area(const Mesh& mesh, const std::vector<Index>& ibug68, const FacePartOptions& options) {
  const FaceRegions parts = face_parts(mesh, ibug68, options);
  const FaceLandmarks lm(mesh, ibug68, "expression area");
  const double D = lm.D, x_mid = lm.x_mid, m = kPartMargin * D;
  const double half_width = std::max(std::abs(lm.at(0).x() - x_mid), std::abs(lm.at(16).x() - x_mid)) + 0.02 * D;
  const double back = 0.5 * (lm.at(0).z() + lm.at(16).z()) - 0.15 * D;
  const std::vector<float> out = largest_part_weight(parts, {"ear_right", "ear_left", "mouth_interior"});
  std::vector<float> w = named_part(parts, "neck").weight;
  for (Index v : material_vertices(mesh, options.face_materials)) {
    const Eigen::Vector3d p = mesh.positions.row(v).cast<double>().transpose();
    const std::size_t i = static_cast<std::size_t>(v);
    const double face = below(p.y(), lm.brow.at(p.x()) + 0.6 * D, m) * below(std::abs(p.x() - x_mid), half_width, m) *
                        above(p.z(), back, m);
    w[i] = std::max(w[i], static_cast<float>(face));
  }
  for (std::size_t i = 0; i < w.size(); ++i) w[i] *= 1.0f - out[i];
  return w;
}

std::vector<float> scalp_area(const Mesh& mesh, const std::vector<Index>& ibug68, const FacePartOptions& options) {
  const FaceRegions parts = face_parts(mesh, ibug68, options);
  const FaceLandmarks lm(mesh, ibug68, "scalp area");
  const double D = lm.D, x_mid = lm.x_mid, m = kPartMargin * D;
  const double y_brow = 0.5 * (lm.at(19).y() + lm.at(24).y());
  const double y_eye = 0.5 * (lm.at(36).y() + lm.at(45).y());
  const double y_jaw = 0.5 * (lm.at(0).y() + lm.at(16).y());
  const double z_centre = 0.5 * (lm.at(0).z() + lm.at(16).z()) - 0.2 * D;
  // the hairline's height by azimuth about the vertical axis (x_mid, z_centre), 0 = the front
  const double knots_deg[7] = {0, 30, 55, 80, 105, 140, 180};
  const double heights[7] = {y_brow + 0.62 * D, y_brow + 0.62 * D, y_brow + 0.40 * D, y_eye + 0.05 * D,
                             y_eye + 0.05 * D, y_jaw - 0.2 * D, y_jaw - 0.35 * D};
  const auto hairline = [&](double deg) {
    for (int k = 1; k < 7; ++k)
      if (deg <= knots_deg[k])
        return heights[k - 1] + (heights[k] - heights[k - 1]) * (deg - knots_deg[k - 1]) / (knots_deg[k] - knots_deg[k - 1]);
    return heights[6];
  };
  const std::vector<float> out = largest_part_weight(parts, {"ear_right", "ear_left", "mouth_interior"});
  std::vector<float> w(static_cast<std::size_t>(mesh.vertex_count()), 0.0f);
  std::vector<std::string> skin = options.face_materials;
  skin.insert(skin.end(), options.other_skin_materials.begin(), options.other_skin_materials.end());
  if (options.face_materials.empty()) skin.clear();  // every face
  for (Index v : material_vertices(mesh, skin)) {
    const Eigen::Vector3d p = mesh.positions.row(v).cast<double>().transpose();
    const double deg = std::atan2(std::abs(p.x() - x_mid), p.z() - z_centre) * 180.0 / std::numbers::pi;
    const std::size_t i = static_cast<std::size_t>(v);
    w[i] = static_cast<float>(above(p.y(), hairline(deg), m) * (1.0 - out[i]));
  }
  return w;
}

std::vector<float> beard_area(const Mesh& mesh, const std::vector<Index>& ibug68, const FacePartOptions& options) {
  const FaceRegions parts = face_parts(mesh, ibug68, options);
  const FaceLandmarks lm(mesh, ibug68, "beard area");
  const double D = lm.D, x_mid = lm.x_mid, m = kPartMargin * D;
  const double y_eye = 0.5 * (lm.at(36).y() + lm.at(45).y());
  const double y_nose_base = lm.at(33).y();
  // the cheek line: from the sideburns' foot in front of each ear down to 0.12 D outside the mouth's
  // corners at the nose's base, level between them (the moustache's top)
  const Polyline cheek = polyline({{lm.at(0).x(), y_eye - 0.05 * D},
                                   {lm.at(48).x() - 0.12 * D, y_nose_base - 0.02 * D},
                                   {lm.at(54).x() + 0.12 * D, y_nose_base - 0.02 * D},
                                   {lm.at(16).x(), y_eye - 0.05 * D}});
  const Polyline& jaw = lm.jaw;
  const Polyline& jaw_depth = lm.jaw_depth;
  const double half_width = std::max(std::abs(lm.at(0).x() - x_mid), std::abs(lm.at(16).x() - x_mid));
  std::vector<float> w(static_cast<std::size_t>(mesh.vertex_count()), 0.0f);
  const std::vector<float> excluded =
      largest_part_weight(parts, {"nose", "top_lip", "bottom_lip", "mouth_interior", "ear_right", "ear_left"});
  for (Index v : material_vertices(mesh, options.face_materials)) {
    const Eigen::Vector3d p = mesh.positions.row(v).cast<double>().transpose();
    const std::size_t i = static_cast<std::size_t>(v);
    const double x = std::clamp(p.x(), lm.at(0).x(), lm.at(16).x());
    const double face = below(p.y(), cheek.at(x), m) * above(p.y(), jaw.at(x) - 0.3 * D, m) *
                        above(p.z(), jaw_depth.at(x) - 0.35 * D, m) * below(std::abs(p.x() - x_mid), half_width, m);
    w[i] = static_cast<float>(face * (1.0 - excluded[i]));
  }
  return w;
}

std::vector<int> face_part_labels(const FaceRegions& parts) {
  const std::size_t nv = parts.regions.empty() ? 0 : parts.regions.front().weight.size();
  std::vector<int> label(nv, -1);
  for (std::size_t v = 0; v < nv; ++v) {
    float best = -1.0f;
    for (std::size_t r = 0; r < parts.regions.size(); ++r) {
      const float w = parts.regions[r].weight[v];
      if (w >= 0.5f && w > best) {
        best = w;
        label[v] = static_cast<int>(r);
      }
    }
  }
  return label;
}

}  // namespace furrow
