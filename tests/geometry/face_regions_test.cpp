// Face regions (geometry/face_regions.h) on ICT-FaceKit's neutral: each region where the anatomy puts
// it relative to the landmarks, soft weights in [0, 1] on the skin only, the same on a scaled mesh,
// sides that follow the landmarks, and bad input.
#include "support/expect.h"
#include "support/test_data.h"

#include <furrow/geometry/face_regions.h>
#include <furrow/io/obj.h>
#include <furrow/io/vertex_mask.h>

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <cstdio>
#include <string>
#include <tuple>

namespace furrow {
namespace {

struct Ict {
  Mesh neutral = read_obj(test::ict_path("generic_neutral_mesh.obj"));
  std::vector<Index> landmarks = read_vertex_mask(test::ict_path("vertex_indices.json"), "idx_to_landmark_verts");
  FaceRegions regions = face_regions(neutral, landmarks, {{"M_Face"}});
  Eigen::Vector3d landmark(int k) const {
    return neutral.positions.row(landmarks[static_cast<std::size_t>(k)]).cast<double>().transpose();
  }
  // The weighted centroid and the weight's sum of a region or group.
  std::pair<Eigen::Vector3d, double> centroid(const std::vector<float>& w) const {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    double s = 0;
    for (Index v = 0; v < neutral.vertex_count(); ++v) {
      c += w[static_cast<std::size_t>(v)] * neutral.positions.row(v).cast<double>().transpose();
      s += w[static_cast<std::size_t>(v)];
    }
    return {c / std::max(s, 1e-12), s};
  }
};

const Ict& ict() {
  static const Ict i;
  return i;
}

TEST(FaceRegions, EachRegionIsWhereTheAnatomyPutsIt) {
  const Ict& f = ict();
  EXPECT_NEAR(f.regions.unit, (f.landmark(36) - f.landmark(45)).norm(), 1e-9);
  ASSERT_EQ(f.regions.regions.size(), face_region_names().size());
  const std::vector<Index> skin = material_vertices(f.neutral, {"M_Face"});
  std::vector<char> on_skin(static_cast<std::size_t>(f.neutral.vertex_count()), 0);
  for (Index v : skin) on_skin[static_cast<std::size_t>(v)] = 1;
  for (const FaceRegion& r : f.regions.regions) {
    const auto [c, sum] = f.centroid(r.weight);
    std::printf("[face regions] %-19s %6.0f vertices of weight, centroid (%.2f, %.2f, %.2f) cm\n", r.name.c_str(), sum, c.x(),
                c.y(), c.z());
    EXPECT_GT(sum, 8.0) << r.name;
    for (std::size_t v = 0; v < r.weight.size(); ++v) {
      ASSERT_GE(r.weight[v], 0.0f);
      ASSERT_LE(r.weight[v], 1.0f);
      if (!on_skin[v]) {
        ASSERT_EQ(r.weight[v], 0.0f) << r.name << ": vertex " << v << " is not skin";
      }
    }
  }
  const double D = f.regions.unit;
  auto centre = [&](const std::string& name) { return f.centroid(f.regions.find(name)->weight).first; };
  // forehead above the brows, on the midline; glabella between the inner brow ends
  const double brow_y = 0.5 * (f.landmark(19).y() + f.landmark(24).y());
  EXPECT_GT(centre("forehead").y(), brow_y + 0.1 * D);
  EXPECT_NEAR(centre("forehead").x(), 0.0, 0.03 * D);
  EXPECT_NEAR(centre("glabella").x(), 0.0, 0.02 * D);
  EXPECT_GT(centre("glabella").y(), f.landmark(27).y());
  EXPECT_LT(centre("glabella").y(), f.landmark(21).y() + 0.1 * D);
  // crow's feet lateral of the outer eye corners, the right one (landmark 36) on the right (-x)
  EXPECT_LT(centre("crows_feet_right").x(), f.landmark(36).x());
  EXPECT_GT(centre("crows_feet_left").x(), f.landmark(45).x());
  EXPECT_NEAR(centre("crows_feet_right").y(), f.landmark(36).y(), 0.12 * D);
  // eyelids above and below their eye's lid landmarks
  EXPECT_GT(centre("upper_eyelid_right").y(), f.landmark(37).y());
  EXPECT_LT(centre("lower_eyelid_left").y(), f.landmark(46).y());
  // the nasolabial fold between the nose wing and the mouth corner, out from both
  const Eigen::Vector3d nl = centre("nasolabial_right");
  EXPECT_LT(nl.y(), f.landmark(31).y());
  EXPECT_GT(nl.y(), f.landmark(48).y() - 0.05 * D);
  EXPECT_LT(nl.x(), f.landmark(31).x());
  EXPECT_LT(centre("marionette_left").y(), f.landmark(54).y());
  EXPECT_LT(std::abs(centre("bunny_right").x()), 0.2 * D);
  // the glabellar lines between the brows' heads (21 right, 22 left), each on its side of the midline,
  // inside the glabella
  for (const auto& [name, head] : {std::pair<const char*, int>{"glabellar_line_right", 21}, {"glabellar_line_left", 22}}) {
    const Eigen::Vector3d g = centre(name);
    EXPECT_GT(g.x() * f.landmark(head).x(), 0.0) << name;
    EXPECT_LT(std::abs(g.x()), std::abs(f.landmark(head).x())) << name;
    EXPECT_GT(std::abs(g.x()), 0.03 * D) << name;
    EXPECT_NEAR(g.y(), f.landmark(head).y(), 0.06 * D) << name;
    const FaceRegion& line = *f.regions.find(name);
    const FaceRegion& glabella = *f.regions.find("glabella");
    ASSERT_TRUE(line.is_line());
    for (std::size_t v = 0; v < line.weight.size(); ++v)
      if (line.weight[v] > 0) {
        EXPECT_GT(glabella.weight[v], 0.0f) << name << ": vertex " << v << " outside the glabella";
      }
  }
  // the line regions carry their centre-line distance, small inside
  const FaceRegion& fold = *f.regions.find("nasolabial_left");
  ASSERT_TRUE(fold.is_line());
  EXPECT_FALSE(f.regions.find("forehead")->is_line());
  for (std::size_t v = 0; v < fold.weight.size(); ++v) {
    if (fold.weight[v] >= 0.999f) {
      ASSERT_LE(std::abs(fold.centerline_offset[v]), 0.0805 * D);
    }
  }
}

// The lid creases: the upper one along the skin 0.075 D above the lid margin, so on the open eye
// (where the skin between them folds back under the skin above) it lies above the margin and behind
// the lid's front; the lower one 0.06 D below the lower lid's margin; each one line per eye.
TEST(FaceRegions, LidCreasesRunAlongTheLidsAtTheirHeight) {
  const Ict& f = ict();
  const double D = f.regions.unit;
  // per eye: its side, an upper lid landmark, the corners and the lower lid landmarks
  for (const auto& [side, upper_lm, c0, c1, l0, l1] :
       {std::tuple{"right", 37, 36, 39, 40, 41}, std::tuple{"left", 44, 42, 45, 46, 47}}) {
    const double corner_y = std::max(f.landmark(c0).y(), f.landmark(c1).y());
    const double lower_y = std::min(f.landmark(l0).y(), f.landmark(l1).y());
    const FaceRegion& upper = *f.regions.find(std::string("upper_lid_crease_") + side);
    const FaceRegion& lower = *f.regions.find(std::string("lower_lid_crease_") + side);
    const FaceRegion& lid = *f.regions.find(std::string("upper_eyelid_") + side);
    ASSERT_TRUE(upper.is_line());
    ASSERT_TRUE(lower.is_line());
    std::size_t on_upper = 0, on_lower = 0;
    double lid_front = -1e9;
    for (Index v = 0; v < f.neutral.vertex_count(); ++v)
      if (lid.weight[static_cast<std::size_t>(v)] >= 0.999f) lid_front = std::max(lid_front, double(f.neutral.positions(v, 2)));
    for (Index v = 0; v < f.neutral.vertex_count(); ++v) {
      const Eigen::Vector3d p = f.neutral.positions.row(v).cast<double>().transpose();
      const std::size_t i = static_cast<std::size_t>(v);
      if (upper.weight[i] >= 0.999f && std::abs(upper.centerline_offset[i]) < 0.01 * D) {
        ++on_upper;
        EXPECT_GT(p.y(), f.landmark(upper_lm).y()) << side << " upper crease vertex " << v << " is below the lid margin";
        EXPECT_LT(p.y(), f.landmark(upper_lm).y() + 0.1 * D) << side << " upper crease vertex " << v;
        EXPECT_LT(p.z(), lid_front) << side << " upper crease vertex " << v << " is the lid's foremost point";
      }
      if (lower.weight[i] >= 0.999f && std::abs(lower.centerline_offset[i]) < 0.01 * D) {
        ++on_lower;
        EXPECT_LT(p.y(), corner_y - 0.03 * D) << side << " lower crease vertex " << v << " is not below the lid";
        EXPECT_GT(p.y(), lower_y - 0.09 * D) << side << " lower crease vertex " << v << " is too far below the lid";
      }
    }
    std::printf("[face regions] %s lid creases: %zu vertices on the upper line, %zu on the lower\n", side, on_upper,
                on_lower);
    EXPECT_GE(on_upper, 6u) << side;
    EXPECT_GE(on_lower, 6u) << side;
  }
}

TEST(FaceRegions, GroupsJoinTheirSides) {
  const Ict& f = ict();
  const std::vector<float> both = f.regions.group_weight("crows_feet");
  const FaceRegion& r = *f.regions.find("crows_feet_right");
  const FaceRegion& l = *f.regions.find("crows_feet_left");
  for (std::size_t v = 0; v < both.size(); ++v) ASSERT_EQ(both[v], std::max(r.weight[v], l.weight[v]));
  EXPECT_EQ(face_region_group_members("eyelids").size(), 4u);
  for (const std::string& g : face_region_groups()) EXPECT_FALSE(f.regions.group_weight(g).empty()) << g;
  test::expect_invalid([&] { f.regions.group_weight("cheeks"); }, "unknown face region group 'cheeks'");
}

TEST(FaceRegions, TheSameOnAScaledMeshAndSidesFollowTheLandmarks) {
  const Ict& f = ict();
  Mesh big = f.neutral;
  big.positions *= 10.0f;  // millimetres
  const FaceRegions r10 = face_regions(big, f.landmarks, {{"M_Face"}});
  EXPECT_NEAR(r10.unit, 10 * f.regions.unit, 1e-4 * r10.unit);
  for (std::size_t k = 0; k < r10.regions.size(); ++k) {
    double diff = 0;
    for (std::size_t v = 0; v < r10.regions[k].weight.size(); ++v)
      diff = std::max(diff, double(std::abs(r10.regions[k].weight[v] - f.regions.regions[k].weight[v])));
    EXPECT_LT(diff, 1e-3) << r10.regions[k].name;
  }
  // mirrored (x -> -x): the subject's right is still where landmark 36 is
  Mesh mirrored = f.neutral;
  mirrored.positions.col(0) *= -1.0f;
  const FaceRegions m = face_regions(mirrored, f.landmarks, {{"M_Face"}});
  const double x36 = mirrored.positions(f.landmarks[36], 0);
  double cx = 0, s = 0;
  for (Index v = 0; v < mirrored.vertex_count(); ++v) {
    cx += m.find("crows_feet_right")->weight[static_cast<std::size_t>(v)] * mirrored.positions(v, 0);
    s += m.find("crows_feet_right")->weight[static_cast<std::size_t>(v)];
  }
  EXPECT_GT(cx / s, x36) << "lateral of landmark 36, now on +x";
}

TEST(FaceRegions, BadInputIsRefused) {
  const Ict& f = ict();
  test::expect_invalid([&] { face_regions(f.neutral, {1, 2, 3}); }, "3 landmark vertices given; expected the 68");
  std::vector<Index> out_of_range = f.landmarks;
  out_of_range[5] = f.neutral.vertex_count();
  test::expect_invalid([&] { face_regions(f.neutral, out_of_range); }, "landmark 5 is vertex 26719");
  std::vector<Index> same_corners = f.landmarks;
  same_corners[45] = same_corners[36];
  test::expect_invalid([&] { face_regions(f.neutral, same_corners); }, "outer eye corners");
  test::expect_invalid([&] { face_regions(f.neutral, f.landmarks, {{"M_Skin"}}); }, "no material 'M_Skin'");
}

// The parts for segmentation (docs/regions.md#parts) on ICT-FaceKit's neutral.
struct IctParts {
  const Ict& f = ict();
  FaceRegions parts = face_parts(f.neutral, f.landmarks, {{"M_Face"}, {"M_BackHead"}});
  std::vector<int> label = face_part_labels(parts);
  std::string of(Index v) const {
    const int l = label[static_cast<std::size_t>(v)];
    return l < 0 ? "none" : parts.regions[static_cast<std::size_t>(l)].name;
  }
  std::string of_landmark(int k) const { return of(f.landmarks[static_cast<std::size_t>(k)]); }
  // The vertex nearest to a point.
  Index nearest(const Eigen::Vector3d& p) const {
    Index best = 0;
    double d = 1e300;
    for (Index v = 0; v < f.neutral.vertex_count(); ++v) {
      const double e = (f.neutral.positions.row(v).cast<double>().transpose() - p).squaredNorm();
      if (e < d) d = e, best = v;
    }
    return best;
  }
};

const IctParts& ict_parts() {
  static const IctParts p;
  return p;
}

TEST(FaceParts, EachPartHoldsItsLandmarks) {
  const IctParts& p = ict_parts();
  ASSERT_EQ(p.parts.regions.size(), face_part_names().size());
  for (int k = 27; k <= 35; ++k) EXPECT_EQ(p.of_landmark(k), "nose") << "landmark " << k;
  for (int k : {49, 50, 51, 52, 53, 61, 62, 63}) EXPECT_EQ(p.of_landmark(k), "top_lip") << "landmark " << k;
  for (int k : {55, 56, 57, 58, 59, 65, 66, 67}) EXPECT_EQ(p.of_landmark(k), "bottom_lip") << "landmark " << k;
  for (int k = 17; k <= 21; ++k) EXPECT_EQ(p.of_landmark(k), "brow_right") << "landmark " << k;  // -x: the subject's right
  for (int k = 22; k <= 26; ++k) EXPECT_EQ(p.of_landmark(k), "brow_left") << "landmark " << k;
  // none on the eyes' lids, the cheeks or the forehead
  for (int k : {36, 37, 38, 39, 40, 41, 42, 43, 44, 45, 46, 47}) EXPECT_EQ(p.of_landmark(k), "none") << "landmark " << k;
  const double D = p.parts.unit;
  const Eigen::Vector3d chin = p.f.landmark(8);
  EXPECT_EQ(p.of(p.nearest(chin + Eigen::Vector3d(0, 0.08 * D, 0))), "none") << "the chin above its landmark";
  EXPECT_EQ(p.of(p.nearest(chin + Eigen::Vector3d(0, -0.1 * D, -0.1 * D))), "neck") << "under the chin";
  EXPECT_EQ(p.of(p.nearest(0.5 * (p.f.landmark(19) + p.f.landmark(37)) + Eigen::Vector3d(0, 0.03 * D, 0))), "none")
      << "between the brow and the lid";
  EXPECT_EQ(p.of(p.nearest(p.f.landmark(19) + Eigen::Vector3d(0, 0.2 * D, 0))), "none") << "the forehead";
}

TEST(FaceParts, EarsMouthSocketAndNeckAreWhereTheyBelong) {
  const IctParts& p = ict_parts();
  const Mesh& m = p.f.neutral;
  const double D = p.parts.unit;
  std::map<std::string, int> count;
  std::map<std::string, Eigen::Vector3d> centroid;
  for (Index v = 0; v < m.vertex_count(); ++v) {
    const std::string n = p.of(v);
    count[n] += 1;
    centroid[n] = centroid.count(n) ? Eigen::Vector3d(centroid[n] + m.positions.row(v).cast<double>().transpose())
                                    : Eigen::Vector3d(m.positions.row(v).cast<double>().transpose());
  }
  for (auto& [n, c] : centroid) c /= count[n];
  for (const auto& [n, c] : count)
    std::printf("[face parts] %-14s %5d vertices, centroid (%.2f, %.2f, %.2f) D from landmark 30\n", n.c_str(), c,
                (centroid[n].x() - p.f.landmark(30).x()) / D, (centroid[n].y() - p.f.landmark(30).y()) / D,
                (centroid[n].z() - p.f.landmark(30).z()) / D);
  for (const char* side : {"right", "left"}) {
    const std::string ear = std::string("ear_") + side;
    const Eigen::Vector3d jaw_top = p.f.landmark(std::string(side) == "right" ? 0 : 16);
    ASSERT_GT(count[ear], 200) << ear;
    EXPECT_GT(std::abs(centroid[ear].x()), std::abs(jaw_top.x())) << ear << " lateral of the jaw's top";
    EXPECT_LT(centroid[ear].z(), jaw_top.z() - 0.25 * D) << ear << " behind it";
    EXPECT_NEAR(centroid[ear].y(), jaw_top.y() - 0.3 * D, 0.15 * D) << ear << " below it, about the nose's height";
  }
  EXPECT_LT(centroid["ear_right"].x(), 0.0) << "the subject's right is -x";
  // the mouth socket (M_BackHead's part behind the lips) is mouth interior; the eye sockets are not
  EXPECT_GT(count["mouth_interior"], 1500);
  EXPECT_NEAR(centroid["mouth_interior"].y(), 0.5 * (p.f.landmark(51).y() + p.f.landmark(57).y()), 0.15 * D);
  EXPECT_LT(centroid["mouth_interior"].z(), p.f.landmark(57).z());
  // the neck: below the jaw, in front and at the back (M_BackHead's lower part)
  ASSERT_GT(count["neck"], 1000);
  EXPECT_LT(centroid["neck"].y(), p.f.landmark(8).y());
  int back_neck = 0;
  for (Index v = 0; v < m.vertex_count(); ++v)
    if (p.of(v) == "neck" && m.positions(v, 2) < p.f.landmark(0).z() - 0.6 * D) ++back_neck;
  EXPECT_GT(back_neck, 100) << "the back of the neck";
  for (const std::string& n : face_part_names()) EXPECT_GT(count[n], 0) << n;
}

// The expression area (the coarse mask of cleaning): the face's landmarks and the neck in, the
// scalp's top, the ears, the mouth socket and the back of the head out.
TEST(FaceParts, ExpressionAreaIsTheHockeyMaskAndTheNeck) {
  const IctParts& p = ict_parts();
  const Mesh& m = p.f.neutral;
  const std::vector<float> area = expression_area(m, p.f.landmarks, {{"M_Face"}, {"M_BackHead"}});
  ASSERT_EQ(area.size(), static_cast<std::size_t>(m.vertex_count()));
  for (int k = 17; k < 68; ++k) EXPECT_GE(area[static_cast<std::size_t>(p.f.landmarks[static_cast<std::size_t>(k)])], 0.99f) << "landmark " << k;
  // The forehead up to 0.5 D above the brows is in; the crown is out.
  const double D = p.parts.unit;
  EXPECT_GE(area[static_cast<std::size_t>(p.nearest(p.f.landmark(24) + Eigen::Vector3d(0, 0.5 * D, 0)))], 0.99f);
  Index top = 0;
  for (Index v = 0; v < m.vertex_count(); ++v)
    if (m.positions(v, 1) > m.positions(top, 1)) top = v;
  EXPECT_EQ(area[static_cast<std::size_t>(top)], 0.0f) << "the crown";
  std::map<std::string, double> kept, all;
  Index behind = 0, behind_kept = 0;
  for (Index v = 0; v < m.vertex_count(); ++v) {
    const std::string n = p.of(v);
    all[n] += 1;
    kept[n] += area[static_cast<std::size_t>(v)] >= 0.5f ? 1 : 0;
    if (n == "none" && m.positions(v, 2) < p.f.landmark(0).z() - 0.6 * D && m.positions(v, 1) > p.f.landmark(27).y()) {
      ++behind;
      behind_kept += area[static_cast<std::size_t>(v)] >= 0.5f ? 1 : 0;
    }
  }
  for (const char* n : {"nose", "top_lip", "bottom_lip", "brow_right", "brow_left", "neck"}) EXPECT_EQ(kept[n], all[n]) << n;
  for (const char* n : {"ear_right", "ear_left", "mouth_interior"}) EXPECT_LT(kept[n], 0.05 * all[n]) << n;
  ASSERT_GT(behind, 200);
  EXPECT_EQ(behind_kept, 0) << "the back of the head above the eyes";
  test::expect_invalid([&] { expression_area(m, {1, 2, 3}); }, "face parts: 3 landmark vertices given");
}

// Where scalp hair grows (scalp_area): the crown and the back of the head above the eyes are in; the
// face below the hairline (the forehead 0.3 D above the brows, every inner landmark), the ears, the
// mouth socket and the back of the neck below the nape are out.
TEST(FaceParts, ScalpIsAboveTheHairlineAndOffTheFaceAndEars) {
  const IctParts& p = ict_parts();
  const Mesh& m = p.f.neutral;
  const std::vector<float> scalp = scalp_area(m, p.f.landmarks, {{"M_Face"}, {"M_BackHead"}});
  ASSERT_EQ(scalp.size(), static_cast<std::size_t>(m.vertex_count()));
  const double D = p.parts.unit;
  Index top = 0;
  for (Index v = 0; v < m.vertex_count(); ++v)
    if (m.positions(v, 1) > m.positions(top, 1)) top = v;
  EXPECT_GE(scalp[static_cast<std::size_t>(top)], 0.99f) << "the crown";
  for (int k = 17; k < 68; ++k) EXPECT_EQ(scalp[static_cast<std::size_t>(p.f.landmarks[static_cast<std::size_t>(k)])], 0.0f) << "landmark " << k;
  EXPECT_EQ(scalp[static_cast<std::size_t>(p.nearest(p.f.landmark(24) + Eigen::Vector3d(0, 0.3 * D, 0)))], 0.0f) << "the forehead";
  Index behind = 0, behind_in = 0, nape = 0, nape_in = 0;
  std::map<std::string, double> in, all;
  for (Index v = 0; v < m.vertex_count(); ++v) {
    const std::string n = p.of(v);
    all[n] += 1;
    in[n] += scalp[static_cast<std::size_t>(v)] >= 0.5f ? 1 : 0;
    if (n != "none") continue;
    const double z = m.positions(v, 2), y = m.positions(v, 1);
    if (z < p.f.landmark(0).z() - 0.6 * D && y > p.f.landmark(27).y()) {
      ++behind;
      behind_in += scalp[static_cast<std::size_t>(v)] >= 0.5f ? 1 : 0;
    }
    if (z < p.f.landmark(0).z() - 0.6 * D && y < p.f.landmark(0).y() - 0.6 * D) {
      ++nape;
      nape_in += scalp[static_cast<std::size_t>(v)] > 0.0f ? 1 : 0;
    }
  }
  ASSERT_GT(behind, 200);
  EXPECT_GT(behind_in, 0.95 * behind) << "the back of the head above the eyes";
  ASSERT_GT(nape, 50);
  EXPECT_EQ(nape_in, 0) << "the back of the neck";
  for (const char* n : {"nose", "top_lip", "bottom_lip", "brow_right", "brow_left", "neck", "ear_right", "ear_left", "mouth_interior"})
    EXPECT_LT(in[n], 0.02 * all[n]) << n;
  test::expect_invalid([&] { scalp_area(m, {1, 2, 3}); }, "face parts: 3 landmark vertices given");
}

// Where a beard grows (beard_area): the chin (landmark 8), the jaw's middle points and the skin between
// the nose and the upper lip are in; the eyes' and brows' landmarks, the nose, the lips, the ears and
// the forehead are out.
TEST(FaceParts, BeardIsBelowTheCheekLineAndOffTheLipsAndNose) {
  const IctParts& p = ict_parts();
  const Mesh& m = p.f.neutral;
  const std::vector<float> beard = beard_area(m, p.f.landmarks, {{"M_Face"}, {"M_BackHead"}});
  ASSERT_EQ(beard.size(), static_cast<std::size_t>(m.vertex_count()));
  const auto at = [&](int k) { return beard[static_cast<std::size_t>(p.f.landmarks[static_cast<std::size_t>(k)])]; };
  for (int k : {6, 7, 8, 9, 10}) EXPECT_GE(at(k), 0.99f) << "jaw landmark " << k;
  const double D = p.parts.unit;
  const Eigen::Vector3d moustache = 0.5 * (p.f.landmark(33) + p.f.landmark(51));
  EXPECT_GE(beard[static_cast<std::size_t>(p.nearest(moustache + Eigen::Vector3d(0.05 * D, 0, 0)))], 0.5f) << "the moustache";
  for (int k = 17; k < 48; ++k) EXPECT_EQ(at(k), 0.0f) << "landmark " << k;
  std::map<std::string, double> in, all;
  for (Index v = 0; v < m.vertex_count(); ++v) {
    const std::string n = p.of(v);
    all[n] += 1;
    in[n] += beard[static_cast<std::size_t>(v)] >= 0.5f ? 1 : 0;
  }
  for (const char* n : {"nose", "top_lip", "bottom_lip", "ear_right", "ear_left", "mouth_interior", "brow_right", "brow_left"})
    EXPECT_LT(in[n], 0.02 * all[n]) << n;
  EXPECT_GT(in["neck"], 0.05 * all["neck"]) << "the upper neck";
  EXPECT_LT(in["neck"], 0.6 * all["neck"]) << "not the whole neck";
}

TEST(FaceParts, ScaleAndBadInput) {
  const IctParts& p = ict_parts();
  Mesh scaled = p.f.neutral;
  scaled.positions *= 10.0f;
  const std::vector<int> l = face_part_labels(face_parts(scaled, p.f.landmarks, {{"M_Face"}, {"M_BackHead"}}));
  std::size_t differ = 0;
  for (std::size_t v = 0; v < l.size(); ++v) differ += l[v] != p.label[v];
  EXPECT_LE(differ, l.size() / 1000) << "the parts scale with the face";
  test::expect_invalid([&] { face_parts(p.f.neutral, {1, 2, 3}); }, "face parts: 3 landmark vertices given");
  test::expect_invalid([&] { face_parts(p.f.neutral, p.f.landmarks, {{"M_Face"}, {"M_Scalp"}}); }, "no material 'M_Scalp'");
}

}  // namespace
}  // namespace furrow
