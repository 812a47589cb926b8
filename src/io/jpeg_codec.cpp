// JPEG through libjpeg(-turbo), with an error manager per decompress or compress structure: errors
// jump back, messages are kept instead of printed.
#include "image_codecs.h"

#include <cstdio>
// jpeglib.h needs size_t and FILE declared before it.
#include <jpeglib.h>

#include <csetjmp>
#include <cstdlib>
#include <cstring>

namespace furrow::codec {

// libjpeg's error manager extended with the jump target and the first message.
struct JpegErrors {
  jpeg_error_mgr mgr;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX] = {};
  bool corrupt = false;  // a corrupt-data warning (a cut file decodes to grey rows after one)
};

namespace {

void jpeg_exit(j_common_ptr c) {
  auto* e = reinterpret_cast<JpegErrors*>(c->err);
  (*c->err->format_message)(c, e->message);
  std::longjmp(e->jump, 1);
}

// Level -1 is a corrupt-data warning ("Premature end of JPEG file"); above, trace messages.
void jpeg_emit(j_common_ptr c, int level) {
  auto* e = reinterpret_cast<JpegErrors*>(c->err);
  if (level < 0 && !e->corrupt) {
    e->corrupt = true;
    (*c->err->format_message)(c, e->message);
  }
}

void jpeg_output(j_common_ptr) {}

void install(JpegErrors& e) {
  jpeg_std_error(&e.mgr);
  e.mgr.error_exit = jpeg_exit;
  e.mgr.emit_message = jpeg_emit;
  e.mgr.output_message = jpeg_output;
}

struct JpegRead {
  JpegErrors errors;
  jpeg_decompress_struct info{};
  std::FILE* file = nullptr;
  bool created = false;
  ~JpegRead() {
    if (created) jpeg_destroy_decompress(&info);
    if (file) std::fclose(file);
  }
};

// The functions holding setjmp create no object with a destructor after it (only libjpeg's C frames
// lie between it and the longjmp).
bool jpeg_header(JpegRead& r, Header& h) {
  if (setjmp(r.errors.jump)) return false;
  jpeg_create_decompress(&r.info);
  r.created = true;
  jpeg_stdio_src(&r.info, r.file);
  jpeg_read_header(&r.info, TRUE);
  if (r.info.num_components == 1) {
    r.info.out_color_space = JCS_GRAYSCALE;
  } else if (r.info.jpeg_color_space == JCS_YCbCr || r.info.jpeg_color_space == JCS_RGB) {
    r.info.out_color_space = JCS_RGB;
  } else {
    std::snprintf(r.errors.message, sizeof r.errors.message, "colour space %d (CMYK or YCCK) is not supported",
                  static_cast<int>(r.info.jpeg_color_space));
    return false;
  }
  h.width = static_cast<int>(r.info.image_width);
  h.height = static_cast<int>(r.info.image_height);
  h.channels = r.info.num_components == 1 ? 1 : 3;
  h.stored = Sample::u8;
  return true;
}

bool jpeg_rows(JpegRead& r, unsigned char* data, std::size_t row_bytes) {
  if (setjmp(r.errors.jump)) return false;
  jpeg_start_decompress(&r.info);
  while (r.info.output_scanline < r.info.output_height) {
    JSAMPROW row = data + static_cast<std::size_t>(r.info.output_scanline) * row_bytes;
    jpeg_read_scanlines(&r.info, &row, 1);
  }
  jpeg_finish_decompress(&r.info);
  return true;
}

void open_jpeg(const std::filesystem::path& path, JpegRead& r, Header& h) {
  install(r.errors);
  r.info.err = &r.errors.mgr;
  r.file = std::fopen(path.c_str(), "rb");
  if (!r.file) throw Failure(std::string("cannot open: ") + std::strerror(errno), true);
  if (!jpeg_header(r, h) || r.errors.corrupt) throw Failure(std::string("libjpeg: ") + r.errors.message, true);
}

struct JpegWrite {
  JpegErrors errors;
  jpeg_compress_struct info{};
  unsigned char* buffer = nullptr;
  unsigned long size = 0;
  bool created = false;
  ~JpegWrite() {
    if (created) jpeg_destroy_compress(&info);
    std::free(buffer);
  }
};

bool jpeg_encode(JpegWrite& w, int width, int height, int channels, const std::uint8_t* data, int quality) {
  if (setjmp(w.errors.jump)) return false;
  jpeg_create_compress(&w.info);
  w.created = true;
  jpeg_mem_dest(&w.info, &w.buffer, &w.size);
  w.info.image_width = static_cast<JDIMENSION>(width);
  w.info.image_height = static_cast<JDIMENSION>(height);
  w.info.input_components = channels;
  w.info.in_color_space = channels == 1 ? JCS_GRAYSCALE : JCS_RGB;
  jpeg_set_defaults(&w.info);
  jpeg_set_quality(&w.info, quality, TRUE);
  jpeg_start_compress(&w.info, TRUE);
  const std::size_t row_bytes = static_cast<std::size_t>(width) * channels;
  while (w.info.next_scanline < w.info.image_height) {
    JSAMPROW row = const_cast<JSAMPROW>(data + static_cast<std::size_t>(w.info.next_scanline) * row_bytes);
    jpeg_write_scanlines(&w.info, &row, 1);
  }
  jpeg_finish_compress(&w.info);
  return true;
}

}  // namespace

Header read_jpeg_header(const std::filesystem::path& path) {
  JpegRead r;
  Header h;
  open_jpeg(path, r, h);
  return h;
}

Decoded decode_jpeg(const std::filesystem::path& path) {
  JpegRead r;
  Decoded d;
  open_jpeg(path, r, d.header);
  d.sample = Sample::u8;
  const std::size_t row_bytes = static_cast<std::size_t>(d.header.width) * d.header.channels;
  d.bytes.resize(row_bytes * d.header.height);
  // A corrupt-data warning means rows were made up (grey after a cut): the read fails.
  if (!jpeg_rows(r, d.bytes.data(), row_bytes) || r.errors.corrupt)
    throw Failure(std::string("libjpeg: ") + r.errors.message, false);
  return d;
}

std::vector<unsigned char> encode_jpeg(int width, int height, int channels, const std::uint8_t* data, int quality) {
  if (channels != 1 && channels != 3)
    throw Failure("JPEG holds 1 or 3 channels, not " + std::to_string(channels), true);
  JpegWrite w;
  install(w.errors);
  w.info.err = &w.errors.mgr;
  if (!jpeg_encode(w, width, height, channels, data, quality)) throw Failure(std::string("libjpeg: ") + w.errors.message, false);
  return std::vector<unsigned char>(w.buffer, w.buffer + w.size);
}

}  // namespace furrow::codec
