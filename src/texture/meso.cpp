#include <furrow/texture/meso.h>

#include <furrow/core/color.h>
#include <furrow/core/error.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <string>

namespace furrow {

void validate(const MesoOptions& o) {
  require(std::isfinite(o.sigma_mm) && o.sigma_mm > 0, "meso: sigma must be > 0 mm; found " + std::to_string(o.sigma_mm));
  require(std::isfinite(o.depth_mm) && o.depth_mm >= 0 && o.depth_mm <= 10,
          "meso: depth must be 0 to 10 mm; found " + std::to_string(o.depth_mm));
  require(std::isfinite(o.units_per_mm) && o.units_per_mm > 0,
          "meso: units per millimetre must be > 0 (0.1 for centimetre meshes); found " + std::to_string(o.units_per_mm));
}

ImageF meso_displacement(const ImageF& albedo, Index width, Index height, double texels_per_mm, const MesoOptions& o) {
  validate(o);
  require(albedo.width > 0 && albedo.height > 0 && (albedo.channels == 3 || albedo.channels == 4),
          "meso: the albedo must be a 3- or 4-channel image; found " + std::to_string(albedo.width) + " x " +
              std::to_string(albedo.height) + " x " + std::to_string(albedo.channels));
  require(albedo.color_space != ColorSpace::data, "meso: the albedo is declared data; expected sRGB or linear colour");
  require(width > 0 && height > 0, "meso: the output size must be positive");
  require(std::isfinite(texels_per_mm) && texels_per_mm > 0,
          "meso: texels per millimetre must be a positive number; found " + std::to_string(texels_per_mm));
  // linear luminance at the albedo's size, then box-resampled to the output's
  const Index aw = albedo.width, ah = albedo.height, c = albedo.channels;
  cv::Mat lum(static_cast<int>(ah), static_cast<int>(aw), CV_32F);
  const bool srgb = albedo.color_space == ColorSpace::srgb;
  for (Index i = 0; i < aw * ah; ++i) {
    const float* p = albedo.pixels.data() + static_cast<std::size_t>(i) * c;
    float rgb[3];
    for (int k = 0; k < 3; ++k) rgb[k] = srgb ? srgb_to_linear(p[k]) : p[k];
    lum.ptr<float>()[i] = 0.2126f * rgb[0] + 0.7152f * rgb[1] + 0.0722f * rgb[2];
  }
  cv::Mat l;
  if (aw == width && ah == height) l = lum;
  else cv::resize(lum, l, cv::Size(static_cast<int>(width), static_cast<int>(height)), 0, 0, cv::INTER_AREA);
  cv::Mat blur;
  const double sigma = std::max(0.5, o.sigma_mm * texels_per_mm);
  cv::GaussianBlur(l, blur, cv::Size(0, 0), sigma, sigma, cv::BORDER_REFLECT);
  ImageF out(height, width, 1, ColorSpace::data, 0.0f);
  const double depth = o.depth_mm * o.units_per_mm;
  for (Index i = 0; i < width * height; ++i) {
    const double b = blur.ptr<float>()[i], v = l.ptr<float>()[i];
    const double contrast = b > 1e-4 ? std::clamp((v - b) / b, -1.0, 1.0) : 0.0;
    out.pixels[static_cast<std::size_t>(i)] = static_cast<float>(depth * contrast);
  }
  return out;
}

}  // namespace furrow
