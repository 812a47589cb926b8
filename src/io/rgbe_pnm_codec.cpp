// The formats simple enough to read here: Radiance RGBE (.hdr, flat or run-length scanlines, -Y H +X W
// orientation) and binary PNM (P5 grey, P6 RGB, 8 or 16 bits); and the signature sniffing and the
// per-format dispatch of image_codecs.h.
#include "image_codecs.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

namespace furrow::codec {

namespace {

// The file's bytes, or its first `limit` bytes (enough for a header).
std::vector<unsigned char> slurp(const std::filesystem::path& path, std::size_t limit = static_cast<std::size_t>(-1)) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Failure(std::string("cannot open: ") + std::strerror(errno), true);
  if (limit == static_cast<std::size_t>(-1)) return std::vector<unsigned char>(std::istreambuf_iterator<char>(in), {});
  std::vector<unsigned char> head(limit);
  in.read(reinterpret_cast<char*>(head.data()), static_cast<std::streamsize>(limit));
  head.resize(static_cast<std::size_t>(in.gcount()));
  return head;
}
constexpr std::size_t kHeaderBytes = 1 << 16;

// A Radiance file's header: lines up to an empty one, then "-Y H +X W".
struct RgbeLayout {
  Header header;
  std::size_t data = 0;  // offset of the first scanline
};

RgbeLayout rgbe_layout(const std::vector<unsigned char>& f) {
  std::size_t pos = 0;
  const auto line = [&](std::string& s) {
    s.clear();
    while (pos < f.size() && f[pos] != '\n') s += static_cast<char>(f[pos++]);
    if (pos >= f.size()) return false;
    ++pos;
    return true;
  };
  std::string s;
  if (!line(s) || s.rfind("#?", 0) != 0) throw Failure("Radiance: no #? signature", true);
  bool rgbe = true;
  for (;;) {
    if (!line(s)) throw Failure("Radiance: the header is cut short", true);
    if (s.empty()) break;
    if (s.rfind("FORMAT=", 0) == 0) rgbe = s == "FORMAT=32-bit_rle_rgbe";
  }
  if (!rgbe) throw Failure("Radiance: only FORMAT=32-bit_rle_rgbe is supported", true);
  if (!line(s)) throw Failure("Radiance: no resolution line", true);
  std::istringstream r(s);
  std::string y, x;
  int h = 0, w = 0;
  if (!(r >> y >> h >> x >> w) || y != "-Y" || x != "+X" || h <= 0 || w <= 0)
    throw Failure("Radiance: resolution line '" + s + "' is not '-Y H +X W'", true);
  RgbeLayout l;
  l.header.width = w;
  l.header.height = h;
  l.header.channels = 3;
  l.header.stored = Sample::f32;
  l.header.linear = true;
  l.data = pos;
  return l;
}

struct PnmLayout {
  Header header;
  int maxval = 255;
  std::size_t data = 0;
};

PnmLayout pnm_layout(const std::vector<unsigned char>& f) {
  if (f.size() < 2 || f[0] != 'P' || (f[1] != '5' && f[1] != '6'))
    throw Failure("PNM: only binary P5 (grey) and P6 (RGB) files are supported", true);
  std::size_t pos = 2;
  const auto number = [&]() {
    for (;;) {
      while (pos < f.size() && std::isspace(f[pos])) ++pos;
      if (pos < f.size() && f[pos] == '#') {
        while (pos < f.size() && f[pos] != '\n') ++pos;
        continue;
      }
      break;
    }
    long v = 0;
    const std::size_t start = pos;
    while (pos < f.size() && std::isdigit(f[pos]) && v < 1'000'000'000) v = v * 10 + (f[pos++] - '0');
    if (pos == start) throw Failure("PNM: the header is cut short or not numeric", true);
    return v;
  };
  PnmLayout l;
  l.header.channels = f[1] == '5' ? 1 : 3;
  l.header.width = static_cast<int>(number());
  l.header.height = static_cast<int>(number());
  l.maxval = static_cast<int>(number());
  if (pos >= f.size() || !std::isspace(f[pos])) throw Failure("PNM: the header is cut short", true);
  ++pos;  // one whitespace character before the samples
  if (l.header.width <= 0 || l.header.height <= 0 || l.maxval <= 0 || l.maxval > 65535)
    throw Failure("PNM: bad size or maximum value", true);
  l.header.stored = l.maxval > 255 ? Sample::u16 : Sample::u8;
  l.data = pos;
  return l;
}

}  // namespace

Header read_hdr_header(const std::filesystem::path& path) { return rgbe_layout(slurp(path, kHeaderBytes)).header; }

Decoded decode_hdr(const std::filesystem::path& path) {
  const std::vector<unsigned char> f = slurp(path);
  const RgbeLayout l = rgbe_layout(f);
  const std::size_t W = static_cast<std::size_t>(l.header.width), H = static_cast<std::size_t>(l.header.height);
  Decoded d;
  d.header = l.header;
  d.sample = Sample::f32;
  d.floats.resize(W * H * 3);
  std::vector<unsigned char> scan(W * 4);
  std::size_t pos = l.data;
  const auto cut = [] { return Failure("Radiance: the pixel data is cut short or corrupt", false); };
  for (std::size_t y = 0; y < H; ++y) {
    if (pos + 4 > f.size()) throw cut();
    if (W >= 8 && W < 32768 && f[pos] == 2 && f[pos + 1] == 2 && ((f[pos + 2] << 8) | f[pos + 3]) == static_cast<int>(W)) {
      pos += 4;  // run-length: each of the four components in turn
      for (std::size_t c = 0; c < 4; ++c) {
        for (std::size_t x = 0; x < W;) {
          if (pos >= f.size()) throw cut();
          int n = f[pos++];
          if (n > 128) {
            n -= 128;
            if (pos >= f.size() || x + n > W) throw cut();
            for (int k = 0; k < n; ++k) scan[(x++) * 4 + c] = f[pos];
            ++pos;
          } else {
            if (n == 0 || pos + n > f.size() || x + n > W) throw cut();
            for (int k = 0; k < n; ++k) scan[(x++) * 4 + c] = f[pos++];
          }
        }
      }
    } else {
      if (pos + W * 4 > f.size()) throw cut();
      std::memcpy(scan.data(), f.data() + pos, W * 4);
      pos += W * 4;
    }
    for (std::size_t x = 0; x < W; ++x) {
      const unsigned char* p = &scan[x * 4];
      const float scale = p[3] ? std::ldexp(1.0f, static_cast<int>(p[3]) - (128 + 8)) : 0.0f;
      for (std::size_t c = 0; c < 3; ++c) d.floats[(y * W + x) * 3 + c] = static_cast<float>(p[c]) * scale;
    }
  }
  return d;
}

Header read_pnm_header(const std::filesystem::path& path) { return pnm_layout(slurp(path, kHeaderBytes)).header; }

Decoded decode_pnm(const std::filesystem::path& path) {
  const std::vector<unsigned char> f = slurp(path);
  const PnmLayout l = pnm_layout(f);
  Decoded d;
  d.header = l.header;
  d.sample = l.header.stored;
  const std::size_t n = static_cast<std::size_t>(l.header.width) * l.header.height * l.header.channels;
  const std::size_t size = d.sample == Sample::u16 ? 2 : 1;
  if (l.data + n * size > f.size()) throw Failure("PNM: the pixel data is cut short", false);
  d.bytes.resize(n * size);
  // Samples are scaled to the full range of their byte width when maxval is less.
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned v = size == 2 ? (f[l.data + 2 * i] << 8) | f[l.data + 2 * i + 1] : f[l.data + i];
    const unsigned full = size == 2 ? 65535u : 255u;
    const unsigned s = l.maxval == static_cast<int>(full) ? v : (std::min<unsigned>(v, l.maxval) * full + l.maxval / 2) / l.maxval;
    if (size == 2) {
      const std::uint16_t s16 = static_cast<std::uint16_t>(s);
      std::memcpy(&d.bytes[2 * i], &s16, 2);
    } else {
      d.bytes[i] = static_cast<std::uint8_t>(s);
    }
  }
  return d;
}

Format sniff(const std::filesystem::path& path) {
  unsigned char b[8] = {};
  std::ifstream in(path, std::ios::binary);
  in.read(reinterpret_cast<char*>(b), sizeof b);
  const std::streamsize n = in.gcount();
  if (n >= 8 && std::memcmp(b, "\x89PNG\r\n\x1a\n", 8) == 0) return Format::png;
  if (n >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return Format::jpeg;
  if (n >= 4 && ((b[0] == 'I' && b[1] == 'I' && b[2] == 42 && b[3] == 0) || (b[0] == 'M' && b[1] == 'M' && b[2] == 0 && b[3] == 42)))
    return Format::tiff;
  if (n >= 4 && b[0] == 0x76 && b[1] == 0x2f && b[2] == 0x31 && b[3] == 0x01) return Format::exr;
  if (n >= 2 && b[0] == '#' && b[1] == '?') return Format::hdr;
  if (n >= 2 && b[0] == 'P' && (b[1] == '5' || b[1] == '6')) return Format::pnm;
  return Format::unknown;
}

Header read_header(const std::filesystem::path& path, Format format) {
  switch (format) {
    case Format::png: return read_png_header(path);
    case Format::jpeg: return read_jpeg_header(path);
    case Format::tiff: return read_tiff_header(path);
    case Format::exr: return read_exr_header(path);
    case Format::hdr: return read_hdr_header(path);
    case Format::pnm: return read_pnm_header(path);
    case Format::unknown: break;
  }
  throw Failure("not PNG, JPEG, TIFF, OpenEXR, Radiance HDR or binary PNM by its first bytes", true);
}

Decoded decode(const std::filesystem::path& path, Format format) {
  switch (format) {
    case Format::png: return decode_png(path);
    case Format::jpeg: return decode_jpeg(path);
    case Format::tiff: return decode_tiff(path);
    case Format::exr: return decode_exr(path);
    case Format::hdr: return decode_hdr(path);
    case Format::pnm: return decode_pnm(path);
    case Format::unknown: break;
  }
  throw Failure("not PNG, JPEG, TIFF, OpenEXR, Radiance HDR or binary PNM by its first bytes", true);
}

}  // namespace furrow::codec
