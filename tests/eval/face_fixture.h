#pragma once
// A 68-point iBUG face built in code: outer eye corners (36, 45) exactly `inter_ocular` apart on a
// horizontal line, each eye 30% of that wide with an aperture of 12% of it, every coordinate a multiple of
// 1/8 pixel (so shifting by whole pixels is exact in floating point).

#include <furrow/eval/landmarks.h>

#include <algorithm>
#include <cmath>

namespace furrow::test {

inline Landmarks synthetic_face(double inter_ocular = 100.0, double cx = 200.0, double cy = 200.0) {
  const double u = inter_ocular / 100.0;
  Landmarks l(68, 2);
  auto set = [&](int i, double x, double y) {
    l(i, 0) = std::round((cx + x * u) * 8.0) / 8.0;
    l(i, 1) = std::round((cy + y * u) * 8.0) / 8.0;
  };
  const double pi = 3.14159265358979323846;
  for (int i = 0; i <= 16; ++i) {  // jaw: from the right temple (image left) round the chin
    const double a = pi * (1.0 - i / 16.0);
    set(i, 70.0 * std::cos(a), -5.0 + 115.0 * std::sin(a));
  }
  for (int i = 0; i < 5; ++i) {  // brows
    set(17 + i, -60.0 + 11.0 * i, -25.0 - 2.0 * std::min(i, 4 - i));
    set(22 + i, 16.0 + 11.0 * i, -25.0 - 2.0 * std::min(i, 4 - i));
  }
  for (int i = 0; i < 4; ++i) set(27 + i, 0.0, -15.0 + 18.0 * i);  // nose bridge
  for (int i = 0; i < 5; ++i) set(31 + i, -12.0 + 6.0 * i, 48.0 + (i == 2 ? 3.0 : (i == 1 || i == 3 ? 2.0 : 0.0)));
  // right eye (the subject's right, image left): 36 outer corner, 37-38 upper lid, 39 inner, 40-41 lower
  set(36, -50, 0);
  set(37, -40, -6);
  set(38, -30, -6);
  set(39, -20, 0);
  set(40, -30, 6);
  set(41, -40, 6);
  // left eye: 42 inner corner, 43-44 upper lid, 45 outer corner, 46-47 lower
  set(42, 20, 0);
  set(43, 30, -6);
  set(44, 40, -6);
  set(45, 50, 0);
  set(46, 40, 6);
  set(47, 30, 6);
  for (int i = 0; i < 12; ++i) {  // outer lip
    const double a = pi + 2.0 * pi * i / 12.0;
    set(48 + i, 25.0 * std::cos(a), 75.0 + 10.0 * std::sin(a));
  }
  for (int i = 0; i < 8; ++i) {  // inner lip
    const double a = pi + 2.0 * pi * i / 8.0;
    set(60 + i, 15.0 * std::cos(a), 75.0 + 4.0 * std::sin(a));
  }
  return l;
}

/// The same face with pupils appended (70 points: 68 = right eye, 69 = left eye, the eye centres).
inline Landmarks synthetic_face70(double inter_ocular = 100.0, double cx = 200.0, double cy = 200.0) {
  const Landmarks f = synthetic_face(inter_ocular, cx, cy);
  Landmarks l(70, 2);
  l.topRows(68) = f;
  l.row(68) = f.middleRows(36, 6).colwise().mean();
  l.row(69) = f.middleRows(42, 6).colwise().mean();
  return l;
}

}  // namespace furrow::test
