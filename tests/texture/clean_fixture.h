#pragma once
// Known artefacts and wrinkles over the Lee Perry-Smith albedo, for the cleaning tests (library and
// CLI): hair-like strands (thin curved strokes, dark and faint) and noise blotches pasted at seeded,
// recorded places; multiplicative wrinkle darkening (forehead furrows, crow's feet, a nasolabial
// fold), partly overlapping the artefacts. Everything is quantised to 8 bits like a texture file.

#include <furrow/core/image.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace furrow::test {

struct Stroke {
  float x0, y0, x1, y1, x2, y2;  // quadratic Bezier control points, texels
  float width;                   // texels; coverage is hard: texel centre within width / 2
  float alpha;                   // mix towards the hair colour
};

struct Blotch {
  float cx, cy, rx, ry;  // ellipse, texels
  unsigned seed;
};

struct CleanScene {
  std::vector<Stroke> dark, faint;
  std::vector<Blotch> blotches;
  ImageF darkening;  // H x W x 1, the wrinkle darkening d in [0, 0.35]: expression = clean * (1 - d)
};

inline float quantise(float v) { return std::round(std::clamp(v, 0.0f, 1.0f) * 255.0f) / 255.0f; }

/// Texels a stroke covers, as (y * W + x).
inline std::vector<std::size_t> stroke_texels(const Stroke& s, Index W, Index H) {
  std::vector<std::pair<float, float>> pts;
  for (int k = 0; k <= 64; ++k) {
    const float t = k / 64.0f, a = (1 - t) * (1 - t), b = 2 * (1 - t) * t, c = t * t;
    pts.emplace_back(a * s.x0 + b * s.x1 + c * s.x2, a * s.y0 + b * s.y1 + c * s.y2);
  }
  float xmin = 1e9f, xmax = -1e9f, ymin = 1e9f, ymax = -1e9f;
  for (auto [x, y] : pts) {
    xmin = std::min(xmin, x), xmax = std::max(xmax, x), ymin = std::min(ymin, y), ymax = std::max(ymax, y);
  }
  const float r = s.width / 2;
  std::vector<std::size_t> out;
  for (Index y = std::max<Index>(0, Index(ymin - r - 1)); y <= std::min<Index>(H - 1, Index(ymax + r + 1)); ++y) {
    for (Index x = std::max<Index>(0, Index(xmin - r - 1)); x <= std::min<Index>(W - 1, Index(xmax + r + 1)); ++x) {
      const float px = x + 0.5f, py = y + 0.5f;
      float best = 1e9f;
      for (std::size_t k = 0; k + 1 < pts.size(); ++k) {
        const float ax = pts[k].first, ay = pts[k].second, bx = pts[k + 1].first, by = pts[k + 1].second;
        const float dx = bx - ax, dy = by - ay, l2 = dx * dx + dy * dy;
        const float t = l2 > 0 ? std::clamp(((px - ax) * dx + (py - ay) * dy) / l2, 0.0f, 1.0f) : 0.0f;
        const float ex = ax + t * dx - px, ey = ay + t * dy - py;
        best = std::min(best, ex * ex + ey * ey);
      }
      if (best <= r * r) out.push_back(static_cast<std::size_t>(y) * W + x);
    }
  }
  return out;
}

/// The scene for a W x H texture (the tests use Lee Perry-Smith's 1024 x 1024 albedo). Artefact
/// positions are seeded; three strands and one blotch are placed across the wrinkle regions.
inline CleanScene make_clean_scene(Index W, Index H, unsigned seed = 7) {
  CleanScene s;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> ux(0.08f * W, 0.92f * W), uy(0.08f * H, 0.92f * H), off(-60, 60);
  auto stroke = [&](float x, float y, float width, float alpha) {
    const float len = std::uniform_real_distribution<float>(40, 120)(rng), ang = std::uniform_real_distribution<float>(0, 6.283f)(rng);
    const float ex = x + len * std::cos(ang), ey = y + len * std::sin(ang);
    return Stroke{x, y, (x + ex) / 2 + off(rng) * 0.5f, (y + ey) / 2 + off(rng) * 0.5f, ex, ey, width, alpha};
  };
  std::uniform_real_distribution<float> wd(2.0f, 3.2f), wf(1.6f, 2.6f);
  for (int k = 0; k < 30; ++k) s.dark.push_back(stroke(ux(rng), uy(rng), wd(rng), 0.85f));
  for (int k = 0; k < 20; ++k) s.faint.push_back(stroke(ux(rng), uy(rng), wf(rng), 0.4f));
  // Across the forehead furrows and the crow's feet (overlaps with the wrinkles).
  s.dark.push_back({0.42f * W, 0.20f * H, 0.47f * W, 0.25f * H, 0.52f * W, 0.22f * H, 2.5f, 0.85f});
  s.faint.push_back({0.58f * W, 0.18f * H, 0.60f * W, 0.24f * H, 0.63f * W, 0.27f * H, 2.0f, 0.4f});
  s.dark.push_back({0.30f * W, 0.33f * H, 0.33f * W, 0.36f * H, 0.31f * W, 0.40f * H, 2.2f, 0.85f});
  std::uniform_real_distribution<float> ur(5, 14);
  for (int k = 0; k < 12; ++k) s.blotches.push_back({ux(rng), uy(rng), ur(rng), ur(rng), unsigned(rng())});
  s.blotches.push_back({0.66f * W, 0.34f * H, 9, 6, 99});

  // Wrinkle darkening: forehead furrows (horizontal), crow's feet (radiating), one nasolabial fold.
  s.darkening = ImageF(H, W, 1, ColorSpace::data, 0.0f);
  for (Index y = 0; y < H; ++y) {
    for (Index x = 0; x < W; ++x) {
      const float u = (x + 0.5f) / W, v = (y + 0.5f) / H;
      float d = 0;
      if (u > 0.36f && u < 0.66f && v > 0.16f && v < 0.28f) {  // forehead
        const float win = std::sin(3.14159f * (u - 0.36f) / 0.30f) * std::sin(3.14159f * (v - 0.16f) / 0.12f);
        const float f = std::pow(std::max(0.0f, std::sin(2 * 3.14159f * v * H / 14.0f)), 4.0f);
        d = std::max(d, 0.35f * win * f);
      }
      for (float side : {-1.0f, 1.0f}) {  // crow's feet at the outer eye corners
        const float cx = 0.5f + side * 0.19f, cy = 0.36f;
        const float dx = (u - cx) * side, dy = v - cy, r = std::sqrt(dx * dx + dy * dy);
        if (dx > 0 && r > 0.01f && r < 0.07f) {
          const float ang = std::atan2(dy, dx);
          const float f = std::pow(std::max(0.0f, std::cos(ang * 9.0f)), 6.0f);
          d = std::max(d, 0.3f * f * std::sin(3.14159f * (r - 0.01f) / 0.06f) * (std::abs(ang) < 1.2f ? 1.0f : 0.0f));
        }
      }
      {  // nasolabial fold: a curved dark line beside the nose
        const float t = (v - 0.44f) / 0.14f;
        if (t > 0 && t < 1) {
          const float cx = 0.43f - 0.03f * t, dist = std::abs(u - cx) * W;
          d = std::max(d, 0.3f * std::sin(3.14159f * t) * std::exp(-dist * dist / 18.0f));
        }
      }
      s.darkening.pixels[static_cast<std::size_t>(y) * W + x] = d;
    }
  }
  return s;
}

/// `base` with the scene's artefacts pasted (hair mixed towards a dark brown; blotches shifted by a
/// blotch colour plus per-texel noise of 0.14 to 0.25 per channel), quantised to 8 bits.
inline ImageF paste_artefacts(const ImageF& base, const CleanScene& s) {
  ImageF out = base;
  const Index W = base.width, H = base.height, C = base.channels;
  const float hair[3] = {0.14f, 0.09f, 0.06f};
  for (const auto* list : {&s.dark, &s.faint}) {
    for (const Stroke& st : *list) {
      for (std::size_t t : stroke_texels(st, W, H)) {
        for (Index c = 0; c < C; ++c) {
          float& v = out.pixels[t * C + c];
          v = (1 - st.alpha) * v + st.alpha * hair[std::min<Index>(c, 2)];
        }
      }
    }
  }
  for (const Blotch& b : s.blotches) {
    std::mt19937 rng(b.seed);
    std::uniform_real_distribution<float> n(0.14f, 0.25f);
    std::bernoulli_distribution sign(0.5);
    const float shift[3] = {0.12f, -0.05f, -0.08f};
    for (Index y = std::max<Index>(0, Index(b.cy - b.ry)); y <= std::min<Index>(H - 1, Index(b.cy + b.ry)); ++y) {
      for (Index x = std::max<Index>(0, Index(b.cx - b.rx)); x <= std::min<Index>(W - 1, Index(b.cx + b.rx)); ++x) {
        const float dx = (x + 0.5f - b.cx) / b.rx, dy = (y + 0.5f - b.cy) / b.ry;
        if (dx * dx + dy * dy > 1) continue;
        for (Index c = 0; c < C; ++c) {
          float& v = out.pixels[(static_cast<std::size_t>(y) * W + x) * C + c];
          float dv = shift[std::min<Index>(c, 2)] + (sign(rng) ? 1.0f : -1.0f) * n(rng);
          if (v + dv > 1.0f || v + dv < 0.0f) dv = -dv;  // reflect off the clamp so the change survives
          v += dv;
        }
      }
    }
  }
  for (float& v : out.pixels) v = quantise(v);
  return out;
}

/// The expression without artefacts: clean * (1 - d), quantised.
inline ImageF apply_wrinkles(const ImageF& clean, const CleanScene& s) {
  ImageF out = clean;
  const Index C = clean.channels;
  for (std::size_t p = 0; p < s.darkening.pixels.size(); ++p) {
    for (Index c = 0; c < C; ++c) out.pixels[p * C + c] = quantise(clean.pixels[p * C + c] * (1 - s.darkening.pixels[p]));
  }
  return out;
}

/// 1 where `a` and `b` differ in any channel (the truth of what was pasted).
inline std::vector<char> differs(const ImageF& a, const ImageF& b) {
  std::vector<char> m(static_cast<std::size_t>(a.width) * a.height, 0);
  for (std::size_t p = 0; p < m.size(); ++p) {
    for (Index c = 0; c < a.channels; ++c) m[p] |= a.pixels[p * a.channels + c] != b.pixels[p * a.channels + c];
  }
  return m;
}

}  // namespace furrow::test
