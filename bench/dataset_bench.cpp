// Dataset throughput (docs/benchmarks.md): samples per second per core of `furrow dataset` at 256 x 256
// and 512 x 512 with all ground truth (image, segmentation, 70 landmarks, normals PNG + EXR, depth EXR,
// dense landmarks, metadata), and the projected core-hours of the paper's 100k images.
//
//   build/bench/dataset_bench [--count N] [--jobs J] [--sizes 256,512] [--spp 64] [--subdivision auto]
//                             [--identity-size 1024] [--shape library|model] [--bump on|off] [--hair on|off]
//
// Identities are fixture identities (`furrow make-fixture-identity`, maps of --identity-size texels)
// on ICT-FaceKit with its 53 expressions, 5 samples each; the rest is the config defaults of
// docs/dataset.md. `--shape model` draws every dataset identity's shape from all 100 ICT-FaceKit
// identity modes (ict-facekit/derived/identity_modes_100.npy), so each identity's renderer is built
// for its own shape; `library` (default) renders the two fixture identities' own shape. The time is
// that of rendering and writing, identity preparation included (the generator's own clock), not of
// loading the model. `--hair on` gives every identity the dataset's default "hair" section (scalp hair
// of 80,000 strands drawn 10 to 50 mm long, lashes and brows; docs/hair.md).
#include <furrow/dataset/dataset.h>

#include <nlohmann/json.hpp>
#include <tbb/info.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  int count = 6, jobs = 1, spp = 64, identity_size = 1024;
  std::string sizes = "256,512", subdivision = "auto", shape = "library", bump = "on", hair = "off";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--count") count = std::stoi(v);
    else if (a == "--jobs") jobs = std::stoi(v);
    else if (a == "--sizes") sizes = v;
    else if (a == "--spp") spp = std::stoi(v);
    else if (a == "--subdivision") subdivision = v;
    else if (a == "--identity-size") identity_size = std::stoi(v);
    else if (a == "--shape") shape = v;
    else if (a == "--bump") bump = v;
    else if (a == "--hair") hair = v;
    else {
      std::cerr << "unknown option " << a << "\n";
      return 1;
    }
  }
  const fs::path shared = FURROW_BENCH_SHARED_DIR;
  const fs::path model = shared / "data/ict-facekit/FaceXModel";
  const fs::path tmp = fs::temp_directory_path() / ("furrow-dataset-bench-" + std::to_string(::getpid()));
  fs::create_directories(tmp);
  for (int s : {1, 2}) {
    const std::string cmd = std::string(FURROW_CLI) + " make-fixture-identity --mesh " +
                            (model / "generic_neutral_mesh.obj").string() + " --materials M_Face --size " +
                            std::to_string(identity_size) + " --seed " + std::to_string(s) + " -o " +
                            (tmp / ("id" + std::to_string(s))).string() + " > /dev/null";
    if (std::system(cmd.c_str()) != 0) {
      std::cerr << "make-fixture-identity failed\n";
      return 2;
    }
  }
  const int cores = tbb::info::default_concurrency();
  std::printf("dataset_bench: %d cores, %d samples per size, --jobs %d, spp %d (noise 0.02, min 16), subdivision %s, "
              "identity maps %d px, shape %s, bump %s, hair %s\n",
              cores, count, jobs, spp, subdivision.c_str(), identity_size, shape.c_str(), bump.c_str(), hair.c_str());
  std::printf("%-6s %10s %12s %16s %22s\n", "size", "s/sample", "samples/s", "samples/s/core", "core-hours per 100k");
  std::stringstream ss(sizes);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const int size = std::stoi(item);
    nlohmann::json c = {{"furrow_dataset", 1},
                        {"seed", 1},
                        {"count", count},
                        {"samples_per_identity", 5},
                        {"identities", {(tmp / "id1").string(), (tmp / "id2").string()}},
                        {"model", model.string()},
                        {"lighting", {{"environments", {"studio", "forest", "city"}}}},
                        {"image", {{"size", size}, {"spp", spp}, {"min_spp", std::min(16, spp)}}}};
    if (shape == "model") {
      const fs::path modes = shared / "data/ict-facekit/derived/identity_modes_100.npy";
      if (!fs::exists(modes)) {
        std::cerr << "error: benchmark data missing: " << modes.string() << "\n";
        return 2;
      }
      c["shape"] = {{"source", "model"}, {"identity_modes", modes.string()}};
    } else if (shape != "library") {
      std::cerr << "--shape: expected library or model\n";
      return 1;
    }
    if (subdivision == "auto") c["wrinkles"] = {{"subdivision", "auto"}};
    else c["wrinkles"] = {{"subdivision", std::stoi(subdivision)}};
    if (bump != "on" && bump != "off") {
      std::cerr << "--bump: expected on or off\n";
      return 1;
    }
    c["wrinkles"]["bump"] = bump == "on";
    if (hair != "on" && hair != "off") {
      std::cerr << "--hair: expected on or off\n";
      return 1;
    }
    if (hair == "on") c["hair"] = nlohmann::json::object();
    const furrow::DatasetConfig config = furrow::parse_dataset_config(c.dump(), "bench");
    furrow::GenerateOptions o;
    o.jobs = jobs;
    double seconds = 0;
    o.progress = [&](const furrow::DatasetProgress& p) { seconds = p.seconds; };
    const fs::path out = tmp / ("out" + std::to_string(size));
    furrow::generate_dataset(config, out, o);
    const double per = seconds / count;
    const double rate_core = count / seconds / cores;
    std::printf("%-6d %10.2f %12.3f %16.4f %22.0f\n", size, per, count / seconds, rate_core, 100000.0 / rate_core / 3600.0);
    std::fflush(stdout);
  }
  fs::remove_all(tmp);
  return 0;
}
