// fit_expression_scan: the box-constrained coefficient solve; an expression of the model itself is
// recovered; synthetic expression scans of James (his own scan topology, posed with ICT-FaceKit
// expressions, captured facecap frames and smooth random bumps, perturbed like a sensor) give back
// each expression's tension (issue 24's known answers); bad input is refused with the element named.
#include <furrow/fit/expression_fit.h>
#include <furrow/fit/fit_scan.h>
#include <furrow/fit/scan_landmarks.h>
#include <furrow/fit/surface_query.h>
#include <furrow/fit/synthetic_scan.h>
#include <furrow/fit/texture_transfer.h>
#include <furrow/geometry/tension.h>
#include <furrow/io/face_model_io.h>
#include <furrow/io/image_io.h>
#include <furrow/io/obj.h>
#include <furrow/io/vertex_mask.h>
#include <furrow/model/sampling.h>
#include <furrow/texture/texel_map.h>
#include <furrow/texture/wrinkle_map_builder.h>

#include "support/expect.h"
#include "support/test_data.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cstdio>
#include <map>

namespace furrow {
namespace {
namespace fs = std::filesystem;

struct IctFull {
  FaceModel model;
  std::vector<Index> landmarks;
};

// The whole ICT-FaceKit model (every expression) and its 68 landmark vertices.
const IctFull& ict_full() {
  static const IctFull m{read_ict_face_model(test::data_path("ict-facekit/FaceXModel")),
                         read_vertex_mask(test::ict_path("vertex_indices.json"), "idx_to_landmark_verts")};
  return m;
}

VectorXf weights(const FaceModel& model, const std::map<std::string, float>& named) {
  VectorXf w = VectorXf::Zero(model.expression_count());
  for (const auto& [name, value] : named) w[model.find_expression(name)] = value;
  return w;
}

TEST(FitBoxQp, MatchesTheUnconstrainedSolveInsideAndClampsAtTheBounds) {
  // Correlated columns, as a left and a right shape.
  Eigen::MatrixXd A(6, 3);
  A << 1, 0.9, 0, 0.9, 1, 0.1, 0, 0.1, 1, 0.5, 0.4, 0.2, 0.1, 0.2, 0.7, 0.3, 0.3, 0.3;
  const Eigen::MatrixXd H = A.transpose() * A;
  const Eigen::VectorXd inside(Eigen::Vector3d(0.3, 0.6, 0.2));
  Eigen::VectorXd g = H * inside;
  Eigen::VectorXd w = Eigen::VectorXd::Zero(3);
  solve_box_qp(H, g, Eigen::VectorXd::Zero(3), Eigen::VectorXd::Ones(3), w);
  EXPECT_LT((w - inside).norm(), 1e-8) << w.transpose();
  // A target outside the box: the answer is the minimum over a grid of the box, or better.
  g = H * Eigen::Vector3d(1.4, -0.3, 0.5);
  w.setZero();
  solve_box_qp(H, g, Eigen::VectorXd::Zero(3), Eigen::VectorXd::Ones(3), w);
  const auto f = [&](const Eigen::VectorXd& x) { return 0.5 * x.dot(H * x) - g.dot(x); };
  double best = 1e30;
  for (int a = 0; a <= 50; ++a)
    for (int b = 0; b <= 50; ++b)
      for (int c = 0; c <= 50; ++c) best = std::min(best, f(Eigen::Vector3d(a / 50.0, b / 50.0, c / 50.0)));
  EXPECT_LE(f(w), best + 1e-12);
  EXPECT_TRUE((w.array() >= 0).all() && (w.array() <= 1).all()) << w.transpose();
  EXPECT_THROW(solve_box_qp(H, g, Eigen::VectorXd::Ones(3), Eigen::VectorXd::Zero(3), w), InvalidInput);
  EXPECT_THROW(solve_box_qp(H, Eigen::VectorXd::Zero(2), Eigen::VectorXd::Zero(3), Eigen::VectorXd::Ones(3), w), InvalidInput);
}

TEST(SurfaceAttachment, CarriesPointsRigidlyWithARigidMotion) {
  const IctFull& m = ict_full();
  const Mesh& mean = m.model.mean();
  // Points floating 1 mm off the surface, carried through a rotation and a translation.
  const MatrixX3fR normals = SurfaceQuery(mean).vertex_normals();
  MatrixX3fR points(200, 3);
  for (Eigen::Index i = 0; i < 200; ++i) points.row(i) = mean.positions.row(i * 97) + 0.1f * normals.row(i * 97);
  const SurfaceAttachment a(mean, points);
  EXPECT_NEAR(a.max_offset(), 0.1, 0.02);
  EXPECT_LT((a.carry(mean.positions) - points).cwiseAbs().maxCoeff(), 1e-4);
  const Eigen::Matrix3f R = Eigen::AngleAxisf(0.4f, Eigen::Vector3f(0.3f, 1, 0.2f).normalized()).toRotationMatrix();
  const Eigen::RowVector3f t(1, -2, 3);
  const MatrixX3fR moved = (mean.positions * R.transpose()).rowwise() + t;
  const MatrixX3fR expected = (points * R.transpose()).rowwise() + t;
  EXPECT_LT((a.carry(moved) - expected).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_THROW(a.carry(points), InvalidInput);
}

TEST(SensorNoise, RemovesTheAskedShareInHolesAndIsDeterministic) {
  const IctFull& m = ict_full();
  std::vector<Index> verts;
  const Mesh face = submesh_by_materials(m.model.mean(), {"M_Face"}, verts);
  SensorNoiseOptions o;
  o.seed = 7;
  const SensorNoiseResult a = perturb_like_a_sensor(face, o);
  const SensorNoiseResult b = perturb_like_a_sensor(face, o);
  EXPECT_GE(a.removed_area_fraction, 0.02);
  EXPECT_LT(a.removed_area_fraction, 0.03);
  EXPECT_GT(a.holes, 10);
  EXPECT_EQ(a.mesh.positions, b.mesh.positions);
  EXPECT_EQ(a.mesh.face_vertices, b.mesh.face_vertices);
  // The noise is along the normals with the asked sigma (cm).
  double sum2 = 0;
  for (std::size_t k = 0; k < a.kept_vertices.size(); ++k)
    sum2 += (a.mesh.positions.row(static_cast<Eigen::Index>(k)) - face.positions.row(a.kept_vertices[k])).squaredNorm();
  EXPECT_NEAR(std::sqrt(sum2 / double(a.kept_vertices.size())), o.normal_sigma, 0.1 * o.normal_sigma);
  o.hole_fraction = 0.7;
  EXPECT_THROW(perturb_like_a_sensor(face, o), InvalidInput);
}

// An expression of the model on its own mesh, in another frame: the weights come back, and with
// them the tension.
TEST(ExpressionFit, RecoversAnExpressionOfTheModel) {
  const IctFull& m = ict_full();
  VectorXf beta = VectorXf::Zero(m.model.identity_count());
  beta[1] = 0.8f;
  beta[2] = -0.5f;
  const MatrixX3fR neutral = m.model.evaluate(beta, VectorXf::Zero(m.model.expression_count()));
  const VectorXf w = weights(m.model, {{"browInnerUp_L", 0.9f}, {"browInnerUp_R", 0.8f}, {"eyeSquint_L", 0.5f},
                                       {"mouthSmile_L", 0.7f}, {"mouthSmile_R", 0.6f}, {"jawOpen", 0.2f}});
  const MatrixX3fR truth = m.model.apply_to(neutral, VectorXf::Zero(m.model.identity_count()), w);
  Mesh posed = m.model.mean();
  posed.positions = truth;
  std::vector<Index> verts;
  Mesh scan = submesh_by_materials(posed, {"M_Face"}, verts);
  Similarity to_scan;
  to_scan.scale = 10.0;
  to_scan.rotation = Eigen::AngleAxisd(0.2, Eigen::Vector3d(0.1, 1, 0.3).normalized()).toRotationMatrix();
  to_scan.translation = Eigen::Vector3d(5, -200, 40);
  scan.positions = to_scan.apply_float(scan.positions);
  MatrixX3dR lm(68, 3);
  for (int l = 0; l < 68; ++l) lm.row(l) = to_scan.apply(truth.row(m.landmarks[l]).cast<double>().transpose()).transpose();
  ExpressionFitOptions o;
  o.scale = 0.1;
  const ExpressionFitResult r = fit_expression_scan(m.model, neutral, m.landmarks, scan, lm, o);
  std::printf("model expression: |w - truth| max %.4f, distance %.4f -> %.4f -> %.4f cm, residual mean %.5f cm\n",
              (r.expression - w).cwiseAbs().maxCoeff(), r.distance_neutral.mean, r.distance_coefficients.mean,
              r.distance_after.mean, r.residual.mean);
  EXPECT_LT((r.expression - w).cwiseAbs().maxCoeff(), 0.03);
  EXPECT_LT(r.distance_after.mean, 0.005);
  EXPECT_NEAR(r.scan_to_model.scale, 0.1, 1e-12);
  EXPECT_LT((r.scan_to_model.rotation - to_scan.rotation.transpose()).norm(), 1e-3);
  Mesh rest = m.model.mean();
  rest.positions = neutral;
  const TensionEvaluator tension(rest);
  const VectorXd tt = tension.evaluate(truth).tension, tf = tension.evaluate(r.positions).tension;
  double err = 0;
  Index n = 0;
  for (Index v : verts)
    if (std::abs(tt[v]) > 0.02) {
      err += std::abs(tf[v] - tt[v]);
      ++n;
    }
  ASSERT_GT(n, 100);
  EXPECT_LT(err / double(n), 0.005);
}

// PSNR (dB) of two images of values in [0, 1] over the texels `use` marks.
double masked_psnr(const ImageF& a, const ImageF& b, const std::vector<char>& use) {
  double se = 0;
  std::size_t n = 0;
  for (std::size_t p = 0; p < use.size(); ++p) {
    if (!use[p]) continue;
    for (Index c = 0; c < a.channels; ++c) {
      const double d = a.pixels[p * a.channels + c] - b.pixels[p * b.channels + c];
      se += d * d;
      ++n;
    }
  }
  return n > 0 && se > 0 ? 10 * std::log10(double(n) / se) : 99.0;
}

// Issue 24's known answers, on James's own scan topology: per-vertex tension, and the wrinkle maps
// built from the fitted scans against the maps built from the true meshes.
TEST(ExpressionFitRealData, SyntheticScansOfJamesGiveBackTheirTensionAndMaps) {
  const IctFull& m = ict_full();
  const Mesh raw = read_obj(test::data_path("james-menpo3d/james.obj"));
  const MatrixX3dR raw_lm = parse_scan_landmarks(test::read_text(test::data_path("james-menpo3d/james.ljson")));
  FitOptions fo;
  fo.icp.stiffness = {20, 5, 2};
  fo.icp.iterations_per_step = 2;
  fo.identity_iterations = 3;
  const FitResult fit = fit_scan(m.model, m.landmarks, raw, raw_lm, fo);
  Mesh rest = m.model.mean();
  rest.positions = fit.positions;
  const TensionEvaluator tension(rest);
  // The scan's own topology (welded, in the model's frame), attached to the fitted neutral.
  const SurfaceAttachment attach(rest, fit.scan.positions);
  ExpressionFitOptions o;
  o.scale = fit.scan_to_model.scale;
  o.neutral_offsets = neutral_scan_offsets(m.model, fit, o);
  // The vertices a scan shows: the face area's skin within 1 mm of the (unperturbed) scan.
  std::vector<Index> face_verts;
  (void)submesh_by_faces(rest, 0, 6560, face_verts);
  std::sort(face_verts.begin(), face_verts.end());
  const std::vector<Index> skin = material_vertices(rest, {"M_Face", "M_BackHead"});
  std::vector<Index> region;
  std::set_intersection(face_verts.begin(), face_verts.end(), skin.begin(), skin.end(), std::back_inserter(region));

  // Textures: James's photo in his scan's UVs; each expression paints known wrinkles into it where
  // the truth compresses (dark furrows) or stretches (lighter bands), and the maps are built in the
  // identity's layout (512 px) twice: from the true meshes and textures moved through them, and from
  // the fits and textures moved through them from the perturbed scans.
  const ImageF photo = read_image(test::data_path("james-menpo3d/james.jpg"), ColorSpace::srgb);
  const TexelMap layout(rest, 512, 512, {4, {"M_Face"}});
  const auto move_texture = [&](const Mesh& fitted_topology, PositionsRef fitted, const Mesh& scan_model, const MatrixX3dR& lm_model,
                                const ImageF& texture) {
    Mesh f = fitted_topology;
    f.positions = fitted;
    const SurfaceQuery q(scan_model);
    TextureTransferOptions tto;
    tto.max_distance = 1.5;
    tto.boundary_margin = 2.0;
    tto.hole_perimeter = 10.0;
    const auto eyes = std::make_shared<const ScanEyes>(f, f.positions, lm_model);
    tto.reject_point = [eyes](const Eigen::Vector3f& p) { return eyes->is_eye(p); };
    return transfer_texture(project_texels(layout, f, q, tto), q, scan_model, texture, tto);
  };
  const TransferredTexture neutral_transfer = move_texture(rest, fit.positions, fit.scan, fit.scan_landmarks, photo);
  const ImageF& neutral_albedo = neutral_transfer.image;
  const ImageF no_displacement(512, 512, 1, ColorSpace::data, 0.0f);
  WrinkleMapBuilder from_truth(rest, neutral_albedo, no_displacement), from_fits(rest, neutral_albedo, no_displacement);
  // Texels every transfer sampled from its scan (the neutral's, and each expression's through the
  // truth and through the fit): where a transfer fills a texel (a hole, an eye, the inside of the
  // lips, a scan's rim) it measures nothing.
  std::vector<char> sampled(static_cast<std::size_t>(512 * 512), 0);
  for (std::size_t p = 0; p < sampled.size(); ++p) sampled[p] = neutral_transfer.source[p] == 1;

  const WeightAnimation capture = read_weight_animation(test::data_path("facecap/derived/facecap_animation.json"));
  const ExpressionMapping to_ict = map_expressions(capture.names, m.model.expression_names());
  // A captured frame on ICT-FaceKit's shapes, gaze left out (a scan looks ahead: ExpressionFitOptions::expressions).
  const auto frame = [&](int f) {
    VectorXf w = to_ict.apply(capture.weights.row(f).transpose());
    for (Index j = 0; j < m.model.expression_count(); ++j)
      if (m.model.expression_names()[static_cast<std::size_t>(j)].rfind("eyeLook", 0) == 0) w[j] = 0;
    return w;
  };
  struct Case {
    std::string name;
    VectorXf w;
    double bumps = 0;  // amplitude, cm
  };
  const std::vector<Case> cases = {
      {"browInnerUp+browOuterUp", weights(m.model, {{"browInnerUp_L", 1}, {"browInnerUp_R", 1}, {"browOuterUp_L", 0.6f}, {"browOuterUp_R", 0.6f}})},
      {"browDown", weights(m.model, {{"browDown_L", 1}, {"browDown_R", 1}})},
      {"eyeSquint+cheekSquint", weights(m.model, {{"eyeSquint_L", 1}, {"eyeSquint_R", 1}, {"cheekSquint_L", 1}, {"cheekSquint_R", 1}})},
      {"eyeBlink", weights(m.model, {{"eyeBlink_L", 1}, {"eyeBlink_R", 1}})},
      {"mouthSmile+jawOpen", weights(m.model, {{"mouthSmile_L", 0.9f}, {"mouthSmile_R", 0.9f}, {"jawOpen", 0.3f}})},
      {"facecap frame 200", frame(200)},
      {"facecap frame 150 + bumps", frame(150), 0.1},
  };
  const double mm = 1.0 / fit.scan_to_model.scale;
  std::printf("James's neutral fit: scan to fit %.3f mm mean\n", fit.distance_after.mean * mm);
  std::printf("%-26s %7s %6s %6s %8s %8s %8s %8s %6s\n", "synthetic James scan", "|dw|max", "d0 mm", "d mm", "MAE coef",
              "MAE fit", "sens", "bumps'", "verts");
  int seed = 0;
  for (const Case& c : cases) {
    ++seed;
    MatrixX3fR truth = m.model.apply_to(fit.positions, VectorXf::Zero(m.model.identity_count()), c.w);
    const MatrixX3fR in_basis = truth;
    if (c.bumps > 0) {
      SmoothDeformationOptions so;
      so.amplitude = c.bumps;
      so.seed = static_cast<std::uint64_t>(seed);
      truth += smooth_normal_deformation(rest, truth, so);
    }
    Mesh scan = fit.scan;
    scan.positions = attach.carry(truth);
    ImageF painted;
    {
      // Full strength from 15 % compression (stretch) on: the wrinkles show where the tension does.
      const TensionResult t = tension.evaluate(truth);
      MatrixXfR w(rest.vertex_count(), 2);
      w.col(0) = t.w_compress;
      w.col(1) = t.w_stretch;
      const MatrixXfR on_scan = attach.interpolate(w);
      painted = paint_tension_wrinkles(fit.scan, photo, on_scan.col(0), on_scan.col(1));
    }
    const SurfaceQuery clean(scan);
    SensorNoiseOptions no;
    no.seed = static_cast<std::uint64_t>(seed);
    // What a scanner sees: not the eyeballs behind closed lids.
    const std::vector<std::uint8_t> hidden = attach.covered(truth, {"M_Face", "M_BackHead"}, 2.0);
    Mesh noisy = perturb_like_a_sensor(scan, no, hidden).mesh;
    // Into a scanner's frame (mm), the head turned a little from the neutral's capture.
    Similarity to_scanner = fit.scan_to_model.inverse();
    to_scanner.rotation = to_scanner.rotation * Eigen::AngleAxisd(0.07, Eigen::Vector3d(0.2, 1, -0.1).normalized()).toRotationMatrix();
    to_scanner.translation += Eigen::Vector3d(3, -2, 4);
    noisy.positions = to_scanner.apply_float(noisy.positions);
    Rng rng(static_cast<std::uint64_t>(100 + seed));
    MatrixX3dR lm(68, 3);
    for (int l = 0; l < 68; ++l) {
      const Eigen::Vector3d jitter(rng.normal(), rng.normal(), rng.normal());
      lm.row(l) = to_scanner.apply(truth.row(m.landmarks[static_cast<std::size_t>(l)]).cast<double>().transpose() + 0.05 * jitter).transpose();
    }
    const ExpressionFitResult r = fit_expression_scan(m.model, fit.positions, m.landmarks, noisy, lm, o);
    MatrixX3dR lm_true(68, 3);
    for (int l = 0; l < 68; ++l) lm_true.row(l) = truth.row(m.landmarks[static_cast<std::size_t>(l)]).cast<double>();
    // The true maps see what the scanner sees (no eyeball behind a closed lid), without its noise and holes.
    SensorNoiseOptions seen_only;
    seen_only.normal_sigma = 0;
    seen_only.hole_fraction = 0;
    const Mesh visible = perturb_like_a_sensor(scan, seen_only, hidden).mesh;
    const TransferredTexture true_texture = move_texture(rest, truth, visible, lm_true, painted);
    // The perturbed scan's texture is the same image: a scanner photographs the painted skin.
    const TransferredTexture fit_texture = move_texture(rest, r.positions, r.scan, r.scan_landmarks, painted);
    for (std::size_t p = 0; p < sampled.size(); ++p) sampled[p] &= true_texture.source[p] == 1 && fit_texture.source[p] == 1;
    from_truth.add(c.name, truth, true_texture.image, {});
    from_fits.add(c.name, r.positions, fit_texture.image, {});

    const VectorXd tt = tension.evaluate(truth).tension, tc = tension.evaluate(r.coefficient_positions).tension,
                   tf = tension.evaluate(r.positions).tension;
    const VectorXd tb = tension.evaluate(in_basis).tension;
    // Over the face's skin that the scan shows (within 1 mm of the unperturbed scan), where the true
    // tension exceeds 0.02 in magnitude.
    double err_c = 0, err_f = 0, err_b = 0;
    Index n = 0;
    for (Index v : region) {
      if (!(std::abs(tt[v]) > 0.02)) continue;
      const SurfacePoint s = clean.closest_point(truth.row(v).transpose(), 0.1f);
      if (!s.found || s.on_boundary) continue;
      err_c += std::abs(tc[v] - tt[v]);
      err_f += std::abs(tf[v] - tt[v]);
      err_b += std::abs(tb[v] - tt[v]);
      ++n;
    }
    ASSERT_GT(n, 100) << c.name << ": the expression compresses or stretches almost nothing the scan shows";
    std::printf("%-26s %7.3f %6.2f %6.3f %8.4f %8.4f %8.4f %8.4f %6ld\n", c.name.c_str(), (r.expression - c.w).cwiseAbs().maxCoeff(),
                r.distance_neutral.mean * mm, r.distance_after.mean * mm, err_c / double(n), err_f / double(n),
                r.tension_sensitivity.mean, err_b / double(n), static_cast<long>(n));
    EXPECT_LT(err_f / double(n), 0.02) << c.name;
    // The scan floats over the neutral fit by its own fit error, and the sensor adds 0.16 mm mean.
    EXPECT_LT(r.distance_after.mean * mm, fit.distance_after.mean * mm + 0.2) << c.name;
  }
  const WrinkleMaps truth_maps = from_truth.finish(), fit_maps = from_fits.finish();
  // The face region: layout texels inside the islands of faces 0:6560 that every transfer sampled.
  std::vector<char> face(static_cast<std::size_t>(512 * 512), 0);
  std::size_t face_texels = 0, wrinkled = 0;
  for (std::size_t p = 0; p < face.size(); ++p) {
    const Index t = layout.triangle(p);
    face[p] = layout.coverage()[p] == TexelMap::inside && t >= 0 && layout.triangle_face(t) < 6560 && sampled[p];
    if (!face[p]) continue;
    ++face_texels;
    for (int ch = 0; ch < 3; ++ch) {
      if (std::abs(truth_maps.albedo_compressed.pixels[3 * p + ch] - truth_maps.albedo_neutral.pixels[3 * p + ch]) > 0.05f) {
        ++wrinkled;
        break;
      }
    }
  }
  const double compressed = masked_psnr(fit_maps.albedo_compressed, truth_maps.albedo_compressed, face);
  const double expanded = masked_psnr(fit_maps.albedo_expanded, truth_maps.albedo_expanded, face);
  const double painted_c = masked_psnr(truth_maps.albedo_compressed, truth_maps.albedo_neutral, face);
  const double painted_e = masked_psnr(truth_maps.albedo_expanded, truth_maps.albedo_neutral, face);
  std::printf("maps from the fits vs from the truth: compressed %.1f dB, expanded %.1f dB over %zu texels (the truth's own "
              "wrinkles: %.1f / %.1f dB from the neutral; %.1f %% of the texels differ from it by over 0.05)\n",
              compressed, expanded, face_texels, painted_c, painted_e, 100.0 * double(wrinkled) / double(face_texels));
  EXPECT_GE(compressed, 35.0);
  EXPECT_GE(expanded, 35.0);
  // The comparison is not between two neutrals: the true maps carry the painted wrinkles.
  EXPECT_GT(double(wrinkled), 0.03 * double(face_texels));
}

TEST(ExpressionFit, BadInputThrows) {
  const IctFull& m = ict_full();
  const MatrixX3fR& neutral = m.model.mean().positions;
  std::vector<Index> verts;
  const Mesh scan = submesh_by_materials(m.model.mean(), {"M_Face"}, verts);
  MatrixX3dR lm(68, 3);
  for (int l = 0; l < 68; ++l) lm.row(l) = neutral.row(m.landmarks[static_cast<std::size_t>(l)]).cast<double>();
  test::expect_invalid([&] { fit_expression_scan(m.model, neutral.topRows(10), m.landmarks, scan, lm); },
                       "neutral: it has 10 vertices; the model has 26719");
  test::expect_invalid([&] { fit_expression_scan(m.model, neutral, m.landmarks, scan, lm.topRows(12)); },
                       "landmarks: expected 68 points");
  ExpressionFitOptions o;
  o.landmark_iterations = 20;
  test::expect_invalid([&] { fit_expression_scan(m.model, neutral, m.landmarks, scan, lm, o); },
                       "landmark iterations must be 0 to iterations (10), got 20");
  o = {};
  o.fit_materials = {"M_Nothing"};
  test::expect_invalid([&] { fit_expression_scan(m.model, neutral, m.landmarks, scan, lm, o); }, "M_Nothing");
}

}  // namespace
}  // namespace furrow
