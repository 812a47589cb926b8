#include <furrow/core/error.h>
#include <furrow/eval/ced_plot.h>

#include <furrow/core/detail/font5x7.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace furrow {
namespace {

using Rgb = std::array<std::uint8_t, 3>;

constexpr Rgb kWhite{255, 255, 255};
constexpr Rgb kBlack{0, 0, 0};
constexpr Rgb kGrid{225, 225, 225};
constexpr Rgb kText{40, 40, 40};
constexpr int kScale = 2;                     // text is drawn at twice the font's size
constexpr int kAdvance = 6 * kScale;          // 5 columns + 1 space
constexpr int kTextHeight = 7 * kScale;

struct Canvas {
  Image8& image;
  void set(Index x, Index y, const Rgb& c) {
    if (x < 0 || y < 0 || x >= image.width || y >= image.height) return;
    for (int k = 0; k < 3; ++k) image.at(y, x, k) = c[static_cast<std::size_t>(k)];
  }
  void hline(Index x0, Index x1, Index y, const Rgb& c) {
    for (Index x = std::min(x0, x1); x <= std::max(x0, x1); ++x) set(x, y, c);
  }
  void vline(Index x, Index y0, Index y1, const Rgb& c) {
    for (Index y = std::min(y0, y1); y <= std::max(y0, y1); ++y) set(x, y, c);
  }
  void fill(Index x0, Index y0, Index x1, Index y1, const Rgb& c) {
    for (Index y = y0; y <= y1; ++y) hline(x0, x1, y, c);
  }
  // Text with its top-left corner at (x, y).
  void text(Index x, Index y, std::string_view s, const Rgb& c) {
    for (char ch : s) {
      if (const detail::Glyph* g = detail::find_glyph(ch)) {
        for (int r = 0; r < 7; ++r) {
          for (int col = 0; col < 5; ++col) {
            if (g->rows[static_cast<std::size_t>(r)][static_cast<std::size_t>(col)] != '#') continue;
            fill(x + col * kScale, y + r * kScale, x + col * kScale + kScale - 1, y + r * kScale + kScale - 1, c);
          }
        }
      }
      x += kAdvance;
    }
  }
};

Index text_width(std::string_view s) { return s.empty() ? 0 : static_cast<Index>(s.size()) * kAdvance - kScale; }

// A tick value with as few decimals as it needs (at most 3).
std::string tick_label(double v) {
  char buf[32];
  for (int decimals = 0; decimals <= 3; ++decimals) {
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
    if (std::abs(std::strtod(buf, nullptr) - v) < 1e-9 * std::max(1.0, std::abs(v))) break;
  }
  return buf;
}

}  // namespace

std::array<std::uint8_t, 3> ced_curve_color(std::size_t index) {
  static const Rgb palette[] = {{31, 119, 180}, {255, 127, 14},  {44, 160, 44},   {214, 39, 40},  {148, 103, 189},
                                {140, 86, 75},  {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207}};
  return palette[index % (sizeof palette / sizeof palette[0])];
}

Image8 plot_ced(const std::vector<CedCurve>& curves, const CedPlotOptions& o) {
  require(!curves.empty(), "a CED plot needs at least one curve");
  require(std::isfinite(o.max_error) && o.max_error > 0,
          "the CED plot's max_error must be finite and positive; got " + std::to_string(o.max_error));
  require(o.margin_left >= 0 && o.margin_right >= 0 && o.margin_top >= 0 && o.margin_bottom >= 0,
          "the CED plot's margins must be non-negative");
  const Index pw = o.width - o.margin_left - o.margin_right;
  const Index ph = o.height - o.margin_top - o.margin_bottom;
  require(pw >= 32 && ph >= 32 && o.width <= 16384 && o.height <= 16384,
          "the CED plot area is " + std::to_string(pw) + " x " + std::to_string(ph) +
              " pixels; it must be at least 32 x 32 (and the image at most 16384 wide and high)");
  for (std::size_t c = 0; c < curves.size(); ++c) {
    for (std::size_t i = 0; i < curves[c].errors.size(); ++i) {
      const double e = curves[c].errors[i];
      require(!std::isnan(e) && e >= 0, "curve '" + curves[c].name + "' error " + std::to_string(i) + " is " +
                                            std::to_string(e) + "; errors must be non-negative");
    }
  }

  Image8 image(o.height, o.width, 3, ColorSpace::srgb, 255);
  Canvas canvas{image};
  const Index x0 = o.margin_left, x1 = o.margin_left + pw - 1;
  const Index y_top = o.margin_top, y_bottom = o.margin_top + ph - 1;
  auto col = [&](double e) { return x0 + static_cast<Index>(std::lround(e / o.max_error * static_cast<double>(pw - 1))); };
  auto row = [&](double s) { return y_bottom - static_cast<Index>(std::lround(s * static_cast<double>(ph - 1))); };
  const double scale = o.percent ? 100.0 : 1.0;

  // Grid, ticks and tick labels: five divisions on each axis.
  for (int i = 0; i <= 5; ++i) {
    const double e = o.max_error * i / 5.0, s = i / 5.0;
    const Index cx = col(e), ry = row(s);
    canvas.vline(cx, y_top, y_bottom, kGrid);
    canvas.hline(x0, x1, ry, kGrid);
    canvas.vline(cx, y_bottom, y_bottom + 4, kBlack);
    canvas.hline(x0 - 4, x0, ry, kBlack);
    const std::string xl = tick_label(e * scale), yl = tick_label(s * scale);
    canvas.text(cx - text_width(xl) / 2, y_bottom + 8, xl, kText);
    canvas.text(x0 - 8 - text_width(yl), ry - kTextHeight / 2, yl, kText);
  }
  // Axes.
  canvas.vline(x0, y_top, y_bottom, kBlack);
  canvas.hline(x0, x1, y_bottom, kBlack);
  // Axis labels.
  const std::string x_label = o.x_label + (o.percent ? " %" : "");
  const std::string y_label = o.y_label + (o.percent ? " %" : "");
  canvas.text(x0 + pw / 2 - text_width(x_label) / 2, y_bottom + 8 + kTextHeight + 8, x_label, kText);
  canvas.text(x0 + 6, std::max<Index>(0, y_top - kTextHeight - 4), y_label, kText);

  // Curves: the CED as a step function, sampled at every column and joined vertically, 2 pixels thick.
  for (std::size_t c = 0; c < curves.size(); ++c) {
    const Rgb colour = ced_curve_color(c);
    std::vector<double> sorted = curves[c].errors;
    std::sort(sorted.begin(), sorted.end());
    const double n = static_cast<double>(sorted.size());
    Index previous = -1;
    std::size_t below = 0;
    for (Index x = x0; x <= x1; ++x) {
      const double e = static_cast<double>(x - x0) / static_cast<double>(pw - 1) * o.max_error;
      while (below < sorted.size() && sorted[below] <= e) ++below;
      const double share = sorted.empty() ? 0.0 : static_cast<double>(below) / n;
      const Index y = row(share);
      if (previous >= 0) canvas.vline(x, previous, y, colour);
      canvas.set(x, y, colour);
      canvas.set(x, y - 1, colour);
      previous = y;
    }
  }

  // Legend in the bottom-right corner of the plot area.
  Index named = 0, widest = 0;
  for (const auto& c : curves) {
    if (c.name.empty()) continue;
    ++named;
    widest = std::max(widest, text_width(c.name));
  }
  if (named > 0) {
    const Index line_h = kTextHeight + 6, swatch = 20;
    const Index box_w = 8 + swatch + 6 + widest + 8, box_h = 6 + named * line_h;
    const Index bx1 = x1 - 8, by1 = y_bottom - 8;
    const Index bx0 = std::max(x0 + 1, bx1 - box_w), by0 = std::max(y_top, by1 - box_h);
    canvas.fill(bx0, by0, bx1, by1, kWhite);
    canvas.hline(bx0, bx1, by0, kGrid);
    canvas.hline(bx0, bx1, by1, kGrid);
    canvas.vline(bx0, by0, by1, kGrid);
    canvas.vline(bx1, by0, by1, kGrid);
    Index y = by0 + 6;
    for (std::size_t c = 0; c < curves.size(); ++c) {
      if (curves[c].name.empty()) continue;
      const Rgb colour = ced_curve_color(c);
      canvas.fill(bx0 + 8, y + kTextHeight / 2 - 1, bx0 + 8 + swatch, y + kTextHeight / 2, colour);
      canvas.text(bx0 + 8 + swatch + 6, y, curves[c].name, kText);
      y += line_h;
    }
  }
  return image;
}

}  // namespace furrow
