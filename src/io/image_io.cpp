#include <furrow/core/error.h>
#include <furrow/io/image_io.h>

#include "image_codecs.h"

#include <Imath/half.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <vector>

namespace furrow {
namespace fs = std::filesystem;

namespace {

std::string lower_extension(const fs::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// Whether the file can be opened for reading at all (permissions, I/O) as opposed to being unreadable
// as an image.
bool readable(const fs::path& path) {
  std::ifstream probe(path, std::ios::binary);
  return static_cast<bool>(probe);
}

PixelFormat format_of(codec::Sample s) {
  switch (s) {
    case codec::Sample::u8: return PixelFormat::uint8;
    case codec::Sample::u16: return PixelFormat::uint16;
    case codec::Sample::f16: return PixelFormat::half;
    case codec::Sample::f32: return PixelFormat::float32;
  }
  return PixelFormat::uint8;
}

void check_path(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw IoError(path.string() + " is a directory; expected an image");
  if (!fs::exists(path, ec)) throw IoError("cannot read image " + path.string() + ": no such file");
  if (!readable(path)) throw IoError("cannot read image " + path.string() + ": " + std::strerror(errno));
}

[[noreturn]] void rethrow(const fs::path& path, const codec::Failure& f) {
  // A header that does not parse: empty, cut in its header, or not an image. Pixel data that does
  // not decode: cut or corrupt after a good header.
  if (f.in_header)
    throw InvalidInput(path.string() + " is not a readable image (empty, truncated or not an image file: " + f.what() + ")");
  throw InvalidInput(path.string() + ": the image's pixel data is truncated or corrupt (" + f.what() + ")");
}

codec::Header header_of(const fs::path& path, codec::Format& format) {
  check_path(path);
  format = codec::sniff(path);
  codec::Header h;
  try {
    h = codec::read_header(path, format);
  } catch (const codec::Failure& f) {
    rethrow(path, f);
  }
  if (h.width <= 0 || h.height <= 0 || h.channels <= 0) throw InvalidInput(path.string() + " has no pixels");
  return h;
}

// Decoded in one pass (each decoder checks its header; a Radiance or PNM file is read once).
codec::Decoded decode_file(const fs::path& path) {
  check_path(path);
  const codec::Format format = codec::sniff(path);
  codec::Decoded d;
  try {
    d = codec::decode(path, format);
  } catch (const codec::Failure& f) {
    rethrow(path, f);
  }
  if (d.header.width <= 0 || d.header.height <= 0 || d.header.channels <= 0) throw InvalidInput(path.string() + " has no pixels");
  return d;
}

// Decoded samples as floats: integers scaled to [0, 1] (value / 255, value / 65535).
std::vector<float> as_floats(codec::Decoded&& d) {
  if (d.sample == codec::Sample::f32) return std::move(d.floats);
  std::vector<float> out;
  if (d.sample == codec::Sample::u8) {
    out.resize(d.bytes.size());
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = static_cast<float>(d.bytes[i]) / 255.0f;
  } else {
    out.resize(d.bytes.size() / 2);
    for (std::size_t i = 0; i < out.size(); ++i) {
      std::uint16_t v;
      std::memcpy(&v, &d.bytes[2 * i], 2);
      out[i] = static_cast<float>(static_cast<double>(v) / 65535.0);
    }
  }
  return out;
}

// Decoded samples as 8 bits: 16-bit and floating-point values rounded to the nearest code
// (floats clamped to [0, 1]).
std::vector<std::uint8_t> as_bytes(codec::Decoded&& d) {
  if (d.sample == codec::Sample::u8) return std::move(d.bytes);
  std::vector<std::uint8_t> out;
  if (d.sample == codec::Sample::u16) {
    out.resize(d.bytes.size() / 2);
    for (std::size_t i = 0; i < out.size(); ++i) {
      std::uint16_t v;
      std::memcpy(&v, &d.bytes[2 * i], 2);
      out[i] = static_cast<std::uint8_t>((static_cast<std::uint32_t>(v) * 255u + 32767u) / 65535u);
    }
  } else {
    out.resize(d.floats.size());
    for (std::size_t i = 0; i < out.size(); ++i) {
      const float v = std::isnan(d.floats[i]) ? 0.0f : std::clamp(d.floats[i], 0.0f, 1.0f);
      out[i] = static_cast<std::uint8_t>(v * 255.0f + 0.5f);
    }
  }
  return out;
}

// Writes H x W x C samples (`stored`: u8 or u16 integers, or floats for f16 / f32) by the path's
// extension, through a temporary sibling renamed into place. The one place image files are written.
void write_pixels(const fs::path& path, Index width, Index height, Index channels, ColorSpace space,
                  codec::Sample stored, const void* data, Overwrite overwrite) {
  check_output_path(path, overwrite);
  const std::string ext = lower_extension(path);
  const int w = static_cast<int>(width), h = static_cast<int>(height), c = static_cast<int>(channels);
  try {
    if (ext == ".png" || ext == ".jpg" || ext == ".jpeg") {
      // Encoded in memory, then written through a checked stream: a full disk fails the write.
      std::vector<unsigned char> bytes;
      if (ext == ".png") {
        bytes = codec::encode_png(w, h, c, stored, data, space);
      } else {
        // JPEG has no alpha: grey + alpha and RGBA keep their colour channels.
        const auto* in = static_cast<const std::uint8_t*>(data);
        const int keep = c == 2 ? 1 : c == 4 ? 3 : c;
        std::vector<std::uint8_t> colour;
        if (keep != c) {
          colour.resize(static_cast<std::size_t>(w) * h * keep);
          for (std::size_t p = 0; p < static_cast<std::size_t>(w) * h; ++p)
            for (int k = 0; k < keep; ++k) colour[p * keep + k] = in[p * c + k];
          in = colour.data();
        }
        bytes = codec::encode_jpeg(w, h, keep, in, 95);
      }
      write_file_atomically(path, overwrite, [&](std::ostream& o) {
        o.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
      });
      return;
    }
    if (ext != ".tif" && ext != ".tiff" && ext != ".exr")
      throw IoError("cannot write " + path.string() + ": no image format for this extension (.png, .jpg, .tif or .exr)");
    const fs::path tmp = temporary_sibling(path);
    try {
      if (ext == ".exr")
        codec::write_exr(tmp, w, h, c, stored, static_cast<const float*>(data));
      else
        codec::write_tiff(tmp, w, h, c, stored, data);
    } catch (...) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw;
    }
    if (overwrite == Overwrite::forbid && fs::exists(path)) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw IoError(path.string() + " already exists; pass --force to overwrite it");
    }
    commit_temporary(tmp, path);
  } catch (const codec::Failure& f) {
    if (f.in_header) throw InvalidInput("cannot write " + path.string() + ": " + f.what());
    throw IoError("cannot write " + path.string() + ": " + f.what());
  }
}

template <typename T>
void require_consistent(const Image<T>& image, const fs::path& path) {
  require(image.height > 0 && image.width > 0 && image.channels > 0, "cannot write an empty image to " + path.string());
  require(image.pixels.size() == static_cast<std::size_t>(image.height) * image.width * image.channels,
          "image for " + path.string() + " has " + std::to_string(image.pixels.size()) + " values for " +
              std::to_string(image.height) + " x " + std::to_string(image.width) + " x " + std::to_string(image.channels));
}

template <typename T>
std::vector<T> quantize(const std::vector<float>& pixels, float max) {
  std::vector<T> q(pixels.size());
  for (std::size_t i = 0; i < q.size(); ++i) {
    const float v = std::isnan(pixels[i]) ? 0.0f : std::clamp(pixels[i], 0.0f, 1.0f);
    q[i] = static_cast<T>(v * max + 0.5f);
  }
  return q;
}

}  // namespace

void write_image(const fs::path& path, const Image8& image, Overwrite overwrite) {
  require_consistent(image, path);
  const std::string ext = lower_extension(path);
  if (ext == ".exr") {  // EXR holds floating point: the codes / 255, as half
    std::vector<float> f(image.pixels.size());
    for (std::size_t i = 0; i < f.size(); ++i) f[i] = static_cast<float>(image.pixels[i]) / 255.0f;
    write_pixels(path, image.width, image.height, image.channels, image.color_space, codec::Sample::f16, f.data(), overwrite);
    return;
  }
  write_pixels(path, image.width, image.height, image.channels, image.color_space, codec::Sample::u8, image.pixels.data(),
               overwrite);
}

Image8 read_image8(const fs::path& path) {
  codec::Decoded d = decode_file(path);
  Image8 image(d.header.height, d.header.width, d.header.channels, d.header.linear ? ColorSpace::linear : ColorSpace::srgb);
  image.pixels = as_bytes(std::move(d));
  return image;
}

ImageInfo read_image_info(const fs::path& path) {
  codec::Format format;
  const codec::Header h = header_of(path, format);
  return ImageInfo{h.width, h.height, h.channels, format_of(h.stored)};
}

ImageF read_image(const fs::path& path, ColorSpace color_space, PixelFormat* format) {
  codec::Decoded d = decode_file(path);
  ImageF image(d.header.height, d.header.width, d.header.channels, color_space);
  if (format) *format = format_of(d.header.stored);
  image.pixels = as_floats(std::move(d));
  return image;
}

ImageFileF read_image_float(const fs::path& path) {
  codec::Decoded d = decode_file(path);
  ImageFileF file;
  file.floating_point = d.header.stored == codec::Sample::f16 || d.header.stored == codec::Sample::f32;
  const ColorSpace space = file.floating_point || d.header.linear ? ColorSpace::linear : ColorSpace::srgb;
  file.image = ImageF(d.header.height, d.header.width, d.header.channels, space);
  file.image.pixels = as_floats(std::move(d));
  return file;
}

PixelFormat parse_pixel_format(const std::string& name) {
  if (name == "uint8" || name == "8") return PixelFormat::uint8;
  if (name == "uint16" || name == "16") return PixelFormat::uint16;
  if (name == "half" || name == "f16") return PixelFormat::half;
  if (name == "float" || name == "float32" || name == "f32") return PixelFormat::float32;
  throw InvalidInput("unknown pixel format '" + name + "'; expected uint8, uint16, half or float");
}

void write_image(const fs::path& path, const ImageF& image, PixelFormat format, Overwrite overwrite) {
  require_consistent(image, path);
  const std::string ext = lower_extension(path);
  const bool integer = format == PixelFormat::uint8 || format == PixelFormat::uint16;
  if (ext == ".png" && !integer) throw InvalidInput(path.string() + ": PNG holds 8- or 16-bit integers; use .exr or .tif for half/float");
  if (ext == ".exr" && integer) throw InvalidInput(path.string() + ": EXR holds half or float; use .png or .tif for 8/16-bit");
  if ((ext == ".jpg" || ext == ".jpeg") && format != PixelFormat::uint8) throw InvalidInput(path.string() + ": JPEG holds 8-bit only");
  if ((ext == ".tif" || ext == ".tiff") && format == PixelFormat::half)
    throw InvalidInput(path.string() + ": furrow writes TIFF as uint8, uint16 or float; use .exr for half");
  const auto write = [&](codec::Sample stored, const void* data) {
    write_pixels(path, image.width, image.height, image.channels, image.color_space, stored, data, overwrite);
  };
  switch (format) {
    case PixelFormat::uint8: write(codec::Sample::u8, quantize<std::uint8_t>(image.pixels, 255.0f).data()); break;
    case PixelFormat::uint16: write(codec::Sample::u16, quantize<std::uint16_t>(image.pixels, 65535.0f).data()); break;
    case PixelFormat::half: write(codec::Sample::f16, image.pixels.data()); break;
    case PixelFormat::float32: write(codec::Sample::f32, image.pixels.data()); break;
  }
}

}  // namespace furrow
