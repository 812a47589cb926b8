#pragma once
/// \file
/// Procedural expression textures for identities without expression scans (docs/procedural.md): the
/// creases an expression makes, generated from the deformation itself, per face region at sizes taken
/// from published skin measurements, and written as if they were an expression scan's albedo and
/// displacement, for the paper's own aggregation (WrinkleMapBuilder, SPEC section 4). GENERATED, not
/// scanned: every output is labelled so.
///
/// Per expression and texel:
/// 1. Strain (geometry/strain.h): the compressive principal strain eps and its direction d on the rest
///    surface (per-vertex tensors interpolated), and the stretch s = largest principal stretch - 1.
/// 2. Where the creases run: perpendicular to d. The crease pattern's wave vector in texel space is
///    k = (2 pi / spacing) J^T d, J = dX/d(texel) the rest surface's Jacobian over the texel's
///    triangle, so the spacing is a length on the skin whatever the UV layout's own stretch.
/// 3. A pattern of lines: phasor noise (Tricard et al., SIGGRAPH 2019), a sum of Gaussian-windowed
///    complex waves exp(i (k . (p - p_i) + phase_i)) over random impulses p_i near the texel; its
///    phase psi gives parallel lines `spacing` apart with a crease profile of the chosen width
///    (a Gaussian in the phase distance to the valley, full width at half depth `width`), its
///    normalised amplitude A (Rayleigh, P(A > t) = exp(-t^2)) decides where a line shows: where
///    A > sqrt(-ln coverage), with a soft edge, so `coverage` is the share of the pattern's length
///    with lines and lines end where the phase field has its singularities. The window is
///    `elongation` times longer along the lines than across them.
///    A fold (the nasolabial, marionette, lid-crease and glabellar-line regions) is one crease along the region's
///    centre line (geometry/face_regions.h) instead of a pattern. The upper lid's crease is driven by
///    stretch: closing the lid pulls its skin taut and the crease, tied to the levator's fibres, stays
///    as a line (FurrowDriver::stretch).
/// 4. Depth: zero below an onset strain; past it `depth x sqrt((eps - onset) / (full_strain - onset))`,
///    capped at `depth` (thin-skin buckling's square-root growth). Albedo darkens in the crease by
///    `darkening` x the same profile (linear colour, slightly warmer: shadowed skin reads redder).
///    Buckling: the skin between the creases bulges. The pattern adds `undulation` x A cos(psi), the
///    sinusoid whose extra arc length takes up the excess strain (Cerda and Mahadevan 2003):
///    A = (spacing / pi) sqrt(min(eps, full_strain) - onset); its crests are midway between creases.
/// 5. Regions: each face region has its own profile (spacing, width, depth, coverage, onset,
///    darkening, elongation), blended by the regions' soft weights; the rest of the skin takes the
///    `skin` profile, and fine `microrelief` lines are added everywhere. Every size has a value at
///    severity 0 (young skin) and 1 (deep wrinkles); `severity` interpolates them per identity.
/// 6. Stretch: stretched skin loses fine lines and lightens in its creases. Where s > 0 the neutral
///    displacement's detail (its difference to a blur over `stretch_blur_mm`) is removed by
///    `stretch_smoothing` x min(s / stretch_full, 1), and the albedo's darker-than-its-surroundings
///    texels move towards the blur by `stretch_lightening` x the same. So build-maps' expanded maps are
///    the smoothed neutral, not a copy of it. A region with `unfold_mm` (the upper eyelids: the
///    supratarsal fold opens flat when the lid closes) removes its shading at that larger scale too.
/// 7. Identity: the crease depth is modulated by the neutral displacement's own detail
///    (`neutral_modulation`), and the seed (with the expression's salt) decorrelates patterns.
///
/// The expression's displacement is the (smoothed) neutral plus the crease height (mesh units, from
/// millimetres through units_per_mm); its albedo the (lightened) neutral, darkened in the creases.

#include <furrow/core/image.h>
#include <furrow/core/mesh.h>
#include <furrow/geometry/face_regions.h>
#include <furrow/texture/texel_map.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace furrow {

/// A size at severity 0 (young skin) and 1 (deep wrinkles).
struct SeverityRange {
  double young = 0;
  double deep = 0;
  double at(double severity) const { return young + (deep - young) * severity; }
};

/// What deepens a profile's creases: the compressive strain eps (expression wrinkles), or the stretch
/// s (a line the skin keeps while pulled taut around it: the closed upper lid's crease).
enum class FurrowDriver { compression, stretch };

/// One region's dynamic wrinkles (docs/procedural.md has the sources of every default).
struct FurrowProfile {
  /// The face-region group it applies to (face_region_groups(): "forehead", "crows_feet", ...);
  /// "skin" = the skin outside every region; "microrelief" = everywhere, on top.
  std::string region;
  bool fold = false;              ///< one crease along the region's centre line, not a pattern of lines
  double spacing_mm = 10;         ///< crest to crest of the line pattern (not for a fold)
  SeverityRange width_mm{1, 2};   ///< crease width at half depth
  SeverityRange depth_mm{0.2, 0.8};  ///< crease depth at full strain
  SeverityRange coverage{0.4, 0.9};  ///< share of the pattern's length where lines show, in (0, 1]
  SeverityRange onset{0.03, 0.01};   ///< compressive strain below which the skin does not crease
  double full_strain = 0.1;       ///< strain at which the depth is reached (> onset)
  SeverityRange darkening{0.15, 0.35};  ///< albedo darkening at the bottom of a full-depth crease, [0, 1)
  double elongation = 3;          ///< window length along the lines over its width across, 1 to 8
  /// Share of the buckling amplitude (spacing / pi) sqrt(excess strain) that the skin between the
  /// lines bulges by, in [0, 1]; 0 = creases in flat skin (not for a fold).
  double undulation = 0;
  /// Where the skin unfolds: stretched, the neutral's shading darker than its surroundings at this
  /// scale (a fold's shadow baked into a scan's albedo, the fold's own relief in its displacement) is
  /// removed by the stretch rule as the `stretch_blur_mm` detail is; 0 = that detail only.
  double unfold_mm = 0;
  /// compression: onset and full_strain are compressive strains; stretch (folds only): they are
  /// stretches s, and the fold deepens as the skin around it is pulled taut.
  FurrowDriver driver = FurrowDriver::compression;
  /// false: the profile's weight is part of the partition of the skin between regions (where regions
  /// overlap their weights are shared); true: it adds on top of the region it lies in, as microrelief.
  bool overlay = false;
};

/// The default profiles: forehead, glabella, crows_feet, bunny_lines, upper_eyelids, lower_eyelids,
/// nasolabial (fold), marionette (fold), skin, microrelief, upper_lid_creases (fold, stretch,
/// overlay), lower_lid_creases (fold, overlay), glabellar_lines (fold, overlay).
std::vector<FurrowProfile> default_furrow_profiles();

struct FurrowOptions {
  /// Mesh units per millimetre: 0.1 for centimetre meshes (ICT-FaceKit), 1 for millimetres, 0.001 for
  /// metres. Every length is converted with it.
  double units_per_mm = 0.1;
  /// 0 (young skin: few, shallow lines at strong compression) to 1 (deep wrinkles: many, deep, dark).
  double severity = 0.5;
  std::vector<FurrowProfile> profiles = default_furrow_profiles();
  /// Gabor window radius across the lines (where it falls to 1 %), in spacings.
  double window_spacings = 1.25;
  int impulses_per_cell = 8;
  /// How much the neutral displacement's detail modulates the crease depth: factor 1 + m x (its
  /// normalised high-pass in [-1, 1]); 0 = off.
  double neutral_modulation = 0.3;
  double stretch_full = 0.1;        ///< stretch at which the smoothing and lightening are full
  double stretch_smoothing = 0.8;   ///< share of the neutral displacement's detail removed there, [0, 1]
  double stretch_lightening = 0.6;  ///< share of the albedo's crease darkness removed there, [0, 1]
  double stretch_blur_mm = 1.0;     ///< the scale of "detail" and "crease" for the stretch rule
  std::uint64_t seed = 0;
  TexelMapOptions texels;  ///< gutter and the faces that own the UV tile
};

/// \throws InvalidInput naming the profile and key for non-positive or non-finite sizes, an onset
/// at or above full_strain, coverage outside (0, 1], darkening outside [0, 1), an unknown region, a
/// fold on a region without a centre line; or bad global options (severity outside [0, 1], ...).
void validate(const FurrowOptions& options);

/// One expression's generated textures and the fields they came from (albedo resolution for albedo;
/// displacement resolution for the rest).
struct FurrowMaps {
  ImageF albedo;        ///< the neutral albedo, lightened where stretched and darkened in the creases
  ImageF displacement;  ///< neutral displacement (smoothed where stretched) + crease height
  ImageF height;        ///< crease height alone (mesh units, <= 0), H x W x 1
  ImageF strain;        ///< compressive principal strain eps per texel, H x W x 1
  ImageF stretch;       ///< stretch s per texel (>= 0), H x W x 1
  /// The crease direction in texel space (x right, y down), unit, H x W x 2; (0, 0) where eps is not
  /// above the lowest onset.
  ImageF orientation;
};

/// Generates crease textures for an identity's expressions. Built once per identity (texel maps,
/// the rest Jacobians, the regions' weights, the neutral's detail); generate() per expression,
/// thread-safe.
class FurrowGenerator {
public:
  /// `neutral` is the identity's rest mesh with UVs; its albedo (sRGB or linear, 3 or 4 channels) and
  /// displacement (1 channel) maps, which may differ in size; `regions` its face regions
  /// (face_regions()), or null: then only the `skin` and `microrelief` profiles apply.
  /// \throws InvalidInput on a mesh without UVs, invalid maps or options, regions of another mesh.
  FurrowGenerator(const Mesh& neutral, const ImageF& neutral_albedo, const ImageF& neutral_displacement,
                  const FurrowOptions& options = {}, const FaceRegions* regions = nullptr);
  ~FurrowGenerator();
  FurrowGenerator(FurrowGenerator&&) noexcept;
  FurrowGenerator& operator=(FurrowGenerator&&) noexcept;

  /// The creases of the expression whose mesh positions are `positions` (#V x 3). `salt` varies the
  /// pattern per expression (e.g. its index); the same (seed, salt, positions) gives the same bytes.
  /// \throws InvalidInput on a vertex-count mismatch or non-finite positions.
  FurrowMaps generate(PositionsRef positions, std::uint64_t salt = 0) const;

  const FurrowOptions& options() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace furrow
