// Identity manifest (identity.json): a checked manifest or InvalidInput, nothing else; what is
// accepted satisfies the documented guarantees (finite mid-level and scale, scale not 0, file names
// not empty).
#include <furrow/core/error.h>
#include <furrow/io/identity.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const furrow::IdentityManifest m = furrow::parse_identity_manifest(text, "fuzz/identity.json");
    if (!std::isfinite(m.displacement_mid_level) || !std::isfinite(m.displacement_scale) ||
        m.displacement_scale == 0.0) {
      std::abort();
    }
    for (const auto* f : {&m.neutral_mesh, &m.albedo_neutral, &m.albedo_compressed, &m.albedo_expanded,
                          &m.displacement_neutral, &m.displacement_compressed, &m.displacement_expanded}) {
      if (f->empty()) std::abort();
    }
  } catch (const furrow::InvalidInput&) {
  }
  return 0;
}
