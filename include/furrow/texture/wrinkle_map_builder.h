#pragma once
/// \file
/// Wrinkle maps from expression scans (SPEC section 4): an identity's compressed and expanded albedo
/// and displacement maps, aggregated from J expression scans registered to its topology and UV layout.
///
/// For every expression j, the tension of its mesh against the neutral (the same TensionOptions as
/// synthesis) gives per-vertex weights c_j = w_compress and e_j = w_stretch (SPEC section 1: the
/// clamped, propagated, strength- and bias-adjusted tension), baked to texels. Per texel, separately
/// for compression and expansion, the candidates are the neutral and every expression with c_j > 0
/// (e_j > 0), with the softmax weights
///
///     w_j = c_j exp(c_j / T) / Z,     w_0 = s exp(s / T) / Z,     Z = s exp(s / T) + sum_k c_k exp(c_k / T)
///
/// (a softmax over the logits c_j / T + ln c_j, where the neutral is a candidate whose compression is
/// its score s). The compressed map is sum_j w_j X_j + w_0 N, with X_j expression j's texture and N the
/// neutral's. Hence:
/// - a texel that no expression compresses is exactly the neutral (w_0 = 1);
/// - an expression that compresses a texel by nothing takes no part there, so adding an expression with
///   zero tension everywhere changes nothing, bit for bit;
/// - the weights are continuous in the tension: an expression's weight fades to 0 with its compression;
/// - T -> 0 picks, per texel, the most compressed expression (or the neutral where no expression
///   compresses it by more than s); T -> infinity blends in proportion to the compression.
/// Albedo is aggregated in linear colour (converted once, on add) and returned in the neutral's colour
/// space; alpha (a 4th channel) is the neutral's.
///
/// The builder streams: each add() bakes one expression and folds it into running per-texel sums (an
/// online softmax), so J expressions at 4K never sit in memory together.

#include <furrow/core/image.h>
#include <furrow/core/mesh.h>
#include <furrow/geometry/tension.h>
#include <furrow/texture/texel_map.h>
#include <furrow/texture/wrinkle_synthesis.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace furrow {

/// How the expressions are weighed per texel (docs/maps.md#aggregation).
enum class WrinkleAggregation : std::uint8_t {
  /// furrow's (the default): logits c_j / T + ln c_j over the expressions that compress the texel,
  /// and the neutral as a candidate of score s (the file comment).
  furrow,
  /// The paper's section 4.3 as written: per texel a softmax of the compression values over every
  /// expression, w_j = exp(c_j / T) / sum_k exp(c_k / T) (an expression that does not compress the
  /// texel takes part with c = 0), no neutral candidate, T = paper_temperature (1 unless set); the
  /// same for expansion.
  paper,
};

struct WrinkleMapOptions {
  TensionOptions tension;  ///< the same parameters synthesis will use
  TexelMapOptions texels;  ///< gutter and the faces that own the UV tile
  /// T, in tension-weight units (w_compress / w_stretch, in [0, 1]). Smaller is sharper. Default 0.05:
  /// of two expressions compressing a texel by 0.10 and 0.05, the first gets 84 %.
  double temperature = 0.05;
  /// s, the neutral's score: the compression at which an expression weighs as much as the neutral.
  /// Default 0.02 (2 % shorter edges): an expression compressing a texel by 0.005 gets 16 % there.
  /// 0 makes the neutral a candidate only where no expression compresses the texel at all.
  double neutral_score = 0.02;
  WrinkleAggregation aggregation = WrinkleAggregation::furrow;
  /// T of WrinkleAggregation::paper (temperature and neutral_score are furrow's). The paper's 1.
  double paper_temperature = 1.0;
  /// Keep each expression's per-vertex weights so that weight_maps() can be baked after finish().
  bool keep_weights = true;
};

/// \throws InvalidInput for a temperature (either) <= 0 or not finite, or a negative or non-finite score.
void validate(const WrinkleMapOptions& options);

/// One expression's softmax weights in texel space (albedo resolution), for checking by eye.
struct ExpressionWeightMaps {
  std::string name;
  ImageF compress;  ///< H x W x 1 data, in [0, 1]: w_j of the compressed maps
  ImageF expand;    ///< H x W x 1 data, in [0, 1]: w_j of the expanded maps
  ImageF tension;   ///< H x W x 1 data: the baked signed weight c_j - e_j, in [-1, 1]
};

/// Per-expression statistics, returned by add().
struct ExpressionSummary {
  std::string name;
  Index compressed_vertices = 0;  ///< vertices with c_j > 0
  Index expanded_vertices = 0;    ///< vertices with e_j > 0
  float max_compress = 0, max_expand = 0;
};

/// Aggregates expression scans into an identity's wrinkle maps.
class WrinkleMapBuilder {
public:
  /// `neutral` is the identity's rest mesh with its UV layout; `neutral_albedo` (sRGB or linear, 3 or 4
  /// channels) and `neutral_displacement` (1 channel, heights) are its neutral maps, which may differ
  /// in size. \throws InvalidInput on a mesh without UVs, invalid maps or options.
  WrinkleMapBuilder(const Mesh& neutral, const ImageF& neutral_albedo, const ImageF& neutral_displacement,
                    const WrinkleMapOptions& options = {});
  ~WrinkleMapBuilder();
  WrinkleMapBuilder(WrinkleMapBuilder&&) noexcept;
  WrinkleMapBuilder& operator=(WrinkleMapBuilder&&) noexcept;

  /// Folds in expression `name`: its mesh positions (#V x 3, the neutral's topology), albedo (the
  /// neutral albedo's size, channels and colour space) and displacement (the neutral displacement's
  /// size). An empty image stands for "same as the neutral" (a scan without that map).
  /// \throws InvalidInput on a vertex-count, size, channel or colour-space mismatch, NaN, a repeated
  /// name, or a call after finish().
  ExpressionSummary add(const std::string& name, PositionsRef positions, const ImageF& albedo,
                        const ImageF& displacement);

  Index expression_count() const;
  const std::vector<std::string>& expression_names() const;

  /// The identity's six maps: the neutral's, and the aggregated compressed and expanded ones.
  /// Ends the build. \throws InvalidInput if no expression was added.
  WrinkleMaps finish();

  /// After finish() (with keep_weights): expression j's weights at the albedo resolution.
  /// \throws InvalidInput before finish(), without keep_weights, or for j out of range.
  ExpressionWeightMaps weight_maps(Index j) const;
  /// After finish(): the neutral's weights (compressed, expanded) at the albedo resolution.
  ExpressionWeightMaps neutral_weight_maps() const;

  const TexelMap& albedo_texels() const;
  const TexelMap& displacement_texels() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace furrow
