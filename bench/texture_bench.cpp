// Per-frame wrinkle synthesis (tension, per-texel weights, albedo and displacement blend) on
// generated 2K, 4K and 8K maps, next to a memcpy of the same number of bytes in the same run.
//
// "The same number of bytes" = what a frame writes: linear RGB albedo (12 B/texel), displacement
// (4 B), w_compress and w_expand (8 B) = 24 B per texel. The memcpy copies that many bytes from one
// buffer to another (so it reads and writes them once, like the synthesis writes its outputs).
// Mesh: ICT-FaceKit's neutral with jawOpen (the face's UV tile, M_Face); without them the benchmark
// fails (bench_data.h).
#include <furrow/io/obj.h>
#include <furrow/texture/fixtures.h>
#include <furrow/texture/wrinkle_synthesis.h>

#include "bench_data.h"

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <cstring>
#include <filesystem>
#include <map>
#include <memory>

namespace fs = std::filesystem;
using namespace furrow;

namespace {

constexpr std::size_t kBytesPerTexel = 24;

struct Scene {
  Mesh neutral;
  MatrixX3fR expression;
  std::vector<std::string> materials;
  std::string source;
};

const Scene& scene() {
  static const Scene s = [] {
    Scene sc;
    const fs::path shared = furrow::bench::shared_dir();
    const fs::path ict = shared / "data/ict-facekit/FaceXModel";
    sc.neutral = read_obj(furrow::bench::require_path(ict / "generic_neutral_mesh.obj"));
    sc.expression = read_obj(furrow::bench::require_path(ict / "jawOpen.obj")).positions;
    sc.materials = {"M_Face"};
    sc.source = "ICT-FaceKit jawOpen";
    return sc;
  }();
  return s;
}

const WrinkleSynthesizer& synthesizer(Index size) {
  static std::map<Index, std::unique_ptr<WrinkleSynthesizer>> cache;
  auto& slot = cache[size];
  if (!slot) {
    cache.clear();  // one size at a time: an 8K synthesizer holds several GB
    SynthesisOptions o;
    o.texels.materials = scene().materials;
    auto s = std::make_unique<WrinkleSynthesizer>(scene().neutral, make_fixture_maps(size, size, 1), o);
    return *(cache[size] = std::move(s));
  }
  return *slot;
}

void synth(benchmark::State& state) {
  const Index size = static_cast<Index>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  std::unique_ptr<tbb::global_control> limit;
  if (threads > 0) limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
  const WrinkleSynthesizer& s = synthesizer(size);
  WrinkleFrame frame;
  s.synthesize(scene().expression, Ablation::full, frame);  // warm: buffers allocated once per pipeline
  for (auto _ : state) {
    s.synthesize(scene().expression, Ablation::full, frame);
    benchmark::DoNotOptimize(frame.albedo.pixels.data());
    benchmark::ClobberMemory();
  }
  const double texels = double(size) * size;
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * texels * kBytesPerTexel));
  state.counters["ns_per_texel"] =
      benchmark::Counter(texels, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.SetLabel(scene().source);
}

void copy(benchmark::State& state) {
  const Index size = static_cast<Index>(state.range(0));
  const std::size_t bytes = static_cast<std::size_t>(size) * size * kBytesPerTexel;
  std::vector<char> a(bytes, 1), b(bytes, 0);
  for (auto _ : state) {
    std::memcpy(b.data(), a.data(), bytes);
    benchmark::DoNotOptimize(b.data());
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * bytes));
}

}  // namespace

// Baseline and synthesis side by side for each size; threads 1 = one core, 0 = every core.
BENCHMARK(copy)->Name("memcpy_frame_bytes")->Arg(2048)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(synth)->Name("synthesize_frame")->Args({2048, 1})->Args({2048, 0})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(copy)->Name("memcpy_frame_bytes")->Arg(4096)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(synth)->Name("synthesize_frame")->Args({4096, 1})->Args({4096, 0})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(copy)->Name("memcpy_frame_bytes")->Arg(8192)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(5);
BENCHMARK(synth)->Name("synthesize_frame")->Args({8192, 1})->Args({8192, 0})->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

BENCHMARK_MAIN();
