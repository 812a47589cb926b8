#pragma once
// The texel-space footprint of a bilinear lookup, shared by every sampler of UV-space maps
// (texture/texel_map.h sample_bilinear, geometry/displacement.h sample_height): texel centres at
// u = (x + 0.5) / W, v = 1 - (y + 0.5) / H (row 0 is the top, v = 1), borders clamped.
#include <furrow/core/types.h>

#include <algorithm>
#include <cmath>

namespace furrow::detail {

struct BilinearFootprint {
  Index x0, x1, y0, y1;  ///< the four texels
  double tx, ty;         ///< weights of x1 and y1
};

inline BilinearFootprint bilinear_footprint(Index width, Index height, float u, float v) {
  const double fx = double(u) * width - 0.5;
  const double fy = (1.0 - double(v)) * height - 0.5;
  const double x0f = std::floor(fx), y0f = std::floor(fy);
  auto clampi = [](double a, Index hi) { return static_cast<Index>(std::clamp(a, 0.0, double(hi - 1))); };
  return {clampi(x0f, width), clampi(x0f + 1, width), clampi(y0f, height), clampi(y0f + 1, height), fx - x0f, fy - y0f};
}

}  // namespace furrow::detail
