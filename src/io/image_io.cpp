#include <furrow/core/error.h>
#include <furrow/io/image_io.h>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <memory>
#include <vector>

namespace furrow {
namespace fs = std::filesystem;

namespace {

const char* color_space_name(ColorSpace c) {
  switch (c) {
    case ColorSpace::srgb: return "sRGB";
    case ColorSpace::linear: return "Linear";
    case ColorSpace::data: return "Raw";
  }
  return "Raw";
}

std::string lower_extension(const fs::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// An image file opened for reading, with its spec checked. The one place files are opened.
struct OpenedImage {
  std::unique_ptr<OIIO::ImageInput> in;
  const OIIO::ImageSpec& spec() const { return in->spec(); }
  bool says_linear() const {
    const std::string cs = spec().get_string_attribute("oiio:ColorSpace");
    return cs == "Linear" || cs == "linear";
  }
  PixelFormat format() const {
    const auto base = spec().format.basetype;
    if (base == OIIO::TypeDesc::UINT8) return PixelFormat::uint8;
    if (base == OIIO::TypeDesc::HALF) return PixelFormat::half;
    if (base == OIIO::TypeDesc::FLOAT || base == OIIO::TypeDesc::DOUBLE) return PixelFormat::float32;
    return PixelFormat::uint16;
  }
  void read(const fs::path& path, OIIO::TypeDesc type, void* data);
};

// OpenImageIO's messages can span lines; the CLI prints one.
std::string one_line(std::string m) {
  std::replace(m.begin(), m.end(), '\n', ' ');
  while (!m.empty() && m.back() == ' ') m.pop_back();
  return m;
}

// libpng reports a corrupt file on stderr itself ("libpng error: ...") before OpenImageIO returns the
// same text as an error. While an image is read, stderr goes to a temporary file; what was written
// there is passed on if the read succeeds (warnings) and dropped if it fails (the exception says it).
// fd 2 belongs to the whole process: one capture at a time, or two overlapping captures would leave
// it pointing at one of their temporary files for good (found by `furrow dataset --jobs 3`, which lost
// its later messages). Reads in parallel threads therefore wait for each other here.
std::mutex& stderr_capture_mutex() {
  static std::mutex m;
  return m;
}

class StderrCapture {
public:
  StderrCapture() : lock_(stderr_capture_mutex()) {
    std::fflush(stderr);
    file_ = std::tmpfile();
    if (!file_) return;
    saved_ = ::dup(2);
    if (saved_ < 0 || ::dup2(::fileno(file_), 2) < 0) restore();
  }
  ~StderrCapture() { finish(true); }
  StderrCapture(const StderrCapture&) = delete;
  StderrCapture& operator=(const StderrCapture&) = delete;
  void finish(bool pass_on) {
    if (!file_) return;
    std::fflush(stderr);
    restore();
    if (pass_on) {
      std::rewind(file_);
      char buf[4096];
      for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, file_)) > 0;) std::fwrite(buf, 1, n, stderr);
    }
    std::fclose(file_);
    file_ = nullptr;
    if (lock_.owns_lock()) lock_.unlock();
  }

private:
  void restore() {
    if (saved_ >= 0) {
      ::dup2(saved_, 2);
      ::close(saved_);
      saved_ = -1;
    }
  }
  std::unique_lock<std::mutex> lock_;
  std::FILE* file_ = nullptr;
  int saved_ = -1;
};

// Whether the file can be opened for reading at all (permissions, I/O) as opposed to being unreadable
// as an image.
bool readable(const fs::path& path) {
  std::ifstream probe(path, std::ios::binary);
  return static_cast<bool>(probe);
}

void OpenedImage::read(const fs::path& path, OIIO::TypeDesc type, void* data) {
  StderrCapture capture;
  // libtiff reports missing strips of a cut file as an error but OpenImageIO's read still succeeds
  // (filling zeros): an error left behind after a "successful" read is a failed read.
  if (!in->read_image(0, 0, 0, spec().nchannels, type, data) || in->has_error()) {
    capture.finish(false);
    // The file opened and its header parsed: failing now means its pixel data is cut or corrupt.
    throw InvalidInput(path.string() + ": the image's pixel data is truncated or corrupt (" + one_line(in->geterror()) +
                       ")");
  }
  in->close();
}

OpenedImage open_image(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw IoError(path.string() + " is a directory; expected an image");
  if (!fs::exists(path, ec)) throw IoError("cannot read image " + path.string() + ": no such file");
  if (!readable(path)) throw IoError("cannot read image " + path.string() + ": " + std::strerror(errno));
  StderrCapture capture;
  OpenedImage img{OIIO::ImageInput::open(path.string())};
  if (!img.in) {
    capture.finish(false);
    // A file we can read that no image reader accepts: empty, truncated in its header, or not an image.
    throw InvalidInput(path.string() + " is not a readable image (empty, truncated or not an image file: " +
                       one_line(OIIO::geterror()) + ")");
  }
  capture.finish(true);
  if (img.spec().width <= 0 || img.spec().height <= 0 || img.spec().nchannels <= 0) {
    throw InvalidInput(path.string() + " has no pixels");
  }
  return img;
}

// Writes pixels given as `data_type` into a file storing `file_type` (OpenImageIO converts, e.g. float ->
// half), through a temporary sibling renamed into place. The one place image files are written.
void write_pixels(const fs::path& path, Index width, Index height, Index channels, ColorSpace space,
                  OIIO::TypeDesc file_type, OIIO::TypeDesc data_type, const void* data, Overwrite overwrite) {
  check_output_path(path, overwrite);
  auto out = OIIO::ImageOutput::create(path.string());
  if (!out) throw IoError("cannot write " + path.string() + ": no image format for this extension");
  OIIO::ImageSpec spec(width, height, channels, file_type);
  spec.attribute("oiio:ColorSpace", color_space_name(space));
  const std::string ext = lower_extension(path);
  if (ext == ".exr") spec.attribute("compression", "zip");
  // OpenImageIO stamps EXR and TIFF files with the current time (capDate / DateTime) unless the spec
  // says otherwise; an empty DateTime writes none, so the same pixels give the same bytes.
  spec.attribute("DateTime", "");
  if ((ext == ".png" || ext == ".jpg" || ext == ".jpeg") && out->supports("ioproxy")) {
    // Encode in memory, then write the bytes through a checked stream: OpenImageIO's PNG and JPEG
    // writers do not report a failed write, so a full disk would leave a truncated image behind.
    // (Not TIFF: libtiff reads back what it wrote, which an output-only proxy cannot serve.)
    std::vector<unsigned char> bytes;
    OIIO::Filesystem::IOVecOutput memory(bytes);
    if (!out->set_ioproxy(&memory) || !out->open(path.string(), spec) || !out->write_image(data_type, data) ||
        !out->close()) {
      throw IoError("cannot write " + path.string() + ": " + one_line(out->geterror()));
    }
    write_file_atomically(path, overwrite, [&](std::ostream& o) {
      o.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    });
    return;
  }
  const fs::path tmp = temporary_sibling(path);
  const auto fail = [&](const std::string& why) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw IoError("cannot write " + path.string() + ": " + why);
  };
  // TIFF (libtiff) and EXR (OpenEXR) check their own writes and report a full disk as an error.
  if (!out->open(tmp.string(), spec) || !out->write_image(data_type, data) || !out->close()) {
    fail(one_line(out->geterror()) + " (disk full or I/O error)");
  }
  if (overwrite == Overwrite::forbid && fs::exists(path)) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw IoError(path.string() + " already exists; pass --force to overwrite it");
  }
  commit_temporary(tmp, path);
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
  write_pixels(path, image.width, image.height, image.channels, image.color_space, OIIO::TypeDesc::UINT8,
               OIIO::TypeDesc::UINT8, image.pixels.data(), overwrite);
}

Image8 read_image8(const fs::path& path) {
  OpenedImage in = open_image(path);
  Image8 image(in.spec().height, in.spec().width, in.spec().nchannels, in.says_linear() ? ColorSpace::linear : ColorSpace::srgb);
  in.read(path, OIIO::TypeDesc::UINT8, image.pixels.data());
  return image;
}

ImageInfo read_image_info(const fs::path& path) {
  OpenedImage in = open_image(path);
  ImageInfo info{in.spec().width, in.spec().height, in.spec().nchannels, in.format()};
  in.in->close();
  return info;
}

ImageF read_image(const fs::path& path, ColorSpace color_space, PixelFormat* format) {
  OpenedImage in = open_image(path);
  ImageF image(in.spec().height, in.spec().width, in.spec().nchannels, color_space);
  if (format) *format = in.format();
  in.read(path, OIIO::TypeDesc::FLOAT, image.pixels.data());
  return image;
}

ImageFileF read_image_float(const fs::path& path) {
  OpenedImage in = open_image(path);
  ImageFileF file;
  file.floating_point = in.spec().format.is_floating_point();
  const ColorSpace space = file.floating_point || in.says_linear() ? ColorSpace::linear : ColorSpace::srgb;
  file.image = ImageF(in.spec().height, in.spec().width, in.spec().nchannels, space);
  in.read(path, OIIO::TypeDesc::FLOAT, file.image.pixels.data());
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
  const auto write = [&](OIIO::TypeDesc file_type, OIIO::TypeDesc data_type, const void* data) {
    write_pixels(path, image.width, image.height, image.channels, image.color_space, file_type, data_type, data, overwrite);
  };
  switch (format) {
    case PixelFormat::uint8:
      write(OIIO::TypeDesc::UINT8, OIIO::TypeDesc::UINT8, quantize<std::uint8_t>(image.pixels, 255.0f).data());
      break;
    case PixelFormat::uint16:
      write(OIIO::TypeDesc::UINT16, OIIO::TypeDesc::UINT16, quantize<std::uint16_t>(image.pixels, 65535.0f).data());
      break;
    case PixelFormat::half: write(OIIO::TypeDesc::HALF, OIIO::TypeDesc::FLOAT, image.pixels.data()); break;
    case PixelFormat::float32: write(OIIO::TypeDesc::FLOAT, OIIO::TypeDesc::FLOAT, image.pixels.data()); break;
  }
}

}  // namespace furrow
