// TIFF through libtiff, with error and warning handlers per open file (TIFFOpenExt, libtiff 4.5):
// libtiff's process-wide handlers print on stderr and are left alone.
#include "image_codecs.h"

#include <Imath/half.h>
#include <tiffio.h>

#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <memory>

namespace furrow::codec {

struct TiffMessages {
  char error[512] = {};
  bool failed = false;
};

namespace {

int on_tiff_error(TIFF*, void* user, const char* module, const char* format, va_list args) {
  auto* m = static_cast<TiffMessages*>(user);
  if (!m->failed) {
    char text[400];
    std::vsnprintf(text, sizeof text, format, args);
    std::snprintf(m->error, sizeof m->error, "%s%s%s", module ? module : "", module ? ": " : "", text);
  }
  m->failed = true;
  return 1;  // handled: the process-wide handler is not called
}

int on_tiff_warning(TIFF*, void*, const char*, const char*, va_list) { return 1; }  // unknown tags and the like

struct Tiff {
  TiffMessages messages;
  TIFF* tif = nullptr;
  Tiff(const std::filesystem::path& path, const char* mode) {
    std::unique_ptr<TIFFOpenOptions, void (*)(TIFFOpenOptions*)> opts(TIFFOpenOptionsAlloc(), TIFFOpenOptionsFree);
    TIFFOpenOptionsSetErrorHandlerExtR(opts.get(), on_tiff_error, &messages);
    TIFFOpenOptionsSetWarningHandlerExtR(opts.get(), on_tiff_warning, &messages);
    tif = TIFFOpenExt(path.c_str(), mode, opts.get());
  }
  ~Tiff() {
    if (tif) TIFFClose(tif);
  }
  std::string why(const char* otherwise) const {
    return std::string("libtiff: ") + (messages.error[0] ? messages.error : otherwise);
  }
};

struct Layout {
  Header header;
  bool direct = false;  // strips of contiguous 1-4 channel samples furrow reads as they are
  bool alpha = false;   // for the RGBA fallback
};

Layout layout(const std::filesystem::path& path, Tiff& t) {
  if (!t.tif) throw Failure(t.why("cannot open the file"), true);
  std::uint32_t w = 0, h = 0;
  std::uint16_t spp = 1, bits = 1, format = SAMPLEFORMAT_UINT, photometric = PHOTOMETRIC_MINISBLACK,
                planar = PLANARCONFIG_CONTIG, extra_count = 0;
  std::uint16_t* extra = nullptr;
  if (!TIFFGetField(t.tif, TIFFTAG_IMAGEWIDTH, &w) || !TIFFGetField(t.tif, TIFFTAG_IMAGELENGTH, &h))
    throw Failure(t.why("no image size"), true);
  TIFFGetFieldDefaulted(t.tif, TIFFTAG_SAMPLESPERPIXEL, &spp);
  TIFFGetFieldDefaulted(t.tif, TIFFTAG_BITSPERSAMPLE, &bits);
  TIFFGetFieldDefaulted(t.tif, TIFFTAG_SAMPLEFORMAT, &format);
  TIFFGetFieldDefaulted(t.tif, TIFFTAG_PLANARCONFIG, &planar);
  TIFFGetFieldDefaulted(t.tif, TIFFTAG_EXTRASAMPLES, &extra_count, &extra);
  if (!TIFFGetField(t.tif, TIFFTAG_PHOTOMETRIC, &photometric)) photometric = spp >= 3 ? PHOTOMETRIC_RGB : PHOTOMETRIC_MINISBLACK;
  if (t.messages.failed) throw Failure(t.why("bad header"), true);
  Layout l;
  l.header.width = static_cast<int>(w);
  l.header.height = static_cast<int>(h);
  const bool uint8 = bits == 8 && format == SAMPLEFORMAT_UINT, uint16 = bits == 16 && format == SAMPLEFORMAT_UINT;
  const bool f16 = bits == 16 && format == SAMPLEFORMAT_IEEEFP, f32 = bits == 32 && format == SAMPLEFORMAT_IEEEFP;
  l.direct = !TIFFIsTiled(t.tif) && planar == PLANARCONFIG_CONTIG && spp >= 1 && spp <= 4 &&
             (photometric == PHOTOMETRIC_MINISBLACK || photometric == PHOTOMETRIC_RGB) && (uint8 || uint16 || f16 || f32) &&
             (photometric == PHOTOMETRIC_RGB ? spp >= 3 : spp <= 2);
  if (l.direct) {
    l.header.channels = spp;
    l.header.stored = uint8 ? Sample::u8 : uint16 ? Sample::u16 : f16 ? Sample::f16 : Sample::f32;
  } else {
    // Palettes, bilevel, YCbCr, CMYK, tiles, separate planes: libtiff's RGBA reader, 8 bits.
    if (bits > 16 || format == SAMPLEFORMAT_IEEEFP)
      throw Failure("libtiff: " + std::to_string(bits) + "-bit samples in this layout are not supported (" +
                        path.filename().string() + ")",
                    true);
    l.alpha = extra_count > 0;
    l.header.channels = l.alpha ? 4 : 3;
    l.header.stored = Sample::u8;
  }
  return l;
}

}  // namespace

Header read_tiff_header(const std::filesystem::path& path) {
  Tiff t(path, "r");
  return layout(path, t).header;
}

Decoded decode_tiff(const std::filesystem::path& path) {
  Tiff t(path, "r");
  const Layout l = layout(path, t);
  Decoded d;
  d.header = l.header;
  const std::size_t W = static_cast<std::size_t>(l.header.width), H = static_cast<std::size_t>(l.header.height);
  const std::size_t n = W * H * static_cast<std::size_t>(l.header.channels);
  if (!l.direct) {
    std::vector<std::uint32_t> raster(W * H);
    if (!TIFFReadRGBAImageOriented(t.tif, static_cast<std::uint32_t>(W), static_cast<std::uint32_t>(H), raster.data(),
                                   ORIENTATION_TOPLEFT, 0) ||
        t.messages.failed)
      throw Failure(t.why("cannot decode the pixels"), false);
    d.sample = Sample::u8;
    d.bytes.resize(n);
    const int c = l.header.channels;
    for (std::size_t i = 0; i < W * H; ++i) {
      const std::uint32_t p = raster[i];
      d.bytes[i * c] = static_cast<std::uint8_t>(TIFFGetR(p));
      d.bytes[i * c + 1] = static_cast<std::uint8_t>(TIFFGetG(p));
      d.bytes[i * c + 2] = static_cast<std::uint8_t>(TIFFGetB(p));
      if (c == 4) d.bytes[i * c + 3] = static_cast<std::uint8_t>(TIFFGetA(p));
    }
    return d;
  }
  const std::size_t size = l.header.stored == Sample::u8 ? 1 : l.header.stored == Sample::f32 ? 4 : 2;
  const std::size_t row_bytes = W * static_cast<std::size_t>(l.header.channels) * size;
  if (static_cast<std::size_t>(TIFFScanlineSize64(t.tif)) != row_bytes) throw Failure(t.why("unexpected row size"), true);
  std::vector<std::uint8_t> raw(row_bytes * H);
  for (std::size_t y = 0; y < H; ++y) {
    if (TIFFReadScanline(t.tif, raw.data() + y * row_bytes, static_cast<std::uint32_t>(y), 0) < 0 || t.messages.failed)
      throw Failure(t.why("cannot read a row"), false);
  }
  if (l.header.stored == Sample::u8 || l.header.stored == Sample::u16) {
    d.sample = l.header.stored;
    d.bytes = std::move(raw);
  } else {
    d.sample = Sample::f32;
    d.floats.resize(n);
    if (l.header.stored == Sample::f32) {
      std::memcpy(d.floats.data(), raw.data(), n * 4);
    } else {
      for (std::size_t i = 0; i < n; ++i) {
        Imath::half h;
        std::uint16_t bits;
        std::memcpy(&bits, raw.data() + 2 * i, 2);
        h.setBits(bits);
        d.floats[i] = static_cast<float>(h);
      }
    }
  }
  return d;
}

void write_tiff(const std::filesystem::path& path, int width, int height, int channels, Sample sample, const void* data) {
  if (channels < 1 || channels > 4) throw Failure("TIFF: furrow writes 1 to 4 channels, not " + std::to_string(channels), true);
  if (sample == Sample::f16) throw Failure("TIFF: furrow writes uint8, uint16 or float samples", true);
  Tiff t(path, "w");
  if (!t.tif) throw Failure(t.why("cannot create the file"), false);
  const std::uint16_t bits = sample == Sample::u8 ? 8 : sample == Sample::u16 ? 16 : 32;
  TIFFSetField(t.tif, TIFFTAG_IMAGEWIDTH, static_cast<std::uint32_t>(width));
  TIFFSetField(t.tif, TIFFTAG_IMAGELENGTH, static_cast<std::uint32_t>(height));
  TIFFSetField(t.tif, TIFFTAG_SAMPLESPERPIXEL, static_cast<std::uint16_t>(channels));
  TIFFSetField(t.tif, TIFFTAG_BITSPERSAMPLE, bits);
  TIFFSetField(t.tif, TIFFTAG_SAMPLEFORMAT, static_cast<std::uint16_t>(sample == Sample::f32 ? SAMPLEFORMAT_IEEEFP : SAMPLEFORMAT_UINT));
  TIFFSetField(t.tif, TIFFTAG_PHOTOMETRIC, static_cast<std::uint16_t>(channels >= 3 ? PHOTOMETRIC_RGB : PHOTOMETRIC_MINISBLACK));
  TIFFSetField(t.tif, TIFFTAG_PLANARCONFIG, static_cast<std::uint16_t>(PLANARCONFIG_CONTIG));
  TIFFSetField(t.tif, TIFFTAG_ORIENTATION, static_cast<std::uint16_t>(ORIENTATION_TOPLEFT));
  TIFFSetField(t.tif, TIFFTAG_COMPRESSION, static_cast<std::uint16_t>(COMPRESSION_ADOBE_DEFLATE));
  if (channels == 2 || channels == 4) {
    const std::uint16_t extra[1] = {EXTRASAMPLE_UNASSALPHA};  // alpha as given, not premultiplied
    TIFFSetField(t.tif, TIFFTAG_EXTRASAMPLES, static_cast<std::uint16_t>(1), extra);
  }
  TIFFSetField(t.tif, TIFFTAG_ROWSPERSTRIP, TIFFDefaultStripSize(t.tif, 0));
  const std::size_t row_bytes = static_cast<std::size_t>(width) * channels * (bits / 8);
  for (int y = 0; y < height; ++y) {
    auto* row = const_cast<std::uint8_t*>(static_cast<const std::uint8_t*>(data) + static_cast<std::size_t>(y) * row_bytes);
    if (TIFFWriteScanline(t.tif, row, static_cast<std::uint32_t>(y), 0) < 0 || t.messages.failed)
      throw Failure(t.why("cannot write a row (disk full or I/O error)"), false);
  }
  if (!TIFFFlush(t.tif) || t.messages.failed) throw Failure(t.why("cannot finish the file (disk full or I/O error)"), false);
}

}  // namespace furrow::codec
