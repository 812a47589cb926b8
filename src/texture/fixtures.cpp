#include <furrow/core/detail/font5x7.h>
#include <furrow/core/error.h>
#include <furrow/texture/fixtures.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace furrow {
namespace {

std::uint64_t mix(std::uint64_t x) {  // splitmix64 finaliser
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

float hash01(std::uint64_t seed, std::uint64_t a, std::uint64_t b) {
  return static_cast<float>(mix(seed ^ mix(a * 0x100000001b3ull + b)) >> 40) / float(1 << 24);
}

// Smooth value noise on a grid of `cell` texels.
float value_noise(std::uint64_t seed, double x, double y, double cell) {
  const double gx = x / cell, gy = y / cell;
  const auto ix = static_cast<std::int64_t>(std::floor(gx)), iy = static_cast<std::int64_t>(std::floor(gy));
  const double fx = gx - ix, fy = gy - iy;
  const double sx = fx * fx * (3 - 2 * fx), sy = fy * fy * (3 - 2 * fy);
  auto h = [&](std::int64_t a, std::int64_t b) { return hash01(seed, static_cast<std::uint64_t>(a), static_cast<std::uint64_t>(b)); };
  const double top = h(ix, iy) * (1 - sx) + h(ix + 1, iy) * sx;
  const double bottom = h(ix, iy + 1) * (1 - sx) + h(ix + 1, iy + 1) * sx;
  return static_cast<float>(top * (1 - sy) + bottom * sy);
}

}  // namespace

WrinkleMaps make_fixture_maps(Index width, Index height, std::uint64_t seed) {
  require(width >= 1 && height >= 1 && width <= 32768 && height <= 32768,
          "fixture maps need 1 to 32768 texels per side");
  WrinkleMaps m;
  m.albedo_neutral = ImageF(height, width, 3, ColorSpace::srgb);
  m.albedo_compressed = m.albedo_neutral;
  m.albedo_expanded = m.albedo_neutral;
  m.displacement_neutral = ImageF(height, width, 1, ColorSpace::data);
  m.displacement_compressed = m.displacement_neutral;
  m.displacement_expanded = m.displacement_neutral;
  const float skin[3] = {0.80f, 0.62f, 0.52f}, pale[3] = {0.96f, 0.82f, 0.84f};
  tbb::parallel_for(Index{0}, height, [&](Index y) {
    for (Index x = 0; x < width; ++x) {
      const double blotch = value_noise(seed, x, y, 96.0) - 0.5;
      const double fine = hash01(seed + 1, static_cast<std::uint64_t>(x), static_cast<std::uint64_t>(y)) - 0.5;
      // Furrow lines: raised cosine, 1 at the centre of each 24-texel line, 0 between.
      const double phase = std::fmod(double(y), 24.0) / 24.0;
      const double line = std::pow(std::max(0.0, std::cos(2 * std::numbers::pi * (phase - 0.5))), 6.0);
      const bool dot = (x % 8 < 2) && (y % 8 < 2);
      const std::size_t i = static_cast<std::size_t>(y) * width + x;
      for (int c = 0; c < 3; ++c) {
        const float n = std::clamp(static_cast<float>(skin[c] * (1.0 + 0.12 * blotch) + 0.03 * fine), 0.0f, 1.0f);
        m.albedo_neutral.pixels[3 * i + c] = n;
        m.albedo_compressed.pixels[3 * i + c] = std::clamp(static_cast<float>(n * 0.72 * (1.0 - 0.4 * line)), 0.0f, 1.0f);
        const float e = 0.5f * n + 0.5f * pale[c];
        m.albedo_expanded.pixels[3 * i + c] = std::clamp(dot ? e * 0.9f : e, 0.0f, 1.0f);
      }
      const float dn = static_cast<float>(0.004 * fine);
      m.displacement_neutral.pixels[i] = dn;
      m.displacement_compressed.pixels[i] = static_cast<float>(dn - 0.05 * line);
      m.displacement_expanded.pixels[i] = 0.25f * dn;
    }
  });
  return m;
}

FixtureExpressionTextures make_fixture_expression(const ImageF& na, const ImageF& nd, Index index,
                                                  const std::string& label) {
  require(!na.empty() && na.channels >= 3, "fixture expression textures need a 3- or 4-channel neutral albedo");
  require(!nd.empty() && nd.channels == 1, "fixture expression textures need a 1-channel neutral displacement");
  require(index >= 0, "fixture expression index must be 0 or more");
  FixtureExpressionTextures f;
  // Hue by the golden angle, full saturation, value 0.9 (HSV to RGB).
  const double hue = std::fmod(index * 0.61803398875, 1.0) * 6.0;
  const double c = 0.9, x = c * (1 - std::abs(std::fmod(hue, 2.0) - 1));
  const int sector = static_cast<int>(hue);
  const double rgb[6][3] = {{c, x, 0}, {x, c, 0}, {0, c, x}, {0, x, c}, {x, 0, c}, {c, 0, x}};
  for (int k = 0; k < 3; ++k) f.tint[static_cast<std::size_t>(k)] = static_cast<float>(rgb[sector][k] + 0.05);
  f.albedo = na;
  const Index cell = 64, scale = 2;  // a label every 64 texels, glyphs drawn 2x
  const Index label_w = static_cast<Index>(label.size()) * 6 * scale;
  tbb::parallel_for(Index{0}, na.height, [&](Index yy) {
    for (Index xx = 0; xx < na.width; ++xx) {
      bool ink = false;
      const Index cy = yy % cell, row = yy / cell;
      const Index cx = (xx + (row % 2) * cell / 2) % std::max(cell, label_w + 8);
      if (cy >= 4 && cy < 4 + 7 * scale && cx >= 4 && cx < 4 + label_w) {
        const Index gx = (cx - 4) / scale, gy = (cy - 4) / scale;
        const std::size_t ch = static_cast<std::size_t>(gx / 6);
        if (ch < label.size() && gx % 6 < 5) {
          if (const detail::Glyph* g = detail::find_glyph(label[ch])) {
            ink = g->rows[static_cast<std::size_t>(gy)][static_cast<std::size_t>(gx % 6)] == '#';
          }
        }
      }
      for (Index k = 0; k < 3; ++k) {
        float& v = f.albedo.at(yy, xx, k);
        v = 0.55f * v + 0.45f * f.tint[static_cast<std::size_t>(k)];
        if (ink) v *= 0.25f;
      }
    }
  });
  f.displacement = nd;
  const double angle = index * 37.0 * std::numbers::pi / 180.0;
  const double ca = std::cos(angle), sa = std::sin(angle);
  for (Index yy = 0; yy < nd.height; ++yy) {
    for (Index xx = 0; xx < nd.width; ++xx) {
      const double t = (xx * ca + yy * sa) / 16.0;
      f.displacement.at(yy, xx, 0) += static_cast<float>(0.02 * std::pow(std::cos(std::numbers::pi * t), 8.0));
    }
  }
  return f;
}

}  // namespace furrow
