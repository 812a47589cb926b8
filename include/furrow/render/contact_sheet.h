#pragma once
/// \file
/// Contact sheets: labelled thumbnails in rows, for looking at many maps at once (`furrow viz maps`).
/// Thumbnails are area-averaged down (or nearest-neighbour up) to the tile size, keeping the aspect
/// ratio; labels are drawn in a 5 x 7 pixel font under each tile, row titles on the left.

#include <furrow/core/image.h>

#include <string>
#include <vector>

namespace furrow {

struct SheetTile {
  std::string label;
  Image8 image;  ///< 1, 3 or 4 channels (grey, RGB, RGBA: alpha is dropped), sRGB
};

struct SheetRow {
  std::string title;
  std::vector<SheetTile> tiles;
};

struct ContactSheetOptions {
  Index tile = 256;          ///< the longer side of a thumbnail, in pixels
  Index padding = 8;         ///< between tiles
  Index title_width = 150;   ///< the row-title column (0 = no titles)
  std::uint8_t background = 30;
};

/// Lays out the rows (each as wide as it needs; the sheet is as wide as the widest row). Labels longer
/// than a tile are cut. \throws InvalidInput for no tiles, an empty image or a tile size outside [16, 4096].
Image8 make_contact_sheet(const std::vector<SheetRow>& rows, const ContactSheetOptions& options = {});

/// An 8-bit RGB view of a one-channel data image: values mapped linearly from [lo, hi] to black..white.
Image8 grey_view(const ImageF& data, float lo, float hi);
/// An 8-bit RGB view of a signed one-channel image: red for positive, green for negative, black at 0,
/// full colour at |v| >= scale (the tension colours of the paper's Figure 3).
Image8 signed_view(const ImageF& data, float scale);
/// An 8-bit view of a float image that holds sRGB-encoded or linear colour (clamped to [0, 1]).
Image8 color_view(const ImageF& image);

}  // namespace furrow
