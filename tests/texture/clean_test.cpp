// Cleaning raw expression textures: the fine mask (MOG2) on known artefacts over a real albedo, the
// coarse masks, the cleaned textures keeping the wrinkles, the shadow decision, bad input, and the
// fine mask on the James scan's raw capture texture.
//
// Set FURROW_TEST_PICTURES=DIR to have the real-data tests write their pictures there (docs/clean.md).
#include "clean_fixture.h"
#include "support/expect.h"
#include "support/test_data.h"

#include <furrow/core/color.h>
#include <furrow/core/error.h>
#include <furrow/geometry/primitives.h>
#include <furrow/io/image_io.h>
#include <furrow/texture/clean.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>

namespace furrow {
namespace {
namespace fs = std::filesystem;

fs::path pictures_dir() {
  const char* env = std::getenv("FURROW_TEST_PICTURES");
  if (!env || !*env) return {};
  fs::create_directories(env);
  return env;
}

void picture(const std::string& name, const ImageF& image) {
  const fs::path dir = pictures_dir();
  if (!dir.empty()) write_image(dir / name, image, PixelFormat::uint8, Overwrite::allow);
}

/// The clean neutral: Lee Perry-Smith's albedo, on the exact k / 255 grid the fixture quantises to.
ImageF lee_albedo() {
  ImageF a = read_image(test::data_path("lee-perry-smith/Map-COL.jpg"), ColorSpace::srgb);
  for (float& v : a.pixels) v = test::quantise(v);
  return a;
}

struct Counts {
  std::size_t tp = 0, fp = 0, fn = 0;
  double iou() const { return tp + fp + fn == 0 ? 1.0 : double(tp) / double(tp + fp + fn); }
  double precision() const { return tp + fp == 0 ? 1.0 : double(tp) / double(tp + fp); }
  double recall() const { return tp + fn == 0 ? 1.0 : double(tp) / double(tp + fn); }
};

Counts compare(const ImageF& mask, const std::vector<char>& truth) {
  Counts c;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const bool m = mask.pixels[i] > 0.5f;
    c.tp += m && truth[i];
    c.fp += m && !truth[i];
    c.fn += !m && truth[i];
  }
  return c;
}

ImageF ones_like(const ImageF& image) { return ImageF(image.height, image.width, 1, ColorSpace::data, 1.0f); }
ImageF zeros_like(const ImageF& image) { return ImageF(image.height, image.width, 1, ColorSpace::data, 0.0f); }

/// A 1-channel mask as an RGB picture (white = 1).
ImageF grey(const ImageF& mask) {
  ImageF out(mask.height, mask.width, 3, ColorSpace::srgb);
  for (std::size_t p = 0; p < mask.pixels.size(); ++p) {
    for (int c = 0; c < 3; ++c) out.pixels[3 * p + c] = mask.pixels[p];
  }
  return out;
}

TEST(CleanFineMask, RecoversPastedArtefactsOnLeePerrySmith) {
  const ImageF clean = lee_albedo();
  ASSERT_EQ(clean.width, 1024);
  ASSERT_EQ(clean.channels, 3);
  const test::CleanScene scene = test::make_clean_scene(clean.width, clean.height);
  const ImageF raw = test::paste_artefacts(clean, scene);
  const std::vector<char> truth = test::differs(raw, clean);
  std::size_t truth_count = 0;
  for (char t : truth) truth_count += t;
  ASSERT_GT(truth_count, 5000u);  // the artefacts are there

  const ImageF mask = fine_mask(clean, raw);
  EXPECT_EQ(mask.channels, 1);
  EXPECT_EQ(mask.color_space, ColorSpace::data);
  const Counts c = compare(mask, truth);
  std::cout << "[ fine mask ] Lee Perry-Smith 1024^2, " << scene.dark.size() << " dark + " << scene.faint.size()
            << " faint strands, " << scene.blotches.size() << " blotches, " << truth_count
            << " artefact texels: IoU " << c.iou() << ", precision " << c.precision() << ", recall " << c.recall()
            << "\n";
  RecordProperty("fine_mask_iou", std::to_string(c.iou()));
  EXPECT_GE(c.iou(), 0.9);

  // Without the default closing the detection is the raw MOG2 foreground.
  CleanOptions none;
  none.close_radius = 0;
  const Counts raw_c = compare(fine_mask(clean, raw, none), truth);
  std::cout << "[ fine mask ] no morphology: IoU " << raw_c.iou() << ", precision " << raw_c.precision() << ", recall "
            << raw_c.recall() << "\n";
  EXPECT_GE(raw_c.iou(), 0.9);
  picture("lee_raw_neutral.png", raw);
  picture("lee_fine_mask.png", grey(mask));
}

TEST(CleanTexture, KeepsTheWrinklesAndRemovesTheArtefacts) {
  const ImageF clean = lee_albedo();
  const test::CleanScene scene = test::make_clean_scene(clean.width, clean.height);
  const ImageF raw_neutral = test::paste_artefacts(clean, scene);
  const ImageF wrinkled = test::apply_wrinkles(clean, scene);          // the expression, as it should come out
  const ImageF raw_expression = test::paste_artefacts(wrinkled, scene);  // as scanned
  const std::vector<char> artefact = test::differs(raw_neutral, clean);

  const ImageF fine = fine_mask(clean, raw_neutral);
  const ImageF coarse = ones_like(clean);
  const ImageF cleaned = clean_texture(raw_expression, clean, coarse, fine);
  ASSERT_EQ(cleaned.width, clean.width);
  ASSERT_EQ(cleaned.channels, 3);

  // Darkening retained in the wrinkle region: the cleaned texture's darkening against the true one.
  double kept = 0, wanted = 0;
  std::size_t wrinkle_texels = 0, overlap = 0;
  double left_artefact = 0;
  std::size_t artefact_outside = 0, remaining = 0;
  for (std::size_t p = 0; p < artefact.size(); ++p) {
    const bool in_wrinkle = scene.darkening.pixels[p] > 0.02f;
    for (int ch = 0; ch < 3; ++ch) {
      const std::size_t i = 3 * p + ch;
      if (in_wrinkle) {
        kept += clean.pixels[i] - cleaned.pixels[i];
        wanted += clean.pixels[i] - wrinkled.pixels[i];
      }
    }
    wrinkle_texels += in_wrinkle;
    overlap += in_wrinkle && artefact[p];
    if (artefact[p] && !in_wrinkle) {
      ++artefact_outside;
      float d = 0;
      for (int ch = 0; ch < 3; ++ch) d = std::max(d, std::abs(cleaned.pixels[3 * p + ch] - clean.pixels[3 * p + ch]));
      left_artefact += d;
      remaining += d > 0;
    }
    // Away from artefacts (and the closing's few extra texels), the raw expression is kept as it is.
    if (fine.pixels[p] == 0.0f) {
      for (int ch = 0; ch < 3; ++ch) ASSERT_EQ(cleaned.pixels[3 * p + ch], raw_expression.pixels[3 * p + ch]) << p;
    } else {
      for (int ch = 0; ch < 3; ++ch) ASSERT_EQ(cleaned.pixels[3 * p + ch], clean.pixels[3 * p + ch]) << p;
    }
  }
  ASSERT_GT(wrinkle_texels, 10000u);
  ASSERT_GT(overlap, 100u);  // the scene does overlap artefacts and wrinkles
  const double retained = kept / wanted;
  std::cout << "[ cleaned ] wrinkle region " << wrinkle_texels << " texels (" << overlap
            << " under artefacts): mean darkening retained " << 100 * retained << " %; artefact texels outside it "
            << artefact_outside << ", " << remaining << " not restored, mean residual " << left_artefact / artefact_outside
            << "\n";
  EXPECT_GE(retained, 0.90);
  EXPECT_LE(retained, 1.0 + 1e-9);
  EXPECT_LE(double(remaining) / artefact_outside, 0.02);
  EXPECT_LE(left_artefact / artefact_outside, 0.005);

  // The raw expression itself would fail both measures: the artefacts are large, not noise.
  double raw_left = 0;
  for (std::size_t p = 0; p < artefact.size(); ++p) {
    if (artefact[p] && scene.darkening.pixels[p] <= 0.02f) {
      float d = 0;
      for (int ch = 0; ch < 3; ++ch) d = std::max(d, std::abs(raw_expression.pixels[3 * p + ch] - clean.pixels[3 * p + ch]));
      raw_left += d;
    }
  }
  EXPECT_GT(raw_left / artefact_outside, 0.15);

  picture("lee_raw_expression.png", raw_expression);
  picture("lee_cleaned_expression.png", cleaned);
  picture("lee_true_expression.png", wrinkled);
}

TEST(CleanFineMask, ShadowDetectionWouldKeepFaintHair) {
  // The documented decision: with MOG2's shadow detection on, faint (semi-transparent) hair is a
  // "darker, same-hue" texel, so it is labelled shadow and kept; with it off (the default) it is removed.
  const ImageF clean = lee_albedo();
  const test::CleanScene scene = test::make_clean_scene(clean.width, clean.height);
  test::CleanScene faint_only = scene;
  faint_only.dark.clear();
  faint_only.blotches.clear();
  const ImageF raw = test::paste_artefacts(clean, faint_only);
  const std::vector<char> truth = test::differs(raw, clean);
  CleanOptions shadows;
  shadows.detect_shadows = true;
  const Counts off = compare(fine_mask(clean, raw), truth), on = compare(fine_mask(clean, raw, shadows), truth);
  std::cout << "[ shadows ] faint strands: recall " << off.recall() << " with shadow detection off, " << on.recall()
            << " with it on\n";
  EXPECT_GE(off.recall(), 0.95);
  EXPECT_LE(on.recall(), 0.5);
}

TEST(CleanFineMask, IdenticalNeutralsGiveAnEmptyMask) {
  const ImageF clean = lee_albedo();
  const ImageF mask = fine_mask(clean, clean);
  for (float v : mask.pixels) ASSERT_EQ(v, 0.0f);
}

TEST(CleanFineMask, ThresholdIsTheSquareRootOfVarThresholdTimesVarInit) {
  // Default: background while the squared 8-bit distance is below 16 * 15 = 240 (15.49 levels).
  ImageF clean(4, 4, 3, ColorSpace::srgb, 100.0f / 255);
  ImageF raw = clean;
  raw.at(1, 1, 0) = 115.0f / 255;  // 225 < 240: background
  raw.at(2, 2, 1) = 116.0f / 255;  // 256 > 240: foreground
  raw.at(3, 0, 0) = 109.0f / 255;  // 81 + 81 + 81 = 243 > 240: foreground, channels add up
  raw.at(3, 0, 1) = 109.0f / 255;
  raw.at(3, 0, 2) = 109.0f / 255;
  CleanOptions o;
  o.close_radius = 0;
  ImageF m = fine_mask(clean, raw, o);
  EXPECT_EQ(m.at(1, 1, 0), 0.0f);
  EXPECT_EQ(m.at(2, 2, 0), 1.0f);
  EXPECT_EQ(m.at(3, 0, 0), 1.0f);
  EXPECT_EQ(m.at(0, 0, 0), 0.0f);
  // A larger var_threshold (here 20 * 15 = 300) lets 16 levels (256) and 3 x 9 (243) pass.
  o.var_threshold = 20;
  m = fine_mask(clean, raw, o);
  EXPECT_EQ(m.at(2, 2, 0), 0.0f);
  EXPECT_EQ(m.at(3, 0, 0), 0.0f);
  // A smaller var_init (4: threshold 8 levels) catches 15.
  o.var_threshold = 16;
  o.var_init = 4;
  m = fine_mask(clean, raw, o);
  EXPECT_EQ(m.at(1, 1, 0), 1.0f);
}

TEST(CleanFineMask, LinearImagesAreComparedInDisplayLevels) {
  // 100 and 116 as sRGB levels, handed over as linear values: still 16 levels apart, foreground.
  ImageF clean(2, 2, 3, ColorSpace::linear, srgb_to_linear(100.0f / 255));
  ImageF raw = clean;
  raw.at(0, 0, 1) = srgb_to_linear(116.0f / 255);
  raw.at(1, 1, 1) = srgb_to_linear(114.0f / 255);
  CleanOptions o;
  o.close_radius = 0;
  const ImageF m = fine_mask(clean, raw, o);
  EXPECT_EQ(m.at(0, 0, 0), 1.0f);
  EXPECT_EQ(m.at(1, 1, 0), 0.0f);
}

TEST(CleanFineMask, MorphologyOpensClosesAndDilates) {
  ImageF clean(21, 21, 1, ColorSpace::data, 0.5f);
  ImageF raw = clean;
  raw.at(2, 2, 0) = 1.0f;                                         // an isolated speck
  for (Index y = 8; y <= 14; ++y) {
    for (Index x = 8; x <= 14; ++x) raw.at(y, x, 0) = 1.0f;       // a 7 x 7 blotch ...
  }
  raw.at(11, 11, 0) = 0.5f;                                       // ... with a one-texel hole
  auto count = [](const ImageF& m) {
    std::size_t n = 0;
    for (float v : m.pixels) n += v > 0.5f;
    return n;
  };
  CleanOptions o;
  o.close_radius = 0;
  ImageF m = fine_mask(clean, raw, o);
  EXPECT_EQ(count(m), 1u + 48u);
  o.close_radius = 1;  // the hole is filled, the speck stays
  m = fine_mask(clean, raw, o);
  EXPECT_EQ(m.at(11, 11, 0), 1.0f);
  EXPECT_EQ(m.at(2, 2, 0), 1.0f);
  EXPECT_EQ(count(m), 1u + 49u);
  o.open_radius = 1;  // the speck goes; the blotch (a filled square) loses its 4 corners to the cross
  m = fine_mask(clean, raw, o);
  EXPECT_EQ(m.at(2, 2, 0), 0.0f);
  EXPECT_EQ(m.at(11, 11, 0), 1.0f);
  EXPECT_EQ(count(m), 49u - 4u);
  o = CleanOptions{};
  o.close_radius = 0;
  o.dilate_radius = 1;  // the speck becomes OpenCV's 3 x 3 ellipse, a cross of 5
  ImageF speck = clean;
  speck.at(10, 10, 0) = 0.0f;
  m = fine_mask(clean, speck, o);
  EXPECT_EQ(count(m), 5u);
  EXPECT_EQ(m.at(9, 10, 0), 1.0f);
  EXPECT_EQ(m.at(9, 9, 0), 0.0f);
}

TEST(CleanTexture, DisplacementDataAndSoftMasks) {
  // One-channel data (displacement): the same rules, values untouched by any colour conversion.
  ImageF raw(3, 4, 1, ColorSpace::data), clean(3, 4, 1, ColorSpace::data);
  for (std::size_t i = 0; i < raw.pixels.size(); ++i) {
    raw.pixels[i] = 0.25f + 0.5f * i;  // data may leave [0, 1]
    clean.pixels[i] = -1.0f - i;
  }
  ImageF coarse = ones_like(raw), fine = zeros_like(raw);
  coarse.at(0, 0, 0) = 0.0f;   // outside the coarse mask: clean
  fine.at(1, 1, 0) = 1.0f;     // artefact: clean
  fine.at(2, 3, 0) = 0.25f;    // soft: a quarter of the way to clean
  const ImageF out = clean_texture(raw, clean, coarse, fine);
  EXPECT_EQ(out.color_space, ColorSpace::data);
  EXPECT_EQ(out.at(0, 0, 0), clean.at(0, 0, 0));
  EXPECT_EQ(out.at(1, 1, 0), clean.at(1, 1, 0));
  EXPECT_FLOAT_EQ(out.at(2, 3, 0), 0.75f * raw.at(2, 3, 0) + 0.25f * clean.at(2, 3, 0));
  EXPECT_EQ(out.at(0, 1, 0), raw.at(0, 1, 0));
  const ImageF m = combined_mask(coarse, fine);
  EXPECT_EQ(m.at(0, 0, 0), 1.0f);
  EXPECT_EQ(m.at(1, 1, 0), 1.0f);
  EXPECT_EQ(m.at(2, 3, 0), 0.25f);
  EXPECT_EQ(m.at(0, 1, 0), 0.0f);

  // The fine mask on 1-channel data: levels of 255 as for colour.
  ImageF dc(2, 2, 1, ColorSpace::data, 0.5f), dr = dc;
  dr.at(0, 1, 0) = 0.5f + 16.0f / 255;
  CleanOptions o;
  o.close_radius = 0;
  const ImageF dm = fine_mask(dc, dr, o);
  EXPECT_EQ(dm.at(0, 1, 0), 1.0f);
  EXPECT_EQ(dm.at(1, 0, 0), 0.0f);
}

// Signed displacement (heights around 0 in mesh units): with the defaults every negative height
// clamps to level 0, so a dent in the raw neutral cannot be told from the clean one's; with the
// mid-level at 0 and a scale that spans the heights, it is found, and the median background keeps
// the heights' sign and values to within a level.
TEST(CleanFineMask, SignedDisplacementWithItsMidLevelAndScale) {
  ImageF clean(8, 8, 1, ColorSpace::data, -0.02f), raw = clean;
  raw.at(3, 3, 0) = -0.045f;  // a dent, deeper
  raw.at(5, 6, 0) = 0.03f;    // a bump
  CleanOptions o;
  o.close_radius = 0;
  const ImageF plain = fine_mask(clean, raw, o);
  EXPECT_EQ(plain.at(3, 3, 0), 0.0f) << "with the defaults the dent clamps to level 0 with the clean heights";
  o.mid_level = 0.0;
  o.scale = 10.0;  // +-0.05 -> +-0.5
  const ImageF signed_mask = fine_mask(clean, raw, o);
  EXPECT_EQ(signed_mask.at(3, 3, 0), 1.0f) << "the dent";
  EXPECT_EQ(signed_mask.at(5, 6, 0), 1.0f) << "the bump";
  EXPECT_EQ(signed_mask.at(0, 0, 0), 0.0f);
  const ImageF bg = median_background(raw, 1, o);
  EXPECT_NEAR(bg.at(0, 0, 0), -0.02f, 1.0f / (255.0f * 10.0f)) << "values back in heights, sign kept";
  EXPECT_NEAR(bg.at(3, 3, 0), -0.02f, 1.0f / (255.0f * 10.0f)) << "the dent removed";
  o.scale = 0;
  test::expect_invalid([&] { fine_mask(clean, raw, o); }, "scale must be > 0");
}

TEST(CleanTexture, CoarseMaskRemovesEverythingOutsideIt) {
  const ImageF clean = lee_albedo();
  const test::CleanScene scene = test::make_clean_scene(clean.width, clean.height);
  const ImageF raw = test::paste_artefacts(test::apply_wrinkles(clean, scene), scene);
  ImageF coarse = zeros_like(clean);
  for (Index y = 0; y < clean.height; ++y) {
    for (Index x = 0; x < clean.width / 2; ++x) coarse.at(y, x, 0) = 1.0f;  // keep the left half only
  }
  const ImageF out = clean_texture(raw, clean, coarse, zeros_like(clean));
  for (Index y = 0; y < clean.height; y += 7) {
    for (Index x = 0; x < clean.width; x += 3) {
      for (int c = 0; c < 3; ++c) {
        ASSERT_EQ(out.at(y, x, c), x < clean.width / 2 ? raw.at(y, x, c) : clean.at(y, x, c)) << x << "," << y;
      }
    }
  }
}

TEST(CleanCoarseMask, FromAnImageWhiteKeeps) {
  ImageF rgb(2, 3, 3, ColorSpace::srgb, 0.0f);
  rgb.at(0, 0, 0) = rgb.at(0, 0, 1) = rgb.at(0, 0, 2) = 1.0f;
  rgb.at(1, 2, 0) = 1.0f;  // pure red: grey 1/3, not kept
  rgb.at(1, 1, 0) = rgb.at(1, 1, 1) = 0.8f;  // grey 0.533: kept
  const ImageF m = coarse_mask_from_image(rgb);
  EXPECT_EQ(m.channels, 1);
  EXPECT_EQ(m.at(0, 0, 0), 1.0f);
  EXPECT_EQ(m.at(1, 2, 0), 0.0f);
  EXPECT_EQ(m.at(1, 1, 0), 1.0f);
  EXPECT_EQ(m.at(0, 1, 0), 0.0f);
  EXPECT_EQ(coarse_mask_from_image(rgb, 0.2f).at(1, 2, 0), 1.0f);
  ImageF g(1, 2, 2, ColorSpace::data, 0.0f);  // grey + alpha: channel 0
  g.at(0, 1, 0) = 0.9f;
  g.at(0, 0, 1) = 1.0f;
  const ImageF mg = coarse_mask_from_image(g);
  EXPECT_EQ(mg.at(0, 0, 0), 0.0f);
  EXPECT_EQ(mg.at(0, 1, 0), 1.0f);
}

TEST(CleanCoarseMask, BakedFromVerticesKeepsTexelsOverHalfMembership) {
  // A 4 x 4-quad grid over the unit UV square; keep the vertices of the columns u <= 0.5.
  const Mesh g = make_grid(4, 4, 1.0f, 1.0f);
  std::vector<Index> keep;
  for (Index v = 0; v < g.vertex_count(); ++v) {
    if (g.uvs(v, 0) <= 0.5f + 1e-6f) keep.push_back(v);
  }
  keep.push_back(keep.front());  // duplicates are fine
  const TexelMap map(g, 32, 32);
  const ImageF m = coarse_mask_from_vertices(map, keep);
  // Membership is 1 up to u = 0.5, then falls linearly to 0 at u = 0.75: kept where u < 0.625.
  for (Index y = 0; y < 32; ++y) {
    for (Index x = 0; x < 32; ++x) {
      const float u = (x + 0.5f) / 32;
      ASSERT_EQ(m.at(y, x, 0), u < 0.625f ? 1.0f : 0.0f) << x << "," << y;
    }
  }
  test::expect_invalid([&] { coarse_mask_from_vertices(map, {0, 25}); }, "region vertex 1 is 25; the mesh has 25 vertices");
  test::expect_invalid([&] { coarse_mask_from_vertices(map, {-1}); }, "region vertex 0 is -1");
  // Texels outside every island are not kept.
  Mesh half = g;
  for (Index v = 0; v < half.vertex_count(); ++v) half.uvs(v, 0) *= 0.5f;
  TexelMapOptions no_gutter;
  no_gutter.gutter = 0;
  const ImageF all = coarse_mask_from_vertices(TexelMap(half, 32, 32, no_gutter), [&] {
    std::vector<Index> every(static_cast<std::size_t>(half.vertex_count()));
    for (Index v = 0; v < half.vertex_count(); ++v) every[v] = v;
    return every;
  }());
  EXPECT_EQ(all.at(5, 3, 0), 1.0f);
  EXPECT_EQ(all.at(5, 20, 0), 0.0f);
}

TEST(CleanBadInput, ClearErrors) {
  const ImageF a(8, 8, 3, ColorSpace::srgb, 0.5f);
  const ImageF small(8, 4, 3, ColorSpace::srgb, 0.5f), grey1(8, 8, 1, ColorSpace::srgb, 0.5f);
  ImageF lin = a;
  lin.color_space = ColorSpace::linear;
  const ImageF m1 = ones_like(a), m0 = zeros_like(a);
  test::expect_invalid([&] { fine_mask(a, small); }, "the raw neutral is 4 x 8 texels; the clean neutral is 8 x 8");
  test::expect_invalid([&] { fine_mask(a, grey1); }, "the raw neutral has 1 channels; the clean neutral has 3");
  test::expect_invalid([&] { fine_mask(a, lin); }, "the raw neutral is linear; the clean neutral is sRGB");
  test::expect_invalid([&] { fine_mask(ImageF{}, a); }, "the clean neutral is empty");
  test::expect_invalid([&] { fine_mask(ImageF(2, 2, 5, ColorSpace::data), ImageF(2, 2, 5, ColorSpace::data)); },
                       "has 5 channels; expected 1 to 4");
  ImageF nan = a;
  nan.at(3, 5, 1) = std::numeric_limits<float>::quiet_NaN();
  test::expect_invalid([&] { fine_mask(a, nan); }, "the raw neutral has a non-finite value at texel (x 5, y 3) channel 1");
  CleanOptions bad;
  bad.var_threshold = 0;
  test::expect_invalid([&] { fine_mask(a, a, bad); }, "var_threshold must be > 0");
  bad = {};
  bad.dilate_radius = -1;
  test::expect_invalid([&] { fine_mask(a, a, bad); }, "dilate_radius must be 0 to 64");
  bad = {};
  bad.shadow_threshold = 1.5;
  test::expect_invalid([&] { fine_mask(a, a, bad); }, "shadow_threshold must be in (0, 1)");

  test::expect_invalid([&] { clean_texture(small, a, m1, m0); }, "the raw texture is 4 x 8 texels; the clean neutral is 8 x 8");
  test::expect_invalid([&] { clean_texture(grey1, a, m1, m0); }, "the raw texture has 1 channels; the clean neutral has 3");
  test::expect_invalid([&] { clean_texture(a, a, ImageF{}, m0); }, "the coarse mask is empty");
  test::expect_invalid([&] { clean_texture(a, a, m1, ones_like(small)); }, "the fine mask is 4 x 8 texels; the textures are 8 x 8");
  test::expect_invalid([&] { clean_texture(a, a, a, m0); }, "the coarse mask has 3 channels; a mask has 1");
  ImageF over = m1;
  over.at(2, 1, 0) = 2.0f;
  test::expect_invalid([&] { clean_texture(a, a, over, m0); }, "the coarse mask has value 2.000000 at texel (x 1, y 2)");
  test::expect_invalid([&] { clean_texture(a, nan, m1, m0); }, "the clean neutral has a non-finite value");
  test::expect_invalid([&] { combined_mask(m1, ones_like(small)); }, "the fine mask is 4 x 8 texels");
  test::expect_invalid([&] { coarse_mask_from_image(ImageF{}); }, "the coarse mask image is empty");
  test::expect_invalid([&] { coarse_mask_from_image(a, 2.0f); }, "threshold must be in [0, 1]");
  test::expect_invalid([&] { median_background(a, 0); }, "the median radius must be 1 to 127");
  ImageF broken = a;
  broken.pixels.pop_back();
  test::expect_invalid([&] { fine_mask(broken, a); }, "the clean neutral has 191 values; 8 x 8 x 3 needs 192");
}

TEST(CleanMedianBackground, RemovesThinDetailAndKeepsFlatAreas) {
  ImageF img(15, 15, 4, ColorSpace::srgb, 0.5f);
  for (Index y = 0; y < 15; ++y) img.at(y, 7, 0) = 0.0f;  // a one-texel line in the red channel
  for (Index p = 0; p < 15 * 15; ++p) img.pixels[4 * p + 3] = 0.25f;
  const ImageF bg = median_background(img, 2);
  EXPECT_EQ(bg.channels, 4);
  for (Index y = 0; y < 15; ++y) {
    EXPECT_NEAR(bg.at(y, 7, 0), 128.0f / 255, 1e-6f);  // 0.5 as 8 bits
    EXPECT_EQ(bg.at(y, 7, 3), 0.25f);                  // alpha copied
  }
}

TEST(CleanFineMask, JamesRawCaptureAgainstAMedianBackground) {
  // The only raw scan texture: no artist-cleaned version exists, so the background is the raw
  // texture median-filtered (radius 7, a 15 x 15 window). The mask then marks what is thinner than
  // the window and differs from it by more than sqrt(36 * 15) = 23 levels (var_threshold 36: at the
  // default 15.5 levels the forehead's pores and its fine lines come out too): hair strands,
  // eyebrows and lashes, stubble, blemishes, specular glints and sharp edges; smooth skin and the
  // dark backdrop stay background.
  const ImageF raw = read_image(test::data_path("james-menpo3d/james.jpg"), ColorSpace::srgb);
  ASSERT_EQ(raw.width, 2400);
  ASSERT_EQ(raw.height, 1600);
  const ImageF background = median_background(raw, 7);
  CleanOptions options;
  options.var_threshold = 36;
  const ImageF mask = fine_mask(background, raw, options);
  auto fraction = [&](Index x0, Index y0, Index x1, Index y1) {
    std::size_t n = 0;
    for (Index y = y0; y < y1; ++y) {
      for (Index x = x0; x < x1; ++x) n += mask.at(y, x, 0) > 0.5f;
    }
    return double(n) / double((x1 - x0) * (y1 - y0));
  };
  double total = 0;
  for (float v : mask.pixels) total += v;
  total /= mask.pixels.size();
  // Regions of the left view (full-resolution texels), picked by looking at the picture.
  const double backdrop = fraction(20, 20, 220, 220);       // dark blue backdrop, top left
  const double forehead = fraction(560, 470, 760, 560);     // smooth skin
  const double beard = fraction(430, 1080, 700, 1200);      // chin stubble
  const double eyebrow = fraction(450, 640, 650, 690);      // the left view's eyebrow
  std::cout << "[ james ] fine mask over a median background: " << 100 * total << " % of texels; backdrop "
            << 100 * backdrop << " %, forehead " << 100 * forehead << " %, eyebrow " << 100 * eyebrow << " %, stubble "
            << 100 * beard << " %\n";
  EXPECT_LT(backdrop, 0.01);
  EXPECT_LT(forehead, 0.05);
  EXPECT_GT(beard, 3 * forehead + 0.05);
  EXPECT_GT(eyebrow, 3 * forehead + 0.05);
  EXPECT_GT(total, 0.005);
  EXPECT_LT(total, 0.25);
  picture("james_background.png", background);
  picture("james_fine_mask.png", grey(mask));
}

}  // namespace
}  // namespace furrow
