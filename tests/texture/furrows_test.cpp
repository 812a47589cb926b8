// Procedural furrows (texture/furrows.h) on a flat grid: uniaxial compression gives straight furrows
// perpendicular to it at the configured wavelength (measured from the spectrum); no compression or
// strain below the onset gives none; the same seed gives the same bytes.
#include "support/expect.h"

#include <furrow/geometry/primitives.h>
#include <furrow/io/image_io.h>
#include <furrow/texture/furrows.h>

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <utility>
#include <numbers>
#include <vector>

namespace furrow {
namespace {

constexpr Index kTileSize = 256;

// FURROW_TEST_PICTURES=DIR: write a height map there as a grey PNG (mid grey = 0).
void picture(const ImageF& h, const char* name) {
  const char* dir = std::getenv("FURROW_TEST_PICTURES");
  if (!dir || !*dir) return;
  float m = 1e-12f;
  for (float v : h.pixels) m = std::max(m, std::abs(v));
  ImageF g(h.height, h.width, 1, ColorSpace::data);
  for (std::size_t i = 0; i < h.pixels.size(); ++i) g.pixels[i] = 0.5f + 0.5f * h.pixels[i] / m;
  write_image(std::filesystem::path(dir) / name, g, PixelFormat::uint8, Overwrite::allow);
}

// The dominant gradient direction of `h` over its central half (the structure tensor), in degrees
// from the x axis in [0, 180), and its coherence in [0, 1].
std::pair<double, double> dominant_gradient(const ImageF& h) {
  double jxx = 0, jyy = 0, jxy = 0;
  for (Index y = kTileSize / 4; y < 3 * kTileSize / 4; ++y) {
    for (Index x = kTileSize / 4; x < 3 * kTileSize / 4; ++x) {
      const double gx = 0.5 * (h.at(y, x + 1, 0) - h.at(y, x - 1, 0)), gy = 0.5 * (h.at(y + 1, x, 0) - h.at(y - 1, x, 0));
      jxx += gx * gx;
      jyy += gy * gy;
      jxy += gx * gy;
    }
  }
  double angle = 0.5 * std::atan2(2 * jxy, jxx - jyy) * 180.0 / std::numbers::pi;
  if (angle < 0) angle += 180.0;
  const double coherence = std::sqrt((jxx - jyy) * (jxx - jyy) + 4 * jxy * jxy) / (jxx + jyy);
  return {angle, coherence};
}

// A 2 x 2 unit grid over the whole UV square: 128 texels per unit. With units_per_mm = 0.01 (the grid
// is 200 mm wide) a spacing of 8 mm is 0.08 units = 10.24 texels. One profile ("skin", no regions:
// everywhere) with a 2 mm crease, 0.5 mm deep at full strain.
struct Scene {
  Mesh rest = make_grid(32, 32, 2.0f, 2.0f);
  ImageF albedo{kTileSize, kTileSize, 3, ColorSpace::srgb, 0.6f};
  ImageF displacement{kTileSize, kTileSize, 1, ColorSpace::data, 0.0f};
  FurrowOptions options(double coverage = 0.6) const {
    FurrowOptions o;
    o.units_per_mm = 0.01;
    FurrowProfile p;
    p.region = "skin";
    p.spacing_mm = 8.0;
    p.width_mm = {2.0, 2.0};
    p.depth_mm = {0.5, 0.5};
    p.coverage = {coverage, coverage};
    p.onset = {0.02, 0.02};
    p.full_strain = 0.1;
    p.darkening = {0.3, 0.3};
    p.elongation = 3;
    o.profiles = {p};
    o.neutral_modulation = 0;
    o.texels.gutter = 0;
    return o;
  }
  MatrixX3fR squeezed(float sx, float sy) const {
    MatrixX3fR p = rest.positions;
    p.col(0) *= sx;
    p.col(1) *= sy;
    return p;
  }
};

// One line region over the whole grid, its centre line the row y = y0 (signed offsets).
FaceRegions line_regions(const Scene& s, const char* name, float y0) {
  const Index nv = s.rest.vertex_count();
  FaceRegions regions;
  regions.unit = 1;
  FaceRegion line;
  line.name = name;
  line.weight.assign(static_cast<std::size_t>(nv), 1.0f);
  line.centerline_offset.resize(static_cast<std::size_t>(nv));
  for (Index v = 0; v < nv; ++v) line.centerline_offset[static_cast<std::size_t>(v)] = s.rest.positions(v, 1) - y0;
  regions.regions = {line};
  return regions;
}

// A fold overlay on `group`: 2 mm wide, 0.5 mm deep at full strain 0.1, onset 0.02, darkening 0.3.
FurrowProfile fold_profile(const char* group) {
  FurrowProfile fold;
  fold.region = group;
  fold.fold = true;
  fold.overlay = true;
  fold.width_mm = {2.0, 2.0};
  fold.depth_mm = {0.5, 0.5};
  fold.coverage = {1.0, 1.0};
  fold.onset = {0.02, 0.02};
  fold.full_strain = 0.1;
  fold.darkening = {0.3, 0.3};
  fold.undulation = 0;
  return fold;
}

// Mean power spectrum along x (rows) and along y (columns) of the central half of `h`.
std::vector<double> spectrum(const ImageF& h, bool along_x) {
  const Index n = kTileSize / 2, o = kTileSize / 4;
  std::vector<double> power(static_cast<std::size_t>(n / 2), 0.0);
  for (Index line = o; line < o + n; ++line) {
    for (Index k = 1; k < n / 2; ++k) {
      std::complex<double> s = 0;
      for (Index j = 0; j < n; ++j) {
        const float v = along_x ? h.at(line, o + j, 0) : h.at(o + j, line, 0);
        s += double(v) * std::polar(1.0, -2.0 * std::numbers::pi * double(k * j) / double(n));
      }
      power[static_cast<std::size_t>(k)] += std::norm(s);
    }
  }
  return power;
}

// The wavelength at the spectrum's peak, refined by a parabola through the peak and its neighbours.
double peak_wavelength(const std::vector<double>& p) {
  std::size_t k = 1;
  for (std::size_t j = 1; j < p.size(); ++j) {
    if (p[j] > p[k]) k = j;
  }
  double shift = 0;
  if (k > 1 && k + 1 < p.size()) {
    const double a = p[k - 1], b = p[k], c = p[k + 1];
    shift = 0.5 * (a - c) / (a - 2 * b + c);
  }
  return double(kTileSize / 2) / (double(k) + shift);
}

TEST(Furrows, UniaxialCompressionGivesPerpendicularCreasesAtTheSpacing) {
  const Scene s;
  const FurrowGenerator g(s.rest, s.albedo, s.displacement, s.options());
  const FurrowMaps f = g.generate(s.squeezed(0.8f, 1.0f));  // compressed along x
  picture(f.height, "furrows_uniaxial_x.png");
  const std::vector<double> px = spectrum(f.height, true);
  // Creases run along y (perpendicular to the compression): the height's gradient is along x.
  const auto [angle, coherence] = dominant_gradient(f.height);
  std::printf("[furrows] gradient direction %.2f deg from x, coherence %.3f\n", angle, coherence);
  EXPECT_LT(std::min(angle, 180.0 - angle), 3.0);
  EXPECT_GT(coherence, 0.7);
  const double expected = 8.0 * 0.01 * kTileSize / 2.0;  // 10.24 texels
  const double measured = peak_wavelength(px);
  std::printf("[furrows] spacing: configured %.2f texels, measured %.2f (%.1f %%)\n", expected, measured,
              100.0 * (measured - expected) / expected);
  EXPECT_NEAR(measured, expected, 0.1 * expected);
  // The orientation field says the same: creases along y.
  EXPECT_NEAR(std::abs(f.orientation.at(kTileSize / 2, kTileSize / 2, 1)), 1.0f, 1e-4f);
  EXPECT_NEAR(f.strain.at(kTileSize / 2, kTileSize / 2, 0), 0.2f, 1e-4f);
  // Creases, not a sinusoid: the height is 0 or below, reaches the full depth (0.5 mm = 0.005 units at
  // strain 0.2 > full strain), and is below half the depth on about width / spacing of the texels
  // where lines show (coverage 1: all but the phase field's singularities).
  float lowest = 0;
  for (float v : f.height.pixels) {
    ASSERT_LE(v, 0.0f);
    lowest = std::min(lowest, v);
  }
  EXPECT_NEAR(lowest, -0.005f, 0.0005f);
  const FurrowMaps full = FurrowGenerator(s.rest, s.albedo, s.displacement, s.options(1.0)).generate(s.squeezed(0.8f, 1.0f));
  std::size_t deep = 0;
  for (float v : full.height.pixels) deep += v < -0.0025f;
  const double share = double(deep) / full.height.pixels.size();
  std::printf("[furrows] share of texels below half depth at coverage 1: %.3f (width / spacing %.3f)\n", share, 2.0 / 8.0);
  EXPECT_NEAR(share, 0.25, 0.06);
  // Compressed the other way: the creases turn.
  const FurrowMaps fy = g.generate(s.squeezed(1.0f, 0.8f));
  const auto [angle_y, coherence_y] = dominant_gradient(fy.height);
  EXPECT_NEAR(angle_y, 90.0, 3.0);
  EXPECT_GT(coherence_y, 0.7);
  EXPECT_NEAR(peak_wavelength(spectrum(fy.height, false)), expected, 0.1 * expected);
}

TEST(Furrows, CoverageSeverityAndStrainDecideHowManyLinesShowAndHowDeep) {
  const Scene s;
  auto crease_share = [&](const FurrowOptions& o, float squeeze) {
    const FurrowMaps f = FurrowGenerator(s.rest, s.albedo, s.displacement, o).generate(s.squeezed(squeeze, 1.0f));
    std::size_t n = 0;
    float lowest = 0;
    for (float v : f.height.pixels) {
      n += v < -0.001f;
      lowest = std::min(lowest, v);
    }
    return std::pair{double(n) / f.height.pixels.size(), lowest};
  };
  const auto [few, few_depth] = crease_share(s.options(0.2), 0.8f);
  const auto [many, many_depth] = crease_share(s.options(0.9), 0.8f);
  std::printf("[furrows] crease texels at coverage 0.2: %.3f, at 0.9: %.3f\n", few, many);
  EXPECT_GT(many, 2.0 * few);
  EXPECT_GT(few, 0.0);
  // depth grows with the square root of the strain past the onset: at 0.06 (half-way to full 0.1 from
  // the onset 0.02) the deepest crease is sqrt(0.5) of the full depth
  const auto [half, half_depth] = crease_share(s.options(0.9), 0.94f);
  EXPECT_NEAR(half_depth / many_depth, std::sqrt(0.5), 0.05);
  EXPECT_LT(half, many);
  // severity interpolates every size between its young and deep values
  FurrowOptions young = s.options(), old = s.options();
  for (FurrowOptions* o : {&young, &old}) {
    o->profiles[0].depth_mm = {0.1, 0.8};
    o->profiles[0].coverage = {0.2, 0.9};
    o->profiles[0].darkening = {0.1, 0.4};
  }
  young.severity = 0;
  old.severity = 1;
  const auto [ys, yd] = crease_share(young, 0.8f);
  const auto [os, od] = crease_share(old, 0.8f);
  EXPECT_NEAR(yd, -0.001f, 0.0002f);
  EXPECT_NEAR(od, -0.008f, 0.0008f);
  EXPECT_GT(os, 2.0 * ys);
}

// Buckling: with undulation 1 the skin between the creases bulges by A cos(psi), the sinusoid whose
// extra arc length takes up the excess strain, A = (spacing / pi) sqrt(min(eps, full) - onset): the
// crests reach +A midway between the creases, the bulge has no mean, and it grows with the square root
// of the excess strain. The line spacing is unchanged.
TEST(Furrows, UndulationBulgesTheSkinBetweenTheCreasesByTheExcessLength) {
  const Scene s;
  FurrowOptions flat = s.options(1.0), buckled = flat;
  buckled.profiles[0].undulation = 1;
  auto amplitude = [](double eps) { return 0.08 / std::numbers::pi * std::sqrt(std::min(eps, 0.1) - 0.02); };
  for (const float squeeze : {0.8f, 0.94f}) {
    const double eps = 1.0 - squeeze;
    const FurrowMaps a = FurrowGenerator(s.rest, s.albedo, s.displacement, flat).generate(s.squeezed(squeeze, 1.0f));
    const FurrowMaps b = FurrowGenerator(s.rest, s.albedo, s.displacement, buckled).generate(s.squeezed(squeeze, 1.0f));
    picture(b.height, squeeze < 0.9f ? "furrows_buckled.png" : "furrows_buckled_half.png");
    double highest = 0, mean = 0;
    std::size_t n = 0, at_crest_without_crease = 0, crests = 0;
    for (Index y = kTileSize / 4; y < 3 * kTileSize / 4; ++y) {
      for (Index x = kTileSize / 4; x < 3 * kTileSize / 4; ++x) {
        const double bulge = b.height.at(y, x, 0) - a.height.at(y, x, 0);
        highest = std::max(highest, double(b.height.at(y, x, 0)));
        mean += bulge;
        ++n;
        if (bulge > 0.9 * amplitude(eps)) {
          ++crests;
          at_crest_without_crease += a.height.at(y, x, 0) > -0.05f * 0.005f;
        }
      }
    }
    mean /= double(n);
    std::printf("[furrows] strain %.2f: highest crest %.5f units, buckling amplitude %.5f, mean bulge %.6f\n", eps,
                highest, amplitude(eps), mean);
    EXPECT_NEAR(highest, amplitude(eps), 0.08 * amplitude(eps));
    EXPECT_LT(std::abs(mean), 0.15 * amplitude(eps));
    ASSERT_GT(crests, 0u);
    EXPECT_GT(double(at_crest_without_crease) / double(crests), 0.95) << "crests lie between the creases";
    if (squeeze < 0.9f) {
      const double without = peak_wavelength(spectrum(a.height, true)), with = peak_wavelength(spectrum(b.height, true));
      EXPECT_NEAR(with, without, 0.03 * without) << "the bulge keeps the creases' spacing";
    }
  }
  // a fold has no pattern to bulge
  FurrowOptions fold = flat;
  fold.profiles[0].region = "nasolabial";
  fold.profiles[0].fold = true;
  fold.profiles[0].undulation = 0.5;
  test::expect_invalid([&] { FurrowGenerator(s.rest, s.albedo, s.displacement, fold); }, "a fold has no line pattern");
}

TEST(Furrows, NoCompressionAndStrainBelowTheOnsetGiveNoCreases) {
  const Scene s;
  const FurrowGenerator g(s.rest, s.albedo, s.displacement, s.options());
  for (const MatrixX3fR& p : {s.rest.positions, s.squeezed(1.2f, 1.1f), s.squeezed(0.99f, 1.0f)}) {
    const FurrowMaps f = g.generate(p);
    for (float v : f.height.pixels) ASSERT_EQ(v, 0.0f);
    EXPECT_EQ(f.displacement.pixels, s.displacement.pixels);
    EXPECT_EQ(f.albedo.pixels, s.albedo.pixels) << "flat maps have no detail to smooth";
  }
}

TEST(Furrows, StretchSmoothsTheNeutralsDetailAndLightensItsCreases) {
  Scene s;
  // the neutral has fine lines: a displacement ripple and darker albedo stripes 4 texels apart
  for (Index y = 0; y < kTileSize; ++y)
    for (Index x = 0; x < kTileSize; ++x) {
      const bool line = x % 4 == 0;
      s.displacement.at(y, x, 0) = line ? -2e-4f : 0.0f;
      for (Index c = 0; c < 3; ++c) s.albedo.at(y, x, c) = line ? 0.45f : 0.6f;
    }
  FurrowOptions o = s.options();
  o.stretch_blur_mm = 4;  // 5 texels: the blur is the stripes' mean
  const FurrowGenerator g(s.rest, s.albedo, s.displacement, o);
  const FurrowMaps f = g.generate(s.squeezed(1.15f, 1.0f));  // stretched by 15 % (> stretch_full 0.1)
  EXPECT_NEAR(f.stretch.at(kTileSize / 2, kTileSize / 2, 0), 0.15f, 1e-3f);
  for (float v : f.height.pixels) ASSERT_EQ(v, 0.0f) << "stretch makes no creases";
  const Index y = kTileSize / 2, x = kTileSize / 2;  // x % 4 == 0: a line
  // 80 % of the detail is gone, and the line is lighter, the skin between lines as it was
  const double before = s.displacement.at(y, x, 0) - s.displacement.at(y, x + 2, 0);
  const double after = f.displacement.at(y, x, 0) - f.displacement.at(y, x + 2, 0);
  EXPECT_NEAR(after / before, 0.2, 0.05);
  EXPECT_GT(f.albedo.at(y, x, 0), 0.45f + 0.02f);
  EXPECT_LT(f.albedo.at(y, x, 0), 0.6f);
  EXPECT_FLOAT_EQ(f.albedo.at(y, x + 2, 0), 0.6f) << "only darker-than-surroundings texels lighten";
  // unstretched: the neutral, bit for bit
  const FurrowMaps rest = g.generate(s.rest.positions);
  EXPECT_EQ(rest.displacement.pixels, s.displacement.pixels);
  EXPECT_EQ(rest.albedo.pixels, s.albedo.pixels);
}

// A fold that opens flat (the upper lid closing): its shadow in the albedo, a band a few millimetres
// across, and its groove in the displacement go where the profile has unfold_mm at the band's scale;
// the 1 mm stretch rule alone leaves the band's middle as it was.
TEST(Furrows, UnfoldingLiftsAFoldsShadowAtItsOwnScale) {
  Scene s;
  // 6 texels = 4.7 mm wide, across y (the stretch is along y, opening it)
  for (Index y = 0; y < kTileSize; ++y) {
    const bool band = y >= kTileSize / 2 - 3 && y < kTileSize / 2 + 3;
    for (Index x = 0; x < kTileSize; ++x) {
      s.displacement.at(y, x, 0) = band ? -2e-4f : 0.0f;
      for (Index c = 0; c < 3; ++c) s.albedo.at(y, x, c) = band ? 0.3f : 0.6f;
    }
  }
  const auto run = [&](double unfold_mm) {
    FurrowOptions o = s.options();
    o.profiles[0].unfold_mm = unfold_mm;
    const FurrowGenerator g(s.rest, s.albedo, s.displacement, o);
    return g.generate(s.squeezed(1.0f, 1.15f));
  };
  const FurrowMaps plain = run(0), unfolded = run(4.0);
  const Index y = kTileSize / 2, x = kTileSize / 2;
  // Linear-light lightening towards a 4 mm blur (sigma 5.1 texels: 44 % of it is band) by 0.6:
  // 0.3 -> about 0.43 in sRGB; towards the 1 mm blur, under 0.01.
  EXPECT_NEAR(unfolded.albedo.at(y, x, 0), 0.43f, 0.02f);
  EXPECT_LT(plain.albedo.at(y, x, 0) - 0.3f, 0.01f);
  EXPECT_FLOAT_EQ(unfolded.albedo.at(y - 20, x, 0), 0.6f) << "skin lighter than its surroundings is kept";
  // The groove: 80 % of its 4 mm detail (56 % of its depth) removed, against 2 % at 1 mm.
  EXPECT_NEAR(unfolded.displacement.at(y, x, 0) / -2e-4f, 1.0 - 0.8 * 0.56, 0.05);
  EXPECT_GT(plain.displacement.at(y, x, 0) / -2e-4f, 0.95);
  // unstretched: the neutral, bit for bit
  FurrowOptions o = s.options();
  o.profiles[0].unfold_mm = 4.0;
  const FurrowMaps rest = FurrowGenerator(s.rest, s.albedo, s.displacement, o).generate(s.rest.positions);
  EXPECT_EQ(rest.albedo.pixels, s.albedo.pixels);
  EXPECT_EQ(rest.displacement.pixels, s.displacement.pixels);
}

// A fold driven by stretch (the closed upper lid's crease): one crease along its region's line,
// absent at rest and under compression, as deep as the profile at full stretch and by the square
// root below it; an overlay leaves the partition of the skin, and the skin's own pattern, as it was.
TEST(Furrows, AStretchDrivenFoldCreasesAlongItsLineWhereTheSkinIsPulledTaut) {
  const Scene s;
  const float y0 = 0.5f * (s.rest.positions.col(1).minCoeff() + s.rest.positions.col(1).maxCoeff());  // a vertex row
  const FaceRegions regions = line_regions(s, "upper_lid_crease_right", y0);
  FurrowOptions o = s.options();
  FurrowProfile crease = fold_profile("upper_lid_creases");  // 2 mm = 0.02 units: 2.56 texels at half depth
  crease.driver = FurrowDriver::stretch;
  o.profiles.push_back(crease);
  const FurrowGenerator g(s.rest, s.albedo, s.displacement, o, &regions);
  const Index x = kTileSize / 2;
  const Index row = static_cast<Index>(std::lround((1.0f - 0.5f) * kTileSize));  // v = 0.5 at the line
  const auto deepest = [&](const FurrowMaps& f) {
    float h = 0;
    for (Index y = 0; y < kTileSize; ++y) h = std::min(h, f.height.at(y, x, 0));
    return h;
  };
  for (const MatrixX3fR& p : {s.rest.positions, s.squeezed(1.0f, 1.01f)}) {
    const FurrowMaps f = g.generate(p);
    for (float v : f.height.pixels) ASSERT_EQ(v, 0.0f) << "no stretch above the onset, no crease";
  }
  const float depth = 0.5f * 0.01f;
  const FurrowMaps full = g.generate(s.squeezed(1.0f, 1.15f));
  EXPECT_NEAR(deepest(full), -depth, 0.12f * depth);
  EXPECT_NEAR(full.height.at(row, x, 0), deepest(full), 0.12f * depth) << "the crease is on its line";
  EXPECT_GT(full.height.at(row + 6, x, 0), -0.02f * depth) << "one crease, 2 mm wide: 6 texels away it is gone";
  EXPECT_GT(full.height.at(row - 6, x, 0), -0.02f * depth);
  EXPECT_LT(full.albedo.at(row, x, 0), 0.6f * 0.98f) << "the crease darkens";
  const FurrowMaps half = g.generate(s.squeezed(1.0f, 1.04f));  // sqrt((0.04 - 0.02) / 0.08) = 0.5
  EXPECT_NEAR(deepest(half) / deepest(full), 0.5, 0.05);
  // The overlay adds on top of the skin's partition: the skin's compression pattern is as without it.
  const FurrowGenerator skin_only(s.rest, s.albedo, s.displacement, s.options(), &regions);
  const MatrixX3fR squeezed = s.squeezed(0.9f, 1.0f);
  EXPECT_EQ(g.generate(squeezed).height.pixels, skin_only.generate(squeezed).height.pixels);
  FurrowOptions partitioned = o;
  partitioned.profiles.back().overlay = false;
  const FurrowGenerator shared(s.rest, s.albedo, s.displacement, partitioned, &regions);
  EXPECT_NE(shared.generate(squeezed).height.pixels, skin_only.generate(squeezed).height.pixels)
      << "not an overlay, the line's region takes its weight from the skin";
  // a line pattern cannot be driven by stretch
  FurrowOptions pattern = o;
  pattern.profiles.back().fold = false;
  pattern.profiles.back().region = "upper_eyelids";
  test::expect_invalid([&] { FurrowGenerator(s.rest, s.albedo, s.displacement, pattern, &regions); },
                       "only a fold can be driven by stretch");
}

// A fold whose line runs between two rows of vertices, half a 6.5 mm edge from each, still reaches
// its depth on the line: the centre line's signed offset interpolates linearly across the
// triangles it crosses (interpolating the unsigned distance would leave 3.2 mm there, where a 2 mm
// wide crease is gone).
TEST(Furrows, AFoldReachesItsDepthBetweenVertices) {
  const Scene s;
  const float y_min = s.rest.positions.col(1).minCoeff(), y_max = s.rest.positions.col(1).maxCoeff();
  const float edge = (y_max - y_min) / 31.0f;
  const float y0 = 0.5f * (y_min + y_max) + 0.5f * edge;  // between two vertex rows
  const FaceRegions regions = line_regions(s, "glabellar_line_right", y0);
  FurrowOptions o = s.options();
  o.profiles = {fold_profile("glabellar_lines")};
  const FurrowGenerator g(s.rest, s.albedo, s.displacement, o, &regions);
  const FurrowMaps f = g.generate(s.squeezed(1.0f, 0.85f));  // compressed across the line, past full strain
  const Index x = kTileSize / 2;
  Index deepest_row = 0;
  for (Index y = 0; y < kTileSize; ++y)
    if (f.height.at(y, x, 0) < f.height.at(deepest_row, x, 0)) deepest_row = y;
  const float depth = 0.5f * 0.01f;
  EXPECT_NEAR(f.height.at(deepest_row, x, 0), -depth, 0.1f * depth);
  // texel rows run down in v: the line's row is (1 - v) of the tile, v = (y0 - y_min) / (y_max - y_min)
  const float line_row = (1.0f - (y0 - y_min) / (y_max - y_min)) * static_cast<float>(kTileSize);
  EXPECT_NEAR(static_cast<float>(deepest_row), line_row, 1.5f) << "the crease is on its line, not on a vertex row";
}

TEST(Furrows, SameSeedSameBytesOtherSeedOtherPattern) {
  const Scene s;
  const MatrixX3fR p = s.squeezed(0.85f, 1.0f);
  FurrowOptions o = s.options();
  const FurrowMaps a = FurrowGenerator(s.rest, s.albedo, s.displacement, o).generate(p, 3);
  const FurrowMaps b = FurrowGenerator(s.rest, s.albedo, s.displacement, o).generate(p, 3);
  EXPECT_EQ(a.height.pixels, b.height.pixels);
  EXPECT_EQ(a.albedo.pixels, b.albedo.pixels);
  const FurrowMaps c = FurrowGenerator(s.rest, s.albedo, s.displacement, o).generate(p, 4);
  o.seed = 1;
  const FurrowMaps d = FurrowGenerator(s.rest, s.albedo, s.displacement, o).generate(p, 3);
  EXPECT_NE(a.height.pixels, c.height.pixels) << "another salt (expression)";
  EXPECT_NE(a.height.pixels, d.height.pixels) << "another seed (identity)";
}

TEST(Furrows, AlbedoDarkensInTheCreasesOnlyAndWarmer) {
  const Scene s;
  const FurrowMaps f = FurrowGenerator(s.rest, s.albedo, s.displacement, s.options()).generate(s.squeezed(0.8f, 1.0f));
  std::size_t creases = 0;
  for (std::size_t i = 0; i < f.height.pixels.size(); ++i) {
    const float h = f.height.pixels[i];
    const float r = f.albedo.pixels[3 * i], b = f.albedo.pixels[3 * i + 2];
    if (h == 0) {
      EXPECT_EQ(r, 0.6f);
    } else {
      EXPECT_LE(r, 0.6f);
      EXPECT_LE(b, r) << "blue darkens more than red";
      creases += r < 0.55f;
    }
  }
  EXPECT_GT(creases, f.height.pixels.size() / 20);
}

TEST(Furrows, NeutralDetailModulatesTheDepth) {
  Scene s;
  for (Index y = 0; y < kTileSize; ++y) {
    for (Index x = 0; x < kTileSize; ++x) s.displacement.at(y, x, 0) = (x < kTileSize / 2) ? 0.0f : ((x + y) % 2 ? 1e-3f : -1e-3f);
  }
  FurrowOptions o = s.options();
  o.neutral_modulation = 0.5;
  const FurrowMaps f = FurrowGenerator(s.rest, s.albedo, s.displacement, o).generate(s.squeezed(0.8f, 1.0f));
  // No stretch: the displacement is the neutral's plus the creases.
  for (std::size_t i = 0; i < f.height.pixels.size(); ++i) {
    EXPECT_FLOAT_EQ(f.displacement.pixels[i], s.displacement.pixels[i] + f.height.pixels[i]);
  }
  o.neutral_modulation = 0;
  const FurrowMaps plain = FurrowGenerator(s.rest, s.albedo, s.displacement, o).generate(s.squeezed(0.8f, 1.0f));
  EXPECT_NE(f.height.pixels, plain.height.pixels);
}

TEST(Furrows, BadInputIsRefused) {
  const Scene s;
  auto refused = [&](const std::function<void(FurrowOptions&)>& change, const std::string& fragment) {
    FurrowOptions o = s.options();
    change(o);
    test::expect_invalid([&] { FurrowGenerator(s.rest, s.albedo, s.displacement, o); }, fragment);
  };
  refused([](FurrowOptions& o) { o.profiles[0].spacing_mm = 0; }, "furrow profile 'skin': spacing must be > 0");
  refused([](FurrowOptions& o) { o.profiles[0].onset = {0.2, 0.2}; }, "full strain must be above the onset");
  refused([](FurrowOptions& o) { o.profiles[0].coverage = {0, 0.5}; }, "coverage must be in (0");
  refused([](FurrowOptions& o) { o.profiles[0].undulation = 1.5; }, "undulation must be in [0, 1]");
  refused([](FurrowOptions& o) { o.profiles[0].unfold_mm = -1; }, "unfold scale must be 0 (none) to 50 mm");
  refused([](FurrowOptions& o) { o.profiles[0].region = "cheeks"; }, "furrow profile 'cheeks': unknown face region group");
  refused([](FurrowOptions& o) { o.profiles[0].region = "forehead", o.profiles[0].fold = true; }, "centre line");
  refused([](FurrowOptions& o) { o.severity = 1.5; }, "severity must be in [0, 1]");
  refused([](FurrowOptions& o) { o.units_per_mm = -1; }, "units per millimetre");
  Mesh no_uv = s.rest;
  no_uv.uvs.resize(0, 2);
  no_uv.face_uvs.clear();
  test::expect_invalid([&] { FurrowGenerator(no_uv, s.albedo, s.displacement, s.options()); }, "no UVs");
  const FurrowGenerator g(s.rest, s.albedo, s.displacement, s.options());
  test::expect_invalid([&] { g.generate(MatrixX3fR::Zero(4, 3)); }, "has 4 vertices");
  EXPECT_NO_THROW(validate(FurrowOptions{})) << "the defaults are valid";
}

}  // namespace
}  // namespace furrow
