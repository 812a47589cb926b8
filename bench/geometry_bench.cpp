// Tension benchmarks next to their baseline: the published Blender add-on's time for the same mesh
// and parameters (../shared/reference/mesh-tension/timings.json for the spheres; the ICT-FaceKit
// figures from blender/bench/published_addon_timing.py, measured the same way on the same 2-vCPU
// machine type).
//
// Each benchmark reports ns per edge, the add-on's time and the speed-up (add-on time / furrow time):
// against the add-on's whole evaluation (speedup_vs_addon) and against its computation alone, without
// the writing of its results through Blender (speedup_vs_addon_compute). Missing data fails the run.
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
    furrow::bench::missing_data(e.what());
  }
  return *slot;
}

// The add-on's time for a mesh and iteration count, in seconds: its whole per-object evaluation
// (perform_tension_operations: compute, propagate, write both vertex groups and the corner colours
// through Blender's API) and its computation alone (that less set_tension_groups_and_map, the
// writing: difference of the two medians). 0 where the reference did not measure it. The ICT-FaceKit
// figures are not in the reference: blender/bench/published_addon_timing.py measured them the same way
// (medians of 3, Blender 3.4.1, 2026-12-21, the 2-vCPU AMD EPYC VM).
struct AddonTime {
  double whole = 0, compute = 0;
};

AddonTime addon_seconds(const std::string& mesh, int iterations) {
  if (mesh == "ict") {
    if (iterations == 0) return {0.330, 0.330 - 0.190};
    if (iterations == 1) return {11.49, 11.49 - 0.183};
    return {};
  }
  const fs::path path = furrow::bench::require_path(shared_dir() / "reference/mesh-tension/timings.json");
  std::ifstream in(path);
  const auto j = nlohmann::json::parse(in);
  for (const auto& run : j.at("runs")) {
    if (run.at("mesh") == mesh && run.at("stretch_iterations") == iterations &&
        run.at("compress_iterations") == iterations) {
      const double whole = run.at("perform_tension_operations_s").at(0).get<double>();
      const double writing = run.at("set_tension_groups_and_map_s").at(0).get<double>();
      return {whole, whole - writing};
    }
  }
  return {};
}

void report(benchmark::State& state, double seconds_per_eval, Index edges, const AddonTime& addon) {
  state.counters["ns_per_edge"] = seconds_per_eval * 1e9 / edges;
  state.counters["edges"] = edges;
  if (addon.whole > 0) {
    state.counters["addon_ms"] = addon.whole * 1e3;
    state.counters["speedup_vs_addon"] = addon.whole / seconds_per_eval;
  }
  if (addon.compute > 0) {
    state.counters["addon_compute_ms"] = addon.compute * 1e3;
    state.counters["speedup_vs_addon_compute"] = addon.compute / seconds_per_eval;
  }
}

// One frame, evaluator built once (the add-on re-reads rest lengths every frame; furrow keeps them).
void tension_single(benchmark::State& state, const std::string& mesh, int iterations) {
  const Pair& p = load(mesh);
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
