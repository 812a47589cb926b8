#pragma once
/// \file
/// Grafting wrinkles onto an identity without expression scans (SPEC section 6): the source identity
/// whose neutral albedo is closest to the target's (mean squared error over the wrinkle region) lends
/// its wrinkle deltas,
///
///     C_t = N_t + (C_s - N_s)      E_t = N_t + (E_s - N_s)
///
/// for albedo (in linear colour, clamped to [0, 1], written back in the target's colour space) and
/// displacement (heights, not clamped). Source and target share the UV layout and map sizes.

#include <furrow/core/image.h>
#include <furrow/texture/wrinkle_synthesis.h>

#include <string>
#include <vector>

namespace furrow {

/// A candidate source: its name and its six maps.
struct GraftSource {
  std::string name;
  const WrinkleMaps* maps = nullptr;
};

/// Which texels the neutral albedos are compared over: a data mask (H x W x 1, the albedo size; a
/// texel counts where the mask is > 0.5). Empty = every texel.
struct GraftOptions {
  ImageF region;
};

struct GraftChoice {
  Index source = -1;                 ///< index into the sources
  std::string name;                  ///< the chosen source's name
  double mse = 0;                    ///< its neutral-albedo MSE over the region (linear colour, per channel)
  std::vector<double> mse_per_source;  ///< every candidate's MSE, in the sources' order
  Index region_texels = 0;           ///< texels compared
};

/// The source closest to `target_albedo` (the target's neutral albedo) by MSE over the region; ties go
/// to the earlier source. \throws InvalidInput for no sources, sizes or colour spaces that differ, an
/// empty region.
GraftChoice choose_graft_source(const ImageF& target_albedo, const std::vector<GraftSource>& sources,
                                const GraftOptions& options = {});

/// The target's maps with the source's deltas added. `target_neutral_albedo` and
/// `target_neutral_displacement` are the target's neutral maps. \throws InvalidInput when the source's
/// maps and the target's differ in size or channels.
WrinkleMaps graft_wrinkle_maps(const ImageF& target_neutral_albedo, const ImageF& target_neutral_displacement,
                               const WrinkleMaps& source);

}  // namespace furrow
