// Vertex-mask JSON: an index list or InvalidInput.
#include <furrow/core/error.h>
#include <furrow/io/vertex_mask.h>

#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    furrow::parse_vertex_mask(std::string(reinterpret_cast<const char*>(data), size), "fuzz.json");
  } catch (const furrow::InvalidInput&) {
  }
  return 0;
}
