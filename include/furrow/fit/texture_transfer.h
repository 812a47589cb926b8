#pragma once
/// \file
/// Moving a scan's textures into a model's UV layout: every texel of the layout (a TexelMap over the
/// fitted mesh, gutter included) shows a point of the fitted surface; its closest point on the scan
/// gives a scan triangle, the scan's UVs there, and a bilinear sample of the scan's texture. Texels
/// whose fitted point has no acceptable scan point (too far, normals disagree, or off the scan's
/// boundary, or near its boundary: regions the scan does not show as skin) copy the nearest
/// transferred texel within `fill_radius` texels, relaxed into a smooth membrane over the sampled
/// ones, and beyond that a pull-push fill (the transferred texels averaged over ever coarser
/// blocks, interpolated back), so the map has no holes and no background, and a large hole takes
/// the colour of the skin nearest to it.

#include <furrow/core/image.h>
#include <furrow/core/mesh.h>
#include <furrow/fit/surface_query.h>
#include <furrow/texture/texel_map.h>

#include <functional>
#include <limits>
#include <vector>

namespace furrow {

struct TextureTransferOptions {
  double max_distance = std::numeric_limits<double>::infinity();  ///< fitted-mesh units
  double max_normal_angle_deg = 75.0;  ///< between the fitted and the scan normal
  bool reject_boundary = true;         ///< a closest point on the scan's boundary is not a correspondence
  /// A scan point nearer than this to the scan's open boundary, along its edges (fitted-mesh units),
  /// is not a correspondence either: a capture's rim holds what lies beyond the skin (a shirt collar,
  /// the backdrop, the ragged edge). Its texels are filled from the skin around them. 0 = off.
  double boundary_margin = 0;
  /// Boundary loops shorter than this (fitted-mesh units) are holes in the capture, not its rim: the
  /// margin is measured from the longer loops only, so a hole does not blank the skin around it
  /// (James's scan has seven holes of 0.6 to 6.2 cm perimeter besides its 166 cm rim). 0 = every loop.
  double hole_perimeter = 0;
  Index fill_radius = 16;              ///< texels (8-neighbour steps) filled from the nearest transferred texel
  /// Jacobi iterations that then relax the filled texels towards the mean of their 4 neighbours (the
  /// sampled ones fixed), so a hole's fill is a smooth membrane, not streaks of copied texels (images of
  /// up to 4 channels); 0 = off.
  Index smooth_fill_iterations = 200;
  /// A scan point this returns true for is not a correspondence: its texel is filled like one the scan
  /// does not show. `furrow fit` rejects the points on the fitted eyeballs: there the scan shows the
  /// eye, and a lid that closes over it must not carry the eye's picture. Empty = none rejected.
  std::function<bool(const Eigen::Vector3f&)> reject_point;
};

/// Per texel of a layout, the scan point it shows.
struct TexelProjection {
  Index width = 0, height = 0;
  std::vector<SurfacePoint> points;  ///< W*H, row-major; found = false where none was accepted
  Index projected_texels = 0;        ///< texels with a scan point
  Index rejected_texels = 0;         ///< texels whose scan point TextureTransferOptions::reject_point rejected
  Index margin_texels = 0;           ///< texels whose scan point lay within boundary_margin of the scan's boundary
  Index layout_texels = 0;           ///< texels the layout covers (inside + gutter)
};

/// Projects each covered texel of `map` (built on `fitted`'s UVs) from the fitted surface
/// (`fitted`'s positions) onto the scan. `scan` must be built on the scan mesh whose UVs are sampled
/// later. \throws InvalidInput if the map was built for another vertex count or an option is out
/// of range.
TexelProjection project_texels(const TexelMap& map, const Mesh& fitted, const SurfaceQuery& scan,
                               const TextureTransferOptions& options = {});

/// A texture in the layout: image (H x W x C of the scan texture's C and colour space) and, per
/// texel, 1 where it was sampled from the scan, 2 where filled from a neighbour, 3 where filled from
/// the coarser levels beyond fill_radius (`mean_filled` counts those; images of more than 4
/// channels get the mean there).
struct TransferredTexture {
  ImageF image;
  std::vector<std::uint8_t> source;
  Index sampled = 0, filled = 0, mean_filled = 0;
};

/// Samples `texture` (in `scan_mesh`'s UV layout) at every projected texel and fills the rest.
/// \throws InvalidInput if the scan mesh has no UVs, the texture is empty, or no texel was
/// projected (nothing to transfer).
TransferredTexture transfer_texture(const TexelProjection& projection, const SurfaceQuery& scan, const Mesh& scan_mesh,
                                    const ImageF& texture, const TextureTransferOptions& options = {});

}  // namespace furrow
