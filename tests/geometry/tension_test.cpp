#include <furrow/core/error.h>
#include <furrow/geometry/primitives.h>
#include <furrow/geometry/tension.h>

#include "support/mesh_builders.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <map>
#include <random>
#include <set>

namespace furrow {
namespace {

// A direct transcription of the add-on's algorithm (reference README, steps 2-6), with std::map
// dictionaries as the add-on uses: the oracle for randomised comparisons.
struct Naive {
  std::vector<double> t, merged, ws, wc;
  std::map<Index, double> S, C;
};

Naive naive_tension(const Mesh& rest, const MatrixX3fR& def, const TensionOptions& o) {
  const Index nv = rest.vertex_count();
  std::set<std::pair<Index, Index>> edges;
  for (Index f = 0; f < rest.face_count(); ++f) {
    for (Index c = rest.face_offsets[f]; c < rest.face_offsets[f + 1]; ++c) {
      const Index a = rest.face_vertices[c];
      const Index b = rest.face_vertices[c + 1 < rest.face_offsets[f + 1] ? c + 1 : rest.face_offsets[f]];
      if (a != b) edges.insert({std::min(a, b), std::max(a, b)});
    }
  }
  std::vector<std::vector<Index>> nbr(nv);
  std::vector<std::vector<double>> ratios(nv);
  for (auto [a, b] : edges) {
    nbr[a].push_back(b);
    nbr[b].push_back(a);
    const double lr = (rest.positions.row(a).cast<double>() - rest.positions.row(b).cast<double>()).norm();
    const double ld = (def.row(a).cast<double>() - def.row(b).cast<double>()).norm();
    if (lr > 0) {
      ratios[a].push_back(ld / lr);
      ratios[b].push_back(ld / lr);
    }
  }
  std::set<Index> mask;
  if (o.vertex_mask.empty()) {
    for (Index v = 0; v < nv; ++v) mask.insert(v);
  } else {
    mask.insert(o.vertex_mask.begin(), o.vertex_mask.end());
  }
  Naive n;
  n.t.assign(nv, 0.0);
  for (Index v : mask) {
    if (ratios[v].empty()) continue;
    double s = 0;
    for (double r : ratios[v]) s += r;
    const double t = 1.0 - s / ratios[v].size();
    n.t[v] = t;
    if (std::abs(t) > o.threshold) (t < 0 ? n.S : n.C)[v] = t;
  }
  auto propagate = [&](std::map<Index, double>& M, int iters, bool take_min) {
    for (int it = 0; it < std::abs(iters); ++it) {
      const std::map<Index, double> old = M;
      for (const auto& [v, val] : old) {
        for (Index u : nbr[v]) {
          if (mask.count(u) && !M.count(u)) M[u] = 0.0;
        }
      }
      for (auto& [w, val] : M) {
        double best = old.count(w) ? old.at(w) : 0.0;
        for (Index u : nbr[w]) {
          if (!old.count(u)) continue;
          best = take_min ? std::min(best, old.at(u)) : std::max(best, old.at(u));
        }
        val = best;
      }
    }
  };
  propagate(n.S, o.stretch_iterations, o.stretch_iterations > 0);
  propagate(n.C, o.compress_iterations, o.compress_iterations <= 0);
  n.merged.assign(nv, 0.0);
  n.ws.assign(nv, 0.0);
  n.wc.assign(nv, 0.0);
  for (Index v = 0; v < nv; ++v) {
    const double m = (n.S.count(v) ? n.S[v] : 0.0) + (n.C.count(v) ? n.C[v] : 0.0);
    n.merged[v] = m;
    if (mask.count(v)) {
      const double x = o.strength * m + o.bias;
      n.wc[v] = std::clamp(x, 0.0, 1.0);
      n.ws[v] = std::clamp(-x, 0.0, 1.0);
    }
  }
  return n;
}

using test::radial_wave;

TEST(Tension, RigidMotionGivesZeroTension) {
  const Mesh m = make_uv_sphere(32, 16);
  const Eigen::Matrix3f R = Eigen::AngleAxisf(0.7f, Eigen::Vector3f(1, 2, 3).normalized()).toRotationMatrix();
  MatrixX3fR moved = (m.positions * R.transpose()).rowwise() + Eigen::RowVector3f(3, -2, 5);
  const TensionResult r = TensionEvaluator(m).evaluate(moved);
  EXPECT_LT(r.tension.cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_EQ(r.in_stretch.cast<int>().sum(), 0);
  EXPECT_EQ(r.in_compress.cast<int>().sum(), 0);
  EXPECT_EQ(r.w_stretch.maxCoeff(), 0.0f);
  EXPECT_EQ(r.w_compress.maxCoeff(), 0.0f);
}

TEST(Tension, UniformScaleGivesOneMinusScale) {
  const Mesh m = make_uv_sphere(24, 12);
  const TensionEvaluator ev(m);
  const TensionResult up = ev.evaluate(m.positions * 2.0f);
  for (Index v = 0; v < m.vertex_count(); ++v) {
    EXPECT_NEAR(up.tension[v], -1.0, 1e-6);
    EXPECT_TRUE(up.in_stretch[v]);
    EXPECT_FLOAT_EQ(up.w_stretch[v], 1.0f);
    EXPECT_EQ(up.w_compress[v], 0.0f);
  }
  TensionOptions half_strength;
  half_strength.strength = 0.5;
  const TensionResult down = TensionEvaluator(m, half_strength).evaluate(m.positions * 0.5f);
  for (Index v = 0; v < m.vertex_count(); ++v) {
    EXPECT_NEAR(down.tension[v], 0.5, 1e-6);
    EXPECT_TRUE(down.in_compress[v]);
    EXPECT_NEAR(down.w_compress[v], 0.25f, 1e-6);
  }
}

TEST(Tension, BoundaryVerticesAverageTheirOwnEdges) {
  // Open 4 x 3 grid stretched by 1.5 along x. Interior: (1.5+1.5+1+1)/4; corners (1.5+1)/2;
  // bottom/top edges (1.5+1.5+1)/3; left/right edges (1.5+1+1)/3.
  const Mesh m = make_grid(4, 3, 4.0f, 3.0f);
  MatrixX3fR p = m.positions;
  p.col(0) *= 1.5f;
  const TensionResult r = TensionEvaluator(m).evaluate(p);
  auto at = [&](Index i, Index j) { return r.tension[j * 5 + i]; };
  EXPECT_NEAR(at(2, 1), 1 - 5.0 / 4, 1e-6);
  EXPECT_NEAR(at(0, 0), 1 - 2.5 / 2, 1e-6);
  EXPECT_NEAR(at(4, 3), 1 - 2.5 / 2, 1e-6);
  EXPECT_NEAR(at(2, 0), 1 - 4.0 / 3, 1e-6);
  EXPECT_NEAR(at(0, 1), 1 - 3.5 / 3, 1e-6);
}

TEST(Tension, QuadDiagonalsAreNotEdgesInMixedMeshes) {
  // Quad 0-1-2-3 and triangle 1-4-2. Moving vertex 4 changes only 1, 2, 4.
  Mesh m;
  m.positions.resize(5, 3);
  m.positions << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 2, 0.5f, 0;
  m.face_vertices = {0, 1, 2, 3, 1, 4, 2};
  m.face_offsets = {0, 4, 7};
  const TensionEvaluator ev(m);
  EXPECT_EQ(ev.edge_count(), 6);
  MatrixX3fR p = m.positions;
  p(4, 0) = 3.0f;
  const TensionResult r = ev.evaluate(p);
  EXPECT_EQ(r.tension[0], 0.0);
  EXPECT_EQ(r.tension[3], 0.0);
  EXPECT_LT(r.tension[4], -0.5);  // both of its edges got longer
  EXPECT_LT(r.tension[1], 0.0);
  // vertex 1 has edges to 0, 2, 4 (not to 3): K = 3
  const double l_old = std::sqrt(1 + 0.25), l_new = std::sqrt(4 + 0.25);
  EXPECT_NEAR(r.tension[1], 1 - (1 + 1 + l_new / l_old) / 3, 1e-6);
}

TEST(Tension, IsolatedVertexHasZeroTensionAndNoMaps) {
  Mesh m = make_grid(4, 2, 2.0f, 1.0f);
  m.positions.conservativeResize(m.positions.rows() + 1, 3);
  m.positions.row(m.positions.rows() - 1) << 3, 3, 0;
  const Index iso = m.vertex_count() - 1;
  MatrixX3fR p = m.positions * 1.3f;
  p.row(iso) << 100, -50, 7;  // moving it changes nothing
  TensionOptions o;
  o.stretch_iterations = 3;
  o.compress_iterations = -2;
  o.bias = 0.25;
  const TensionResult r = TensionEvaluator(m, o).evaluate(p);
  EXPECT_EQ(r.tension[iso], 0.0);
  EXPECT_FALSE(r.in_stretch[iso]);
  EXPECT_FALSE(r.in_compress[iso]);
  EXPECT_EQ(r.merged[iso], 0.0);
  EXPECT_FLOAT_EQ(r.w_compress[iso], 0.25f);  // clamp(s*0 + b), like every unchanged vertex
  EXPECT_EQ(r.w_stretch[iso], 0.0f);
}

TEST(Tension, ZeroLengthRestEdgeIsLeftOut) {
  // Quad whose vertices 1 and 2 coincide at rest: edge 1-2 has no ratio.
  Mesh m;
  m.positions.resize(4, 3);
  m.positions << 0, 0, 0, 1, 0, 0, 1, 0, 0, 0, 1, 0;
  m.face_vertices = {0, 1, 2, 3};
  m.face_offsets = {0, 4};
  const TensionEvaluator ev(m);
  EXPECT_EQ(ev.degenerate_edge_count(), 1);
  MatrixX3fR p = m.positions;
  p(2, 1) = 0.5f;  // separate them
  const TensionResult r = ev.evaluate(p);
  for (Index v = 0; v < 4; ++v) EXPECT_TRUE(std::isfinite(r.tension[v])) << v;
  // Vertex 1 keeps only edge 0-1 (unchanged): t = 0. Vertex 2 keeps edge 2-3: |(1,.5)-(0,1)| / |(1,0)-(0,1)|.
  EXPECT_EQ(r.tension[1], 0.0);
  EXPECT_NEAR(r.tension[2], 1 - std::sqrt(1.25) / std::sqrt(2.0), 1e-6);
}

TEST(Tension, NonFiniteCoordinatesThrowNamingTheVertex) {
  const Mesh m = make_grid(3, 3, 1, 1);
  const TensionEvaluator ev(m);
  MatrixX3fR p = m.positions;
  p(5, 2) = std::numeric_limits<float>::quiet_NaN();
  try {
    ev.evaluate(p);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("vertex 5"), std::string::npos) << e.what();
  }
  p(5, 2) = std::numeric_limits<float>::infinity();
  EXPECT_THROW(ev.evaluate(p), InvalidInput);
  Mesh bad = m;
  bad.positions(0, 0) = std::nanf("");
  EXPECT_THROW(TensionEvaluator{bad}, InvalidInput);
}

TEST(Tension, PropagationIterationsAreBounded) {
  // Regression (bad-input corpus): --compress-iterations -2147483648 ran std::abs(INT_MIN) (undefined)
  // and two billion sweeps; now |iterations| <= kMaxPropagationIterations or InvalidInput.
  const Mesh m = make_grid(2, 2, 1, 1);
  for (const int it : {std::numeric_limits<int>::min(), -kMaxPropagationIterations - 1, kMaxPropagationIterations + 1}) {
    TensionOptions o;
    o.compress_iterations = it;
    try {
      TensionEvaluator{m, o};
      ADD_FAILURE() << it;
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find("compress iterations must be -1000 to 1000"), std::string::npos) << e.what();
    }
    o.compress_iterations = 0;
    o.stretch_iterations = it;
    EXPECT_THROW(TensionEvaluator(m, o), InvalidInput) << it;
  }
  TensionOptions o;
  o.stretch_iterations = -kMaxPropagationIterations;
  o.compress_iterations = kMaxPropagationIterations;
  EXPECT_NO_THROW(TensionEvaluator(m, o).evaluate(m.positions));
}

TEST(Tension, HugeButFiniteCoordinatesGiveFiniteTension) {
  // Lengths are computed in double: no finite float32 input can overflow them.
  const Mesh m = make_grid(2, 2, 1, 1);
  MatrixX3fR p = m.positions;
  p(4, 0) = 3e38f;
  p(3, 0) = -3e38f;
  const TensionResult r = TensionEvaluator(m).evaluate(p);
  EXPECT_TRUE(r.tension.allFinite());
  EXPECT_LT(r.tension[4], -1e30);
}

TEST(Tension, VertexCountAndMaskAreChecked) {
  const Mesh m = make_grid(2, 2, 1, 1);
  const TensionEvaluator ev(m);
  EXPECT_THROW(ev.evaluate(MatrixX3fR::Zero(4, 3)), InvalidInput);
  TensionOptions o;
  o.vertex_mask = {0, 9};
  try {
    TensionEvaluator bad(m, o);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("vertex mask entry 1 is vertex 9; the mesh has 9 vertices"), std::string::npos)
        << e.what();
  }
  o.vertex_mask = {};
  o.strength = std::nan("");
  EXPECT_THROW(TensionEvaluator(m, o), InvalidInput);
}

TEST(Tension, BiasFollowsThePapersSign) {
  const Mesh m = make_grid(3, 3, 1, 1);
  TensionOptions o;
  o.bias = 0.2;  // t' = s*t + b: unchanged vertices lean to compression
  const TensionResult r = TensionEvaluator(m, o).evaluate(m.positions);
  for (Index v = 0; v < m.vertex_count(); ++v) {
    EXPECT_FLOAT_EQ(r.w_compress[v], 0.2f);
    EXPECT_EQ(r.w_stretch[v], 0.0f);
  }
}

TEST(Tension, WeightsAreNeverBothNonZero) {
  const Mesh m = make_uv_sphere(40, 20);
  TensionOptions o;
  o.strength = 3;
  o.bias = -0.05;
  o.stretch_iterations = 2;
  o.compress_iterations = 1;
  const TensionResult r = TensionEvaluator(m, o).evaluate(radial_wave(m.positions, 0.2, 3, 0.4));
  for (Index v = 0; v < m.vertex_count(); ++v) {
    EXPECT_TRUE(r.w_stretch[v] == 0.0f || r.w_compress[v] == 0.0f) << v;
    EXPECT_GE(r.w_stretch[v], 0.0f);
    EXPECT_LE(r.w_stretch[v], 1.0f);
    EXPECT_GE(r.w_compress[v], 0.0f);
    EXPECT_LE(r.w_compress[v], 1.0f);
  }
}

TEST(Tension, WeightsFollowStrengthTimesTensionPlusBiasClamped) {
  // A sphere scaled by 0.9 (t = 0.1 everywhere) and by 1.2 (t = -0.2): w = clamp(s t + b) for a
  // grid of strengths and biases, compression and stretch.
  const Mesh m = make_uv_sphere(16, 8);
  for (double s : {0.0, 1.0, 4.0, 12.0, -3.0}) {
    for (double b : {0.0, 0.15, -0.3}) {
      TensionOptions o;
      o.strength = s;
      o.bias = b;
      const TensionEvaluator ev(m, o);
      for (const auto& [scale, t] : {std::pair{0.9f, 0.1}, std::pair{1.2f, -0.2}}) {
        const TensionResult r = ev.evaluate(m.positions * scale);
        const double x = s * t + b;
        for (Index v = 0; v < m.vertex_count(); ++v) {
          ASSERT_NEAR(r.w_compress[v], std::clamp(x, 0.0, 1.0), 1e-5) << "s " << s << " b " << b << " t " << t;
          ASSERT_NEAR(r.w_stretch[v], std::clamp(-x, 0.0, 1.0), 1e-5) << "s " << s << " b " << b << " t " << t;
        }
      }
    }
  }
}

TEST(TensionOverrides, ReplaceOnlyWhatIsSet) {
  TensionOptions base;
  base.strength = 9.5;
  base.bias = 0.1;
  base.compress_iterations = 2;
  base.vertex_mask = {1, 2, 3};
  TensionOverrides none;
  EXPECT_TRUE(none.empty());
  EXPECT_EQ(apply_overrides(base, none), base);
  TensionOverrides o;
  o.strength = 1.0;
  o.propagation = PropagationMode::morphology;
  o.vertex_mask = std::vector<Index>{};
  EXPECT_EQ(o.keys(), (std::vector<std::string>{"strength", "propagation", "vertex_mask"}));
  const TensionOptions t = apply_overrides(base, o);
  EXPECT_EQ(t.strength, 1.0);
  EXPECT_EQ(t.bias, 0.1);
  EXPECT_EQ(t.compress_iterations, 2);
  EXPECT_EQ(t.propagation, PropagationMode::morphology);
  EXPECT_TRUE(t.vertex_mask.empty()) << "an empty mask override means every vertex";
  EXPECT_NE(t, base);
}

TEST(TensionOverrides, PropagationNamesRoundTrip) {
  for (PropagationMode m : {PropagationMode::addon, PropagationMode::morphology})
    EXPECT_EQ(parse_propagation(propagation_name(m)), m);
  try {
    parse_propagation("dilate");
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("'dilate'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("morphology"), std::string::npos) << e.what();
  }
}

// --- propagation semantics on a cycle graph (one 12-gon: neighbours of i are i +- 1) ---

struct Cycle {
  Mesh mesh;
  EdgeTopology topo;
  FlagVector mask;
  explicit Cycle(Index n = 12) {
    mesh.positions.resize(n, 3);
    for (Index i = 0; i < n; ++i) {
      mesh.positions.row(i) << float(std::cos(2 * M_PI * i / n)), float(std::sin(2 * M_PI * i / n)), 0;
      mesh.face_vertices.push_back(i);
    }
    mesh.face_offsets = {0, n};
    topo = build_edge_topology(mesh);
    mask.setOnes(n);
  }
};

TEST(Propagation, ErosionLagsOneIteration) {
  Cycle c;
  VectorXd values = VectorXd::Zero(12);
  FlagVector present = FlagVector::Zero(12);
  for (Index i = 2; i <= 6; ++i) {
    values[i] = 0.5;
    present[i] = 1;
  }
  // Compression map, erosion = min.
  VectorXd v1 = values;
  FlagVector p1 = present;
  propagate_map(c.topo, c.mask, v1, p1, -1, true);
  for (Index i = 2; i <= 6; ++i) EXPECT_EQ(v1[i], 0.5) << "a uniform region survives n = -1";
  EXPECT_TRUE(p1[1]);  // inserted with 0: present, value 0 (not absent)
  EXPECT_TRUE(p1[7]);
  EXPECT_EQ(v1[1], 0.0);
  EXPECT_FALSE(p1[0]);
  EXPECT_FALSE(p1[8]);

  VectorXd v2 = values;
  FlagVector p2 = present;
  propagate_map(c.topo, c.mask, v2, p2, -2, true);
  EXPECT_EQ(v2[2], 0.0) << "zeros reach the region from iteration 2 on";
  EXPECT_EQ(v2[6], 0.0);
  EXPECT_EQ(v2[4], 0.5);
  EXPECT_TRUE(p2[0]);
  EXPECT_TRUE(p2[8]);
}

TEST(Propagation, DilationSpreadsIntoNeighboursWithTheirExtreme) {
  Cycle c;
  VectorXd values = VectorXd::Zero(12);
  FlagVector present = FlagVector::Zero(12);
  values[3] = -0.4;  // stretch map: dilation = min
  values[4] = -0.1;
  present[3] = present[4] = 1;
  propagate_map(c.topo, c.mask, values, present, 1, true);
  EXPECT_EQ(values[2], -0.4);
  EXPECT_EQ(values[4], -0.4);
  EXPECT_EQ(values[5], -0.1);
  EXPECT_TRUE(present[5]);
  EXPECT_FALSE(present[6]);
}

TEST(Propagation, NeverEntersVerticesOutsideTheMask) {
  Cycle c;
  c.mask[5] = 0;
  VectorXd values = VectorXd::Zero(12);
  FlagVector present = FlagVector::Zero(12);
  values[4] = 0.3;
  present[4] = 1;
  propagate_map(c.topo, c.mask, values, present, 3, false);
  EXPECT_FALSE(present[5]);
  EXPECT_FALSE(present[6]) << "propagation does not jump over a masked-out vertex";
  EXPECT_TRUE(present[3] && present[2] && present[1]);
  EXPECT_EQ(values[1], 0.3);
}

TEST(Propagation, MorphologyModeErodesAtOnce) {
  Cycle c;
  VectorXd values = VectorXd::Zero(12);
  FlagVector present = FlagVector::Zero(12);
  for (Index i = 2; i <= 6; ++i) {
    values[i] = 0.5;
    present[i] = 1;
  }
  propagate_map(c.topo, c.mask, values, present, -1, true, PropagationMode::morphology);
  EXPECT_EQ(values[2], 0.0);
  EXPECT_FALSE(present[2]);
  EXPECT_EQ(values[4], 0.5);
  EXPECT_FALSE(present[1]);
}

TEST(Tension, DilationOfStretchEntersCompressedVerticesAndMerges) {
  // On the add-on's rule, a stretched neighbour's dilation reaches a compressed vertex: both maps
  // hold it and the merged value is their sum.
  const Mesh m = make_grid(10, 1, 10.0f, 1.0f);
  MatrixX3fR p = m.positions;
  for (Index v = 0; v < m.vertex_count(); ++v) {
    const float x = m.positions(v, 0);
    p(v, 0) = x < 0 ? x * 0.8f : x * 1.4f;  // left compressed, right stretched
  }
  TensionOptions o;
  o.stretch_iterations = 1;
  const TensionResult r = TensionEvaluator(m, o).evaluate(p);
  bool found = false;
  for (Index v = 0; v < m.vertex_count(); ++v) {
    if (r.in_stretch[v] && r.in_compress[v]) {
      found = true;
      EXPECT_DOUBLE_EQ(r.merged[v], r.stretch[v] + r.compress[v]);
    }
  }
  EXPECT_TRUE(found);
}

TEST(Tension, MatchesTheAddonAlgorithmOnRandomCases) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> iters(-3, 3);
  std::uniform_real_distribution<double> u(0, 1);
  const Mesh sphere = make_uv_sphere(20, 10);
  Mesh strip = make_grid(12, 5, 3.0f, 1.0f);
  for (int trial = 0; trial < 40; ++trial) {
    const Mesh& m = trial % 2 ? sphere : strip;
    TensionOptions o;
    o.strength = 0.25 + 2 * u(rng);
    o.bias = 0.4 * (u(rng) - 0.5);
    o.stretch_iterations = iters(rng);
    o.compress_iterations = iters(rng);
    if (trial % 3 == 0) {
      for (Index v = 0; v < m.vertex_count(); ++v) {
        if (u(rng) < 0.6) o.vertex_mask.push_back(v);
      }
    }
    MatrixX3fR p = radial_wave(m.positions, 0.15 * u(rng), 1 + 4 * u(rng), 6 * u(rng));
    const TensionResult r = TensionEvaluator(m, o).evaluate(p);
    const Naive n = naive_tension(m, p, o);
    for (Index v = 0; v < m.vertex_count(); ++v) {
      ASSERT_NEAR(r.tension[v], n.t[v], 1e-12) << "trial " << trial << " vertex " << v;
      ASSERT_EQ(bool(r.in_stretch[v]), n.S.count(v) == 1) << "trial " << trial << " vertex " << v;
      ASSERT_EQ(bool(r.in_compress[v]), n.C.count(v) == 1) << "trial " << trial << " vertex " << v;
      ASSERT_NEAR(r.merged[v], n.merged[v], 1e-12) << "trial " << trial << " vertex " << v;
      ASSERT_NEAR(r.w_stretch[v], n.ws[v], 1e-6);
      ASSERT_NEAR(r.w_compress[v], n.wc[v], 1e-6);
    }
  }
}

TEST(Tension, ParallelPathMatchesTheOracle) {
  const Mesh m = make_uv_sphere(400, 251);  // 200,400 edges: above the parallel threshold
  TensionOptions o;
  o.stretch_iterations = 1;
  o.compress_iterations = -1;
  const TensionEvaluator ev(m, o);
  ASSERT_GT(ev.edge_count(), 131072);
  const MatrixX3fR p = radial_wave(m.positions, 0.1, 5, 0.3);
  const TensionResult r = ev.evaluate(p);
  const Naive n = naive_tension(m, p, o);
  for (Index v = 0; v < m.vertex_count(); ++v) {
    ASSERT_NEAR(r.tension[v], n.t[v], 1e-12) << v;
    ASSERT_NEAR(r.merged[v], n.merged[v], 1e-12) << v;
    ASSERT_EQ(bool(r.in_stretch[v]), n.S.count(v) == 1);
  }
}

TEST(Tension, BatchEqualsOneByOne) {
  const Mesh m = make_uv_sphere(32, 16);
  TensionOptions o;
  o.stretch_iterations = 2;
  o.compress_iterations = 2;
  const TensionEvaluator ev(m, o);
  std::vector<MatrixX3fR> frames;
  MatrixXfR stacked(6, 3 * m.vertex_count());
  for (int f = 0; f < 6; ++f) {
    frames.push_back(radial_wave(m.positions, 0.05 * (f + 1), 2 + f, 0.3 * f));
    stacked.row(f) = Eigen::Map<const Eigen::RowVectorXf>(frames.back().data(), 3 * m.vertex_count());
  }
  const auto batch = ev.evaluate_batch(frames);
  const auto batch2 = ev.evaluate_batch(stacked);
  ASSERT_EQ(batch.size(), 6u);
  ASSERT_EQ(batch2.size(), 6u);
  for (int f = 0; f < 6; ++f) {
    const TensionResult one = ev.evaluate(frames[f]);
    EXPECT_EQ(one.merged, batch[f].merged);
    EXPECT_EQ(one.w_compress, batch[f].w_compress);
    EXPECT_EQ(one.in_stretch, batch[f].in_stretch);
    EXPECT_EQ(one.merged, batch2[f].merged);
  }
  EXPECT_THROW(ev.evaluate_batch(MatrixXfR::Zero(2, 5)), InvalidInput);
  frames[3].resize(3, 3);
  EXPECT_THROW(ev.evaluate_batch(frames), InvalidInput);
}

TEST(Tension, ComputeTensionChecksTopology) {
  const Mesh a = make_grid(2, 2, 1, 1);
  Mesh b = a;
  std::swap(b.face_vertices[0], b.face_vertices[1]);
  EXPECT_THROW(compute_tension(a, b), InvalidInput);
  Mesh c = a;
  c.positions *= 2.0f;
  EXPECT_NEAR(compute_tension(a, c).tension[4], -1.0, 1e-6);
}

}  // namespace
}  // namespace furrow
