// Dataset config (furrow dataset --config): a checked config or InvalidInput, nothing else; what is
// accepted satisfies the documented guarantees, and its canonical JSON parses back to the same text.
#include <furrow/core/error.h>
#include <furrow/dataset/dataset_config.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string_view>

namespace {
bool ordered(const furrow::UniformRange& r) { return std::isfinite(r.low) && std::isfinite(r.high) && r.low <= r.high; }
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const furrow::DatasetConfig c = furrow::parse_dataset_config(text, "fuzz/dataset.json", "/base");
    if (c.count < 1 || c.samples_per_identity < 1 || c.identities.empty() || c.model.empty()) std::abort();
    for (const std::string& id : c.identities)
      if (id.empty()) std::abort();
    if (c.size < 16 || c.size > 8192 || c.spp < 1 || c.min_spp < 1 || c.min_spp > c.spp) std::abort();
    if (c.bounces < 0 || c.bounces > 64 || !(c.noise >= 0) || c.environments.empty()) std::abort();
    if (c.subdivision < -1 || c.subdivision > 4 || c.max_level < 0 || c.max_level > 4) std::abort();
    if (!ordered(c.fov_deg) || c.fov_deg.low <= 1 || c.fov_deg.high >= 120) std::abort();
    if (!ordered(c.fill) || c.fill.low <= 0.05 || !ordered(c.env_rotation_deg) || !ordered(c.env_strength)) std::abort();
    if (c.env_strength.low < 0 || !(c.neutral_share >= 0 && c.neutral_share <= 1)) std::abort();
    for (const furrow::DatasetAngle* a : {&c.yaw, &c.pitch, &c.roll})
      if (!(a->sigma_deg >= 0) || !(a->limit_deg > 0)) std::abort();
    if (c.expression_source == furrow::DatasetConfig::ExpressionSource::capture && c.captures.empty()) std::abort();
    const std::string canonical = furrow::canonical_json(c);
    if (furrow::canonical_json(furrow::parse_dataset_config(canonical, "canonical")) != canonical) std::abort();
  } catch (const furrow::InvalidInput&) {
  }
  return 0;
}
