// furrow clean through the CLI: Lee Perry-Smith textures with known artefacts, a coarse mask baked
// from ICT-FaceKit's vertex lists, displacement data, and bad input that must write nothing.
#include "support/test_data.h"
#include "texture/clean_fixture.h"

#include <furrow/io/image_io.h>
#include <furrow/texture/clean.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdlib>

namespace furrow {
namespace {
namespace fs = std::filesystem;

ImageF lee() {
  ImageF a = read_image(test::data_path("lee-perry-smith/Map-COL.jpg"), ColorSpace::srgb);
  for (float& v : a.pixels) v = test::quantise(v);
  return a;
}

struct LeeFiles {
  test::TempDir tmp;
  ImageF clean = lee();
  test::CleanScene scene = test::make_clean_scene(clean.width, clean.height);
  ImageF raw = test::paste_artefacts(clean, scene);
  ImageF wrinkled = test::apply_wrinkles(clean, scene);
  ImageF smile = test::paste_artefacts(wrinkled, scene);
  fs::path clean_png = tmp / "clean.png", raw_png = tmp / "raw.png", smile_png = tmp / "smile.png",
           blink_png = tmp / "blink.png", coarse_png = tmp / "coarse.png";
  LeeFiles() {
    write_image(clean_png, clean, PixelFormat::uint8);
    write_image(raw_png, raw, PixelFormat::uint8);
    write_image(smile_png, smile, PixelFormat::uint8);
    write_image(blink_png, raw, PixelFormat::uint8);  // an expression with no wrinkles: the raw neutral again
    ImageF coarse(clean.height, clean.width, 1, ColorSpace::data, 1.0f);
    for (Index y = 0; y < clean.height; ++y) {
      for (Index x = 0; x < 100; ++x) coarse.at(y, x, 0) = 0.0f;  // drop a band on the left
    }
    write_image(coarse_png, coarse, PixelFormat::uint8);
  }
  std::vector<std::string> args(const fs::path& out) const {
    return {"clean", "--raw-neutral", raw_png.string(), "--clean-neutral", clean_png.string(), "--coarse-mask",
            coarse_png.string(), "--expressions", smile_png.string(), blink_png.string(), "-o", out.string()};
  }
};

TEST(CliClean, CleansLeeExpressionsWithACoarseMaskImage) {
  LeeFiles f;
  const fs::path out = f.tmp / "out";
  auto r = test::run_furrow(f.args(out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("cleaned 2 textures into"), std::string::npos) << r.out;
  EXPECT_EQ(test::TempDir::entries_of(out), (std::vector<std::string>{"blink.png", "clean.json", "coarse_mask.png",
                                                                       "combined_mask.png", "fine_mask.png", "smile.png"}));
  // The fine mask recovers the pasted artefacts.
  const std::vector<char> truth = test::differs(f.raw, f.clean);
  const ImageF fine = read_image(out / "fine_mask.png", ColorSpace::data);
  ASSERT_EQ(fine.channels, 1);
  std::size_t tp = 0, fp = 0, fn = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const bool m = fine.pixels[i] > 0.5f;
    tp += m && truth[i], fp += m && !truth[i], fn += !m && truth[i];
  }
  const double iou = double(tp) / double(tp + fp + fn);
  std::cout << "[ cli clean ] fine mask IoU " << iou << "\n";
  EXPECT_GE(iou, 0.9);
  // The cleaned smile is the library's answer, byte for byte; the blink (the raw neutral) comes out
  // as the clean neutral; the dropped band is the clean neutral in both.
  const ImageF coarse = read_image(out / "coarse_mask.png", ColorSpace::data);
  const ImageF expected = clean_texture(f.smile, f.clean, coarse, fine);
  const Image8 smile = read_image8(out / "smile.png"), blink = read_image8(out / "blink.png");
  const Image8 clean8 = read_image8(f.clean_png);
  ASSERT_EQ(smile.pixels.size(), expected.pixels.size());
  for (std::size_t i = 0; i < expected.pixels.size(); ++i) {
    ASSERT_EQ(smile.pixels[i], static_cast<std::uint8_t>(expected.pixels[i] * 255.0f + 0.5f)) << i;
  }
  EXPECT_EQ(blink.pixels, clean8.pixels);
  for (Index y = 0; y < f.clean.height; y += 5) {
    for (Index x = 0; x < 100; ++x) ASSERT_EQ(smile.pixels[(y * smile.width + x) * 3], clean8.pixels[(y * smile.width + x) * 3]);
  }
  const ImageF combined = read_image(out / "combined_mask.png", ColorSpace::data);
  EXPECT_EQ(combined.at(10, 50, 0), 1.0f);   // outside the coarse mask
  EXPECT_EQ(combined.at(10, 500, 0), fine.at(10, 500, 0));
  const auto meta = nlohmann::json::parse(test::read_text(out / "clean.json"));
  EXPECT_EQ(meta["cleaned"].size(), 2u);
  EXPECT_NEAR(meta["coarse_kept_fraction"].get<double>(), (1024.0 - 100.0) / 1024.0, 1e-9);
  EXPECT_FALSE(meta["fine_mask_options"]["detect_shadows"].get<bool>());

  // Again without --force: refused, the folder untouched; with --force: replaced.
  r = test::run_furrow(f.args(out));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("already exists; pass --force"), std::string::npos) << r.err;
  auto a = f.args(out);
  a.push_back("--force");
  a.push_back("--dilate");
  a.push_back("1");
  r = test::run_furrow(a);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto meta2 = nlohmann::json::parse(test::read_text(out / "clean.json"));
  EXPECT_EQ(meta2["fine_mask_options"]["dilate_radius"].get<int>(), 1);
  EXPECT_GT(meta2["fine_mask_fraction"].get<double>(), meta["fine_mask_fraction"].get<double>());
}

TEST(CliClean, CoarseMaskBakedFromIctFaceKitRegions) {
  // ICT-FaceKit's fitting region (idx_to_fitting_verts) baked into its face UV tile.
  test::TempDir tmp;
  const Index S = 256;
  ImageF clean(S, S, 3, ColorSpace::srgb), raw(S, S, 3, ColorSpace::srgb);
  for (Index y = 0; y < S; ++y) {
    for (Index x = 0; x < S; ++x) {
      for (int c = 0; c < 3; ++c) clean.at(y, x, c) = test::quantise(0.3f + 0.4f * (x + y) / (2.0f * S) + 0.1f * c);
    }
  }
  raw = clean;
  for (Index y = 100; y < 110; ++y) {
    for (Index x = 120; x < 124; ++x) raw.at(y, x, 0) = raw.at(y, x, 1) = raw.at(y, x, 2) = 0.05f;
  }
  write_image(tmp / "clean.png", clean, PixelFormat::uint8);
  write_image(tmp / "raw.png", raw, PixelFormat::uint8);
  write_image(tmp / "expr.png", raw, PixelFormat::uint8);
  const auto ict = test::data_path("ict-facekit/FaceXModel");
  const auto r = test::run_furrow({"clean", "--raw-neutral", (tmp / "raw.png").string(), "--clean-neutral",
                                   (tmp / "clean.png").string(), "--coarse-regions", (ict / "vertex_indices.json").string(),
                                   "--regions-key", "idx_to_fitting_verts", "--uv-mesh",
                                   (ict / "generic_neutral_mesh.obj").string(), "--materials", "M_Face", "--expressions",
                                   (tmp / "expr.png").string(), "-o", (tmp / "out").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const ImageF coarse = read_image(tmp / "out" / "coarse_mask.png", ColorSpace::data);
  double kept = 0;
  for (float v : coarse.pixels) kept += v;
  kept /= coarse.pixels.size();
  std::cout << "[ cli clean ] ICT fitting region keeps " << 100 * kept << " % of the face tile\n";
  EXPECT_GT(kept, 0.6);    // the fitting region is most of the face tile ...
  EXPECT_LT(kept, 0.95);   // ... but not its corners, nor the eye and mouth openings
  EXPECT_EQ(coarse.at(2, 2, 0), 0.0f);
  // Half the list, in furrow's own vertex-mask format: a subset of the texels, and fewer.
  const auto fitting = nlohmann::json::parse(test::read_text(ict / "vertex_indices.json"))["idx_to_fitting_verts"];
  nlohmann::json half = {{"mask_vertex_indices", nlohmann::json::array()}};
  for (std::size_t k = 0; k < fitting.size() / 2; ++k) half["mask_vertex_indices"].push_back(fitting[k]);
  test::write_text(tmp / "half.json", half.dump());
  const auto r2 = test::run_furrow({"clean", "--raw-neutral", (tmp / "raw.png").string(), "--clean-neutral",
                                    (tmp / "clean.png").string(), "--coarse-regions", (tmp / "half.json").string(),
                                    "--uv-mesh", (ict / "generic_neutral_mesh.obj").string(), "--materials", "M_Face",
                                    "--expressions", (tmp / "expr.png").string(), "-o", (tmp / "half").string()});
  ASSERT_EQ(r2.exit_code, 0) << r2.err;
  const ImageF sub = read_image(tmp / "half" / "coarse_mask.png", ColorSpace::data);
  double kept_half = 0;
  for (std::size_t i = 0; i < sub.pixels.size(); ++i) {
    kept_half += sub.pixels[i];
    ASSERT_LE(sub.pixels[i], coarse.pixels[i]) << i;
  }
  kept_half /= sub.pixels.size();
  std::cout << "[ cli clean ] half the list keeps " << 100 * kept_half << " %\n";
  EXPECT_GT(kept_half, 0.05);
  EXPECT_LT(kept_half, 0.9 * kept);
  const auto meta = nlohmann::json::parse(test::read_text(tmp / "out" / "clean.json"));
  EXPECT_EQ(meta["coarse_mask"]["vertices"].get<int>(), 7801);
  // Outside the coarse mask, and on the pasted square, the output is the clean neutral.
  const ImageF out = read_image(tmp / "out" / "expr.png", ColorSpace::srgb);
  for (Index y = 0; y < S; ++y) {
    for (Index x = 0; x < S; ++x) {
      if (coarse.at(y, x, 0) == 0.0f || (y >= 100 && y < 110 && x >= 120 && x < 124)) {
        ASSERT_FLOAT_EQ(out.at(y, x, 1), clean.at(y, x, 1)) << x << "," << y;
      } else {
        ASSERT_FLOAT_EQ(out.at(y, x, 1), raw.at(y, x, 1)) << x << "," << y;
      }
    }
  }
  const std::string pictures = std::getenv("FURROW_TEST_PICTURES") ? std::getenv("FURROW_TEST_PICTURES") : "";
  if (!pictures.empty()) fs::copy_file(tmp / "out" / "coarse_mask.png", fs::path(pictures) / "ict_fitting_coarse_mask.png",
                                       fs::copy_options::overwrite_existing);
}

TEST(CliClean, DisplacementDataKeepsItsFormat) {
  test::TempDir tmp;
  ImageF clean(32, 32, 1, ColorSpace::data, 0.5f), raw = clean, expr = clean;
  for (Index x = 0; x < 32; ++x) expr.at(20, x, 0) = 0.4f;  // a wrinkle groove
  raw.at(5, 5, 0) = expr.at(5, 5, 0) = 0.9f;               // an artefact
  write_image(tmp / "dc.png", clean, PixelFormat::uint16);
  write_image(tmp / "dr.png", raw, PixelFormat::uint16);
  write_image(tmp / "disp.png", expr, PixelFormat::uint16);
  write_image(tmp / "keep.png", ImageF(32, 32, 1, ColorSpace::data, 1.0f), PixelFormat::uint8);
  const auto r = test::run_furrow({"clean", "--data", "--raw-neutral", (tmp / "dr.png").string(), "--clean-neutral",
                                   (tmp / "dc.png").string(), "--coarse-mask", (tmp / "keep.png").string(), "--expressions",
                                   (tmp / "disp.png").string(), "-o", (tmp / "out").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  PixelFormat format{};
  const ImageF out = read_image(tmp / "out" / "disp.png", ColorSpace::data, &format);
  EXPECT_EQ(format, PixelFormat::uint16);
  EXPECT_NEAR(out.at(5, 5, 0), 0.5f, 1e-4f);   // artefact gone
  EXPECT_NEAR(out.at(20, 9, 0), 0.4f, 1e-4f);  // groove kept
}

TEST(CliClean, BadInputWritesNothing) {
  LeeFiles f;
  const fs::path out = f.tmp / "out";
  write_image(f.tmp / "small.png", ImageF(512, 512, 3, ColorSpace::srgb, 0.5f), PixelFormat::uint8);
  write_image(f.tmp / "grey.png", ImageF(1024, 1024, 1, ColorSpace::srgb, 0.5f), PixelFormat::uint8);
  {  // a PNG cut in half
    const std::string bytes = test::read_text(f.smile_png);
    test::write_text(f.tmp / "cut.png", bytes.substr(0, bytes.size() / 2));
  }
  fs::create_directories(f.tmp / "other");
  write_image(f.tmp / "other" / "smile.png", f.smile, PixelFormat::uint8);
  const std::string raw = f.raw_png.string(), clean = f.clean_png.string(), coarse = f.coarse_png.string(),
                    smile = f.smile_png.string();
  struct Case {
    std::vector<std::string> args;
    int code;
    std::string message;
  };
  for (const Case& c : std::vector<Case>{
           {{"--raw-neutral", raw, "--clean-neutral", clean, "--coarse-mask", coarse, "--expressions",
             (f.tmp / "small.png").string()},
            1, "small.png is 512 x 512 texels, 3 channels, sRGB; the raw neutral " + raw + " is 1024 x 1024 texels"},
           {{"--raw-neutral", raw, "--clean-neutral", clean, "--coarse-mask", coarse, "--expressions", smile,
             (f.tmp / "grey.png").string()},
            1, "grey.png is 1024 x 1024 texels, 1 channel, sRGB; the raw neutral"},
           {{"--raw-neutral", raw, "--clean-neutral", (f.tmp / "small.png").string(), "--coarse-mask", coarse,
             "--expressions", smile},
            1, "the raw neutral " + raw + " is 1024 x 1024 texels, 3 channels, sRGB; the clean neutral"},
           {{"--raw-neutral", raw, "--clean-neutral", clean, "--expressions", smile}, 1, "no coarse mask: give --coarse-mask"},
           {{"--raw-neutral", raw, "--clean-neutral", clean, "--coarse-mask", (f.tmp / "nope.png").string(),
             "--expressions", smile},
            2, "nope.png: no such file"},
           {{"--raw-neutral", raw, "--clean-neutral", clean, "--coarse-mask", (f.tmp / "small.png").string(),
             "--expressions", smile},
            1, "the coarse mask " + (f.tmp / "small.png").string() + " is 512 x 512 texels"},
           {{"--raw-neutral", raw, "--clean-neutral", clean, "--coarse-mask", coarse}, 1, "no expression textures given"},
           {{"--raw-neutral", raw, "--coarse-mask", coarse, "--expressions", smile}, 1, "give the artist-cleaned neutral"},
           {{"--raw-neutral", raw, "--clean-neutral", clean, "--coarse-regions", coarse, "--expressions", smile}, 1,
            "--coarse-regions needs --uv-mesh"},
           {{"--raw-neutral", raw, "--clean-neutral", clean, "--coarse-mask", coarse, "--expressions", smile,
             (f.tmp / "other" / "smile.png").string()},
            1, "two outputs would be named smile.png"},
           {{"--raw-neutral", raw, "--clean-neutral", clean, "--coarse-mask", coarse, "--expressions", smile, "--dilate", "-2"},
            1, "dilate_radius must be 0 to 64"},
           {{"--raw-neutral", raw, "--clean-neutral", clean, "--coarse-mask", coarse, "--expressions", smile,
             (f.tmp / "cut.png").string()},
            1, "cut.png: the image's pixel data is truncated or corrupt"},
           {{"--raw-neutral", raw, "--clean-neutral", clean, "--coarse-regions", (f.tmp / "nope.json").string(),
             "--uv-mesh", raw, "--expressions", smile},
            2, "nope.json"},
       }) {
    test::expect_rejected("clean", c.args, out, c.code, c.message);
  }
  // Nothing half-written beside the output either.
  for (const auto& e : test::TempDir::entries_of(f.tmp.path())) EXPECT_EQ(e.find(".tmp-"), std::string::npos) << e;
}

}  // namespace
}  // namespace furrow
