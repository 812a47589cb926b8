#pragma once
/// \file
/// Image files through OpenImageIO. The file's bytes are kept as they are: an 8-bit sRGB PNG reads
/// back as the same bytes with color_space srgb.

#include <furrow/core/atomic_file.h>
#include <furrow/core/image.h>

#include <filesystem>

namespace furrow {

/// Writes an 8-bit image (format from the extension: .png, .tif, .jpg, ...). Temporary file, then
/// rename. \throws InvalidInput for an empty or inconsistent image; IoError if it cannot be written.
void write_image(const std::filesystem::path& path, const Image8& image, Overwrite overwrite = Overwrite::forbid);

/// Reads any image OpenImageIO can open as 8-bit channels. The colour space is srgb unless the file
/// says linear. \throws IoError if it cannot be read.
Image8 read_image8(const std::filesystem::path& path);

}  // namespace furrow
