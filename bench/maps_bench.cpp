// Building one identity's wrinkle maps from 20 expression scans at 4K (WrinkleMapBuilder: tension per
// expression, baking, the online softmax over albedo and displacement), next to the time of reading
// and writing those maps in the same run: reading 20 expression textures (an 8-bit sRGB PNG albedo
// and a float EXR displacement each) and writing the four aggregated maps (two PNG albedos, two EXR
// displacements), the formats build-maps reads and writes.
//
// Meshes: ICT-FaceKit's neutral and its first 20 expression shapes that move skin (the face's UV
// tile, M_Face); without them the benchmark fails (bench_data.h). The textures are
// fixtures (make_fixture_expression); the arithmetic does not depend on their content. Four distinct
// texture pairs are cycled through the 20 expressions so that the benchmark fits in a few GB.
#include <furrow/core/atomic_file.h>
#include <furrow/io/image_io.h>
#include <furrow/io/obj.h>
#include <furrow/texture/fixtures.h>
#include <furrow/texture/furrows.h>
#include <furrow/texture/wrinkle_map_builder.h>

#include "bench_data.h"

#include <benchmark/benchmark.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace furrow;

namespace {

constexpr Index kSize = 4096;
constexpr int kExpressions = 20;
constexpr int kDistinctTextures = 4;

struct Scene {
  Mesh neutral;
  std::vector<std::string> names;
  std::vector<MatrixX3fR> expressions;
  std::vector<std::string> materials;
  std::string source;
  WrinkleMaps neutral_maps;
  std::vector<FixtureExpressionTextures> textures;
};

const Scene& scene() {
  static const Scene s = [] {
    Scene sc;
    const fs::path shared = furrow::bench::shared_dir();
    const fs::path ict = shared / "data/ict-facekit/FaceXModel";
    sc.neutral = read_obj(furrow::bench::require_path(ict / "generic_neutral_mesh.obj"));
    std::ifstream in(furrow::bench::require_path(ict / "vertex_indices.json"));
    const auto j = nlohmann::json::parse(in);
    for (const auto& e : j["expressions"]) {
      const std::string name = e.get<std::string>();
      if (name.rfind("eyeLook", 0) == 0) continue;  // gaze shapes move the eyeballs, not skin
      sc.names.push_back(name);
      sc.expressions.push_back(read_obj(ict / (name + ".obj")).positions);
      if (static_cast<int>(sc.names.size()) == kExpressions) break;
    }
    sc.materials = {"M_Face"};
    sc.source = "ICT-FaceKit, 20 expressions";
    sc.neutral_maps = make_fixture_maps(kSize, kSize, 1);
    for (int k = 0; k < kDistinctTextures; ++k) {
      sc.textures.push_back(make_fixture_expression(sc.neutral_maps.albedo_neutral, sc.neutral_maps.displacement_neutral,
                                                    k, sc.names[static_cast<std::size_t>(k)]));
    }
    return sc;
  }();
  return s;
}

void build_maps(benchmark::State& state) {
  const Scene& s = scene();
  WrinkleMapOptions o;
  o.texels.materials = s.materials;
  o.keep_weights = false;
  for (auto _ : state) {
    WrinkleMapBuilder b(s.neutral, s.neutral_maps.albedo_neutral, s.neutral_maps.displacement_neutral, o);
    for (int k = 0; k < kExpressions; ++k) {
      const auto& t = s.textures[static_cast<std::size_t>(k % kDistinctTextures)];
      b.add(s.names[static_cast<std::size_t>(k)], s.expressions[static_cast<std::size_t>(k)], t.albedo, t.displacement);
    }
    WrinkleMaps maps = b.finish();
    benchmark::DoNotOptimize(maps.albedo_compressed.pixels.data());
  }
  state.counters["s_per_expression"] =
      benchmark::Counter(kExpressions, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.SetLabel(s.source + ", " + std::to_string(kSize) + "^2");
}

// The files build-maps reads and writes, in a temporary folder.
struct Files {
  fs::path dir;
  std::vector<fs::path> albedo, displacement;
  Files() {
    dir = fs::temp_directory_path() / ("furrow-maps-bench-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const Scene& s = scene();
    for (int k = 0; k < kDistinctTextures; ++k) {
      const auto& t = s.textures[static_cast<std::size_t>(k)];
      albedo.push_back(dir / ("expr" + std::to_string(k) + ".albedo.png"));
      displacement.push_back(dir / ("expr" + std::to_string(k) + ".displacement.exr"));
      write_image(albedo.back(), t.albedo, PixelFormat::uint8, Overwrite::allow);
      write_image(displacement.back(), t.displacement, PixelFormat::float32, Overwrite::allow);
    }
  }
  ~Files() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

void read_and_write_maps(benchmark::State& state) {
  static const Files files;
  const Scene& s = scene();
  for (auto _ : state) {
    for (int k = 0; k < kExpressions; ++k) {
      const auto i = static_cast<std::size_t>(k % kDistinctTextures);
      ImageF a = read_image(files.albedo[i], ColorSpace::srgb);
      ImageF d = read_image(files.displacement[i], ColorSpace::data);
      benchmark::DoNotOptimize(a.pixels.data());
      benchmark::DoNotOptimize(d.pixels.data());
    }
    const WrinkleMaps& m = s.neutral_maps;
    write_image(files.dir / "albedo_compressed.png", m.albedo_compressed, PixelFormat::uint8, Overwrite::allow);
    write_image(files.dir / "albedo_expanded.png", m.albedo_expanded, PixelFormat::uint8, Overwrite::allow);
    write_image(files.dir / "displacement_compressed.exr", m.displacement_compressed, PixelFormat::float32,
                Overwrite::allow);
    write_image(files.dir / "displacement_expanded.exr", m.displacement_expanded, PixelFormat::float32,
                Overwrite::allow);
  }
  state.SetLabel("read 20 x (PNG albedo + EXR displacement), write 2 PNG + 2 EXR, " + std::to_string(kSize) + "^2");
}

// Issue 11's path for an identity without scans: procedural furrow textures for the 20 expressions
// (FurrowGenerator: strain, orientation, two Gabor layers, albedo darkening), each folded into the
// builder as it is made, then the aggregated maps.
void procedural_maps(benchmark::State& state) {
  const Scene& s = scene();
  FurrowOptions fo;
  fo.texels.materials = s.materials;
  WrinkleMapOptions o;
  o.texels.materials = s.materials;
  o.keep_weights = false;
  const FurrowGenerator g(s.neutral, s.neutral_maps.albedo_neutral, s.neutral_maps.displacement_neutral, fo);
  for (auto _ : state) {
    WrinkleMapBuilder b(s.neutral, s.neutral_maps.albedo_neutral, s.neutral_maps.displacement_neutral, o);
    for (int k = 0; k < kExpressions; ++k) {
      const FurrowMaps f = g.generate(s.expressions[static_cast<std::size_t>(k)], static_cast<std::uint64_t>(k));
      b.add(s.names[static_cast<std::size_t>(k)], s.expressions[static_cast<std::size_t>(k)], f.albedo, f.displacement);
    }
    WrinkleMaps maps = b.finish();
    benchmark::DoNotOptimize(maps.displacement_compressed.pixels.data());
  }
  state.counters["s_per_expression"] =
      benchmark::Counter(kExpressions, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.SetLabel(s.source + ", " + std::to_string(kSize) + "^2, generated + aggregated");
}

}  // namespace

// What durable writes cost a dataset sample: its eight files at a 256 px sample's sizes (colour PNG,
// segmentation PNG, landmarks, normals PNG and EXR, depth EXR, dense landmarks .npy, metadata),
// written with write_file_atomically (fsync of each file before its rename and of the folder after)
// against the same bytes written to a temporary file and renamed, without syncing (what furrow did
// before 2026-12-21). In a folder on the build's disk (not /tmp, which may be memory).
const std::vector<std::size_t> kSampleFileBytes = {120000, 5000, 1400, 60000, 520000, 150000, 320000, 10000};

fs::path sample_bench_dir() {
  fs::path d = fs::current_path() / ("bench-sample-writes-" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

void write_sample(benchmark::State& state) {
  const bool durable = state.range(0) != 0;
  const fs::path dir = sample_bench_dir();
  std::vector<std::string> payload;
  for (std::size_t k = 0; k < kSampleFileBytes.size(); ++k) payload.emplace_back(kSampleFileBytes[k], char('a' + k));
  for (auto _ : state) {
    for (std::size_t k = 0; k < payload.size(); ++k) {
      const fs::path path = dir / ("000042_" + std::to_string(k) + ".bin");
      if (durable) {
        furrow::write_file_atomically(path, furrow::Overwrite::allow, [&](std::ostream& o) { o << payload[k]; });
      } else {
        const fs::path tmp = furrow::temporary_sibling(path);
        {
          std::ofstream o(tmp, std::ios::binary);
          o << payload[k];
        }
        fs::rename(tmp, path);
      }
    }
  }
  fs::remove_all(dir);
  state.counters["files"] = static_cast<double>(payload.size());
}

BENCHMARK(write_sample)->Name("write_dataset_sample_files/rename_only")->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(write_sample)->Name("write_dataset_sample_files/durable")->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(read_and_write_maps)->Name("read_write_maps_20_expressions_4k")->Unit(benchmark::kSecond)->UseRealTime()->Iterations(2);
BENCHMARK(build_maps)->Name("build_maps_20_expressions_4k")->Unit(benchmark::kSecond)->UseRealTime()->Iterations(2);
BENCHMARK(procedural_maps)->Name("procedural_maps_20_expressions_4k")->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

BENCHMARK_MAIN();
