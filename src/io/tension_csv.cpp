#include <furrow/io/tension_csv.h>

#include <charconv>
#include <string>

namespace furrow {
namespace {

void put(std::string& s, double x) {
  char buf[40];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), x, std::chars_format::general, 17);
  (void)ec;
  s.append(buf, ptr);
}

void put(std::string& s, float x) {
  char buf[40];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), x, std::chars_format::general, 9);
  (void)ec;
  s.append(buf, ptr);
}

}  // namespace

void write_tension_csv(std::ostream& out, const TensionResult& r, double threshold) {
  std::string s = "vertex_index,t_initial,t_stretch,t_compress,t_merged,w_stretch,w_compress\n";
  s.reserve(s.size() + static_cast<std::size_t>(r.vertex_count()) * 90);
  for (Index v = 0; v < r.vertex_count(); ++v) {
    s += std::to_string(v);
    s += ',';
    put(s, r.initial(v, threshold));
    s += ',';
    if (r.in_stretch[v]) put(s, r.stretch[v]);
    s += ',';
    if (r.in_compress[v]) put(s, r.compress[v]);
    s += ',';
    put(s, r.merged[v]);
    s += ',';
    if (r.in_mask[v]) put(s, r.w_stretch[v]);
    s += ',';
    if (r.in_mask[v]) put(s, r.w_compress[v]);
    s += '\n';
  }
  out.write(s.data(), static_cast<std::streamsize>(s.size()));
}

void write_tension_csv(const std::filesystem::path& path, const TensionResult& result, double threshold,
                       Overwrite overwrite) {
  write_file_atomically(path, overwrite, [&](std::ostream& out) { write_tension_csv(out, result, threshold); });
}

}  // namespace furrow
