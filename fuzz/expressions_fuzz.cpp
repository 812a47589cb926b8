// build-maps expression list (expressions.json): a checked list or InvalidInput, nothing else; what
// is accepted satisfies the documented guarantees (at least one expression, unique non-empty names,
// a mesh for each, a finite non-zero displacement scale).
#include <furrow/core/error.h>
#include <furrow/io/expression_set.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <set>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const furrow::ExpressionSet s = furrow::parse_expression_set(text, "/fuzz", "fuzz/expressions.json");
    if (s.expressions.empty() || !std::isfinite(s.displacement_mid_level) || !std::isfinite(s.displacement_scale) ||
        s.displacement_scale == 0.0) {
      std::abort();
    }
    std::set<std::string> names;
    for (const auto& e : s.expressions) {
      if (e.name.empty() || e.mesh.empty() || !names.insert(e.name).second) std::abort();
    }
  } catch (const furrow::InvalidInput&) {
  }
  return 0;
}
