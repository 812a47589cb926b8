// fit_scan: a synthetic scan made from the model itself is recovered; the James and Lee Perry-Smith
// scans fit with small distances; bad input is refused with the element named.
#include <furrow/fit/fit_scan.h>
#include <furrow/fit/scan_landmarks.h>
#include <furrow/io/face_model_io.h>
#include <furrow/io/image_io.h>
#include <furrow/io/obj.h>
#include <furrow/geometry/weld.h>

#include "support/expect.h"
#include "support/test_data.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <chrono>
#include <fstream>
#include <iostream>
#include <sstream>

namespace furrow {
namespace {
namespace fs = std::filesystem;


// Lee Perry-Smith's textures are stored upside down relative to its UVs (made for three.js's flipY).
ImageF flipped(ImageF img) {
  const std::size_t row = static_cast<std::size_t>(img.width) * img.channels;
  for (Index y = 0; y < img.height / 2; ++y) {
    std::swap_ranges(img.pixels.begin() + static_cast<std::ptrdiff_t>(y * row), img.pixels.begin() + static_cast<std::ptrdiff_t>((y + 1) * row),
                     img.pixels.begin() + static_cast<std::ptrdiff_t>((img.height - 1 - y) * row));
  }
  return img;
}

struct Ict {
  FaceModel model;
  std::vector<Index> landmarks;
};

const Ict& ict() {
  static const Ict m = [] {
    const fs::path dir = test::data_path("ict-facekit/FaceXModel");
    Ict r;
    IctModelOptions o;
    o.expressions = {"jawOpen"};
    r.model = read_ict_face_model(dir, o);
    const auto j = nlohmann::json::parse(test::read_text(dir / "vertex_indices.json"));
    for (const auto& v : j["idx_to_landmark_verts"]) r.landmarks.push_back(v.get<Index>());
    return r;
  }();
  return m;
}

// Tests run a short schedule (ASan); docs/fitting.md's figures use the CLI's defaults.
FitOptions quick() {
  FitOptions o;
  o.icp.stiffness = {20, 5, 2};
  o.icp.iterations_per_step = 2;
  o.identity_iterations = 3;
  return o;
}

TEST(FitScan, RecoversASyntheticScanOfTheModel) {
  const Ict& m = ict();
  // The scan: the model's face at known identity coefficients, in mm, turned and moved.
  VectorXf beta = VectorXf::Zero(m.model.identity_count());
  beta[0] = 1.0f;
  beta[1] = -0.7f;
  beta[3] = 0.5f;
  const MatrixX3fR truth = m.model.evaluate(beta, VectorXf::Zero(m.model.expression_count()));
  std::vector<Index> face_vertices;
  Mesh with_truth = m.model.mean();
  with_truth.positions = truth;
  Mesh scan = submesh_by_materials(with_truth, {"M_Face"}, face_vertices);
  Similarity to_scan;
  to_scan.scale = 10.0;
  to_scan.rotation = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1, 0.1).normalized()).toRotationMatrix();
  to_scan.translation = Eigen::Vector3d(40, -300, 25);
  scan.positions = to_scan.apply_float(scan.positions);
  MatrixX3dR lm(68, 3);
  for (int l = 0; l < 68; ++l) lm.row(l) = to_scan.apply(truth.row(m.landmarks[l]).cast<double>().transpose()).transpose();

  const FitResult r = fit_scan(m.model, m.landmarks, scan, lm, quick());
  EXPECT_NEAR(r.scan_to_model.scale, 0.1, 0.01);
  std::cout << "synthetic: beta " << r.identity.transpose() << ", distance " << r.distance_before.mean << " -> "
            << r.distance_identity.mean << " -> " << r.distance_after.mean << " cm, p95 " << r.distance_after.p95
            << ", landmarks " << r.landmarks_before.mean << " -> " << r.landmarks_identity.mean << " -> " << r.landmarks_after.mean << "\n";
  // Distances in model cm: well under a millimetre after the fit, several before.
  EXPECT_GT(r.distance_before.mean, 0.05);
  EXPECT_GT(r.identity.norm(), 0.3);  // mode 0 is mostly a scale, which the similarity shares: see docs/fitting.md
  EXPECT_LT(r.distance_identity.mean, r.distance_before.mean);
  EXPECT_LT(r.distance_after.mean, 0.02);
  EXPECT_LT(r.distance_after.p95, 0.06);
  EXPECT_LT(r.landmarks_after.mean, 0.1);
  EXPECT_EQ(r.positions.rows(), m.model.vertex_count());
  EXPECT_TRUE(r.positions.allFinite());
}

// Per eye: the sclera's vertex distances to its centroid (min, max) and the mean distance of the eye's
// six contour landmarks to that centroid.
struct EyeShape {
  double radius_min, radius_max, lid_distance;
};
EyeShape eye_shape(const Mesh& mesh, PositionsRef p, const std::vector<Index>& landmarks, const std::string& sclera, int first) {
  const Index mat = static_cast<Index>(std::find(mesh.material_names.begin(), mesh.material_names.end(), sclera) -
                                       mesh.material_names.begin());
  std::vector<Index> verts;
  for (Index f = 0; f < mesh.face_count(); ++f)
    if (mesh.face_materials[f] == mat)
      for (Index c = mesh.face_offsets[f]; c < mesh.face_offsets[f + 1]; ++c) verts.push_back(mesh.face_vertices[c]);
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (Index v : verts) c += p.row(v).cast<double>().transpose();
  c /= static_cast<double>(verts.size());
  EyeShape e{1e30, 0, 0};
  for (Index v : verts) {
    const double r = (p.row(v).cast<double>().transpose() - c).norm();
    e.radius_min = std::min(e.radius_min, r);
    e.radius_max = std::max(e.radius_max, r);
  }
  for (int k = first; k < first + 6; ++k) e.lid_distance += (p.row(landmarks[k]).cast<double>().transpose() - c).norm() / 6;
  return e;
}

TEST(FitScanRealData, James) {
  const Ict& m = ict();
  const Mesh scan = read_obj(test::data_path("james-menpo3d/james.obj"));
  const MatrixX3dR lm = parse_scan_landmarks(test::read_text(test::data_path("james-menpo3d/james.ljson")));
  ASSERT_EQ(lm.rows(), 68);
  const auto t0 = std::chrono::steady_clock::now();
  const FitResult r = fit_scan(m.model, m.landmarks, scan, lm, quick());
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double mm = 1.0 / r.scan_to_model.scale;  // scan units are mm
  std::cout << "James: scale " << r.scan_to_model.scale << ", scan-to-fit mean " << r.distance_before.mean * mm << " -> "
            << r.distance_identity.mean * mm << " -> " << r.distance_after.mean * mm << " mm, p95 "
            << r.distance_before.p95 * mm << " -> " << r.distance_after.p95 * mm << " mm, landmarks "
            << r.landmarks_before.mean * mm << " -> " << r.landmarks_after.mean * mm << " mm, " << secs << " s\n";
  // James's head is about the size of the ICT mean's: mm -> cm is close to 0.1.
  EXPECT_GT(r.scan_to_model.scale, 0.08);
  EXPECT_LT(r.scan_to_model.scale, 0.13);
  EXPECT_LT(r.distance_after.mean, 0.5 * r.distance_before.mean);
  EXPECT_LT(r.distance_after.mean * mm, 1.0);
  EXPECT_LT(r.distance_after.p95 * mm, 3.0);
  EXPECT_LT(r.landmarks_after.mean, r.landmarks_before.mean);
  EXPECT_LT(r.landmarks_after.mean * mm, 6.0);  // menpo's jaw contour sits lower than ICT's: docs/fitting.md
  EXPECT_GT(r.distance_after.count, scan.vertex_count() / 4);  // the face; neck, hair and ears lie beyond it
  // The eyeballs move as rigid parts: each keeps the template's shape, and its lids stay as far out
  // from its centre as the template's (they used to be carried vertex by vertex, and James's right
  // eyeball collapsed to a lens in front of its lids: radius 0.34 to 1.9 cm, lids 0.7 cm from centre).
  const Mesh& t = m.model.mean();
  for (const auto& [sclera, first] : {std::pair{"M_ScleraRight", 36}, std::pair{"M_ScleraLeft", 42}}) {
    const EyeShape before = eye_shape(t, r.identity_positions, m.landmarks, sclera, first);
    const EyeShape after = eye_shape(t, r.positions, m.landmarks, sclera, first);
    std::printf("James %s: radius %.3f..%.3f cm, lids %.3f cm from centre (identity fit: %.3f..%.3f, %.3f)\n", sclera,
                after.radius_min, after.radius_max, after.lid_distance, before.radius_min, before.radius_max,
                before.lid_distance);
    EXPECT_NEAR(after.radius_min, before.radius_min, 1e-4) << sclera;
    EXPECT_NEAR(after.radius_max, before.radius_max, 1e-4) << sclera;
    EXPECT_GT(after.lid_distance, 0.9 * before.lid_distance) << sclera << ": the eyeball pokes through its lids";
  }
}

TEST(FitScanRealData, LeePerrySmithWithDetectedLandmarks) {
  const Ict& m = ict();
  const Mesh scan = read_obj(test::data_path("lee-perry-smith/derived/LeePerrySmith.obj"));
  const ImageF albedo = flipped(read_image(test::data_path("lee-perry-smith/Map-COL.jpg"), ColorSpace::srgb));
  const Mesh welded = weld_by_position(scan).mesh;
  const SurfaceQuery q(welded);
  const ScanLandmarks lm = detect_scan_landmarks(welded, q, albedo);
  const FitResult r = fit_scan(m.model, m.landmarks, scan, lm.points, quick());
  const double mm = 10.0;  // model cm
  std::cout << "LPS: scale " << r.scan_to_model.scale << ", scan-to-fit mean " << r.distance_before.mean * mm << " -> "
            << r.distance_after.mean * mm << " mm, p95 " << r.distance_before.p95 * mm << " -> "
            << r.distance_after.p95 * mm << " mm, landmarks " << r.landmarks_before.mean * mm << " -> "
            << r.landmarks_after.mean * mm << " mm\n";
  // 0.6, not 0.5: the scan's eyes are closed, and the template's inner lid rims, which touch its open
  // eyes' balls, no longer stretch over the scan's lids as a membrane (FitOptions::seat_eyeballs); the
  // lids' scan points now measure to the open eye's rims: 1.13 -> 1.33 mm with the quick schedule.
  EXPECT_LT(r.distance_after.mean, 0.6 * r.distance_before.mean);
  EXPECT_LT(r.distance_after.mean * mm, 1.5);
  EXPECT_LT(r.distance_after.p95 * mm, 3.0);
  EXPECT_LT(r.landmarks_after.mean, r.landmarks_before.mean);
  EXPECT_LT(r.landmarks_after.mean * mm, 9.0);  // 2D jaw-contour detections lifted onto the cheeks
  EXPECT_GT(r.distance_after.count, 2000);
}

TEST(FitScan, BadInputThrows) {
  const Ict& m = ict();
  Mesh no_faces;
  no_faces.positions = MatrixX3fR::Zero(3, 3);
  const MatrixX3dR lm68 = MatrixX3dR::Random(68, 3);
  test::expect_invalid([&] { fit_scan(m.model, m.landmarks, no_faces, lm68); }, "scan: the mesh has no faces");
  const Mesh scan = m.model.mean();
  test::expect_invalid([&] { fit_scan(m.model, m.landmarks, scan, MatrixX3dR::Zero(12, 3)); },
                       "landmarks: expected 68 points (one per landmark vertex of the model), found 12");
  FitOptions o;
  o.fit_materials = {"M_Skin"};
  test::expect_invalid([&] { fit_scan(m.model, m.landmarks, scan, lm68, o); }, "the mesh has no material 'M_Skin'");
  std::vector<Index> bad = m.landmarks;
  bad[5] = 999999;
  test::expect_invalid([&] { fit_scan(m.model, bad, scan, lm68); }, "landmark 5 uses vertex 999999");
}

}  // namespace
}  // namespace furrow
