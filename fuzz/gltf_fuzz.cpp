// glTF / glb reader through a file (read_gltf takes a path): valid meshes or InvalidInput/IoError.
#include <furrow/core/error.h>
#include <furrow/io/gltf.h>

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>
#include <unistd.h>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string base = "/tmp/furrow-gltf-fuzz-" + std::to_string(::getpid());
  const bool binary = size >= 4 && data[0] == 'g' && data[1] == 'l' && data[2] == 'T' && data[3] == 'F';
  const std::string path = base + (binary ? ".glb" : ".gltf");
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    const furrow::GltfMesh g = furrow::read_gltf(path);
    furrow::validate(g.mesh, "fuzzed glTF mesh");
    for (std::size_t a = 0; a < g.animations.size() && a < 2; ++a) {
      if (!g.animations[a].times.empty()) furrow::animation_frame_positions(g, 0, static_cast<furrow::Index>(a));
    }
  } catch (const furrow::InvalidInput&) {
  } catch (const furrow::IoError&) {
  }
  std::remove(path.c_str());
  return 0;
}
