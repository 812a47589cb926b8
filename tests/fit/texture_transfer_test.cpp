// Texture transfer: a mesh transferred onto itself reproduces its texture; holes are filled, and a
// hole between sampled texels is filled smoothly; rejected scan points are holes.
#include <furrow/fit/texture_transfer.h>
#include <furrow/geometry/primitives.h>

#include "support/expect.h"

#include <gtest/gtest.h>

namespace furrow {
namespace {

// A texture whose value is linear in (u, v), so bilinear sampling reproduces it exactly.
ImageF ramp(Index size) {
  ImageF t(size, size, 3, ColorSpace::srgb);
  for (Index y = 0; y < size; ++y) {
    for (Index x = 0; x < size; ++x) {
      t.at(y, x, 0) = (x + 0.5f) / size;
      t.at(y, x, 1) = 1 - (y + 0.5f) / size;
      t.at(y, x, 2) = 0.25f;
    }
  }
  return t;
}

TEST(FitTextureTransfer, AMeshOntoItselfReproducesItsTexture) {
  const Mesh grid = make_grid(6, 6, 2, 2);
  const ImageF tex = ramp(64);
  const TexelMap map(grid, 32, 32, {0, {}});
  const SurfaceQuery q(grid);
  TextureTransferOptions o;
  o.reject_boundary = false;  // the mesh is its own scan: its border is a real correspondence
  const TexelProjection p = project_texels(map, grid, q, o);
  EXPECT_EQ(p.projected_texels, p.layout_texels);
  EXPECT_EQ(p.layout_texels, 32 * 32);
  const TransferredTexture t = transfer_texture(p, q, grid, tex, o);
  EXPECT_EQ(t.sampled, 32 * 32);
  float worst = 0;
  for (Index y = 0; y < 32; ++y) {
    for (Index x = 0; x < 32; ++x) {
      float expect[3];
      sample_bilinear(tex, (x + 0.5f) / 32, 1 - (y + 0.5f) / 32, expect);
      for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(t.image.at(y, x, c) - expect[c]));
    }
  }
  EXPECT_LT(worst, 1e-4f);
}

TEST(FitTextureTransfer, TexelsOffTheScanAreFilledFromNeighboursThenFromCoarserLevels) {
  const Mesh fitted = make_grid(8, 8, 2, 2);
  // The scan is the left half of the grid only (x <= 0), with the same UVs.
  Mesh scan = make_grid(4, 8, 1, 2);
  for (Index v = 0; v < scan.vertex_count(); ++v) scan.positions(v, 0) -= 0.5f;
  for (Index k = 0; k < scan.uvs.rows(); ++k) scan.uvs(k, 0) *= 0.5f;
  const TexelMap map(fitted, 64, 64, {0, {}});
  const SurfaceQuery q(scan);
  TextureTransferOptions o;
  o.max_distance = 0.01;
  o.fill_radius = 4;
  const TexelProjection p = project_texels(map, fitted, q, o);
  EXPECT_EQ(p.projected_texels, 64 * 32);  // the 32 columns left of x = 0
  const TransferredTexture t = transfer_texture(p, q, scan, ramp(64), o);
  EXPECT_EQ(t.sampled + t.filled + t.mean_filled, 64 * 64);
  EXPECT_GT(t.filled, 0);
  EXPECT_GT(t.mean_filled, 0);
  // A far-right texel is filled (no background, no NaN) with the colour of what lies nearest on its
  // side of the hole, not one flat mean: green falls with y on the scan, and at the far right too.
  for (int c = 0; c < 3; ++c) EXPECT_TRUE(std::isfinite(t.image.at(32, 63, c)));
  EXPECT_EQ(t.source[32 * 64 + 63], 3);
  EXPECT_NEAR(t.image.at(32, 63, 2), 0.25f, 1e-5f);
  EXPECT_GT(t.image.at(8, 63, 1) - t.image.at(56, 63, 1), 0.4f) << "the scan's rows differ by 0.75 in green";
  for (Index y = 1; y < 64; ++y)
    EXPECT_LE(t.image.at(y, 63, 1), t.image.at(y - 1, 63, 1) + 1e-5f) << "smooth and monotone like its source, row " << y;
}

TEST(FitTextureTransfer, RejectedScanPointsAreFilledAsAMembraneBetweenTheSampledTexels) {
  const Mesh grid = make_grid(6, 6, 2, 2);
  const TexelMap map(grid, 64, 64, {0, {}});
  const SurfaceQuery q(grid);
  TextureTransferOptions o;
  o.reject_boundary = false;
  // a band of the surface "shows an eye": |x| < 0.2 (the grid spans [-1, 1])
  o.reject_point = [](const Eigen::Vector3f& p) { return std::abs(p.x()) < 0.2f; };
  const TexelProjection p = project_texels(map, grid, q, o);
  EXPECT_GT(p.rejected_texels, 64 * 8);
  EXPECT_EQ(p.projected_texels + p.rejected_texels, p.layout_texels);
  const TransferredTexture smooth = transfer_texture(p, q, grid, ramp(64), o);
  EXPECT_EQ(smooth.filled, p.rejected_texels);
  TextureTransferOptions nearest = o;
  nearest.smooth_fill_iterations = 0;
  const TransferredTexture copied = transfer_texture(p, q, grid, ramp(64), nearest);
  // Across the band the red channel (linear in x) is a ramp: the membrane follows it (a harmonic
  // fill of a linear function is that function), the nearest-texel copy is a step.
  double err_smooth = 0, err_copied = 0;
  int n = 0;
  for (Index y = 8; y < 56; ++y) {
    for (Index x = 0; x < 64; ++x) {
      if (smooth.source[static_cast<std::size_t>(y * 64 + x)] != 2) continue;
      const float truth = (x + 0.5f) / 64;
      err_smooth = std::max(err_smooth, double(std::abs(smooth.image.at(y, x, 0) - truth)));
      err_copied = std::max(err_copied, double(std::abs(copied.image.at(y, x, 0) - truth)));
      ++n;
    }
  }
  EXPECT_GT(n, 100);
  EXPECT_LT(err_smooth, 0.02);
  EXPECT_GT(err_copied, 0.04);
}

TEST(FitTextureTransfer, ScanPointsNearTheScansBoundaryAreFilledFromTheSkinAround) {
  // The grid spans [-1, 1]^2; its rim is 0 along the surface from the boundary, its centre 1.
  const Mesh grid = make_grid(8, 8, 2, 2);
  const SurfaceQuery q(grid);
  const std::vector<float> d = q.boundary_distances();
  ASSERT_EQ(d.size(), static_cast<std::size_t>(grid.vertex_count()));
  for (Index v = 0; v < grid.vertex_count(); ++v) {
    const float x = grid.positions(v, 0), y = grid.positions(v, 1);
    EXPECT_NEAR(d[v], std::min(1 - std::abs(x), 1 - std::abs(y)), 1e-5f) << "vertex " << v;
  }
  const TexelMap map(grid, 64, 64, {0, {}});
  TextureTransferOptions o;
  o.boundary_margin = 0.25;
  const TexelProjection p = project_texels(map, grid, q, o);
  // Texels within 0.25 of the rim (an eighth of the side on each edge) are left to the fill.
  EXPECT_NEAR(static_cast<double>(p.margin_texels), 64.0 * 64.0 * (1 - 0.75 * 0.75), 64 * 4);
  EXPECT_EQ(p.projected_texels + p.margin_texels, p.layout_texels);
  EXPECT_EQ(p.rejected_texels, 0);
  const TransferredTexture t = transfer_texture(p, q, grid, ramp(64), o);
  EXPECT_EQ(t.source[32 * 64 + 32], 1) << "the centre is sampled";
  EXPECT_NE(t.source[32 * 64 + 1], 1) << "the rim is filled";
  o.boundary_margin = -1;
  EXPECT_THROW(project_texels(map, grid, q, o), InvalidInput);
}

TEST(FitTextureTransfer, SmallHolesAreNotTheScansRim) {
  // The grid of the test above with the four faces round its centre removed: a hole of perimeter 2
  // inside a rim of perimeter 8.
  const Mesh full = make_grid(8, 8, 2, 2);
  Mesh holed = full;
  holed.face_offsets = {0};
  holed.face_vertices.clear();
  holed.face_uvs.clear();
  for (Index f = 0; f < full.face_count(); ++f) {
    Eigen::Vector3f c = Eigen::Vector3f::Zero();
    for (Index k = full.face_offsets[f]; k < full.face_offsets[f + 1]; ++k) c += full.positions.row(full.face_vertices[k]).transpose();
    if ((c / float(full.face_size(f))).head<2>().norm() < 0.3f) continue;
    for (Index k = full.face_offsets[f]; k < full.face_offsets[f + 1]; ++k) {
      holed.face_vertices.push_back(full.face_vertices[k]);
      if (full.has_uvs()) holed.face_uvs.push_back(full.face_uvs[k]);
    }
    holed.face_offsets.push_back(static_cast<Index>(holed.face_vertices.size()));
  }
  ASSERT_EQ(holed.face_count(), full.face_count() - 4);
  const SurfaceQuery q(holed);
  const std::vector<float> every = q.boundary_distances(), rim = q.boundary_distances(3.0f);
  const std::vector<float> plain = SurfaceQuery(full).boundary_distances();
  Index near_hole = 0;
  for (Index v = 0; v < full.vertex_count(); ++v) {
    const float r = full.positions.row(v).head<2>().norm();
    if (r > 0.2f && r < 0.4f) {  // on the hole's loop
      EXPECT_EQ(every[v], 0.0f) << "vertex " << v;
      ++near_hole;
    }
    if (r > 0.01f) {
      EXPECT_NEAR(rim[v], plain[v], 1e-5f) << "vertex " << v << ": a hole does not count as the rim";
    }
  }
  EXPECT_EQ(near_hole, 8);
  const TexelMap map(holed, 64, 64, {0, {}});
  TextureTransferOptions o;
  o.boundary_margin = 0.25;
  const Index with_hole = project_texels(map, holed, q, o).margin_texels;
  o.hole_perimeter = 3.0;
  const Index without = project_texels(map, holed, q, o).margin_texels;
  EXPECT_GT(with_hole, without + 64 * 64 / 64) << "the hole's margin";
  EXPECT_NEAR(static_cast<double>(without), 64.0 * 64.0 * (1 - 0.75 * 0.75), 64 * 4);
  o.hole_perimeter = -1;
  EXPECT_THROW(project_texels(map, holed, q, o), InvalidInput);
}

TEST(FitTextureTransfer, BadInputThrows) {
  const Mesh grid = make_grid(2, 2, 1, 1);
  const TexelMap map(grid, 8, 8);
  const SurfaceQuery q(grid);
  const Mesh far = make_grid(2, 2, 1, 1);
  const TexelProjection p = project_texels(map, grid, q);
  Mesh no_uv = grid;
  no_uv.uvs.resize(0, 2);
  no_uv.face_uvs.clear();
  test::expect_invalid([&] { transfer_texture(p, q, no_uv, ramp(8)); }, "the scan has no UVs");
  TexelProjection none = p;
  none.projected_texels = 0;
  test::expect_invalid([&] { transfer_texture(none, q, grid, ramp(8)); }, "no texel of the layout found a point on the scan");
  const Mesh other = make_grid(3, 3, 1, 1);
  test::expect_invalid([&] { project_texels(map, other, q); }, "built for 9 vertices; the fitted mesh has 16");
}

}  // namespace
}  // namespace furrow
