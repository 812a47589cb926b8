#pragma once
/// \file
/// Synthetic expression scans with known answers (docs/fitting.md#synthetic-scans). No textured
/// public expression scans exist, so furrow makes them, and everything made here is generated data,
/// labelled so wherever it is written: a fitted identity is posed (ICT-FaceKit expressions, a captured
/// frame, a smooth random deformation), the pose is carried onto the raw scan's own topology (another
/// mesh, with its holes) by SurfaceAttachment, and the result is perturbed like a sensor.

#include <furrow/core/image.h>
#include <furrow/core/mesh.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace furrow {

/// Points attached to a surface, carried along when it deforms. Each point is attached to its closest
/// point on the surface (a fan triangle and barycentric weights) and keeps its offset from there in the
/// triangle's frame: along the edge from corner 0 to corner 1, across it in the triangle's plane, and
/// along the normal interpolated from the vertex normals. A deformation that moves the triangle
/// rigidly moves the point rigidly with it.
class SurfaceAttachment {
public:
  /// Attaches `points` (#N x 3, the surface's frame) to `surface` (at its own positions).
  /// \throws InvalidInput if the surface is invalid or a point is not finite.
  SurfaceAttachment(const Mesh& surface, PositionsRef points);

  /// The points on the surface deformed to `deformed` (#V x 3, the surface's topology).
  /// \throws InvalidInput on a vertex-count mismatch or a non-finite coordinate.
  MatrixX3fR carry(PositionsRef deformed) const;

  /// Per-vertex values of the surface (#V x C) at the points (#N x C): barycentric in each point's
  /// triangle. \throws InvalidInput on a row-count mismatch.
  MatrixXfR interpolate(const Eigen::Ref<const MatrixXfR>& values) const;

  /// Per point, 1 where the deformed surface hides it from a scanner: it is attached to a face whose
  /// material is not one of `covering` and, carried, a ray from it along the surface's normal meets a
  /// face of `covering` within `max_distance` (an eyeball behind a closed lid). A scanner sees only
  /// the outer surface. \throws InvalidInput as carry(), or naming a material the surface lacks.
  std::vector<std::uint8_t> covered(PositionsRef deformed, const std::vector<std::string>& covering, double max_distance) const;

  Index point_count() const { return static_cast<Index>(attachments_.size()); }
  /// The largest distance of a point from the surface when attached (how far it "floats").
  double max_offset() const { return max_offset_; }

private:
  struct Attachment {
    std::array<Index, 3> vertices;
    Index face;
    float b1, b2;
    float along, across, normal;  // offset in the triangle's frame
  };
  Mesh surface_;
  std::vector<Attachment> attachments_;
  double max_offset_ = 0;
};

/// How SensorNoise perturbs a mesh.
struct SensorNoiseOptions {
  double normal_sigma = 0.02;   ///< Gaussian noise along the vertex normals (mesh units: 0.2 mm in cm), >= 0
  double hole_fraction = 0.02;  ///< share of the surface area removed in holes, in [0, 0.5]
  double hole_radius = 0.2;     ///< radius of each hole (mesh units: 2 mm in cm), > 0
  std::uint64_t seed = 1;
};

/// \throws InvalidInput for values outside the documented ranges.
void validate(const SensorNoiseOptions& options);

struct SensorNoiseResult {
  Mesh mesh;                          ///< the perturbed mesh; vertices no face uses any more are dropped
  std::vector<Index> kept_vertices;   ///< per vertex of `mesh`, its index in the input
  double removed_area_fraction = 0;   ///< of the input's surface area, in holes
  Index hidden_faces = 0;             ///< faces removed because a vertex was hidden
  Index holes = 0;
};

/// `mesh` as a sensor would see it: the faces that use a vertex flagged in `hidden` (#V or empty;
/// SurfaceAttachment::covered) removed first, then every vertex moved along its (area-weighted) normal by
/// N(0, normal_sigma), then the faces whose centroid lies within `hole_radius` of a hole centre
/// removed, the centres drawn area-uniformly on the surface until `hole_fraction` of the area is gone.
/// UVs and materials of the kept faces are kept. The same options give the same bytes.
/// \throws InvalidInput on an invalid mesh or options.
SensorNoiseResult perturb_like_a_sensor(const Mesh& mesh, const SensorNoiseOptions& options = {},
                                        const std::vector<std::uint8_t>& hidden = {});

/// A smooth random deformation: Gaussian bumps along the normals.
struct SmoothDeformationOptions {
  double amplitude = 0.1;   ///< standard deviation of a bump's height (mesh units: 1 mm in cm), >= 0
  double radius = 1.5;      ///< a bump's Gaussian radius (mesh units), > 0
  Index bumps = 12;         ///< >= 0
  /// Vertices whose material is one of these move (ICT-FaceKit's skin); the bumps are centred on
  /// vertices of `centre_materials` (its face). Empty = every vertex.
  std::vector<std::string> materials = {"M_Face", "M_BackHead"};
  std::vector<std::string> centre_materials = {"M_Face"};
  std::uint64_t seed = 1;
};

/// \throws InvalidInput for values outside the documented ranges.
void validate(const SmoothDeformationOptions& options);

/// Per-vertex offsets (#V x 3) of a smooth random deformation of `mesh` at `positions`: the sum over
/// the bumps of h_b exp(-|x - c_b|^2 / (2 r^2)), h_b ~ N(0, amplitude), along each vertex's normal,
/// 0 outside `materials`. A field along the normals changes no correspondence; its tension is what a
/// fit can recover from geometry (docs/fitting.md#expressions).
/// \throws InvalidInput on an invalid mesh, positions of another count, an unknown material, or options.
MatrixX3fR smooth_normal_deformation(const Mesh& mesh, PositionsRef positions, const SmoothDeformationOptions& options = {});

/// Known wrinkles for a synthetic scan's texture (generated data): horizontal stripes of the texture
/// rows, `period` texels apart, darkening skin where it compresses and lightening it between the
/// stripes where it stretches, at full depth from a tension weight of `full_weight` on.
struct PaintedWrinkleOptions {
  double period = 12.0;       ///< texels from one stripe to the next, > 0
  double full_weight = 0.15;  ///< tension weight at which the stripes reach full depth, > 0
  double darken = 0.6;        ///< a compressed texel's albedo x (1 - darken c g), in [0, 1]
  double lighten = 0.4;       ///< a stretched texel's albedo x (1 + lighten e (1 - g)), >= 0
};

/// \throws InvalidInput for values outside the documented ranges.
void validate(const PaintedWrinkleOptions& options);

/// `texture` (in `scan`'s UVs, 3 or 4 channels; alpha kept) with wrinkles painted where the scan's
/// skin compresses or stretches: per texel, with c = min(1, w_c / full_weight) and e likewise from
/// the per-vertex weights of `scan` (#V each, baked through its UVs: TexelMap) and
/// g = 0.5 + 0.5 sin(2 pi y / period), the colour times (1 - darken c g)(1 + lighten e (1 - g)),
/// clamped to 1. \throws InvalidInput if the scan has no UVs, a weight count differs from its
/// vertices, the texture has fewer than 3 channels, or an option is out of range.
ImageF paint_tension_wrinkles(const Mesh& scan, const ImageF& texture, const VectorXf& w_compress, const VectorXf& w_stretch,
                              const PaintedWrinkleOptions& options = {});

}  // namespace furrow
