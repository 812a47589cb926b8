// Rendering against its baseline, Blender Cycles, on the same scene in the same run (docs/benchmarks.md):
// an ICT-FaceKit frame with a fixture identity, subdivided and displaced, exported with
// `furrow export-blender --baked` so both renderers see the same triangles, normals, albedo, camera,
// environment, box filter and bounce limit. Each run reports the renderer's own render time as the
// manual time, and the PSNR against a high-sample Cycles reference. The times cover the same work:
// Cycles' render call (reading the environment, sync, BVH build, render, writing the EXR) and furrow's
// environment (reading it, its sampling tables), render scene (Embree device and BVH) and tracing.
//
// Then the time to equal quality: furrow's samples interpolated to each Cycles run's PSNR, and the
// ratio of the two renderers' times (`speedup`).
//
// Also the throughput of `furrow render` end to end (load, wrinkles, subdivision, render, all ground
// truth written) at 256 x 256 and 512 x 512.
//
//   build/bench/render_bench                              (needs Debian's blender; about 3 minutes)
//   FURROW_BENCH_RENDER_SIZE=256 build/bench/render_bench (comparison image size; default 128)
#include "bench_data.h"

#include <furrow/core/color.h>
#include <furrow/io/image_io.h>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <regex>
#include <sstream>
#include <string>

namespace fs = std::filesystem;
using namespace furrow;

namespace {

struct Output {
  int status = 0;
  std::string text;
  double wall = 0;
};

Output run(const std::string& command) {
  Output o;
  const auto start = std::chrono::steady_clock::now();
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (!p) throw std::runtime_error("cannot run " + command);
  std::array<char, 4096> buf{};
  while (fgets(buf.data(), buf.size(), p)) o.text += buf.data();
  o.status = pclose(p);
  o.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (o.status != 0) throw std::runtime_error("failed (" + std::to_string(o.status) + "): " + command + "\n" + o.text);
  return o;
}

double parse_seconds(const std::string& text, const std::string& pattern) {
  std::smatch m;
  if (!std::regex_search(text, m, std::regex(pattern))) throw std::runtime_error("no timing in output:\n" + text);
  return std::stod(m[1]);
}

std::string quote(const fs::path& p) { return "'" + p.string() + "'"; }

// PSNR of the sRGB-encoded RGB values (what image.png shows), against `ref`.
double psnr(const fs::path& a, const fs::path& ref) {
  const ImageF x = read_image(a, ColorSpace::linear), y = read_image(ref, ColorSpace::linear);
  if (x.width != y.width || x.height != y.height) throw std::runtime_error("image sizes differ");
  double se = 0;
  std::size_t n = 0;
  for (Index r = 0; r < x.height; ++r)
    for (Index c = 0; c < x.width; ++c)
      for (Index k = 0; k < 3; ++k) {
        const double d = linear_to_srgb(x.at(r, c, k)) - linear_to_srgb(y.at(r, c, k));
        se += d * d;
        ++n;
      }
  return 10 * std::log10(1.0 / (se / n));
}

struct Fixture {
  fs::path dir, scene, reference;
  std::string render_args;
  int size = 128;
  struct Measured {
    double seconds = 0, psnr = 0;
  };
  std::map<int, Measured> furrow_runs, cycles_runs;  // by samples per pixel, as measured in this run

  Fixture() {
    if (const char* s = std::getenv("FURROW_BENCH_RENDER_SIZE")) size = std::atoi(s);
    const fs::path ict = bench::shared_dir() / "data/ict-facekit/FaceXModel";
    bench::require_path(ict);
    if (std::system("blender --version > /dev/null 2>&1") != 0) {
      std::cerr << "error: render_bench's baseline is Cycles: blender is not installed (scripts/setup.sh installs it)\n";
      std::exit(2);
    }
    dir = fs::temp_directory_path() / ("furrow-render-bench-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    const std::string f = quote(FURROW_CLI);
    run(f + " make-fixture-identity --mesh " + quote(ict / "generic_neutral_mesh.obj") +
        " --materials M_Face --size 1024 --seed 5 -o " + quote(dir / "id"));
    render_args = " --identity " + quote(dir / "id") + " --expression " + quote(ict / "browInnerUp_L.obj") +
                  " --landmarks " + quote(ict / "vertex_indices.json") + " --size " + std::to_string(size) +
                  " --subdivision 1 --env studio --bounces 4";
    run(f + " export-blender --baked" + render_args + " -o " + quote(dir / "scene"));
    scene = dir / "scene" / "scene.py";
    reference = dir / "cycles_reference.exr";
    // the reference's own seed: a reference sharing the measured runs' first samples would flatter them
    std::cerr << "render_bench: Cycles reference at 2048 samples per pixel...\n";
    run("blender -b --factory-startup -P " + quote(scene) + " -- --samples 2048 --seed 987654 --output " + quote(reference));
  }
  ~Fixture() {
    if (!dir.empty()) fs::remove_all(dir);
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

Fixture::Measured render_furrow(Fixture& fx, int spp) {
  const fs::path out = fx.dir / ("furrow_" + std::to_string(spp));
  const Output o = run(quote(FURROW_CLI) + " render" + fx.render_args + " --spp " + std::to_string(spp) +
                       " --min-spp " + std::to_string(spp) + " --noise 0 --exr --force -o " + quote(out));
  // the environment's reading and tables, the scene's BVH and the tracing: what Cycles' render call does
  Fixture::Measured m{parse_seconds(o.text, "render: ([0-9.]+) s \\(environment"), psnr(out / "image.exr", fx.reference)};
  fx.furrow_runs[spp] = m;
  return m;
}

Fixture::Measured render_cycles(Fixture& fx, int spp) {
  const fs::path out = fx.dir / ("cycles_" + std::to_string(spp) + ".exr");
  const Output o = run("blender -b --factory-startup -P " + quote(fx.scene) + " -- --samples " +
                       std::to_string(spp) + " --output " + quote(out));
  Fixture::Measured m{parse_seconds(o.text, "furrow-export: cycles ([0-9.]+) s"), psnr(out, fx.reference)};
  fx.cycles_runs[spp] = m;
  return m;
}

// One renderer at state.range(0) samples per pixel: its own render time as the manual time, and PSNR.
void measure(benchmark::State& state, Fixture::Measured (*render)(Fixture&, int)) {
  Fixture& fx = fixture();
  Fixture::Measured m;
  for (auto _ : state) {
    m = render(fx, static_cast<int>(state.range(0)));
    state.SetIterationTime(m.seconds);
  }
  state.counters["psnr_db"] = m.psnr;
  state.counters["render_s"] = m.seconds;
}

void BM_FurrowRender(benchmark::State& state) { measure(state, render_furrow); }
void BM_CyclesRender(benchmark::State& state) { measure(state, render_cycles); }

// Time to equal quality: Cycles at N samples (this run's measurement, or rendered now), and furrow at
// the sample count that reaches the same PSNR. Noise variance goes as 1/samples, so a PSNR gap of d dB
// is closed by 10^(d/10) times the samples: furrow renders at N, then at that estimate; the samples
// are interpolated between the two renders (PSNR linear in log samples), and the time is that of the
// nearer render scaled to them. The manual time is furrow's; `speedup` is Cycles' time over it.
void BM_EqualQuality(benchmark::State& state) {
  Fixture& fx = fixture();
  const int n = static_cast<int>(state.range(0));
  double spp = 0, seconds = 0, target = 0, cycles_s = 0;
  for (auto _ : state) {
    const auto c = fx.cycles_runs.count(n) ? fx.cycles_runs[n] : render_cycles(fx, n);
    target = c.psnr;
    cycles_s = c.seconds;
    const auto a = fx.furrow_runs.count(n) ? fx.furrow_runs[n] : render_furrow(fx, n);
    const int k = std::clamp(static_cast<int>(std::lround(n * std::pow(10.0, (target - a.psnr) / 10))), 1, 1 << 16);
    if (k == n) {
      spp = n;
      seconds = a.seconds;
    } else {
      const auto b = fx.furrow_runs.count(k) ? fx.furrow_runs[k] : render_furrow(fx, k);
      const double la = std::log10(double(n)), lb = std::log10(double(k));
      const double t = b.psnr != a.psnr ? (target - a.psnr) / (b.psnr - a.psnr) : 0.0;
      spp = std::pow(10.0, la + t * (lb - la));
      // the time of the render nearer in samples, scaled to them (two renders' times differ by more
      // than their few samples' worth on this shared machine, so a line through them is noise)
      const auto& closer = std::abs(spp - k) < std::abs(spp - n) ? b : a;
      seconds = closer.seconds * spp / (&closer == &b ? k : n);
    }
    state.SetIterationTime(std::max(seconds, 1e-6));
  }
  state.counters["psnr_db"] = target;
  state.counters["furrow_spp"] = spp;
  state.counters["cycles_s"] = cycles_s;
  state.counters["speedup"] = cycles_s / seconds;
}

// The furrow CLI end to end per image, with every ground-truth file: the pipeline's real cost.
void BM_FurrowImageThroughput(benchmark::State& state) {
  Fixture& fx = fixture();
  const std::string size = std::to_string(state.range(0));
  const fs::path out = fx.dir / ("throughput_" + size);
  std::string args = fx.render_args;
  args.replace(args.find(" --size "), 8 + std::to_string(fx.size).size(), " --size " + size);
  for (auto _ : state) {
    const Output o = run(quote(FURROW_CLI) + " render" + args + " --spp 64 --noise 0.02 --quiet --force -o " + quote(out));
    state.SetIterationTime(o.wall);
  }
  state.counters["images_per_s"] = benchmark::Counter(1, benchmark::Counter::kIsIterationInvariantRate);
}

}  // namespace

BENCHMARK(BM_FurrowRender)->Arg(16)->Arg(64)->Arg(256)->UseManualTime()->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_CyclesRender)->Arg(16)->Arg(64)->Arg(256)->UseManualTime()->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_EqualQuality)->Arg(16)->Arg(64)->Arg(256)->UseManualTime()->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_FurrowImageThroughput)->Arg(256)->Arg(512)->UseManualTime()->Iterations(3)->Unit(benchmark::kSecond);

BENCHMARK_MAIN();
