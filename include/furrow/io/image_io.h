#pragma once
/// \file
/// Image files: PNG (libpng), JPEG (libjpeg), TIFF (libtiff) and OpenEXR read and written; Radiance
/// .hdr and binary PNM (P5, P6) read. A file's format is found by its first bytes when read and by
/// its extension when written. The codecs' errors become exceptions; nothing is printed and nothing
/// process-wide is changed, so reads run in parallel. The file's bytes are kept
/// as they are: an 8-bit sRGB PNG reads back as the same bytes with color_space srgb, and alpha is
/// neither multiplied in on reading nor divided out on writing.

#include <furrow/core/atomic_file.h>
#include <furrow/core/image.h>

#include <filesystem>
#include <string>

namespace furrow {

/// Writes an 8-bit image (format from the extension: .png, .tif, .jpg, ...). Temporary file, then
/// rename. \throws InvalidInput for an empty or inconsistent image; IoError if it cannot be written.
void write_image(const std::filesystem::path& path, const Image8& image, Overwrite overwrite = Overwrite::forbid);

/// Reads any image of the formats above as 8-bit channels (16-bit and float values rounded). The colour space is srgb unless the file
/// says linear. \throws IoError if the file is missing or cannot be opened; InvalidInput if it
/// is not a readable image (empty, truncated, corrupt).
Image8 read_image8(const std::filesystem::path& path);

/// An image file's pixels as float32, and whether the file stores floating-point values.
struct ImageFileF {
  ImageF image;                 ///< H x W x C as in the file
  bool floating_point = false;  ///< true for half/float/double files (EXR, float TIFF, HDR)
};

/// Reads any image of the formats above as float32: integer formats scaled to [0, 1] (value / max, so
/// 8-bit 255 and 16-bit 65535 read as 1), floating-point formats as stored. The colour space is linear for
/// floating-point files and for files that say linear, else srgb; values are never colour-converted.
/// \throws IoError if the file is missing or cannot be opened; InvalidInput if it
/// is not a readable image (empty, truncated, corrupt).
ImageFileF read_image_float(const std::filesystem::path& path);

/// How pixel values are stored in a file.
enum class PixelFormat { uint8, uint16, half, float32 };

/// Parses "uint8", "uint16", "half", "float" (also "8", "16", "f16", "f32"). \throws InvalidInput.
PixelFormat parse_pixel_format(const std::string& name);

/// An image file's size, channel count and storage format, from its header alone.
struct ImageInfo {
  Index width = 0, height = 0, channels = 0;
  PixelFormat format = PixelFormat::uint8;
};

/// Opens the file and reads its header only (fast: for checking inputs before a long job).
/// \throws IoError / InvalidInput as read_image.
ImageInfo read_image_info(const std::filesystem::path& path);

/// Reads an image as float32 keeping its precision: 8- and 16-bit integers scaled to [0, 1]
/// (value / 255, value / 65535), half and float as stored. `color_space` is what the caller declares
/// the values to be (an identity manifest says so); it is not guessed. `format` receives the file's
/// storage format when given. \throws IoError if the file is missing or cannot be opened;
/// InvalidInput if it is not a readable image (empty, truncated, corrupt).
ImageF read_image(const std::filesystem::path& path, ColorSpace color_space, PixelFormat* format = nullptr);

/// Writes a float image in `format`: PNG takes uint8/uint16, EXR half/float, TIFF uint8/uint16/float. Integer formats
/// clamp to [0, 1] and round to nearest (x * 255 + 0.5); values are written as they are, never
/// colour-converted (convert with to_srgb / to_linear first). Temporary file, then rename.
/// \throws InvalidInput for an empty image or a format the file type cannot hold; IoError on failure.
void write_image(const std::filesystem::path& path, const ImageF& image, PixelFormat format,
                 Overwrite overwrite = Overwrite::forbid);

}  // namespace furrow
