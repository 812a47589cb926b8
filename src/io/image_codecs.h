#pragma once
// The image codecs behind io/image_io.h, private to furrow_io: PNG (libpng), JPEG (libjpeg-turbo),
// TIFF (libtiff), OpenEXR, and the Radiance .hdr and binary PNM formats (read only, written here).
// Each reports through its own hooks or exceptions: nothing is printed and nothing process-wide is
// set (libtiff's per-file handlers, libpng's and libjpeg's per-struct ones), so reads run in parallel.

#include <furrow/core/image.h>

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace furrow::codec {

enum class Format { png, jpeg, tiff, exr, hdr, pnm, unknown };

/// The format from the file's first bytes (its signature), whatever its extension.
Format sniff(const std::filesystem::path& path);

/// How samples are stored: in the file (Header) or in decoded memory (Decoded).
enum class Sample { u8, u16, f16, f32 };

struct Header {
  int width = 0, height = 0, channels = 0;
  Sample stored = Sample::u8;  ///< as the file stores its samples
  bool linear = false;         ///< the file says its values are linear (PNG gAMA 1, EXR, HDR)
};

/// A codec's refusal, with the codec's message. `in_header`: the file is cut or corrupt before its
/// pixel data (or is no image); otherwise its pixel data is.
struct Failure : std::runtime_error {
  Failure(const std::string& message, bool header) : std::runtime_error(message), in_header(header) {}
  bool in_header;
};

/// Decoded pixels: H x W x C samples of `sample` in row order, native-endian; u8 and u16 in `bytes`,
/// f32 in `floats` (EXR halves are widened).
struct Decoded {
  Header header;
  Sample sample = Sample::u8;
  std::vector<std::uint8_t> bytes;
  std::vector<float> floats;
};

/// \throws Failure.
Header read_header(const std::filesystem::path& path, Format format);
/// \throws Failure.
Decoded decode(const std::filesystem::path& path, Format format);

/// In-memory encodings. `data` holds H x W x C samples of `sample` (PNG: u8 or u16; JPEG: u8).
/// \throws Failure.
std::vector<unsigned char> encode_png(int width, int height, int channels, Sample sample, const void* data,
                                      ColorSpace space);
std::vector<unsigned char> encode_jpeg(int width, int height, int channels, const std::uint8_t* data, int quality);
/// Files written in place (the caller writes a temporary sibling and renames it). TIFF: u8, u16 or
/// f32 samples; EXR: f32 samples stored as f16 or f32. \throws Failure.
void write_tiff(const std::filesystem::path& path, int width, int height, int channels, Sample sample, const void* data);
void write_exr(const std::filesystem::path& path, int width, int height, int channels, Sample stored,
               const float* data);

// One reader per format (read_header and decode pick by format).
Header read_png_header(const std::filesystem::path& path);
Decoded decode_png(const std::filesystem::path& path);
Header read_jpeg_header(const std::filesystem::path& path);
Decoded decode_jpeg(const std::filesystem::path& path);
Header read_tiff_header(const std::filesystem::path& path);
Decoded decode_tiff(const std::filesystem::path& path);
Header read_exr_header(const std::filesystem::path& path);
Decoded decode_exr(const std::filesystem::path& path);
Header read_hdr_header(const std::filesystem::path& path);
Decoded decode_hdr(const std::filesystem::path& path);
Header read_pnm_header(const std::filesystem::path& path);
Decoded decode_pnm(const std::filesystem::path& path);

}  // namespace furrow::codec
