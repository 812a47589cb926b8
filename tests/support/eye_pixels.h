#pragma once
// Issue 19's rule for eyes that render cleanly: in a frontal render, eye-class pixels (Face
// Synthetics' 3 = right eye, 4 = left eye, named by the sides of a frontal image: 3 is the subject's
// left) lie inside the polygon of that eye's six iBUG landmarks (42-47 for class 3, the subject's
// left; 36-41 for class 4) grown by 3 % of the outer-canthal distance; a blink has none.

#include <Eigen/Core>

#include <algorithm>
#include <cstdint>
#include <vector>

namespace furrow::test {

struct EyePixels {
  int inside = 0, outside = 0;
  int total() const { return inside + outside; }
};

inline double distance_to_segment(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-12), 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

// Whether p lies inside the closed polygon or within `grow` of its edges.
inline bool inside_grown_polygon(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& p, double grow) {
  bool in = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Eigen::Vector2d &a = poly[i], &b = poly[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) in = !in;
    if (distance_to_segment(p, a, b) <= grow) return true;
  }
  return in;
}

/// `classes`: width x height, row-major, one class per pixel; `landmarks`: at least the 68 iBUG
/// points in pixels (x right, y down; a pixel's centre is at +0.5).
inline EyePixels count_eye_pixels(const std::vector<std::uint8_t>& classes, int width, int height,
                                  const std::vector<Eigen::Vector2d>& landmarks) {
  const double grow = 0.03 * (landmarks[36] - landmarks[45]).norm();
  const std::vector<Eigen::Vector2d> right(landmarks.begin() + 36, landmarks.begin() + 42);
  const std::vector<Eigen::Vector2d> left(landmarks.begin() + 42, landmarks.begin() + 48);
  EyePixels c;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const int cls = classes[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)];
      if (cls != 3 && cls != 4) continue;
      (inside_grown_polygon(cls == 3 ? left : right, Eigen::Vector2d(x + 0.5, y + 0.5), grow) ? c.inside : c.outside) += 1;
    }
  return c;
}

}  // namespace furrow::test
