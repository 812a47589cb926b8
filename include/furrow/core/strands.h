#pragma once
/// \file
/// The strand value type: hair fibres as polylines with a radius per point (docs/hair.md), what the
/// path tracer renders as round linear curves (Embree's ROUND_LINEAR_CURVE: cones between the points,
/// joined smoothly) and what a groom (hair/groom.h) produces per frame.

#include <furrow/core/types.h>

#include <string>
#include <vector>

namespace furrow {

/// Strands sharing one buffer: strand s has the points `offsets[s] .. offsets[s+1]-1`, from its root
/// to its tip.
struct Strands {
  MatrixX3fR points;                ///< #P x 3, world units
  VectorXf radii;                   ///< #P, the fibre's radius at each point (world units, >= 0)
  std::vector<Index> offsets{0};    ///< #S+1, starts at 0, strictly increasing by at least 2
  /// Optional #S: each strand's melanin as a multiple of its material's (per-strand colour
  /// variation); empty = 1 for every strand.
  std::vector<float> melanin_scale;

  Index strand_count() const { return static_cast<Index>(offsets.size()) - 1; }
  Index point_count() const { return static_cast<Index>(points.rows()); }
  Index segment_count() const { return point_count() - strand_count(); }
};

/// Checks every invariant of `strands`: offsets from 0 to #P, strands of at least 2 points, radii per
/// point, finite positions, finite non-negative radii with a positive one on every segment, melanin
/// scales empty or one per strand, finite and >= 0. An empty set (no strand) is valid.
/// \throws InvalidInput naming `what` and the first offending strand or point.
void validate(const Strands& strands, const std::string& what = "strands");

}  // namespace furrow
