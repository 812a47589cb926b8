// Tension benchmarks next to their baseline: the published Blender add-on's time for the same mesh
// and parameters (../shared/reference/mesh-tension/timings.json for the spheres; the ICT-FaceKit
// figures are from issue #2, measured the same way on the same 2-vCPU machine type).
//
// Each benchmark reports ns per edge, the add-on's time and the speed-up (add-on time / furrow time).
// Single-threaded runs limit TBB to one thread; batch runs use every core.
#include <furrow/geometry/tension.h>
#include <furrow/io/obj.h>

#include "bench_data.h"

#include <benchmark/benchmark.h>
#include <nlohmann/json.hpp>
#include <tbb/global_control.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>

namespace fs = std::filesystem;
using namespace furrow;

namespace {

using furrow::bench::shared_dir;

struct Pair {
  Mesh rest;
  std::vector<MatrixX3fR> frames;  // frames[0] is the benchmarked one
  std::string error;
};

const Pair& load(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Pair>> cache;
  auto& slot = cache[name];
  if (slot) return *slot;
  slot = std::make_unique<Pair>();
  try {
    if (name == "ict") {
      const fs::path dir = shared_dir() / "data/ict-facekit/FaceXModel";
      slot->rest = read_obj(dir / "generic_neutral_mesh.obj");
      slot->frames.push_back(read_obj(dir / "jawOpen.obj").positions);
      std::ifstream in(dir / "vertex_indices.json");
      const auto j = nlohmann::json::parse(in);
      for (const auto& e : j.at("expressions")) {
        if (e.get<std::string>() == "jawOpen") continue;
        slot->frames.push_back(read_obj(dir / (e.get<std::string>() + ".obj")).positions);
      }
    } else {
      const fs::path dir = shared_dir() / "reference/mesh-tension/meshes";
      slot->rest = read_obj(dir / (name + "_rest.obj"));
      slot->frames.push_back(read_obj(dir / (name + "_deformed.obj")).positions);
    }
  } catch (const std::exception& e) {
    slot->error = std::string("missing shared data (set FURROW_SHARED): ") + e.what();
  }
  return *slot;
}

// The add-on's perform_tension_operations median, in seconds.
double addon_seconds(const std::string& mesh, int iterations) {
  if (mesh == "ict") return iterations == 0 ? 0.30 : (iterations == 1 ? 11.3 : 0.0);  // issue #2
  try {
    std::ifstream in(shared_dir() / "reference/mesh-tension/timings.json");
    const auto j = nlohmann::json::parse(in);
    for (const auto& run : j.at("runs")) {
      if (run.at("mesh") == mesh && run.at("stretch_iterations") == iterations &&
          run.at("compress_iterations") == iterations) {
        return run.at("perform_tension_operations_s").at(0).get<double>();
      }
    }
  } catch (...) {
  }
  return 0.0;
}

void report(benchmark::State& state, double seconds_per_eval, Index edges, double addon) {
  state.counters["ns_per_edge"] = seconds_per_eval * 1e9 / edges;
  state.counters["edges"] = edges;
  if (addon > 0) {
    state.counters["addon_ms"] = addon * 1e3;
    state.counters["speedup_vs_addon"] = addon / seconds_per_eval;
  }
}

// One frame, evaluator built once (the add-on re-reads rest lengths every frame; furrow keeps them).
void tension_single(benchmark::State& state, const std::string& mesh, int iterations) {
  const Pair& p = load(mesh);
  if (!p.error.empty()) {
    state.SkipWithError(p.error.c_str());
    return;
  }
  tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
  TensionOptions o;
  o.stretch_iterations = o.compress_iterations = iterations;
  const TensionEvaluator ev(p.rest, o);
  TensionResult r;
  ev.evaluate(p.frames[0], r);
  const auto start = std::chrono::steady_clock::now();
  for (auto _ : state) {
    ev.evaluate(p.frames[0], r);
    benchmark::DoNotOptimize(r.w_compress.data());
    benchmark::ClobberMemory();
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  report(state, s / state.iterations(), ev.edge_count(), addon_seconds(mesh, iterations));
}

// Cold: building the evaluator (edges, CSR, rest lengths) plus one evaluation, as a one-shot call.
void tension_cold(benchmark::State& state, const std::string& mesh, int iterations) {
  const Pair& p = load(mesh);
  if (!p.error.empty()) {
    state.SkipWithError(p.error.c_str());
    return;
  }
  tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
  TensionOptions o;
  o.stretch_iterations = o.compress_iterations = iterations;
  Index edges = 0;
  const auto start = std::chrono::steady_clock::now();
  for (auto _ : state) {
    const TensionEvaluator ev(p.rest, o);
    TensionResult r = ev.evaluate(p.frames[0]);
    edges = ev.edge_count();
    benchmark::DoNotOptimize(r.w_compress.data());
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  report(state, s / state.iterations(), edges, addon_seconds(mesh, iterations));
}

// Many frames at once: every ICT expression (53) or copies of the sphere frame, all cores.
void tension_batch(benchmark::State& state, const std::string& mesh, int iterations, int threads) {
  const Pair& p = load(mesh);
  if (!p.error.empty()) {
    state.SkipWithError(p.error.c_str());
    return;
  }
  std::unique_ptr<tbb::global_control> limit;
  if (threads > 0) limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
  TensionOptions o;
  o.stretch_iterations = o.compress_iterations = iterations;
  const TensionEvaluator ev(p.rest, o);
  std::vector<MatrixX3fR> frames = p.frames;
  while (frames.size() < 53) frames.push_back(p.frames[0]);
  std::vector<TensionResult> results;
  ev.evaluate_batch(frames, results);  // warm: a pipeline reuses its result buffers
  const auto start = std::chrono::steady_clock::now();
  for (auto _ : state) {
    ev.evaluate_batch(frames, results);
    benchmark::DoNotOptimize(results.data());
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double per_frame = s / state.iterations() / frames.size();
  state.counters["frames"] = static_cast<double>(frames.size());
  state.counters["frames_per_s"] = 1.0 / per_frame;
  report(state, per_frame, ev.edge_count(), addon_seconds(mesh, iterations));
}

void register_all() {
  struct Case {
    const char* mesh;
    int iterations;
  };
  for (const Case c : {Case{"sphere7k_wave", 0}, Case{"sphere7k_wave", 2}, Case{"sphere7k_wave", 1},
                       Case{"sphere100k_wave", 0}, Case{"sphere100k_wave", 1}, Case{"sphere100k_wave", 2},
                       Case{"ict", 0}, Case{"ict", 1}, Case{"ict", 2}}) {
    const std::string tag = std::string(c.mesh) + "/iters_" + std::to_string(c.iterations) + "+" +
                            std::to_string(c.iterations);
    benchmark::RegisterBenchmark(("tension/single_thread/" + tag).c_str(),
                                 [c](benchmark::State& s) { tension_single(s, c.mesh, c.iterations); })
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("tension/cold_single_thread/" + tag).c_str(),
                                 [c](benchmark::State& s) { tension_cold(s, c.mesh, c.iterations); })
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("tension/batch53_one_thread/" + tag).c_str(),
                                 [c](benchmark::State& s) { tension_batch(s, c.mesh, c.iterations, 1); })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark(("tension/batch53_all_threads/" + tag).c_str(),
                                 [c](benchmark::State& s) { tension_batch(s, c.mesh, c.iterations, 0); })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
}

}  // namespace

int main(int argc, char** argv) {
  register_all();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
