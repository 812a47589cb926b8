#pragma once
/// \file
/// Eyelashes and eyebrows generated on a face mesh and carried by its expressions (docs/hair.md).
/// GENERATED: the strands are procedural, made from the parameters below and a seed.
///
/// Every strand is rooted on the mesh: its root is a fixed combination of up to three vertices (a
/// point of a face, or of a lid-margin edge), and its shape is stored in the root's local frame
/// (N the interpolated vertex normal, T a reference edge of the root's face projected off N, B = N x T).
/// A frame's strands are the rest shapes placed in the posed frame: they move with the skin under
/// them, so the lashes follow a blink and the brows a frown or a raise. The rules are written in the
/// face's frame as the face regions are (geometry/face_regions.h: x towards the subject's left, y up,
/// z out of the face; D the outer-canthal distance).
///
/// - **Eyelashes** root on the lid margins (the shortest edge paths over the skin through the lid
///   landmarks: 36-37-38-39, 36-41-40-39, 42-43-44-45, 42-47-46-45, as the eyelid closure finds
///   them), spread over the margin's arc length between `start` and `end` (0 the inner corner, 1 the
///   outer) with a jitter of a tenth of a spacing. Each leaves the margin forward (+z) with a slight
///   tilt towards the eye's outer corner for outer lashes (and the inner corner for inner ones) and
///   `droop_deg` below (upper) or above (lower) the horizontal, then curls away from the eye by
///   `curl_deg` over its length (upper lashes up, lower ones down).
/// - **Eyebrows** root in the brows (the face parts brow_right / brow_left, face_parts(), weight >=
///   0.5), `density_per_mm2` on average with the region's weight; each lies in the skin's tangent plane
///   at an angle above the brow's lateral direction that falls from `head_angle_deg` at its head (the
///   medial end, landmarks 21/22) to `tail_angle_deg` at its tail (17/26), turned `herringbone_deg`
///   down above the brow line B(x) and up below it (hairs converge on the line), and rises
///   `elevation_deg` off the skin at its root, lying down to the skin along its length.
/// - **Scalp hair** roots in the scalp (geometry/face_regions.h scalp_area(), on the skin and other
///   skin materials) with a density proportional to its weight, and walks along the head: each step
///   follows the direction field "away from the crown plus `gravity` x down" in the skin's tangent
///   plane (the crown is the scalp's point nearest to 0.35 D behind the head's vertical axis at the
///   scalp's top), turned by the strand's jitter and a wave, and is projected back onto the head (a
///   ray along the skin's normal), standing off it by up to `volume_mm` towards the tip (each strand
///   a random share of it, so the hair has layers). A step with no head skin under it, or whose
///   projection jumps farther than the step, ends the strand; a strand's length is scaled by
///   0.4 + 0.6 x its root's scalp weight (shorter at the hairline).
/// - **Beard** (off by default) roots in the beard area (geometry/face_regions.h beard_area()) with
///   `density_per_mm2` times its weight; each grows down the face (the skin's tangent plane's "down",
///   towards the jaw's outline on the sides), rising `elevation_deg` off the skin and lying down
///   along its length. In the ground truth as beard (14) where it covers a pixel.
/// - Lengths, counts, radii and melanin (Chiang et al. 2016's parametrisation, render/hair_bsdf.h):
///   the defaults are docs/hair.md's, with their sources and which are estimates. Each strand's length
///   is scaled by a uniform draw in [1 - length_jitter, 1 + length_jitter] and its melanin by one in
///   [1 - melanin_variation, 1 + melanin_variation].

#include <furrow/core/mesh.h>
#include <furrow/core/strands.h>
#include <furrow/render/path_tracer.h>

#include <cstdint>
#include <string>
#include <vector>

namespace furrow {

/// One lid's lashes (per eye).
struct LashRowOptions {
  int count = 0;              ///< lashes per lid, >= 0
  double length_mm = 0;       ///< > 0
  double curl_deg = 0;        ///< turn away from the eye from root to tip, [0, 120]
  double droop_deg = 0;       ///< root direction below (upper) / above (lower) the horizontal, [-45, 45]
  double start = 0, end = 1;  ///< share of the margin's length they span, 0 inner corner, 1 outer
};

struct EyelashOptions {
  bool enabled = true;
  LashRowOptions upper{120, 9.5, 70, 5, 0.10, 0.98};
  LashRowOptions lower{70, 6.5, 25, 8, 0.25, 0.96};
  double root_radius_mm = 0.06;   ///< > 0
  double tip_radius_mm = 0.012;   ///< > 0, <= root
  StrandMaterial material{"eyelashes", 8.0, 0.3, 0.25, 0.3, 2.0, 1.55, SegmentClass::hair};
};

struct EyebrowOptions {
  bool enabled = true;
  double density_per_mm2 = 0.6;   ///< hairs per square millimetre at full brow weight, > 0
  double length_mm = 8.0;         ///< > 0
  double head_angle_deg = 75;     ///< above the lateral direction at the medial end
  double tail_angle_deg = -12;    ///< at the lateral end
  double herringbone_deg = 12;    ///< turn towards the brow line, [0, 45]
  double elevation_deg = 14;      ///< off the skin at the root, [0, 60]
  double root_radius_mm = 0.045;
  double tip_radius_mm = 0.012;
  StrandMaterial material{"eyebrows", 2.2, 0.4, 0.3, 0.3, 2.0, 1.55, SegmentClass::hair};
};

/// Short scalp hair lying along the head (from a crop to a few centimetres).
struct ScalpHairOptions {
  bool enabled = true;
  int strands = 80000;           ///< over the whole scalp, 0 to 400000
  double length_mm = 30;         ///< along the scalp, (0, 120]
  double volume_mm = 4;          ///< how far a strand's tip stands off the scalp at most, [0, 30]
  double gravity = 0.6;          ///< weight of "down" against "away from the crown" in the direction field, [0, 4]
  double direction_jitter_deg = 12;  ///< per strand, about the normal, [0, 90]
  double wave = 0.12;            ///< amplitude of a strand's sideways wave, radians, [0, 1]
  double root_radius_mm = 0.04;  ///< a scalp hair is 50 to 100 um across
  double tip_radius_mm = 0.02;
  /// Length of a strand's segments, mm (a strand has ceil(length / segment_mm) of them, at least 2;
  /// GroomOptions::segments is the lashes' and brows'), (0, 50].
  double segment_mm = 7.5;
  StrandMaterial material{"scalp_hair", 2.5, 0.2, 0.3, 0.3, 2.0, 1.55, SegmentClass::hair, true};
};

/// A beard or stubble: short strands on the beard area, growing down the face.
struct BeardOptions {
  bool enabled = false;
  double density_per_mm2 = 0.4;  ///< at full weight of the beard area, (0, 20]
  double length_mm = 3;          ///< (0, 60]: 1 to 4 stubble, above 10 a beard
  double elevation_deg = 35;     ///< off the skin at the root, lying down along the strand, [0, 80]
  double root_radius_mm = 0.05;  ///< beard hairs are about 0.1 mm across
  double tip_radius_mm = 0.02;
  StrandMaterial material{"beard", 3.0, 0.2, 0.35, 0.3, 2.0, 1.55, SegmentClass::beard, true};
};

struct GroomOptions {
  EyelashOptions lashes;
  EyebrowOptions brows;
  ScalpHairOptions scalp;
  BeardOptions beard;
  double units_per_mm = 0.1;     ///< mesh units per millimetre (0.1: centimetres, ICT-FaceKit)
  /// The skin the margins run over and the brows lie on (ICT-FaceKit: M_Face); empty = all faces.
  std::vector<std::string> skin_materials;
  /// Other skin the scalp extends over (ICT-FaceKit: M_BackHead); empty = none (the scalp then lies
  /// on skin_materials alone).
  std::vector<std::string> other_skin_materials;
  double length_jitter = 0.15;   ///< [0, 0.9]
  double melanin_variation = 0.2;  ///< [0, 0.9]
  int segments = 6;              ///< segments per strand, 1 to 32
  /// How far a root starts below the skin along -N, mm (so a strand grows out of the surface rather
  /// than starting on it; >= 0).
  double sink_mm = 0.1;
  std::uint64_t seed = 0;
};

/// \throws InvalidInput naming the first bad option.
void validate(const GroomOptions& options);

class Groom {
public:
  Groom() = default;  ///< no strands
  /// Builds the lashes and brows of `rest` (the neutral, base topology) with its 68 iBUG landmark
  /// vertices. A part whose landmarks or regions are missing on this mesh (no lid margin path, no brow
  /// vertices) is refused.
  /// \throws InvalidInput for bad options, a landmark list that is not 68 vertices of the mesh, an
  ///   unknown skin material or a margin the skin's edges do not join.
  Groom(const Mesh& rest, const std::vector<Index>& ibug68, const GroomOptions& options);

  /// The strands at a frame: `positions` #V x 3 of the base vertices (the surface the strands grow
  /// from: the rendered surface's base vertices), `normals` #V x 3 unit vertex normals there. One
  /// group per part (lashes, brows), in world units.
  /// \throws InvalidInput on a vertex count that is not the rest mesh's or non-finite input.
  std::vector<StrandGroup> pose(PositionsRef positions, const MatrixX3fR& normals) const;

  Index strand_count() const;
  Index lash_count() const { return lash_count_; }  ///< both eyes, both lids
  Index brow_count() const { return brow_count_; }  ///< both brows
  Index scalp_count() const { return scalp_count_; }  ///< scalp hairs
  Index beard_count() const { return beard_count_; }  ///< beard hairs
  bool empty() const { return strand_count() == 0; }

  struct Part {
    StrandMaterial material;
    std::vector<std::array<Index, 3>> root_vertices;  ///< per strand
    std::vector<Eigen::Vector3f> root_weights;        ///< per strand, summing to 1
    std::vector<std::array<Index, 2>> reference;      ///< per strand: the edge whose direction is T
    Strands local;  ///< the strands in their roots' rest frames (T, B, N), origin at the root
  };

private:
  Index vertex_count_ = 0;
  Index lash_count_ = 0, brow_count_ = 0, scalp_count_ = 0, beard_count_ = 0;
  std::vector<Part> parts_;
};

}  // namespace furrow
