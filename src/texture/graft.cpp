#include <furrow/core/color.h>
#include <furrow/core/error.h>
#include <furrow/texture/graft.h>

#include <algorithm>
#include <cmath>

namespace furrow {
namespace {

std::string shape_of(const ImageF& m) {
  return std::to_string(m.width) + " x " + std::to_string(m.height) + " x " + std::to_string(m.channels);
}

bool same_shape(const ImageF& a, const ImageF& b) {
  return a.width == b.width && a.height == b.height && a.channels == b.channels;
}

ImageF linear_of(const ImageF& m) { return m.color_space == ColorSpace::srgb ? to_linear(m) : m; }

}  // namespace

GraftChoice choose_graft_source(const ImageF& target, const std::vector<GraftSource>& sources,
                                const GraftOptions& options) {
  require(!sources.empty(), "grafting needs at least one source identity with wrinkle maps");
  require(!target.empty() && target.channels >= 3, "the target's neutral albedo must have 3 or 4 channels; it is " +
                                                       shape_of(target));
  const bool masked = !options.region.empty();
  if (masked) {
    require(options.region.width == target.width && options.region.height == target.height &&
                options.region.channels == 1,
            "the graft region is " + shape_of(options.region) + "; it must be " + std::to_string(target.width) + " x " +
                std::to_string(target.height) + " x 1, the target albedo's size");
  }
  const std::size_t n = static_cast<std::size_t>(target.width) * target.height;
  std::vector<std::uint8_t> in(n, 1);
  Index count = static_cast<Index>(n);
  if (masked) {
    count = 0;
    for (std::size_t i = 0; i < n; ++i) count += (in[i] = options.region.pixels[i] > 0.5f);
  }
  require(count > 0, "the graft region is empty: no texel of the mask is above 0.5");
  const ImageF t = linear_of(target);
  GraftChoice choice;
  choice.region_texels = count;
  for (std::size_t s = 0; s < sources.size(); ++s) {
    const GraftSource& src = sources[s];
    require(src.maps != nullptr, "graft source " + src.name + " has no maps");
    const ImageF& sa = src.maps->albedo_neutral;
    require(sa.width == target.width && sa.height == target.height,
            "source " + src.name + "'s neutral albedo is " + shape_of(sa) + "; the target's is " + shape_of(target) +
                " (grafting needs one UV layout and size)");
    require(sa.channels >= 3, "source " + src.name + "'s neutral albedo must have 3 or 4 channels");
    const ImageF a = linear_of(sa);
    double sum = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!in[i]) continue;
      for (Index c = 0; c < 3; ++c) {
        const double d = double(a.pixels[i * a.channels + c]) - t.pixels[i * t.channels + c];
        sum += d * d;
      }
    }
    const double mse = sum / (3.0 * count);
    choice.mse_per_source.push_back(mse);
    if (choice.source < 0 || mse < choice.mse) {
      choice.source = static_cast<Index>(s);
      choice.mse = mse;
      choice.name = src.name;
    }
  }
  return choice;
}

WrinkleMaps graft_wrinkle_maps(const ImageF& target_albedo, const ImageF& target_displacement,
                               const WrinkleMaps& source) {
  validate(source);
  require(same_shape(target_albedo, source.albedo_neutral),
          "the target's neutral albedo is " + shape_of(target_albedo) + "; the source's is " +
              shape_of(source.albedo_neutral) + " (grafting needs one UV layout, size and channel count)");
  require(same_shape(target_displacement, source.displacement_neutral),
          "the target's neutral displacement is " + shape_of(target_displacement) + "; the source's is " +
              shape_of(source.displacement_neutral));
  require(target_albedo.color_space != ColorSpace::data, "the target's albedo must be sRGB or linear colour");
  for (std::size_t i = 0; i < target_albedo.pixels.size(); ++i) {
    if (!std::isfinite(target_albedo.pixels[i])) throw InvalidInput("the target's neutral albedo has a non-finite value");
  }
  for (std::size_t i = 0; i < target_displacement.pixels.size(); ++i) {
    if (!std::isfinite(target_displacement.pixels[i])) {
      throw InvalidInput("the target's neutral displacement has a non-finite value");
    }
  }
  const bool srgb = target_albedo.color_space == ColorSpace::srgb;
  const ImageF tn = linear_of(target_albedo);
  const ImageF sn = linear_of(source.albedo_neutral);
  auto graft_albedo = [&](const ImageF& wrinkled) {
    const ImageF sw = linear_of(wrinkled);
    ImageF out = target_albedo;  // alpha (a 4th channel) stays the target's
    const Index ch = out.channels;
    const Index colour = std::min<Index>(ch, 3);
    for (std::size_t p = 0; p < out.pixels.size() / static_cast<std::size_t>(ch); ++p) {
      for (Index c = 0; c < colour; ++c) {
        const std::size_t i = p * static_cast<std::size_t>(ch) + static_cast<std::size_t>(c);
        const float d = sw.pixels[i] - sn.pixels[i];
        if (d == 0.0f) continue;  // no delta: keep the target's stored value exactly
        const float v = std::clamp(tn.pixels[i] + d, 0.0f, 1.0f);
        out.pixels[i] = srgb ? linear_to_srgb(v) : v;
      }
    }
    return out;
  };
  auto graft_displacement = [&](const ImageF& wrinkled) {
    ImageF out = target_displacement;
    for (std::size_t i = 0; i < out.pixels.size(); ++i) {
      out.pixels[i] += wrinkled.pixels[i] - source.displacement_neutral.pixels[i];
    }
    return out;
  };
  WrinkleMaps m;
  m.albedo_neutral = target_albedo;
  m.albedo_compressed = graft_albedo(source.albedo_compressed);
  m.albedo_expanded = graft_albedo(source.albedo_expanded);
  m.displacement_neutral = target_displacement;
  m.displacement_compressed = graft_displacement(source.displacement_compressed);
  m.displacement_expanded = graft_displacement(source.displacement_expanded);
  return m;
}

}  // namespace furrow
