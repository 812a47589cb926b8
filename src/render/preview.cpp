#include <furrow/render/preview.h>

#include <furrow/core/color.h>
#include <furrow/core/error.h>
#include <furrow/geometry/normals.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace furrow {

PreviewView parse_preview_view(const std::string& name) {
  if (name == "front") return PreviewView::front;
  if (name == "back") return PreviewView::back;
  if (name == "side" || name == "left") return PreviewView::left;
  if (name == "right") return PreviewView::right;
  if (name == "top") return PreviewView::top;
  if (name == "bottom") return PreviewView::bottom;
  if (name == "three-quarter" || name == "three_quarter") return PreviewView::three_quarter;
  throw InvalidInput("unknown view '" + name + "'; expected front, back, side, left, right, top, bottom or three-quarter");
}

void parse_face_range(const std::string& text, Index& first, Index& last) {
  const std::size_t colon = text.find(':');
  try {
    if (colon == std::string::npos) throw std::invalid_argument(text);
    std::size_t used_a = 0, used_b = 0;
    const long long a = std::stoll(text.substr(0, colon), &used_a);
    const long long b = std::stoll(text.substr(colon + 1), &used_b);
    if (used_a != colon || used_b != text.size() - colon - 1 || a < 0 || b <= a || b > (1ll << 31) - 1) {
      throw std::invalid_argument(text);
    }
    first = static_cast<Index>(a);
    last = static_cast<Index>(b);
  } catch (const std::logic_error&) {
    throw InvalidInput("face range '" + text + "' must be FIRST:LAST with 0 <= FIRST < LAST (LAST excluded)");
  }
}

ColorsF tension_colors(const VectorXf& w_stretch, const VectorXf& w_compress) {
  require(w_stretch.size() == w_compress.size(), "stretch and compression weights differ in size");
  ColorsF c(w_stretch.size(), 3);
  for (Eigen::Index v = 0; v < w_stretch.size(); ++v) {
    c.row(v) << std::clamp(w_compress[v], 0.0f, 1.0f), std::clamp(w_stretch[v], 0.0f, 1.0f), 0.0f;
  }
  return c;
}

namespace {

void camera_basis(PreviewView view, Eigen::Vector3f& eye, Eigen::Vector3f& up) {
  up = Eigen::Vector3f::UnitY();
  eye = Eigen::Vector3f::UnitZ();
  switch (view) {
    case PreviewView::front: eye = Eigen::Vector3f::UnitZ(); break;
    case PreviewView::back: eye = -Eigen::Vector3f::UnitZ(); break;
    case PreviewView::left: eye = Eigen::Vector3f::UnitX(); break;
    case PreviewView::right: eye = -Eigen::Vector3f::UnitX(); break;
    case PreviewView::top: eye = Eigen::Vector3f::UnitY(); up = -Eigen::Vector3f::UnitZ(); break;
    case PreviewView::bottom: eye = -Eigen::Vector3f::UnitY(); up = Eigen::Vector3f::UnitZ(); break;
    case PreviewView::three_quarter: eye = Eigen::Vector3f(0.62f, 0.18f, 0.76f).normalized(); break;
  }
}

}  // namespace

Image8 render_preview(const Mesh& topology, PositionsRef positions, const ColorsF& colors,
                      const PreviewOptions& options) {
  const Index nv = topology.vertex_count();
  validate_positions(positions, nv, "preview positions");
  require(colors.rows() == nv, "preview colours have " + std::to_string(colors.rows()) + " rows for " +
                                   std::to_string(nv) + " vertices");
  require(options.width > 0 && options.height > 0 && options.width <= 16384 && options.height <= 16384,
          "preview size must be between 1 and 16384 pixels");
  require(options.supersample >= 1 && options.supersample <= 8, "preview supersampling must be 1 to 8");

  const Index nf = topology.face_count();
  auto range = [&](Index first, Index last, const char* what, Index& lo, Index& hi) {
    if (first == 0 && last == 0) {
      lo = 0;
      hi = nf;
      return;
    }
    require(first >= 0 && first < last && last <= nf, std::string("preview ") + what + " range " +
                                                           std::to_string(first) + ":" + std::to_string(last) +
                                                           " is outside the mesh's " + std::to_string(nf) + " faces");
    lo = first;
    hi = last;
  };
  Index draw_lo, draw_hi, fit_lo, fit_hi;
  range(options.faces_first, options.faces_last, "face", draw_lo, draw_hi);
  range(options.fit_first, options.fit_last, "fit", fit_lo, fit_hi);
  if (options.fit_first == 0 && options.fit_last == 0) {
    fit_lo = draw_lo;
    fit_hi = draw_hi;
  }

  Eigen::Vector3f eye, up;
  camera_basis(options.view, eye, up);
  const Eigen::Vector3f right = up.cross(eye).normalized();
  up = eye.cross(right).normalized();

  // Smooth vertex normals, area weighted.
  const MatrixX3fR normals = area_weighted_normals(topology, positions);

  // Projection fitted to the mesh's projected bounds.
  std::vector<Eigen::Vector3f> screen(nv);
  float xmin = std::numeric_limits<float>::max(), xmax = -xmin, ymin = xmin, ymax = -xmin;
  std::vector<char> used(nv, 0);
  for (Index c = topology.face_offsets[fit_lo]; c < topology.face_offsets[fit_hi]; ++c) used[topology.face_vertices[c]] = 1;
  for (Index v = 0; v < nv; ++v) {
    const Eigen::Vector3f p = positions.row(v).transpose();
    screen[v] = {p.dot(right), p.dot(up), p.dot(eye)};
    if (!used[v]) continue;
    xmin = std::min(xmin, screen[v].x());
    xmax = std::max(xmax, screen[v].x());
    ymin = std::min(ymin, screen[v].y());
    ymax = std::max(ymax, screen[v].y());
  }
  const Index ss = options.supersample;
  const Index W = options.width * ss, H = options.height * ss;
  const float extent = std::max({xmax - xmin, (ymax - ymin) * float(W) / float(H), 1e-12f});
  const float scale = 0.9f * float(W) / extent;
  const float cx = 0.5f * (xmin + xmax), cy = 0.5f * (ymin + ymax);
  for (auto& s : screen) {
    s.x() = (s.x() - cx) * scale + 0.5f * W;
    s.y() = 0.5f * H - (s.y() - cy) * scale;
  }

  const Eigen::Vector3f light = (eye + 0.35f * up - 0.25f * right).normalized();
  const Eigen::Vector3f half = (light + eye).normalized();
  std::vector<float> depth(static_cast<std::size_t>(W) * H, -std::numeric_limits<float>::infinity());
  std::vector<Eigen::Vector3f> rgb(static_cast<std::size_t>(W) * H, Eigen::Vector3f::Constant(-1.0f));

  auto shade = [&](Index v0, Index v1, Index v2, float w0, float w1, float w2) {
    Eigen::Vector3f n = w0 * normals.row(v0).transpose() + w1 * normals.row(v1).transpose() +
                        w2 * normals.row(v2).transpose();
    const float len = n.norm();
    n = len > 0 ? Eigen::Vector3f(n / len) : eye;
    if (n.dot(eye) < 0) n = -n;  // two-sided
    const Eigen::Vector3f col = w0 * colors.row(v0).transpose() + w1 * colors.row(v1).transpose() +
                                w2 * colors.row(v2).transpose();
    const float diffuse = 0.3f + 0.7f * std::max(0.0f, n.dot(light));
    const float spec = options.specular * std::pow(std::max(0.0f, n.dot(half)), 32.0f) + 0.03f;
    return Eigen::Vector3f(col * diffuse + Eigen::Vector3f::Constant(spec));
  };

  for (Index f = draw_lo; f < draw_hi; ++f) {
    for_each_fan_triangle(topology, f, [&](const std::array<Index, 3>& corners) {
      const auto [i0, i1, i2] = corner_vertices(topology, corners);
      const Eigen::Vector3f &a = screen[i0], &bb = screen[i1], &cc = screen[i2];
      const float area = (bb.x() - a.x()) * (cc.y() - a.y()) - (bb.y() - a.y()) * (cc.x() - a.x());
      if (std::abs(area) < 1e-12f) return;
      const int x0 = std::max(0, int(std::floor(std::min({a.x(), bb.x(), cc.x()}))));
      const int x1 = std::min(int(W) - 1, int(std::ceil(std::max({a.x(), bb.x(), cc.x()}))));
      const int y0 = std::max(0, int(std::floor(std::min({a.y(), bb.y(), cc.y()}))));
      const int y1 = std::min(int(H) - 1, int(std::ceil(std::max({a.y(), bb.y(), cc.y()}))));
      for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) {
          const float px = x + 0.5f, py = y + 0.5f;
          const float w0 = ((bb.x() - px) * (cc.y() - py) - (bb.y() - py) * (cc.x() - px)) / area;
          const float w1 = ((cc.x() - px) * (a.y() - py) - (cc.y() - py) * (a.x() - px)) / area;
          const float w2 = 1.0f - w0 - w1;
          if (w0 < 0 || w1 < 0 || w2 < 0) continue;
          const float z = w0 * a.z() + w1 * bb.z() + w2 * cc.z();
          const std::size_t k = static_cast<std::size_t>(y) * W + x;
          if (z <= depth[k]) continue;
          depth[k] = z;
          rgb[k] = shade(i0, i1, i2, w0, w1, w2);
        }
      }
    });
  }

  Image8 img(options.height, options.width, 3, ColorSpace::srgb);
  const float bg = options.background;
  for (Index y = 0; y < options.height; ++y) {
    for (Index x = 0; x < options.width; ++x) {
      Eigen::Vector3f acc = Eigen::Vector3f::Zero();
      for (Index sy = 0; sy < ss; ++sy) {
        for (Index sx = 0; sx < ss; ++sx) {
          const Eigen::Vector3f& s = rgb[static_cast<std::size_t>(y * ss + sy) * W + (x * ss + sx)];
          acc += s.x() < 0 ? Eigen::Vector3f::Constant(bg) : s;
        }
      }
      acc /= float(ss * ss);
      for (int ch = 0; ch < 3; ++ch) img.at(y, x, ch) = linear_to_srgb8(acc[ch]);
    }
  }
  return img;
}

}  // namespace furrow
