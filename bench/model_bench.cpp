// FaceModel::evaluate on ICT-FaceKit (26,719 vertices), next to a memcpy of the output bytes
// (26,719 x 3 float32 = 320 KB) in the same run.
//
// Models: ICT-FaceKit as shipped in ../shared (6 identity modes + 53 expressions), and the same
// mean and expressions with 20 identity modes (the 6 real ones and 14 synthetic dense modes made from
// them, since only identity000-005 are in ../shared: the cost depends only on the sizes). Coefficient
// sets: every coefficient non-zero (the dense worst case), and a sampled face (the default prior:
// every identity coefficient plus ~7 active expressions). Without the data the benchmark fails
// (bench_data.h).
#include <furrow/io/face_model_io.h>
#include <furrow/model/face_model.h>
#include <furrow/model/sampling.h>

#include "bench_data.h"

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <cstring>
#include <filesystem>
#include <memory>

namespace fs = std::filesystem;
using namespace furrow;

namespace {

struct Models {
  FaceModel ict;     // as shipped: 6 identity modes
  FaceModel ict20;   // 20 identity modes
  std::string source;
};

std::vector<MatrixX3fR> columns(const ShapeDeltas& d) {
  std::vector<MatrixX3fR> out;
  for (Eigen::Index k = 0; k < d.cols(); ++k) {
    MatrixX3fR m(d.rows() / 3, 3);
    std::memcpy(m.data(), d.col(k).data(), sizeof(float) * static_cast<std::size_t>(d.rows()));
    out.push_back(std::move(m));
  }
  return out;
}

const Models& models() {
  static const Models m = [] {
    Models r;
    const fs::path shared = furrow::bench::shared_dir();
    const fs::path ict = shared / "data/ict-facekit/FaceXModel";
    furrow::bench::require_path(ict / "generic_neutral_mesh.obj");
    r.ict = read_ict_face_model(ict);
    r.source = "ICT-FaceKit";
    std::vector<MatrixX3fR> ids = columns(r.ict.identity_deltas());
    std::vector<std::string> names = r.ict.identity_names();
    for (int k = static_cast<int>(ids.size()); k < 20; ++k) {  // dense synthetic modes: mixes of the real ones
      MatrixX3fR d = 0.5f * ids[k % 6] + 0.3f * ids[(k + 1) % 6] - 0.2f * ids[(k + 3) % 6];
      ids.push_back(std::move(d));
      names.push_back("synthetic" + std::to_string(k));
    }
    r.ict20 = FaceModel::from_deltas(r.ict.mean(), names, ids, r.ict.expression_names(), columns(r.ict.expression_deltas()));
    return r;
  }();
  return m;
}

void evaluate(benchmark::State& state, const FaceModel& model, bool dense) {
  const int threads = static_cast<int>(state.range(0));
  std::unique_ptr<tbb::global_control> limit;
  if (threads > 0) limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
  VectorXf id, ex;
  if (dense) {
    id = VectorXf::Constant(model.identity_count(), 0.7f);
    ex = VectorXf::Constant(model.expression_count(), 0.3f);
  } else {
    const FaceSample s = FaceSampler(model).sample(1, 0);
    id = s.identity;
    ex = s.expression;
  }
  MatrixX3fR out;
  model.evaluate(id, ex, out);
  for (auto _ : state) {
    model.evaluate(id, ex, out);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  const double active = static_cast<double>((id.array() != 0).count() + (ex.array() != 0).count());
  state.counters["coefficients"] = active;
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * 4.0 * 3 * model.vertex_count() * (active + 2)));
  state.SetLabel(models().source);
}

void copy(benchmark::State& state) {
  const std::size_t bytes = sizeof(float) * 3 * static_cast<std::size_t>(models().ict.vertex_count());
  std::vector<char> a(bytes, 1), b(bytes, 0);
  for (auto _ : state) {
    std::memcpy(b.data(), a.data(), bytes);
    benchmark::DoNotOptimize(b.data());
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * bytes));
}

void ict6_dense(benchmark::State& s) { evaluate(s, models().ict, true); }
void ict20_dense(benchmark::State& s) { evaluate(s, models().ict20, true); }
void ict20_sampled(benchmark::State& s) { evaluate(s, models().ict20, false); }

}  // namespace

// threads 1 = one core, 0 = every core.
BENCHMARK(copy)->Name("memcpy_output_bytes")->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(ict6_dense)->Name("evaluate/ict_6id_53ex_all_nonzero")->Arg(1)->Arg(0)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(ict20_dense)->Name("evaluate/ict_20id_53ex_all_nonzero")->Arg(1)->Arg(0)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(ict20_sampled)->Name("evaluate/ict_20id_sampled_face")->Arg(1)->Arg(0)->Unit(benchmark::kMicrosecond)->UseRealTime();

BENCHMARK_MAIN();
