#include <furrow/core/error.h>
#include <furrow/io/image_io.h>

#include "support/test_data.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

namespace furrow {
namespace {

ImageF ramp(Index h, Index w, Index c, ColorSpace space) {
  ImageF img(h, w, c, space);
  for (std::size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = static_cast<float>(i % 997) / 996.0f;
  return img;
}

TEST(ImageIo, FormatsKeepTheirPrecision) {
  test::TempDir tmp;
  const ImageF img = ramp(17, 23, 3, ColorSpace::srgb);
  struct Case {
    const char* name;
    PixelFormat format;
    float tol;
  };
  for (const Case c : {Case{"a.png", PixelFormat::uint8, 0.5f / 255}, Case{"b.png", PixelFormat::uint16, 0.5f / 65535},
                       Case{"c.tif", PixelFormat::uint8, 0.5f / 255}, Case{"d.tif", PixelFormat::uint16, 0.5f / 65535},
                       Case{"e.exr", PixelFormat::half, 5e-4f}, Case{"f.exr", PixelFormat::float32, 0.0f},
                       Case{"g.tif", PixelFormat::float32, 0.0f}}) {
    write_image(tmp / c.name, img, c.format);
    PixelFormat read_format;
    const ImageF back = read_image(tmp / c.name, ColorSpace::srgb, &read_format);
    EXPECT_EQ(read_format, c.format) << c.name;
    ASSERT_EQ(back.width, 23);
    ASSERT_EQ(back.height, 17);
    ASSERT_EQ(back.channels, 3);
    float worst = 0;
    for (std::size_t i = 0; i < img.pixels.size(); ++i) worst = std::max(worst, std::abs(back.pixels[i] - img.pixels[i]));
    EXPECT_LE(worst, c.tol + 1e-7f) << c.name;
  }
}

TEST(ImageIo, SixteenBitTiffKeepsEveryCode) {
  test::TempDir tmp;
  ImageF img(256, 256, 1, ColorSpace::data);
  for (std::size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = static_cast<float>(i) / 65535.0f;
  write_image(tmp / "d.tif", img, PixelFormat::uint16);
  const ImageF back = read_image(tmp / "d.tif", ColorSpace::data);
  for (std::size_t i = 0; i < img.pixels.size(); ++i) {
    ASSERT_EQ(static_cast<int>(back.pixels[i] * 65535.0f + 0.5f), static_cast<int>(i));
  }
}

TEST(ImageIo, DeclaredColourSpaceIsKeptAndNothingIsConverted) {
  test::TempDir tmp;
  const ImageF img = ramp(4, 4, 1, ColorSpace::data);
  write_image(tmp / "m.exr", img, PixelFormat::float32);
  EXPECT_EQ(read_image(tmp / "m.exr", ColorSpace::data).color_space, ColorSpace::data);
  EXPECT_EQ(read_image(tmp / "m.exr", ColorSpace::data).pixels, img.pixels);
}

TEST(ImageIo, BadCombinationsAndMissingFiles) {
  test::TempDir tmp;
  const ImageF img = ramp(4, 4, 3, ColorSpace::srgb);
  EXPECT_THROW(write_image(tmp / "a.png", img, PixelFormat::float32), InvalidInput);
  EXPECT_THROW(write_image(tmp / "a.exr", img, PixelFormat::uint8), InvalidInput);
  EXPECT_THROW(write_image(tmp / "a.png", ImageF{}, PixelFormat::uint8), InvalidInput);
  EXPECT_THROW(read_image(tmp / "none.png", ColorSpace::srgb), IoError);
  test::write_text(tmp / "junk.png", "not an image");  // a file that is there but is no image: bad input
  EXPECT_THROW(read_image(tmp / "junk.png", ColorSpace::srgb), InvalidInput);
  write_image(tmp / "a.png", img, PixelFormat::uint8);
  EXPECT_THROW(write_image(tmp / "a.png", img, PixelFormat::uint8), IoError) << "no overwrite without permission";
  EXPECT_NO_THROW(write_image(tmp / "a.png", img, PixelFormat::uint8, Overwrite::allow));
  EXPECT_EQ(parse_pixel_format("half"), PixelFormat::half);
  EXPECT_THROW(parse_pixel_format("int7"), InvalidInput);
}

TEST(ImageIo, TruncatedAndEmptyFilesAreInvalidInputNamingTheFile) {
  test::TempDir tmp;
  const ImageF img = ramp(64, 64, 3, ColorSpace::data);
  for (const char* name : {"t.png", "t.exr", "t.tif"}) {
    const auto p = tmp / name;
    write_image(p, img, std::string(name) == "t.png" ? PixelFormat::uint8 : PixelFormat::float32);
    const auto full = std::filesystem::file_size(p);
    for (const auto keep : {full / 2, std::uintmax_t{20}, std::uintmax_t{0}}) {
      std::filesystem::resize_file(p, keep);
      try {
        read_image(p, ColorSpace::data);
        ADD_FAILURE() << name << " cut to " << keep << " of " << full << " bytes was read";
      } catch (const InvalidInput& e) {
        EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
      } catch (const std::exception& e) {
        ADD_FAILURE() << name << " cut to " << keep << " bytes: not InvalidInput: " << e.what();
      }
      write_image(p, img, std::string(name) == "t.png" ? PixelFormat::uint8 : PixelFormat::float32, Overwrite::allow);
    }
  }
  // A directory, or a file that cannot be opened, stays an I/O error.
  EXPECT_THROW(read_image(tmp.path(), ColorSpace::data), IoError);
}

TEST(ImageIo, RealScanTexturesRead) {
  PixelFormat f;
  const ImageF disp = read_image(test::data_path("lee-perry-smith/Infinite-Level_02_Disp_NoSmoothUV-4096.jpg"),
                                 ColorSpace::data, &f);
  EXPECT_EQ(disp.width, 4096);
  EXPECT_EQ(f, PixelFormat::uint8);
  const ImageF albedo = read_image(test::data_path("lee-perry-smith/Map-COL.jpg"), ColorSpace::srgb);
  EXPECT_EQ(albedo.channels, 3);
}

TEST(ImageIo, SamePixelsGiveTheSameBytesWhateverTheTime) {
  // OpenImageIO would stamp EXR and TIFF files with the time of writing; furrow's outputs must be the
  // same bytes for the same config and seed.
  test::TempDir tmp;
  const ImageF img = ramp(8, 8, 1, ColorSpace::data);
  for (const char* ext : {".exr", ".tif", ".png"}) {
    write_image(tmp / (std::string("a") + ext), img, std::string(ext) == ".png" ? PixelFormat::uint16 : PixelFormat::float32);
    std::this_thread::sleep_for(std::chrono::milliseconds(1100));
    write_image(tmp / (std::string("b") + ext), img, std::string(ext) == ".png" ? PixelFormat::uint16 : PixelFormat::float32);
    EXPECT_EQ(test::read_text(tmp / (std::string("a") + ext)), test::read_text(tmp / (std::string("b") + ext))) << ext;
  }
}

}  // namespace
}  // namespace furrow
