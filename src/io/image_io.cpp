#include <furrow/core/error.h>
#include <furrow/io/image_io.h>

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <vector>

namespace furrow {

void write_image(const std::filesystem::path& path, const Image8& image, Overwrite overwrite) {
  require(image.height > 0 && image.width > 0 && image.channels > 0, "cannot write an empty image to " + path.string());
  require(image.pixels.size() == static_cast<std::size_t>(image.height) * image.width * image.channels,
          "image for " + path.string() + " has " + std::to_string(image.pixels.size()) + " values for " +
              std::to_string(image.height) + " x " + std::to_string(image.width) + " x " + std::to_string(image.channels));
  check_output_path(path, overwrite);
  const std::filesystem::path tmp = temporary_sibling(path);
  auto out = OIIO::ImageOutput::create(path.string());
  if (!out) throw IoError("cannot write " + path.string() + ": no image format for this extension");
  OIIO::ImageSpec spec(image.width, image.height, image.channels, OIIO::TypeDesc::UINT8);
  spec.attribute("oiio:ColorSpace", image.color_space == ColorSpace::srgb ? "sRGB" : "Linear");
  if (!out->open(tmp.string(), spec) || !out->write_image(OIIO::TypeDesc::UINT8, image.pixels.data()) ||
      !out->close()) {
    const std::string msg = out->geterror();
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw IoError("cannot write " + path.string() + ": " + msg);
  }
  if (overwrite == Overwrite::forbid && std::filesystem::exists(path)) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw IoError(path.string() + " already exists; pass --force to overwrite it");
  }
  commit_temporary(tmp, path);
}

Image8 read_image8(const std::filesystem::path& path) {
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) throw IoError("cannot read image " + path.string() + ": " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  Image8 image(spec.height, spec.width, spec.nchannels, ColorSpace::srgb);
  const std::string cs = spec.get_string_attribute("oiio:ColorSpace");
  if (cs == "Linear" || cs == "linear") image.color_space = ColorSpace::linear;
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT8, image.pixels.data())) {
    throw IoError("cannot read image " + path.string() + ": " + in->geterror());
  }
  in->close();
  return image;
}

ImageFileF read_image_float(const std::filesystem::path& path) {
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) throw IoError("cannot read image " + path.string() + ": " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  ImageFileF file;
  file.floating_point = spec.format.is_floating_point();
  file.image = ImageF(spec.height, spec.width, spec.nchannels, ColorSpace::srgb);
  const std::string cs = spec.get_string_attribute("oiio:ColorSpace");
  if (file.floating_point || cs == "Linear" || cs == "linear") file.image.color_space = ColorSpace::linear;
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, file.image.pixels.data())) {
    throw IoError("cannot read image " + path.string() + ": " + in->geterror());
  }
  in->close();
  return file;
}

PixelFormat parse_pixel_format(const std::string& name) {
  if (name == "uint8" || name == "8") return PixelFormat::uint8;
  if (name == "uint16" || name == "16") return PixelFormat::uint16;
  if (name == "half" || name == "f16") return PixelFormat::half;
  if (name == "float" || name == "float32" || name == "f32") return PixelFormat::float32;
  throw InvalidInput("unknown pixel format '" + name + "'; expected uint8, uint16, half or float");
}

namespace {

const char* color_space_name(ColorSpace c) {
  switch (c) {
    case ColorSpace::srgb: return "sRGB";
    case ColorSpace::linear: return "Linear";
    case ColorSpace::data: return "Raw";
  }
  return "Raw";
}

std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

}  // namespace

ImageF read_image(const std::filesystem::path& path, ColorSpace color_space, PixelFormat* format) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw IoError(path.string() + " is a directory; expected an image");
  if (!std::filesystem::exists(path, ec)) throw IoError("cannot read image " + path.string() + ": no such file");
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) throw IoError("cannot read image " + path.string() + ": " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) throw IoError(path.string() + " has no pixels");
  ImageF image(spec.height, spec.width, spec.nchannels, color_space);
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, image.pixels.data())) {
    throw IoError("cannot read image " + path.string() + ": " + in->geterror());
  }
  if (format) {
    const auto base = spec.format.basetype;
    *format = base == OIIO::TypeDesc::UINT8    ? PixelFormat::uint8
              : base == OIIO::TypeDesc::HALF   ? PixelFormat::half
              : base == OIIO::TypeDesc::FLOAT || base == OIIO::TypeDesc::DOUBLE ? PixelFormat::float32
                                                                                : PixelFormat::uint16;
  }
  in->close();
  return image;
}

void write_image(const std::filesystem::path& path, const ImageF& image, PixelFormat format, Overwrite overwrite) {
  require(image.height > 0 && image.width > 0 && image.channels > 0, "cannot write an empty image to " + path.string());
  require(image.pixels.size() == static_cast<std::size_t>(image.height) * image.width * image.channels,
          "image for " + path.string() + " has an inconsistent pixel count");
  const std::string ext = lower_extension(path);
  const bool integer = format == PixelFormat::uint8 || format == PixelFormat::uint16;
  if (ext == ".png" && !integer) throw InvalidInput(path.string() + ": PNG holds 8- or 16-bit integers; use .exr or .tif for half/float");
  if (ext == ".exr" && integer) throw InvalidInput(path.string() + ": EXR holds half or float; use .png or .tif for 8/16-bit");
  if (ext == ".jpg" && format != PixelFormat::uint8) throw InvalidInput(path.string() + ": JPEG holds 8-bit only");
  check_output_path(path, overwrite);
  auto out = OIIO::ImageOutput::create(path.string());
  if (!out) throw IoError("cannot write " + path.string() + ": no image format for this extension");

  OIIO::TypeDesc type = OIIO::TypeDesc::FLOAT;
  std::vector<std::uint8_t> u8;
  std::vector<std::uint16_t> u16;
  const void* data = image.pixels.data();
  switch (format) {
    case PixelFormat::uint8:
      type = OIIO::TypeDesc::UINT8;
      u8.resize(image.pixels.size());
      for (std::size_t i = 0; i < u8.size(); ++i) {
        const float v = std::isnan(image.pixels[i]) ? 0.0f : std::clamp(image.pixels[i], 0.0f, 1.0f);
        u8[i] = static_cast<std::uint8_t>(v * 255.0f + 0.5f);
      }
      data = u8.data();
      break;
    case PixelFormat::uint16:
      type = OIIO::TypeDesc::UINT16;
      u16.resize(image.pixels.size());
      for (std::size_t i = 0; i < u16.size(); ++i) {
        const float v = std::isnan(image.pixels[i]) ? 0.0f : std::clamp(image.pixels[i], 0.0f, 1.0f);
        u16[i] = static_cast<std::uint16_t>(v * 65535.0f + 0.5f);
      }
      data = u16.data();
      break;
    case PixelFormat::half: type = OIIO::TypeDesc::HALF; break;
    case PixelFormat::float32: type = OIIO::TypeDesc::FLOAT; break;
  }
  OIIO::ImageSpec spec(image.width, image.height, image.channels, type);
  spec.attribute("oiio:ColorSpace", color_space_name(image.color_space));
  if (ext == ".exr") spec.attribute("compression", "zip");
  const std::filesystem::path tmp = temporary_sibling(path);
  const OIIO::TypeDesc in_type = integer ? type : OIIO::TypeDesc::FLOAT;
  if (!out->open(tmp.string(), spec) || !out->write_image(in_type, data) || !out->close()) {
    const std::string msg = out->geterror();
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw IoError("cannot write " + path.string() + ": " + msg);
  }
  if (overwrite == Overwrite::forbid && std::filesystem::exists(path)) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw IoError(path.string() + " already exists; pass --force to overwrite it");
  }
  commit_temporary(tmp, path);
}

}  // namespace furrow
