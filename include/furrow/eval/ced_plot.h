#pragma once
/// \file
/// A picture of cumulative error distributions: error (x, 0 .. max_error) against the share of images
/// with at most that error (y, 0 .. 1), one coloured step curve per subset, with a grid, tick labels and
/// a legend in a built-in 5 x 7 pixel font. Written by the caller with write_image.

#include <furrow/core/image.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace furrow {

/// One curve: its name in the legend and one error per image (+infinity never reaches the curve).
struct CedCurve {
  std::string name;
  std::vector<double> errors;
};

/// Size and layout of the plot. The plot area is the pixels x in [margin_left, width - margin_right)
/// and y in [margin_top, height - margin_bottom); error e maps to column
/// margin_left + e / max_error * (plot width - 1) and share s to row
/// height - margin_bottom - 1 - s * (plot height - 1), both rounded to the nearest pixel.
struct CedPlotOptions {
  Index width = 640;
  Index height = 480;
  Index margin_left = 64;
  Index margin_right = 24;
  Index margin_top = 24;
  Index margin_bottom = 56;
  double max_error = 0.10;        ///< right end of the x axis
  std::string x_label = "NME";    ///< drawn under the x axis (upper-cased; letters, digits, . % - _ : / ( ) @ + =)
  std::string y_label = "IMAGES"; ///< drawn above the y axis
  bool percent = true;            ///< tick labels in percent (x 100) rather than fractions
};

/// The colour of curve `index` (RGB), cycling through a palette of distinct colours.
std::array<std::uint8_t, 3> ced_curve_color(std::size_t index);

/// Draws the curves (H x W x 3, sRGB, white background).
/// \throws InvalidInput for no curves, a NaN or negative error, a plot area under 32 x 32 pixels or a
///   max_error that is not finite and positive.
Image8 plot_ced(const std::vector<CedCurve>& curves, const CedPlotOptions& options = {});

}  // namespace furrow
