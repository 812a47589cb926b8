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
// is 200 mm wide) a wavelength of 8 mm is 0.08 units = 10.24 texels.
struct Scene {
  Mesh rest = make_grid(32, 32, 2.0f, 2.0f);
  ImageF albedo{kTileSize, kTileSize, 3, ColorSpace::srgb, 0.6f};
  ImageF displacement{kTileSize, kTileSize, 1, ColorSpace::data, 0.0f};
  FurrowOptions options() const {
    FurrowOptions o;
    o.units_per_mm = 0.01;
    o.fine.gain = 0;  // one layer, so that the spectrum has one peak
    o.deep = {8.0, 0.02, 1.0};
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

TEST(Furrows, UniaxialCompressionGivesPerpendicularFurrowsAtTheWavelength) {
  const Scene s;
  const FurrowGenerator g(s.rest, s.albedo, s.displacement, s.options());
  const FurrowMaps f = g.generate(s.squeezed(0.8f, 1.0f));  // compressed along x
  picture(f.height, "furrows_uniaxial_x.png");
  const std::vector<double> px = spectrum(f.height, true);
  // Furrows run along y (perpendicular to the compression): the height's gradient is along x.
  const auto [angle, coherence] = dominant_gradient(f.height);
  std::printf("[furrows] gradient direction %.2f deg from x, coherence %.3f\n", angle, coherence);
  EXPECT_LT(std::min(angle, 180.0 - angle), 3.0);
  EXPECT_GT(coherence, 0.8);
  const double expected = 8.0 * 0.01 * kTileSize / 2.0;  // 10.24 texels
  const double measured = peak_wavelength(px);
  std::printf("[furrows] wavelength: configured %.2f texels, measured %.2f (%.1f %%)\n", expected, measured,
              100.0 * (measured - expected) / expected);
  EXPECT_NEAR(measured, expected, 0.1 * expected);
  // The orientation field says the same: furrows along y.
  EXPECT_NEAR(std::abs(f.orientation.at(kTileSize / 2, kTileSize / 2, 1)), 1.0f, 1e-4f);
  EXPECT_NEAR(f.strain.at(kTileSize / 2, kTileSize / 2, 0), 0.2f, 1e-4f);
  // The amplitude: (lambda / pi) sqrt(eps - onset) = 8 mm / pi * sqrt(0.18) = 1.08 mm = 0.0108 units RMS.
  double sum2 = 0;
  for (float v : f.height.pixels) sum2 += double(v) * v;
  const double rms = std::sqrt(sum2 / f.height.pixels.size());
  const double amplitude = 8.0 / std::numbers::pi * std::sqrt(0.18) * 0.01;
  std::printf("[furrows] height RMS %.5f units, buckling amplitude %.5f\n", rms, amplitude);
  EXPECT_NEAR(rms, amplitude, 0.35 * amplitude);
  // Compressed the other way: the furrows turn.
  const FurrowMaps fy = g.generate(s.squeezed(1.0f, 0.8f));
  const auto [angle_y, coherence_y] = dominant_gradient(fy.height);
  EXPECT_NEAR(angle_y, 90.0, 3.0);
  EXPECT_GT(coherence_y, 0.8);
  EXPECT_NEAR(peak_wavelength(spectrum(fy.height, false)), expected, 0.1 * expected);
}

TEST(Furrows, NoCompressionAndStrainBelowTheOnsetGiveNoFurrows) {
  const Scene s;
  const FurrowGenerator g(s.rest, s.albedo, s.displacement, s.options());
  for (const MatrixX3fR& p : {s.rest.positions, s.squeezed(1.2f, 1.1f), s.squeezed(0.99f, 1.0f)}) {
    const FurrowMaps f = g.generate(p);
    for (float v : f.height.pixels) ASSERT_EQ(v, 0.0f);
    EXPECT_EQ(f.displacement.pixels, s.displacement.pixels);
    EXPECT_EQ(f.albedo.pixels, s.albedo.pixels);
  }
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

TEST(Furrows, AlbedoDarkensInTheValleysOnly) {
  const Scene s;
  const FurrowMaps f = FurrowGenerator(s.rest, s.albedo, s.displacement, s.options()).generate(s.squeezed(0.8f, 1.0f));
  std::size_t valleys = 0;
  for (std::size_t i = 0; i < f.height.pixels.size(); ++i) {
    const float h = f.height.pixels[i], a = f.albedo.pixels[3 * i];
    if (h >= 0) {
      EXPECT_EQ(a, 0.6f);
    } else {
      EXPECT_LE(a, 0.6f);
      valleys += a < 0.59f;
    }
  }
  EXPECT_GT(valleys, f.height.pixels.size() / 10);
}

TEST(Furrows, NeutralDetailModulatesTheAmplitude) {
  Scene s;
  for (Index y = 0; y < kTileSize; ++y) {
    for (Index x = 0; x < kTileSize; ++x) s.displacement.at(y, x, 0) = (x < kTileSize / 2) ? 0.0f : ((x + y) % 2 ? 1e-3f : -1e-3f);
  }
  FurrowOptions o = s.options();
  o.neutral_modulation = 0.5;
  const FurrowMaps f = FurrowGenerator(s.rest, s.albedo, s.displacement, o).generate(s.squeezed(0.8f, 1.0f));
  // The furrow height is the displacement minus the neutral's.
  for (std::size_t i = 0; i < f.height.pixels.size(); ++i) {
    EXPECT_FLOAT_EQ(f.displacement.pixels[i], s.displacement.pixels[i] + f.height.pixels[i]);
  }
  o.neutral_modulation = 0;
  const FurrowMaps plain = FurrowGenerator(s.rest, s.albedo, s.displacement, o).generate(s.squeezed(0.8f, 1.0f));
  EXPECT_NE(f.height.pixels, plain.height.pixels);
}

TEST(Furrows, BadInputIsRefused) {
  const Scene s;
  FurrowOptions o = s.options();
  o.deep.wavelength_mm = 0;
  test::expect_invalid([&] { FurrowGenerator(s.rest, s.albedo, s.displacement, o); }, "deep furrow wavelength");
  o = s.options();
  o.units_per_mm = -1;
  test::expect_invalid([&] { FurrowGenerator(s.rest, s.albedo, s.displacement, o); }, "units per millimetre");
  Mesh no_uv = s.rest;
  no_uv.uvs.resize(0, 2);
  no_uv.face_uvs.clear();
  test::expect_invalid([&] { FurrowGenerator(no_uv, s.albedo, s.displacement, s.options()); }, "no UVs");
  const FurrowGenerator g(s.rest, s.albedo, s.displacement, s.options());
  test::expect_invalid([&] { g.generate(MatrixX3fR::Zero(4, 3)); }, "has 4 vertices");
}

}  // namespace
}  // namespace furrow
