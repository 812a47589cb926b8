// PNG through libpng, with furrow's error and warning hooks on each read or write structure (libpng's
// defaults print on stderr).
#include "image_codecs.h"

#include <png.h>

#include <bit>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <memory>

namespace furrow::codec {

// What libpng's hooks write: its message, and nothing on any stream.
struct PngMessages {
  char error[512] = {};
};

namespace {

// libpng calls this on a fatal error and must not return: back to the setjmp of the calling function.
void on_png_error(png_structp png, png_const_charp message) {
  auto* m = static_cast<PngMessages*>(png_get_error_ptr(png));
  std::snprintf(m->error, sizeof m->error, "%s", message && *message ? message : "unknown libpng error");
  png_longjmp(png, 1);
}

// Warnings are benign by libpng's own rule (an iCCP profile it doubts, a bad CRC in an ancillary
// chunk it then skips); the pixels read as stored, so they are not passed on.
void on_png_warning(png_structp, png_const_charp) {}

struct PngRead {
  PngMessages messages;
  std::FILE* file = nullptr;
  png_structp png = nullptr;
  png_infop info = nullptr;
  ~PngRead() {
    if (png) png_destroy_read_struct(&png, info ? &info : nullptr, nullptr);
    if (file) std::fclose(file);
  }
};

// The functions holding setjmp create no object with a destructor after it, and only libpng's C
// frames lie between it and the longjmp, so the jump skips no destructor.
bool png_read_header(png_structp png, png_infop info, std::FILE* file, Header& h) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_init_io(png, file);
  png_read_info(png, info);
  png_set_expand(png);  // palette -> RGB, gray below 8 bits -> 8, tRNS -> alpha
  if (png_get_bit_depth(png, info) == 16 && std::endian::native == std::endian::little) png_set_swap(png);
  (void)png_set_interlace_handling(png);
  png_read_update_info(png, info);
  h.width = static_cast<int>(png_get_image_width(png, info));
  h.height = static_cast<int>(png_get_image_height(png, info));
  h.channels = png_get_channels(png, info);
  h.stored = png_get_bit_depth(png, info) == 16 ? Sample::u16 : Sample::u8;
  int intent = 0;
  double gamma = 0;
  h.linear = !png_get_sRGB(png, info, &intent) && png_get_gAMA(png, info, &gamma) && std::abs(gamma - 1.0) < 1e-3;
  return true;
}

bool png_read_rows(png_structp png, png_bytep* rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_image(png, rows);
  png_read_end(png, nullptr);
  return true;
}

void open_png(const std::filesystem::path& path, PngRead& r, Header& h) {
  r.file = std::fopen(path.c_str(), "rb");
  if (!r.file) throw Failure(std::string("cannot open: ") + std::strerror(errno), true);
  r.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &r.messages, on_png_error, on_png_warning);
  if (!r.png) throw Failure("libpng cannot allocate a read structure", true);
  r.info = png_create_info_struct(r.png);
  if (!r.info) throw Failure("libpng cannot allocate an info structure", true);
  if (!png_read_header(r.png, r.info, r.file, h)) throw Failure(std::string("libpng: ") + r.messages.error, true);
}

struct PngWrite {
  PngMessages messages;
  png_structp png = nullptr;
  png_infop info = nullptr;
  ~PngWrite() {
    if (png) png_destroy_write_struct(&png, info ? &info : nullptr);
  }
};

void append_bytes(png_structp png, png_bytep data, png_size_t n) {
  auto* out = static_cast<std::vector<unsigned char>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + n);
}
void flush_nothing(png_structp) {}

bool png_write_all(png_structp png, png_infop info, int width, int height, int channels, int depth, ColorSpace space,
                   png_bytep* rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  static constexpr int kTypes[] = {PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_GRAY_ALPHA, PNG_COLOR_TYPE_RGB,
                                   PNG_COLOR_TYPE_RGB_ALPHA};
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), depth, kTypes[channels - 1],
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  if (space == ColorSpace::srgb) png_set_sRGB(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
  if (space == ColorSpace::linear) png_set_gAMA(png, info, 1.0);
  png_write_info(png, info);
  if (depth == 16 && std::endian::native == std::endian::little) png_set_swap(png);
  png_write_image(png, rows);
  png_write_end(png, nullptr);
  return true;
}

}  // namespace

Header read_png_header(const std::filesystem::path& path) {
  PngRead r;
  Header h;
  open_png(path, r, h);
  return h;
}

Decoded decode_png(const std::filesystem::path& path) {
  PngRead r;
  Decoded d;
  open_png(path, r, d.header);
  d.sample = d.header.stored;
  const std::size_t size = d.sample == Sample::u16 ? 2 : 1;
  const std::size_t row_bytes = static_cast<std::size_t>(d.header.width) * d.header.channels * size;
  if (png_get_rowbytes(r.png, r.info) != row_bytes) throw Failure("libpng: unexpected row size", true);
  d.bytes.resize(row_bytes * d.header.height);
  std::vector<png_bytep> rows(static_cast<std::size_t>(d.header.height));
  for (std::size_t y = 0; y < rows.size(); ++y) rows[y] = d.bytes.data() + y * row_bytes;
  if (!png_read_rows(r.png, rows.data())) throw Failure(std::string("libpng: ") + r.messages.error, false);
  return d;
}

std::vector<unsigned char> encode_png(int width, int height, int channels, Sample sample, const void* data,
                                      ColorSpace space) {
  if (channels < 1 || channels > 4) throw Failure("PNG holds 1 to 4 channels, not " + std::to_string(channels), true);
  const int depth = sample == Sample::u16 ? 16 : 8;
  PngWrite w;
  w.png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &w.messages, on_png_error, on_png_warning);
  if (!w.png) throw Failure("libpng cannot allocate a write structure", true);
  w.info = png_create_info_struct(w.png);
  if (!w.info) throw Failure("libpng cannot allocate an info structure", true);
  std::vector<unsigned char> out;
  png_set_write_fn(w.png, &out, append_bytes, flush_nothing);
  const std::size_t row_bytes = static_cast<std::size_t>(width) * channels * (depth / 8);
  std::vector<png_bytep> rows(static_cast<std::size_t>(height));
  for (std::size_t y = 0; y < rows.size(); ++y)
    rows[y] = const_cast<png_bytep>(static_cast<const unsigned char*>(data) + y * row_bytes);
  if (!png_write_all(w.png, w.info, width, height, channels, depth, space, rows.data()))
    throw Failure(std::string("libpng: ") + w.messages.error, false);
  return out;
}

}  // namespace furrow::codec
