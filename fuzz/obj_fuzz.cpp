// OBJ reader: any bytes either parse into a valid mesh or throw InvalidInput; nothing else.
#include <furrow/core/error.h>
#include <furrow/io/obj.h>

#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const furrow::Mesh m = furrow::parse_obj(text, "fuzz.obj");
    furrow::validate(m, "fuzzed mesh");  // what parse_obj returns must be valid
    std::ostringstream out;
    furrow::write_obj(out, m);
    const furrow::Mesh back = furrow::parse_obj(out.str(), "round trip");
    if (back.face_vertices != m.face_vertices || back.positions != m.positions) std::abort();
  } catch (const furrow::InvalidInput&) {
  }
  return 0;
}
