#include <furrow/core/error.h>
#include <furrow/io/image_io.h>

#include <OpenImageIO/imageio.h>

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

}  // namespace furrow
