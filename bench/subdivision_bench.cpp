// Subdivision and displacement of ICT-FaceKit's neutral (26,719 vertices, 26,384 quads and
// triangles) at level 2 (422,121 vertices, 419,952 quads), next to a memcpy of the same output bytes
// in the same run.
//
// "The same output bytes" = what one evaluated frame holds: positions and normals (24 B per
// vertex), the faces (offsets, corner vertices, corner UV indices), the UVs, the materials and
// parents per face. The memcpy copies that many bytes from one buffer to another.
//
// - subdivide_topology: Subdivider construction (OpenSubdiv topology refiner, refinement, faces,
//   face-varying UVs): once per topology.
// - subdivide_frame: Subdivider::evaluate, the per-frame path (positions, limit positions and normals).
// - displace_frame: displace() of the level-2 mesh by a 4096^2 height map (sampling, moving, normals).
#include <furrow/geometry/displacement.h>
#include <furrow/geometry/subdivision.h>
#include <furrow/io/obj.h>

#include "bench_data.h"

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <string>

using namespace furrow;

namespace {

struct Data {
  Mesh base;
  std::unique_ptr<Subdivider> subdivider;
  SubdividedMesh frame;
  ImageF map;
  std::size_t frame_bytes = 0;
};

std::size_t bytes_of(const SubdividedMesh& s) {
  const Mesh& m = s.mesh;
  return sizeof(float) * (m.positions.size() + s.normals.size() + m.uvs.size()) +
         sizeof(Index) * (m.face_offsets.size() + m.face_vertices.size() + m.face_uvs.size() + m.face_materials.size() +
                          s.face_parent.size());
}

const Data& data() {
  static Data d = [] {
    Data r;
    try {
      r.base = read_obj(bench::shared_dir() / "data/ict-facekit/FaceXModel/generic_neutral_mesh.obj");
      SubdivisionOptions o;
      o.level = 2;
      r.subdivider = std::make_unique<Subdivider>(r.base, o);
      r.frame = r.subdivider->evaluate(r.base.positions);
      r.frame_bytes = bytes_of(r.frame);
      r.map = ImageF(4096, 4096, 1, ColorSpace::data, 0.0f);
      for (Index y = 0; y < 4096; ++y) {
        for (Index x = 0; x < 4096; ++x) r.map.at(y, x, 0) = 0.01f * std::sin(0.05f * x) * std::cos(0.07f * y);
      }
    } catch (const std::exception& e) {
      bench::missing_data(e.what());
    }
    return r;
  }();
  return d;
}

void memcpy_frame_bytes(benchmark::State& state) {
  const Data& d = data();
  std::vector<char> a(d.frame_bytes, 1), b(d.frame_bytes, 0);
  for (auto _ : state) {
    std::memcpy(b.data(), a.data(), d.frame_bytes);
    benchmark::DoNotOptimize(b.data());
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * d.frame_bytes));
  state.counters["MB"] = d.frame_bytes / 1e6;
}

void subdivide_topology(benchmark::State& state) {
  const Data& d = data();
  SubdivisionOptions o;
  o.level = 2;
  for (auto _ : state) {
    Subdivider s(d.base, o);
    benchmark::DoNotOptimize(s.refined().face_vertices.data());
  }
}

void subdivide_frame(benchmark::State& state) {
  const Data& d = data();
  SubdividedMesh out;
  for (auto _ : state) {
    d.subdivider->evaluate(d.base.positions, out);
    benchmark::DoNotOptimize(out.mesh.positions.data());
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * d.frame_bytes));
  state.counters["vertices"] = out.mesh.vertex_count();
}

void displace_frame(benchmark::State& state) {
  const Data& d = data();
  DisplacementOptions o;
  o.materials = {"M_Face"};
  for (auto _ : state) {
    DisplacedMesh m = displace(d.frame, d.map, o);
    benchmark::DoNotOptimize(m.mesh.positions.data());
  }
}

}  // namespace

BENCHMARK(memcpy_frame_bytes)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(subdivide_topology)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(subdivide_frame)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(displace_frame)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
