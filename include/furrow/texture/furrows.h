#pragma once
/// \file
/// Procedural expression textures for identities without expression scans (docs/procedural.md):
/// furrows generated from the deformation itself, written as if they were an expression scan's
/// albedo and displacement, for the paper's own aggregation (WrinkleMapBuilder, SPEC section 4).
///
/// Per expression:
/// 1. Surface strain (geometry/strain.h): per vertex the compression tensor, baked to texels; per
///    texel its largest eigenvalue eps (the compressive principal strain) and eigenvector d (the
///    compression direction on the rest surface, a 3D unit vector).
/// 2. Orientation: the furrow's wave vector in texel space is the gradient of the phase
///    phi = 2 pi (d . X) / lambda, i.e. k = (2 pi / lambda) J^T d with J = dX/d(texel) the rest
///    surface's Jacobian over the texel's triangle. Furrows (the crests and valleys, where phi is
///    constant) therefore run perpendicular to the compression on the surface, whatever the UV
///    layout's own stretch, and lambda is a length on the skin.
/// 3. Pattern: anisotropic Gabor noise (Lagae et al. 2009) with the orientation evaluated at the
///    texel (so it follows the field smoothly): a sum of Gaussian-windowed cosines
///    w_i exp(-pi a^2 (across^2 + along^2 / e^2)) cos(k . (p - p_i) + phase_i) over random impulses p_i
///    in the texel's 3 x 3 neighbouring cells, normalised to unit standard deviation; the window is e
///    times longer along the furrow than across it. Impulses, weights and phases come from
///    a hash of (cell, layer, seed): the same seed gives the same bytes.
/// 4. Depth: thin skin on soft tissue buckles past an onset strain eps_0, and its excess length goes
///    into the furrows: amplitude A = (lambda / pi) sqrt(eps - eps_0) (an inextensible film folding a
///    length lambda (1 + eps - eps_0) into one wavelength lambda, small-slope approximation), times a
///    gain, and zero below the onset. Two layers: fine lines and deep furrows, each with its wavelength,
///    onset and gain; heights add.
/// 5. Identity: the amplitude is modulated by the identity's own neutral displacement detail (its
///    high-pass, normalised: deeper where the skin already has lines), and the seed decorrelates
///    identities. Albedo darkens in the valleys: albedo x (1 - darkening x clamp(-h / A_ref, 0, 1)),
///    A_ref the deep layer's amplitude at eps = eps_0 + 0.1, in linear colour.
///
/// The expression's displacement is the neutral's plus the furrow height (in the mesh's units, from
/// millimetres through units_per_mm); its albedo the neutral's, darkened. Stretched texels get no
/// furrows: the expression's texture is the neutral there (build-maps' expanded map then stays neutral).

#include <furrow/core/image.h>
#include <furrow/core/mesh.h>
#include <furrow/texture/texel_map.h>

#include <cstdint>
#include <memory>

namespace furrow {

/// One scale of furrows.
struct FurrowLayer {
  double wavelength_mm = 1.5;  ///< crest to crest, on the skin
  double onset = 0.02;         ///< compressive strain below which the skin does not buckle
  double gain = 1.0;           ///< scales the buckling amplitude (lambda / pi) sqrt(eps - onset); 0 = off
};

struct FurrowOptions {
  /// Mesh units per millimetre: 0.1 for centimetre meshes (ICT-FaceKit), 1 for millimetres, 0.001 for
  /// metres. Wavelengths and heights are converted with it.
  double units_per_mm = 0.1;
  FurrowLayer fine{1.5, 0.02, 1.0};  ///< fine lines: short, from small compressions
  FurrowLayer deep{4.0, 0.08, 1.0};  ///< deep furrows: long, past larger compressions
  /// Gabor window radius (where it falls to 1 %), in wavelengths: larger is more regular stripes.
  double window_wavelengths = 1.25;
  /// The window's length along the furrow over its width across it: longer, straighter furrows.
  double elongation = 3.0;
  int impulses_per_cell = 6;
  /// Darkening of the albedo at the bottom of a reference-depth valley (linear colour factor).
  double albedo_darkening = 0.15;
  /// How much the neutral displacement's detail modulates the amplitude: factor 1 + m x (normalised
  /// high-pass in [-1, 1]); 0 = off.
  double neutral_modulation = 0.3;
  std::uint64_t seed = 0;
  TexelMapOptions texels;  ///< gutter and the faces that own the UV tile
};

/// \throws InvalidInput on non-positive or non-finite wavelengths, units, window or impulses, negative
/// onsets, gains or darkening, or a modulation outside [0, 1].
void validate(const FurrowOptions& options);

/// One expression's generated textures and the fields they came from (albedo resolution for albedo;
/// displacement resolution for the rest).
struct FurrowMaps {
  ImageF albedo;        ///< the neutral albedo darkened in the valleys (its colour space)
  ImageF displacement;  ///< neutral displacement + furrow height
  ImageF height;        ///< furrow height alone (mesh units), H x W x 1
  ImageF strain;        ///< compressive principal strain eps per texel, H x W x 1
  /// The furrow direction in texel space (x right, y down), unit, H x W x 2; (0, 0) where eps is not
  /// above the lowest onset.
  ImageF orientation;
};

/// Generates furrow textures for an identity's expressions. Built once per identity (texel maps,
/// the rest Jacobians, the neutral's detail); generate() per expression, thread-safe.
class FurrowGenerator {
public:
  /// `neutral` is the identity's rest mesh with UVs; its albedo (sRGB or linear, 3 or 4 channels) and
  /// displacement (1 channel) maps, which may differ in size. \throws InvalidInput on a mesh without
  /// UVs, invalid maps or options.
  FurrowGenerator(const Mesh& neutral, const ImageF& neutral_albedo, const ImageF& neutral_displacement,
                  const FurrowOptions& options = {});
  ~FurrowGenerator();
  FurrowGenerator(FurrowGenerator&&) noexcept;
  FurrowGenerator& operator=(FurrowGenerator&&) noexcept;

  /// The furrows of the expression whose mesh positions are `positions` (#V x 3). `salt` varies the
  /// pattern per expression (e.g. its index); the same (seed, salt, positions) gives the same bytes.
  /// \throws InvalidInput on a vertex-count mismatch or non-finite positions.
  FurrowMaps generate(PositionsRef positions, std::uint64_t salt = 0) const;

  const FurrowOptions& options() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace furrow
