// Landmark readers (.pts, _ldmks.txt, JSON and CSV tables): points or InvalidInput.
#include <furrow/core/error.h>
#include <furrow/eval/landmarks.h>

#include <cstdint>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try { furrow::parse_pts(text, "fuzz.pts"); } catch (const furrow::InvalidInput&) {}
  try { furrow::parse_ldmks_txt(text, "fuzz_ldmks.txt"); } catch (const furrow::InvalidInput&) {}
  try { furrow::parse_landmark_json(text, "fuzz.json"); } catch (const furrow::InvalidInput&) {}
  try { furrow::parse_landmark_csv(text, "fuzz.csv"); } catch (const furrow::InvalidInput&) {}
  return 0;
}
