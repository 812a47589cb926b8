#pragma once
/// \file
/// Texture space: which surface point each texel of a UV layout shows, built once per topology and UV
/// layout and reused every frame (docs/texture.md has the conventions, with pictures).
///
/// Conventions, identical everywhere in furrow:
/// - UVs are OBJ's: u to the right, v up; the texture's row 0 is the top (v = 1).
/// - Texel (x, y) of a W x H texture has its centre at u = (x + 0.5) / W, v = 1 - (y + 0.5) / H.
/// - Polygons are split into a fan of triangles from their first corner; values are interpolated
///   linearly (barycentrically) inside each triangle. Quads are therefore two triangles (corner 0-1-2
///   and 0-2-3), as Blender and most bakers triangulate them.
/// - A texel belongs to the first triangle (lowest face, then fan order) whose closed UV triangle
///   contains its centre. Seams are real: each side of a seam uses its own corners' UVs.
/// - Texels outside every island within `gutter` texels (8-neighbour steps) of one copy the surface
///   point of the nearest covered texel, so filtered lookups near seams do not bleed background.

#include <furrow/core/image.h>
#include <furrow/core/mesh.h>

#include <array>
#include <string>
#include <vector>

namespace furrow {

struct TexelMapOptions {
  Index gutter = 4;  ///< texels of gutter around the islands (0 = none)
  /// Only faces with these material names take part (e.g. {"M_Face"} for ICT-FaceKit's face, whose
  /// eyeballs reuse the same UV tile); empty = every face.
  std::vector<std::string> materials;
};

/// The surface point a texel shows: a triangle (-1 = none) and the barycentric weights of its
/// corners 1 and 2 (corner 0 has 1 - b1 - b2).
struct TexelRef {
  Index triangle;
  float b1, b2;
};

/// Per texel: the triangle that covers it and its barycentric coordinates.
class TexelMap {
public:
  /// \throws InvalidInput if the mesh has no UVs, is invalid, the size is not in [1, 32768], a
  /// material is not in the mesh, or the gutter is negative.
  TexelMap(const Mesh& mesh, Index width, Index height, const TexelMapOptions& options = {});

  Index width() const { return width_; }
  Index height() const { return height_; }
  Index vertex_count() const { return vertex_count_; }

  /// What a texel is: 0 = empty, 1 = inside an island, 2 = gutter.
  enum Coverage : std::uint8_t { empty = 0, inside = 1, gutter = 2 };
  const std::vector<std::uint8_t>& coverage() const { return coverage_; }
  Index covered_texel_count() const { return inside_count_; }

  /// The triangle of texel i (row-major), -1 when empty; its three vertex indices.
  Index triangle(std::size_t texel) const { return texels_[texel].triangle; }
  const std::array<Index, 3>& triangle_vertices(Index t) const { return triangles_[t]; }
  /// Triangle t's three face corners (indices into the mesh's face_vertices / face_uvs), for the UVs
  /// of its corners.
  const std::array<Index, 3>& triangle_corners(Index t) const { return corners_[t]; }
  /// The face triangle t comes from.
  Index triangle_face(Index t) const { return faces_[t]; }
  /// Barycentric weights of the triangle's corners 1 and 2 at texel i (corner 0 is 1 - b1 - b2).
  float b1(std::size_t texel) const { return texels_[texel].b1; }
  float b2(std::size_t texel) const { return texels_[texel].b2; }

  /// Interpolates per-vertex values (#V x C, any C >= 1) into a W x H x C data image; empty texels
  /// get `fill`. Parallel over rows. \throws InvalidInput on a vertex-count mismatch.
  ImageF bake(const Eigen::Ref<const MatrixXfR>& values, float fill = 0.0f) const;
  /// One channel into `out` (W*H floats, row-major), the per-frame fast path.
  void bake_scalar(const float* values, float* out, float fill = 0.0f) const;

  std::size_t memory_bytes() const;
  Index triangle_count() const { return static_cast<Index>(triangles_.size()); }
  /// Texels are grouped in chunks of kChunkTexels consecutive (row-major) texels; each chunk lists the
  /// distinct triangles its texels use, so a frame can skip chunks none of whose triangles moves.
  static constexpr std::size_t kChunkTexels = 2048;
  std::size_t chunk_count() const { return chunk_offsets_.size() - 1; }
  /// Distinct triangles of chunk c: chunk_triangles_data()[chunk_offsets()[c] .. chunk_offsets()[c+1]).
  const std::vector<Index>& chunk_offsets() const { return chunk_offsets_; }
  const Index* chunk_triangles_data() const { return chunk_triangles_.data(); }
  /// The per-texel records (W*H, row-major), for per-frame kernels.
  const TexelRef* texel_data() const { return texels_.data(); }

private:
  void build_chunks();
  Index width_ = 0, height_ = 0, vertex_count_ = 0, inside_count_ = 0;
  std::vector<std::array<Index, 3>> triangles_, corners_;
  std::vector<Index> faces_;
  std::vector<TexelRef> texels_;  // per texel, interleaved: one stream for the per-frame pass
  std::vector<std::uint8_t> coverage_;
  std::vector<Index> chunk_offsets_{0}, chunk_triangles_;
};

/// Samples `image` at (u, v) with bilinear filtering between texel centres (conventions above),
/// clamping at the borders. `out` receives image.channels values.
void sample_bilinear(const ImageF& image, float u, float v, float* out);

}  // namespace furrow
