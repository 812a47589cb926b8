// OpenEXR (scanline or tiled, one part), read and written with OpenEXR's C++ library, which reports
// through exceptions. One channel is written as Y, two as Y and A, three or four as R, G, B (and A).
#include "image_codecs.h"

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>

#include <exception>
#include <memory>
#include <string>

namespace furrow::codec {

namespace {

// The file's channels in image order: R, G, B (A) or Y (A) when present, else the file's order.
std::vector<std::string> image_channels(const Imf::Header& h, bool& all_half) {
  std::vector<std::string> names;
  all_half = true;
  for (auto it = h.channels().begin(); it != h.channels().end(); ++it) {
    names.emplace_back(it.name());
    if (it.channel().type != Imf::HALF) all_half = false;
  }
  const auto has = [&](const char* n) { return h.channels().findChannel(n) != nullptr; };
  if (has("R") && has("G") && has("B")) return has("A") ? std::vector<std::string>{"R", "G", "B", "A"} : std::vector<std::string>{"R", "G", "B"};
  if (has("Y")) return has("A") ? std::vector<std::string>{"Y", "A"} : std::vector<std::string>{"Y"};
  if (names.size() > 4) names.resize(4);
  return names;
}

Header header_of(const Imf::InputFile& in, std::vector<std::string>& names) {
  const Imath::Box2i dw = in.header().dataWindow();
  Header h;
  h.width = dw.max.x - dw.min.x + 1;
  h.height = dw.max.y - dw.min.y + 1;
  bool all_half = true;
  names = image_channels(in.header(), all_half);
  h.channels = static_cast<int>(names.size());
  h.stored = all_half ? Sample::f16 : Sample::f32;
  h.linear = true;
  if (h.channels == 0) throw Failure("OpenEXR: the file has no channels", true);
  return h;
}

}  // namespace

Header read_exr_header(const std::filesystem::path& path) {
  try {
    Imf::InputFile in(path.c_str());
    std::vector<std::string> names;
    return header_of(in, names);
  } catch (const Failure&) {
    throw;
  } catch (const std::exception& e) {
    throw Failure(std::string("OpenEXR: ") + e.what(), true);
  }
}

Decoded decode_exr(const std::filesystem::path& path) {
  std::unique_ptr<Imf::InputFile> in;
  Decoded d;
  std::vector<std::string> names;
  try {
    in = std::make_unique<Imf::InputFile>(path.c_str());
    d.header = header_of(*in, names);
  } catch (const Failure&) {
    throw;
  } catch (const std::exception& e) {
    throw Failure(std::string("OpenEXR: ") + e.what(), true);
  }
  try {
    const Imath::Box2i dw = in->header().dataWindow();
    const std::size_t W = static_cast<std::size_t>(d.header.width), C = names.size();
    d.sample = Sample::f32;
    d.floats.assign(W * static_cast<std::size_t>(d.header.height) * C, 0.0f);
    Imf::FrameBuffer fb;
    // The slices' base is where pixel (0, 0) of the data window's origin would lie.
    char* base = reinterpret_cast<char*>(d.floats.data()) -
                 (static_cast<std::ptrdiff_t>(dw.min.x) + static_cast<std::ptrdiff_t>(dw.min.y) * static_cast<std::ptrdiff_t>(W)) *
                     static_cast<std::ptrdiff_t>(C * sizeof(float));
    for (std::size_t c = 0; c < C; ++c)
      fb.insert(names[c], Imf::Slice(Imf::FLOAT, base + c * sizeof(float), C * sizeof(float), W * C * sizeof(float)));
    in->setFrameBuffer(fb);
    in->readPixels(dw.min.y, dw.max.y);
    if (!in->isComplete()) throw Failure("OpenEXR: the file is incomplete (cut short)", false);
  } catch (const Failure&) {
    throw;
  } catch (const std::exception& e) {
    throw Failure(std::string("OpenEXR: ") + e.what(), false);
  }
  return d;
}

void write_exr(const std::filesystem::path& path, int width, int height, int channels, Sample stored, const float* data) {
  static const char* const kNames[4][4] = {{"Y"}, {"Y", "A"}, {"R", "G", "B"}, {"R", "G", "B", "A"}};
  if (channels < 1 || channels > 4) throw Failure("EXR: furrow writes 1 to 4 channels, not " + std::to_string(channels), true);
  try {
    Imf::Header header(width, height);
    header.compression() = Imf::ZIP_COMPRESSION;
    const Imf::PixelType type = stored == Sample::f16 ? Imf::HALF : Imf::FLOAT;
    for (int c = 0; c < channels; ++c) header.channels().insert(kNames[channels - 1][c], Imf::Channel(type));
    const std::size_t n = static_cast<std::size_t>(width) * height * channels;
    std::vector<Imath::half> halves;
    if (type == Imf::HALF) {
      halves.resize(n);
      for (std::size_t i = 0; i < n; ++i) halves[i] = Imath::half(data[i]);
    }
    const std::size_t size = type == Imf::HALF ? sizeof(Imath::half) : sizeof(float);
    const char* base = type == Imf::HALF ? reinterpret_cast<const char*>(halves.data()) : reinterpret_cast<const char*>(data);
    Imf::FrameBuffer fb;
    for (int c = 0; c < channels; ++c)
      fb.insert(kNames[channels - 1][c], Imf::Slice(type, const_cast<char*>(base) + c * size, channels * size,
                                                    static_cast<std::size_t>(width) * channels * size));
    Imf::OutputFile out(path.c_str(), header);
    out.setFrameBuffer(fb);
    out.writePixels(height);
  } catch (const std::exception& e) {
    throw Failure(std::string("OpenEXR: ") + e.what() + " (disk full or I/O error)", false);
  }
}

}  // namespace furrow::codec
