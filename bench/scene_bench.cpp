// Building what a frame renders from (docs/benchmarks.md#scene-construction): an Environment from
// Blender's CC0 `studio` HDR (its sampling tables), and a RenderScene of a 423k-quad mesh (the size of
// a level-2 ICT-FaceKit frame: validation, triangulation, Embree's BVH). The per-pixel and per-face
// checks these run build their error messages only on failure (core/error.h, require's lazy form).
//
//   build/bench/scene_bench
#include <furrow/geometry/primitives.h>
#include <furrow/io/image_io.h>
#include <furrow/render/environment.h>
#include <furrow/render/path_tracer.h>

#include "bench_data.h"

#include <benchmark/benchmark.h>

#include <filesystem>

namespace {

const std::filesystem::path kStudio = "/usr/share/blender/datafiles/studiolights/world/studio.exr";

void environment_build(benchmark::State& state) {
  if (!std::filesystem::exists(kStudio)) furrow::bench::missing_data(kStudio.string() + " (Debian's blender-data)");
  const furrow::ImageF map = furrow::read_image_float(kStudio).image;
  for (auto _ : state) {
    const furrow::Environment env(map);
    benchmark::DoNotOptimize(&env);
  }
  state.counters["pixels"] = static_cast<double>(map.width * map.height);
}

void render_scene_build(benchmark::State& state) {
  const furrow::Mesh mesh = furrow::make_uv_sphere(920, 460);
  furrow::SurfaceMaterial m;
  m.name = "skin";
  for (auto _ : state) {
    const furrow::RenderScene scene(mesh, {m});
    benchmark::DoNotOptimize(&scene);
  }
  state.counters["faces"] = static_cast<double>(mesh.face_count());
}

}  // namespace

BENCHMARK(environment_build)->Name("environment_build_studio")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(render_scene_build)->Name("render_scene_build_423k_quads")->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
