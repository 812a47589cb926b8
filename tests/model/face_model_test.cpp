// FaceModel: evaluation (zero = mean, one shape at weight 1 = that shape's file exactly, linearity,
// coefficient checks) on a model built in code and on the real ICT-FaceKit, facecap and Surrey
// models; the loaders' bad input.
#include <furrow/geometry/primitives.h>
#include <furrow/io/face_model_io.h>
#include <furrow/io/gltf.h>
#include <furrow/io/npy.h>
#include <furrow/io/obj.h>
#include <furrow/model/face_model.h>

#include "support/expect.h"
#include "support/test_data.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstring>
#include <fstream>
#include <random>

namespace furrow {
namespace {
namespace fs = std::filesystem;

// A 6 x 5 grid with two identity shapes and three expressions, coordinates chosen so that some
// deltas are not representable in float32 (sign changes near zero).
struct SmallModel {
  Mesh mean = make_grid(6, 5, 2.0f, 1.5f);
  std::vector<MatrixX3fR> ids, exs;
  FaceModel model;
  SmallModel() {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    for (int k = 0; k < 5; ++k) {
      MatrixX3fR s = mean.positions;
      for (Index i = 0; i < s.size(); ++i) s.data()[i] = k == 4 ? 1e-7f * u(rng) : s.data()[i] + 0.3f * u(rng);
      (k < 2 ? ids : exs).push_back(s);
    }
    model = FaceModel::from_shapes(mean, {"id0", "id1"}, ids, {"smile_L", "smile_R", "tiny"}, exs);
  }
};

TEST(FaceModel, ZeroCoefficientsGiveTheMeanAndUnitWeightsTheShapeExactly) {
  const SmallModel s;
  const FaceModel& m = s.model;
  EXPECT_EQ(m.vertex_count(), s.mean.vertex_count());
  EXPECT_EQ(m.identity_count(), 2);
  EXPECT_EQ(m.expression_count(), 3);
  const VectorXf zi = VectorXf::Zero(2), ze = VectorXf::Zero(3);
  EXPECT_EQ(m.evaluate(zi, ze), s.mean.positions);
  for (Index k = 0; k < 2; ++k) {
    VectorXf w = zi;
    w[k] = 1;
    EXPECT_EQ(m.evaluate(w, ze), s.ids[k]) << k;
  }
  for (Index k = 0; k < 3; ++k) {
    VectorXf w = ze;
    w[k] = 1;
    EXPECT_EQ(m.evaluate(zi, w), s.exs[k]) << k;
  }
  const Mesh mesh = m.evaluate_mesh(zi, ze);
  EXPECT_TRUE(same_faces(mesh, s.mean));
  EXPECT_EQ(mesh.uvs, s.mean.uvs);
}

TEST(FaceModel, EvaluationIsLinearAndMatchesTheDeltaFormula) {
  const SmallModel s;
  const VectorXf a = (VectorXf(2) << 0.7f, -1.3f).finished(), b = (VectorXf(3) << 0.25f, 1.0f, -0.5f).finished();
  const MatrixX3fR v = s.model.evaluate(a, b);
  for (Index i = 0; i < v.size(); ++i) {
    double want = s.mean.positions.data()[i];
    for (int k = 0; k < 2; ++k) want += a[k] * (double(s.ids[k].data()[i]) - s.mean.positions.data()[i]);
    for (int k = 0; k < 3; ++k) want += b[k] * (double(s.exs[k].data()[i]) - s.mean.positions.data()[i]);
    EXPECT_NEAR(v.data()[i], want, 1e-6) << i;
  }
  // f(x + y) - mean = (f(x) - mean) + (f(y) - mean), and f(2x) - mean = 2 (f(x) - mean).
  const VectorXf zi = VectorXf::Zero(2), ze = VectorXf::Zero(3);
  const MatrixX3fR fa = s.model.evaluate(a, ze), fb = s.model.evaluate(zi, b), f2 = s.model.evaluate(2 * a, 2 * b);
  const MatrixX3fR& mean = s.mean.positions;
  EXPECT_LT(((v - mean) - (fa - mean) - (fb - mean)).cwiseAbs().maxCoeff(), 1e-6f);
  EXPECT_LT(((f2 - mean) - 2 * (v - mean)).cwiseAbs().maxCoeff(), 1e-6f);
  // Reusing the output buffer gives the same values.
  MatrixX3fR out = MatrixX3fR::Constant(s.mean.vertex_count(), 3, 9.0f);
  s.model.evaluate(a, b, out);
  EXPECT_EQ(out, v);
}

TEST(FaceModel, CoefficientCountsAndValuesAreChecked) {
  const SmallModel s;
  test::expect_invalid([&] { s.model.evaluate(VectorXf::Zero(3), VectorXf::Zero(3)); },
                       "got 3 identity coefficients; the model has 2 identity modes (id0, id1)");
  test::expect_invalid([&] { s.model.evaluate(VectorXf::Zero(2), VectorXf::Zero(2)); },
                       "got 2 expression coefficients; the model has 3 expression shapes (smile_L, smile_R, tiny)");
  VectorXf bad = VectorXf::Zero(3);
  bad[1] = std::nanf("");
  test::expect_invalid([&] { s.model.evaluate(VectorXf::Zero(2), bad); }, "expression coefficient 1 (smile_R) is not finite");
  test::expect_invalid([&] { FaceModel().evaluate(VectorXf(), VectorXf()); }, "empty");
  EXPECT_EQ(s.model.find_expression("tiny"), 2);
  test::expect_invalid([&] { s.model.find_expression("frown"); }, "no expression shape 'frown'; it has 3: smile_L");
}

TEST(FaceModel, ConstructionChecksShapes) {
  const SmallModel s;
  MatrixX3fR wrong(3, 3);
  wrong.setZero();
  test::expect_invalid([&] { FaceModel::from_shapes(s.mean, {}, {}, {"x"}, {wrong}); }, "expression shape x");
  test::expect_invalid([&] { FaceModel::from_shapes(s.mean, {}, {}, {"a", "a"}, {s.exs[0], s.exs[1]}); },
                       "'a' appears twice");
  test::expect_invalid([&] { FaceModel::from_deltas(s.mean, {"m"}, {}, {}, {}); }, "1 identity names for 0");
  MatrixX3fR nan = s.exs[0];
  nan(3, 1) = std::nanf("");
  test::expect_invalid([&] { FaceModel::from_shapes(s.mean, {}, {}, {"n"}, {nan}); }, "expression shape n");
}

// --- ICT-FaceKit, read once for the suite ---

const fs::path& ict_dir() {
  static const fs::path d = test::data_path("ict-facekit/FaceXModel");
  return d;
}

const FaceModel& ict() {
  static const FaceModel m = read_ict_face_model(ict_dir());
  return m;
}

TEST(IctFaceModel, HasTheFolderShapesInModelOrder) {
  const FaceModel& m = ict();
  EXPECT_EQ(m.vertex_count(), 26719);
  EXPECT_EQ(m.mean().face_count(), 26384);
  EXPECT_EQ(m.mean().uvs.rows(), 28911);
  EXPECT_EQ(m.identity_count(), 6);  // identity000 ... identity005: the files there are
  EXPECT_EQ(m.identity_names().front(), "identity000");
  EXPECT_EQ(m.unit, "cm");
  std::ifstream in(ict_dir() / "vertex_indices.json");
  const auto j = nlohmann::json::parse(in);
  std::vector<std::string> listed;
  for (const auto& n : j.at("expressions")) listed.push_back(n.get<std::string>());
  EXPECT_EQ(m.expression_names(), listed);
  EXPECT_EQ(m.expression_count(), 53);
}

TEST(IctFaceModel, ZeroIsTheNeutralAndUnitWeightsAreTheFilesExactly) {
  const FaceModel& m = ict();
  const VectorXf zi = VectorXf::Zero(m.identity_count()), ze = VectorXf::Zero(m.expression_count());
  EXPECT_EQ(m.evaluate(zi, ze), read_obj(ict_dir() / "generic_neutral_mesh.obj").positions);
  for (const char* name : {"jawOpen", "eyeBlink_L", "mouthSmile_R", "browInnerUp_L", "noseSneer_R", "mouthLeft"}) {
    VectorXf w = ze;
    w[m.find_expression(name)] = 1.0f;
    const MatrixX3fR v = m.evaluate(zi, w);
    const MatrixX3fR file = read_obj(ict_dir() / (std::string(name) + ".obj")).positions;
    EXPECT_EQ((v.array() != file.array()).count(), 0) << name;
  }
  for (Index k = 0; k < m.identity_count(); ++k) {
    VectorXf w = zi;
    w[k] = 1.0f;
    const MatrixX3fR file = read_obj(ict_dir() / (m.identity_names()[k] + ".obj")).positions;
    EXPECT_EQ((m.evaluate(w, ze).array() != file.array()).count(), 0) << m.identity_names()[k];
  }
}

// All 100 identity modes from ../shared's derived .npy: rows 0-5 are the six identityNNN.obj bit for
// bit, and every row is what the model evaluates for that mode at weight 1.
TEST(IctFaceModel, HundredIdentityModesFromTheNpyAndTheFirstSixAreTheObjs) {
  IctModelOptions o;
  o.identity_modes_file = test::data_path("ict-facekit/derived/identity_modes_100.npy");
  o.expressions = {"jawOpen"};
  const FaceModel m = read_ict_face_model(ict_dir(), o);
  ASSERT_EQ(m.identity_count(), 100);
  EXPECT_EQ(m.identity_names()[0], "identity000");
  EXPECT_EQ(m.identity_names()[99], "identity099");
  EXPECT_NE(m.source.find("identity_modes_100.npy"), std::string::npos) << m.source;
  const NpyArray rows = read_npy(o.identity_modes_file);
  ASSERT_EQ(rows.shape, (std::vector<std::size_t>{100, 26719, 3}));
  const VectorXf ze = VectorXf::Zero(m.expression_count());
  for (Index k = 0; k < 100; ++k) {
    VectorXf w = VectorXf::Zero(100);
    w[k] = 1.0f;
    const MatrixX3fR v = m.evaluate(w, ze);
    const Eigen::Map<const MatrixX3fR> row(rows.data.data() + static_cast<std::size_t>(k) * 26719 * 3, 26719, 3);
    EXPECT_EQ((v.array() != row.array()).count(), 0) << "mode " << k;
    if (k < 6) {
      const MatrixX3fR file = read_obj(ict_dir() / (m.identity_names()[k] + ".obj")).positions;
      EXPECT_EQ((row.array() != file.array()).count(), 0) << m.identity_names()[k] << ".obj";
    }
  }
  // The modes beyond the six differ from them and from the mean.
  EXPECT_GT((m.identity_deltas().col(99).array().abs() > 1e-3f).count(), 1000);
  // identity_modes picks the first N of the file; more than it holds is an error naming both.
  o.identity_modes = 20;
  EXPECT_EQ(read_ict_face_model(ict_dir(), o).identity_count(), 20);
  o.identity_modes = 101;
  test::expect_invalid([&] { read_ict_face_model(ict_dir(), o); }, "has 100 identity modes; asked for 101");
}

TEST(IctFaceModel, IdentityModesFileOfAnotherMeshIsRefused) {
  test::TempDir tmp;
  IctModelOptions o;
  o.expressions = {"jawOpen"};
  o.identity_modes_file = tmp / "modes.npy";
  write_npy(o.identity_modes_file, std::vector<float>(2 * 12, 0.0f), 2, 12);  // 2-D: not (modes, vertices, 3)
  test::expect_invalid([&] { read_ict_face_model(ict_dir(), o); }, "expected (modes, vertices, 3)");
  // (2, 4, 3) written by hand: four vertices where the neutral has 26719
  const std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 4, 3), }";
  std::string bytes = std::string("\x93NUMPY\x01\x00", 8) + static_cast<char>(header.size() + 1) + '\0' + header + "\n";
  bytes.append(2 * 4 * 3 * sizeof(float), '\0');
  const fs::path small = tmp / "small.npy";
  std::ofstream(small, std::ios::binary) << bytes;
  o.identity_modes_file = small;
  test::expect_invalid([&] { read_ict_face_model(ict_dir(), o); }, "holds modes of 4 vertices; the neutral generic_neutral_mesh.obj has 26719");
  // Only ICT-FaceKit folders take one.
  test::expect_invalid([&] { read_face_model(test::data_path("facecap/derived/facecap_decoded.glb"), o); },
                       "only for an ICT-FaceKit model folder");
}

TEST(IctFaceModel, MixedCoefficientsFollowUpstreamsFormulaAndAreLinear) {
  const FaceModel& m = ict();
  const Mesh n = read_obj(ict_dir() / "generic_neutral_mesh.obj");
  const Mesh blink = read_obj(ict_dir() / "eyeBlink_R.obj"), jaw = read_obj(ict_dir() / "jawOpen.obj");
  const Mesh id2 = read_obj(ict_dir() / "identity002.obj");
  VectorXf wi = VectorXf::Zero(m.identity_count()), we = VectorXf::Zero(m.expression_count());
  wi[2] = -1.7f;
  we[m.find_expression("eyeBlink_R")] = 0.8f;
  we[m.find_expression("jawOpen")] = 0.35f;
  const MatrixX3fR v = m.evaluate(wi, we);
  double worst = 0;
  for (Index i = 0; i < v.size(); ++i) {
    const double base = n.positions.data()[i];
    const double want = base + -1.7 * (double(id2.positions.data()[i]) - base) +
                        0.8 * (double(blink.positions.data()[i]) - base) + 0.35 * (double(jaw.positions.data()[i]) - base);
    worst = std::max(worst, std::abs(v.data()[i] - want));
  }
  EXPECT_LT(worst, 2e-6);  // float32 rounding of cm coordinates up to ~25
  // Linearity: f(a) + f(b) - mean = f(a + b).
  VectorXf wi2 = VectorXf::Zero(m.identity_count());
  wi2[0] = 0.9f;
  const MatrixX3fR sum = m.evaluate(wi + wi2, we), fa = m.evaluate(wi, we), fb = m.evaluate(wi2, VectorXf::Zero(53));
  EXPECT_LT((sum - (fa + fb - n.positions)).cwiseAbs().maxCoeff(), 5e-6f);
}

TEST(IctFaceModel, ReadsASubsetAndChecksCounts) {
  IctModelOptions o;
  o.identity_modes = 2;
  o.expressions = {"eyeBlink_L", "eyeBlink_R"};
  const FaceModel m = read_ict_face_model(ict_dir(), o);
  EXPECT_EQ(m.identity_count(), 2);
  EXPECT_EQ(m.expression_names(), o.expressions);
  o.identity_modes = 7;
  test::expect_invalid([&] { read_ict_face_model(ict_dir(), o); }, "has 6 identity modes (identity000.obj ...); asked for 7");
  o.identity_modes = 0;
  o.expressions = {"tongueOut"};
  test::expect_invalid([&] { read_ict_face_model(ict_dir(), o); }, "expression 'tongueOut' has no file tongueOut.obj");
}

// A folder in ICT-FaceKit's layout made of small grids, for the loader's bad input.
struct GridFolder {
  test::TempDir tmp;
  fs::path dir = tmp / "model";
  GridFolder() {
    fs::create_directories(dir);
    const Mesh g = make_grid(4, 4, 1, 1);
    write_obj(dir / "generic_neutral_mesh.obj", g);
    Mesh s = g;
    s.positions.array() += 0.1f;
    write_obj(dir / "identity000.obj", s);
    write_obj(dir / "identity001.obj", s);
    write_obj(dir / "smile.obj", s);
    write_obj(dir / "blink.obj", s);
  }
};

TEST(IctFaceModel, FolderWithoutIndexFileReadsEveryOtherObjByName) {
  GridFolder f;
  const FaceModel m = read_ict_face_model(f.dir);
  EXPECT_EQ(m.identity_count(), 2);
  EXPECT_EQ(m.expression_names(), (std::vector<std::string>{"blink", "smile"}));
  EXPECT_EQ(read_face_model(f.dir).expression_count(), 2);
}

TEST(IctFaceModel, BadFoldersGiveClearErrors) {
  {
    GridFolder f;
    write_obj(f.dir / "smile.obj", make_grid(5, 4, 1, 1), Overwrite::allow);
    test::expect_invalid([&] { read_ict_face_model(f.dir); },
                         "smile.obj has 30 vertices; the neutral generic_neutral_mesh.obj has 25");
  }
  {
    GridFolder f;
    Mesh flipped = make_grid(4, 4, 1, 1);
    std::swap(flipped.face_vertices[0], flipped.face_vertices[1]);
    write_obj(f.dir / "blink.obj", flipped, Overwrite::allow);
    test::expect_invalid([&] { read_ict_face_model(f.dir); }, "face 0");
  }
  {
    GridFolder f;
    fs::rename(f.dir / "identity001.obj", f.dir / "identity002.obj");
    test::expect_invalid([&] { read_ict_face_model(f.dir); }, "identity002.obj exists but identity001.obj is missing");
  }
  {
    GridFolder f;
    test::write_text(f.dir / "vertex_indices.json", R"({"expressions": ["smile", "frown"]})");
    test::expect_invalid([&] { read_ict_face_model(f.dir); },
                         "expression 'frown' (listed in vertex_indices.json) has no file frown.obj");
    test::write_text(f.dir / "vertex_indices.json", R"({"expression": []})");
    test::expect_invalid([&] { read_ict_face_model(f.dir); }, "'expressions' list");
  }
  {
    GridFolder f;
    fs::remove(f.dir / "generic_neutral_mesh.obj");
    test::expect_invalid([&] { read_ict_face_model(f.dir); }, "has no generic_neutral_mesh.obj");
    test::expect_invalid([&] { read_face_model(f.dir); }, "is not a face model folder");
  }
  {
    GridFolder f;
    test::write_text(f.dir / "smile.obj", "v 1 2 nope\n");
    test::expect_invalid([&] { read_ict_face_model(f.dir); }, "smile.obj");
  }
  test::expect_io_error([] { read_ict_face_model("/nonexistent/model"); }, "does not exist");
  test::expect_io_error([] { read_face_model("/nonexistent/model"); }, "does not exist");
}

// --- facecap glTF morph targets ---

TEST(GltfFaceModel, MorphTargetsAreExpressions) {
  const fs::path glb = test::data_path("facecap/derived/facecap_decoded.glb");
  const FaceModel m = read_gltf_face_model(glb);
  const GltfMesh g = read_gltf(glb);
  EXPECT_EQ(m.vertex_count(), 2694);
  EXPECT_EQ(m.identity_count(), 0);
  ASSERT_EQ(m.expression_count(), 52);
  EXPECT_EQ(m.expression_names()[0], "browInnerUp");
  EXPECT_EQ(m.expression_names()[51], "tongueOut");
  const VectorXf none(0);
  for (const char* name : {"jawOpen", "eyeBlink_L"}) {
    VectorXf w = VectorXf::Zero(52);
    w[m.find_expression(name)] = 1;
    EXPECT_EQ(m.evaluate(none, w), morph_positions(g, w)) << name;
  }
  const VectorXf frame = g.animations.at(0).weights.row(120).transpose();
  // A captured frame: the double-precision sum, rounded once (glTF's own float accumulation drifts more).
  const MatrixX3fR v = m.evaluate(none, frame);
  double worst = 0;
  for (Index i = 0; i < v.size(); ++i) {
    double want = g.mesh.positions.data()[i];
    for (Index t = 0; t < 52; ++t) want += double(frame[t]) * double(g.targets[t].position_deltas.data()[i]);
    worst = std::max(worst, std::abs(v.data()[i] - want) / std::max(1.0, std::abs(want)));
  }
  EXPECT_LT(worst, 1.2e-7);
  const float scale = g.mesh.positions.cwiseAbs().maxCoeff();
  EXPECT_LT((v - animation_frame_positions(g, 120)).cwiseAbs().maxCoeff(), 1e-4f * scale);
  test::expect_invalid([&] { m.evaluate(VectorXf::Zero(1), frame); }, "got 1 identity coefficients; the model has 0");
}

// --- Surrey Face Model, read without eos ---

TEST(SfmFaceModel, ReadsShapeModesBlendshapesAndUvs) {
  const fs::path share = test::data_path("eos-sfm/share");
  const FaceModel m = read_face_model(share);
  EXPECT_EQ(m.vertex_count(), 3448);
  EXPECT_EQ(m.mean().face_count(), 6736);
  EXPECT_EQ(m.identity_count(), 63);
  EXPECT_EQ(m.expression_names(),
            (std::vector<std::string>{"anger", "disgust", "fear", "happiness", "sadness", "surprise"}));
  EXPECT_EQ(m.unit, "mm");
  ASSERT_TRUE(m.mean().has_uvs());
  EXPECT_GE(m.mean().uvs.minCoeff(), 0.0f);
  EXPECT_LE(m.mean().uvs.maxCoeff(), 1.0f);
  // Modes are the orthonormal basis scaled by sqrt(eigenvalue): orthogonal, |mode 0|^2 = 56502.37.
  const auto& d = m.identity_deltas();
  EXPECT_NEAR(d.col(0).squaredNorm() / 56502.3671875, 1.0, 1e-5);
  EXPECT_NEAR(d.col(0).dot(d.col(1)) / (d.col(0).norm() * d.col(1).norm()), 0.0, 1e-5);
  EXPECT_GT(d.col(0).norm(), d.col(62).norm());
  // A face: about 15 cm wide in mm, +Z out of the face (the nose tip is the largest z).
  const MatrixX3fR& p = m.mean().positions;
  EXPECT_GT(p.col(0).maxCoeff() - p.col(0).minCoeff(), 120.0f);
  EXPECT_LT(p.col(0).maxCoeff() - p.col(0).minCoeff(), 200.0f);
}

TEST(SfmFaceModel, TruncatedOrWrongFilesAreInvalidInput) {
  test::TempDir tmp;
  const fs::path share = test::data_path("eos-sfm/share");
  std::ifstream in(share / "sfm_shape_3448.bin", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  test::write_text(tmp / "cut.bin", bytes.substr(0, 100000));
  test::expect_invalid([&] { read_sfm_face_model(tmp / "cut.bin"); }, "file ends inside the shape basis");
  test::write_text(tmp / "long.bin", bytes + "xx");
  test::expect_invalid([&] { read_sfm_face_model(tmp / "long.bin"); }, "2 bytes after the model's last field");
  std::string v2 = bytes;
  v2[0] = 2;
  test::write_text(tmp / "v2.bin", v2);
  test::expect_invalid([&] { read_sfm_face_model(tmp / "v2.bin"); }, "MorphableModel version 2");
  // The blendshapes of another model size.
  test::write_text(tmp / "bs.bin", std::string("\x01\0\0\0\0\0\0\0\x01\0\0\0\0\0\0\0x\x03\0\0\0\x01\0\0\0", 25) +
                                       std::string(12, '\0'));
  test::expect_invalid([&] { read_sfm_face_model(share / "sfm_shape_3448.bin", tmp / "bs.bin"); },
                       "blendshape 'x' is 3 x 1; the model needs 10344 x 1");
  test::expect_io_error([&] { read_sfm_face_model(tmp / "missing.bin"); }, "does not exist");
}

// A tetrahedron in eos's layout (the fuzz seed fuzz/corpus/face_model/tetra_sfm.bin without its
// selector byte), built here so that the test needs no shared data.
std::string tetra_sfm(std::uint64_t triangle_count) {
  std::string b;
  const auto put = [&](const auto& v) { b.append(reinterpret_cast<const char*>(&v), sizeof v); };
  const auto matrix = [&](std::int32_t rows, std::int32_t cols, const std::vector<float>& values) {
    put(rows);
    put(cols);
    for (float v : values) put(v);
  };
  put(std::uint32_t{1});
  matrix(12, 1, {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1});
  matrix(12, 1, std::vector<float>(12, 0.5f));
  matrix(1, 1, {4.0f});
  put(triangle_count);
  for (const std::int32_t t : {0, 1, 2, 0, 1, 3, 0, 2, 3, 1, 2, 3}) put(t);
  matrix(0, 0, {});
  matrix(0, 0, {});
  matrix(0, 0, {});
  put(std::uint64_t{0});
  put(std::uint64_t{4});
  for (const double uv : {0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 1.0}) put(uv);
  return b;
}

TEST(SfmFaceModel, ASmallModelReadsAndAHugeCountFailsBeforeAllocating) {
  test::TempDir tmp;
  test::write_text(tmp / "tetra.bin", tetra_sfm(4));
  const FaceModel m = read_sfm_face_model(tmp / "tetra.bin");
  EXPECT_EQ(m.mean().vertex_count(), 4);
  EXPECT_EQ(m.mean().face_count(), 4);
  EXPECT_EQ(m.identity_count(), 1);
  // 2^26 triangles claimed in a 300-byte file: refused from the file size, not after allocating
  // 1.3 GB for them (found by reading the reader for face_model_fuzz).
  test::write_text(tmp / "huge.bin", tetra_sfm(std::uint64_t{1} << 26));
  test::expect_invalid([&] { read_sfm_face_model(tmp / "huge.bin"); }, "file ends inside the triangles");
  // A matrix header claiming 12 x 46 million floats (2.2 GB) in a short file: face_model_fuzz's
  // out-of-memory input, refused before the matrix is allocated.
  std::string big = tetra_sfm(4);
  const std::int32_t cols = 46137345;
  std::memcpy(&big[8], &cols, sizeof cols);  // the shape mean's column count
  test::write_text(tmp / "big.bin", big);
  test::expect_invalid([&] { read_sfm_face_model(tmp / "big.bin"); }, "file ends inside the shape mean");
}

}  // namespace
}  // namespace furrow
