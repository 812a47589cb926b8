// Surrey Face Model shape file (eos's cereal binary, read_sfm_face_model takes a path) and captured
// weight animations (facecap-style JSON, read_weight_animation): a valid model / animation or
// InvalidInput, nothing else. The first byte picks the reader; the rest is the file.
#include <furrow/core/error.h>
#include <furrow/io/face_model_io.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <unistd.h>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const bool sfm = (data[0] & 1) == 0;
  static const std::string base = "/tmp/furrow-face-model-fuzz-" + std::to_string(::getpid());
  const std::string path = base + (sfm ? ".bin" : ".json");
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
  }
  try {
    if (sfm) {
      const furrow::FaceModel m = furrow::read_sfm_face_model(path);
      furrow::validate(m.mean(), "fuzzed Surrey Face Model");
    } else {
      const furrow::WeightAnimation a = furrow::read_weight_animation(path);
      if (a.weights.rows() != static_cast<furrow::Index>(a.times.size()) ||
          a.weights.cols() != static_cast<furrow::Index>(a.names.size()) || !a.weights.allFinite()) {
        std::abort();
      }
    }
  } catch (const furrow::InvalidInput&) {
  }
  std::remove(path.c_str());
  return 0;
}
