#include <furrow/core/color.h>
#include <furrow/core/detail/font5x7.h>
#include <furrow/core/error.h>
#include <furrow/render/contact_sheet.h>

#include <algorithm>
#include <cmath>

namespace furrow {
namespace {

constexpr int kAdvance = 6;  // 5 px glyph + 1 px space

// A thumbnail of `src` whose longer side is `size` (RGB).
Image8 thumbnail(const Image8& src, Index size) {
  const double scale = double(size) / std::max(src.width, src.height);
  const Index w = std::max<Index>(1, static_cast<Index>(std::lround(src.width * scale)));
  const Index h = std::max<Index>(1, static_cast<Index>(std::lround(src.height * scale)));
  Image8 out(h, w, 3, ColorSpace::srgb);
  const Index sc = src.channels;
  for (Index y = 0; y < h; ++y) {
    const Index y0 = static_cast<Index>(std::floor(y / scale));
    const Index y1 = std::max<Index>(y0 + 1, std::min<Index>(src.height, static_cast<Index>(std::floor((y + 1) / scale))));
    for (Index x = 0; x < w; ++x) {
      const Index x0 = static_cast<Index>(std::floor(x / scale));
      const Index x1 = std::max<Index>(x0 + 1, std::min<Index>(src.width, static_cast<Index>(std::floor((x + 1) / scale))));
      double sum[3] = {0, 0, 0};
      Index n = 0;
      for (Index yy = std::min(y0, src.height - 1); yy < std::min(y1, src.height); ++yy) {
        for (Index xx = std::min(x0, src.width - 1); xx < std::min(x1, src.width); ++xx) {
          for (Index c = 0; c < 3; ++c) sum[c] += src.at(yy, xx, sc >= 3 ? c : 0);
          ++n;
        }
      }
      for (Index c = 0; c < 3; ++c) out.at(y, x, c) = static_cast<std::uint8_t>(std::lround(sum[c] / std::max<Index>(n, 1)));
    }
  }
  return out;
}

void draw_text(Image8& img, Index x, Index y, const std::string& s, Index max_width, std::uint8_t v) {
  for (std::size_t k = 0; k < s.size() && static_cast<Index>(k + 1) * kAdvance <= max_width; ++k) {
    if (const detail::Glyph* g = detail::find_glyph(s[k])) {
      for (int r = 0; r < 7; ++r) {
        for (int c = 0; c < 5; ++c) {
          if (g->rows[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)] != '#') continue;
          const Index px = x + static_cast<Index>(k) * kAdvance + c, py = y + r;
          if (px < 0 || py < 0 || px >= img.width || py >= img.height) continue;
          for (Index ch = 0; ch < 3; ++ch) img.at(py, px, ch) = v;
        }
      }
    }
  }
}

}  // namespace

Image8 make_contact_sheet(const std::vector<SheetRow>& rows, const ContactSheetOptions& o) {
  require(o.tile >= 16 && o.tile <= 4096, "contact sheet tile size must be 16 to 4096; got " + std::to_string(o.tile));
  require(o.padding >= 0 && o.title_width >= 0, "contact sheet padding and title width must be 0 or more");
  const Index label_h = 7 + 6;
  std::vector<std::vector<Image8>> thumbs;
  Index width = 0, height = o.padding;
  std::size_t count = 0;
  for (const SheetRow& row : rows) {
    std::vector<Image8> t;
    Index w = o.title_width + o.padding, h = 0;
    for (const SheetTile& tile : row.tiles) {
      require(!tile.image.empty() && tile.image.width > 0 && tile.image.height > 0,
              "contact sheet tile '" + tile.label + "' has no pixels");
      t.push_back(thumbnail(tile.image, o.tile));
      w += o.tile + o.padding;
      h = std::max(h, t.back().height);
      ++count;
    }
    width = std::max(width, w);
    height += h + label_h + o.padding;
    thumbs.push_back(std::move(t));
  }
  require(count > 0, "a contact sheet needs at least one tile");
  Image8 sheet(height, width, 3, ColorSpace::srgb, o.background);
  Index y = o.padding;
  for (std::size_t r = 0; r < rows.size(); ++r) {
    Index x = o.title_width + o.padding, h = 0;
    if (o.title_width > 0) draw_text(sheet, o.padding, y + 4, rows[r].title, o.title_width - o.padding, 235);
    for (std::size_t k = 0; k < thumbs[r].size(); ++k) {
      const Image8& t = thumbs[r][k];
      for (Index yy = 0; yy < t.height; ++yy) {
        for (Index xx = 0; xx < t.width; ++xx) {
          for (Index c = 0; c < 3; ++c) sheet.at(y + yy, x + xx, c) = t.at(yy, xx, c);
        }
      }
      draw_text(sheet, x, y + t.height + 3, rows[r].tiles[k].label, o.tile, 210);
      h = std::max(h, t.height);
      x += o.tile + o.padding;
    }
    y += h + label_h + o.padding;
  }
  return sheet;
}

Image8 grey_view(const ImageF& d, float lo, float hi) {
  require(d.channels >= 1 && !d.empty(), "grey_view needs a non-empty image");
  Image8 out(d.height, d.width, 3, ColorSpace::srgb);
  const float range = hi > lo ? hi - lo : 1.0f;
  for (std::size_t p = 0; p < static_cast<std::size_t>(d.width) * d.height; ++p) {
    const float v = std::clamp((d.pixels[p * d.channels] - lo) / range, 0.0f, 1.0f);
    const auto g = static_cast<std::uint8_t>(std::lround(v * 255.0f));
    for (Index c = 0; c < 3; ++c) out.pixels[p * 3 + c] = g;
  }
  return out;
}

Image8 signed_view(const ImageF& d, float scale) {
  require(d.channels >= 1 && !d.empty(), "signed_view needs a non-empty image");
  Image8 out(d.height, d.width, 3, ColorSpace::srgb, 0);
  const float s = scale > 0 ? scale : 1.0f;
  for (std::size_t p = 0; p < static_cast<std::size_t>(d.width) * d.height; ++p) {
    const float v = std::clamp(d.pixels[p * d.channels] / s, -1.0f, 1.0f);
    const auto g = static_cast<std::uint8_t>(std::lround(std::abs(v) * 255.0f));
    out.pixels[p * 3 + (v >= 0 ? 0 : 1)] = g;
  }
  return out;
}

Image8 color_view(const ImageF& img) {
  require(!img.empty(), "color_view needs a non-empty image");
  Image8 out(img.height, img.width, 3, ColorSpace::srgb);
  const bool lin = img.color_space == ColorSpace::linear;
  for (std::size_t p = 0; p < static_cast<std::size_t>(img.width) * img.height; ++p) {
    for (Index c = 0; c < 3; ++c) {
      float v = img.pixels[p * img.channels + (img.channels >= 3 ? c : 0)];
      v = std::clamp(lin ? linear_to_srgb(v) : v, 0.0f, 1.0f);
      out.pixels[p * 3 + c] = static_cast<std::uint8_t>(std::lround(v * 255.0f));
    }
  }
  return out;
}

}  // namespace furrow
