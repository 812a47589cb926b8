#pragma once
/// \file
/// Keeps a posed face's eyelids outside its eyeballs. A face model's expression offsets close the
/// lids of its own template; added to a fitted identity whose lids sit nearer the eyeball than the
/// template's (a scan's eye region, the eyeballs placed as rigid parts), a blink can take the lid
/// through the ball, and the render shows the sclera through the closed lid. Production face rigs
/// drape the lids over the eye; this does the same after the offsets:
///
/// - per eye, the eyeball is its `ball` material's faces (ICT-FaceKit's sclera: a closed surface whose
///   front bulges over the iris), its centre the centre of the least-squares sphere through their
///   vertices (the vertices' mean leans towards the finely meshed front), R the largest distance from it;
/// - the candidates are the skin's vertices within `reach` x R of the centre, in front of it (towards
///   the `front` material, the iris), chosen once on the rest mesh;
/// - for each candidate, its clearance is its distance to the centre minus the eyeball's radius in its
///   direction (a ray from the centre, the outermost hit). A posed candidate whose clearance falls
///   below min(margin x R, its clearance at rest) moves out along that ray to exactly that clearance.
///
/// So the rest mesh is unchanged (no candidate is below its own rest clearance), a lid that stays
/// clear of the eye is unchanged, and a lid never goes deeper into the eye than it was at rest.
///
/// EyelidClosure seals a blink. The model's blink closes its own template's lids to about 1 mm
/// (ICT-FaceKit: 1.0 to 1.3 mm between the lid landmarks, of 8 mm open); on a fitted identity, whose
/// lids open wider or sit differently, the same offsets leave 1.6 to 2.5 mm, and the render shows the
/// eyeball through the slit. Per eye, from the 68 iBUG landmark vertices:
///
/// - the lid margins are the shortest edge paths over the skin through the upper lid's landmarks
///   (36-37-38-39; 42-43-44-45) and the lower lid's (36-41-40-39; 42-47-46-45); each margin vertex is
///   placed along the eye by its rest position's projection on the corner-to-corner axis;
/// - the eye's closure is 1 - (posed / rest) mean distance of the opposite lid landmarks (37-41,
///   38-40); the seal s = smoothstep(`start`, `sealed`, closure), 0 for an open eye;
/// - each margin vertex moves towards the point of the opposite margin at its place along the eye,
///   by s x its lid's share (`upper_share` for the upper lid, the rest for the lower) of the way
///   there in depth and along the eye, and across the opening of what it takes for the margins to
///   pass each other by `overlap` x D (nothing across where they already have), so at s = 1 the
///   margins meet in depth and overlap across the eye; the corner landmarks stay; the skin within `falloff` x D (D the outer-canthal distance, along
///   the skin's edges) of a margin follows its nearest margin vertex, weighted 1 - smoothstep(0,
///   falloff, distance).
///
/// So an open eye, a neutral face and a squint below `start` are unchanged, and a blink that the
/// model leaves `sealed` closed or more is shut.

#include <furrow/core/mesh.h>
#include <furrow/core/types.h>

#include <array>
#include <limits>
#include <string>
#include <vector>

namespace furrow {

/// How EyelidClosure seals a blink (the header's rule). Closure is 1 - posed / rest lid opening.
struct EyelidClosureOptions {
  bool enabled = true;
  double start = 0.5;         ///< closure below which nothing moves, in [0, sealed)
  double sealed = 0.75;       ///< closure from which the lids meet, in (start, 1]
  double upper_share = 0.75;  ///< share of the gap the upper lid closes, in [0, 1]
  /// How far the sealed margins pass each other across the eye, in outer-canthal distances D, in
  /// [0, 0.05]: margins that only meet leave slivers between their vertices (their polylines have
  /// vertices at different places along the eye), and subdivision rounds the lids' rims back.
  double overlap = 0.005;
  double falloff = 0.05;      ///< how far the skin follows its margin, in outer-canthal distances D, > 0
  std::vector<std::string> skin = {"M_Face"};  ///< materials whose vertices may move
};

/// \throws InvalidInput for values outside the documented ranges.
void validate(const EyelidClosureOptions& options);

/// One eye: the material whose faces are its ball, and the one that marks its front.
struct EyeballParts {
  std::string ball;   ///< ICT-FaceKit: M_ScleraLeft / M_ScleraRight
  std::string front;  ///< ICT-FaceKit: M_IrisLeft / M_IrisRight; empty = every direction is in front
};

struct EyelidCollisionOptions {
  bool enabled = true;
  /// Eyes whose materials the mesh lacks are left out (a mesh without eyes has no collision).
  std::vector<EyeballParts> eyes = {{"M_ScleraLeft", "M_IrisLeft"}, {"M_ScleraRight", "M_IrisRight"}};
  std::vector<std::string> skin = {"M_Face"};  ///< materials whose vertices are kept outside
  double margin = 0.04;  ///< clearance as a share of the eyeball's radius (0.5 mm on a 12 mm eye), >= 0
  double reach = 1.4;    ///< candidates lie within reach x the eyeball's radius of its centre, > 1
};

/// \throws InvalidInput for a negative or non-finite margin, or a reach at or below 1.
void validate(const EyelidCollisionOptions& options);

/// The eyeballs of a mesh at given positions, to ask how far a point is from them (e.g. whether a
/// scan point shows an eye rather than skin: fit/texture_transfer.h).
class EyeballSurfaces {
public:
  EyeballSurfaces() = default;
  /// Eyes whose `ball` material `mesh` lacks are left out. \throws InvalidInput on a position count
  /// that is not the mesh's.
  EyeballSurfaces(const Mesh& mesh, PositionsRef positions,
                  const std::vector<EyeballParts>& eyes = EyelidCollisionOptions{}.eyes);
  Index eye_count() const { return static_cast<Index>(eyes_.size()); }
  /// The same eyes at other positions of the mesh (#V x 3). \throws InvalidInput on a count mismatch.
  EyeballSurfaces at(PositionsRef positions) const;
  /// One eye's radius: the largest distance of its ball's vertices from its centre.
  double radius(Index eye) const { return eyes_[static_cast<std::size_t>(eye)].radius; }
  /// The largest eyeball radius (0 without eyes).
  double largest_radius() const;
  /// Over the eyes, the least distance from `p` to the eyeball's surface along the ray from its centre
  /// through `p`: < 0 inside an eyeball; +infinity when `p` is beyond 2 radii of every centre.
  double clearance(const Eigen::Vector3f& p) const;
  /// The same for one eye (0 .. eye_count() - 1), in the order of the parts given.
  double clearance(Index eye, const Eigen::Vector3f& p) const;
  Eigen::Vector3d centre(Index eye) const { return eyes_[static_cast<std::size_t>(eye)].centre; }
  /// The eye whose centre is nearest `p` (-1 without eyes).
  Index nearest_eye(const Eigen::Vector3d& p) const {
    Index best = -1;
    double d = std::numeric_limits<double>::infinity();
    for (Index e = 0; e < eye_count(); ++e) {
      const double de = (p - centre(e)).norm();
      if (de < d) {
        d = de;
        best = e;
      }
    }
    return best;
  }
  /// The mesh vertices of one eye's ball and front materials.
  const std::vector<Index>& vertices(Index eye) const { return eyes_[static_cast<std::size_t>(eye)].vertices; }
  /// Unit vector from the centre towards the front material's vertices (zero without one).
  Eigen::Vector3d front(Index eye) const { return eyes_[static_cast<std::size_t>(eye)].front; }

private:
  struct Ball {
    std::vector<Index> ball_vertices, front_vertices, vertices;  // vertices = ball + front
    std::vector<std::array<Index, 3>> triangles;                 // the ball's faces, fan-triangulated
    // at the current positions:
    Eigen::Vector3d centre, front = Eigen::Vector3d::Zero();
    double radius = 0;
    std::vector<Eigen::Vector3d> a, e1, e2;
  };
  void place(Ball& b, PositionsRef positions) const;
  Index vertex_count_ = 0;
  std::vector<Ball> eyes_;
};

class EyelidCollision {
public:
  EyelidCollision() = default;
  /// Finds the eyes and the candidates on the rest mesh. \throws InvalidInput for invalid options or
  /// mesh; a skin material the mesh lacks is an error unless the mesh has no eyes at all.
  EyelidCollision(const Mesh& rest, const EyelidCollisionOptions& options = {});

  /// The number of eyes found (0: resolve() leaves every position as it is).
  Index eye_count() const { return static_cast<Index>(eyes_.size()); }
  /// Candidate vertices of each eye.
  Index candidate_count() const;

  /// Moves the candidates of `positions` (#V x 3, the rest mesh's vertex order, posed by an
  /// expression) that come nearer an eyeball than allowed. Returns how many moved.
  /// \throws InvalidInput on a vertex-count mismatch.
  Index resolve(MatrixX3fR& positions) const;

private:
  struct Eye {
    Index eye = 0;               // in surfaces_
    std::vector<Index> candidates;
    std::vector<float> allowed;  // per candidate, the least clearance (mesh units)
  };
  Index vertex_count_ = 0;
  EyeballSurfaces surfaces_;     // at rest
  std::vector<Eye> eyes_;
};

class EyelidClosure {
public:
  EyelidClosure() = default;
  /// Finds the lid margins and the skin that follows them on the rest mesh. An empty `ibug68` (no
  /// landmarks) or `options.enabled = false` gives a closure that moves nothing.
  /// \throws InvalidInput for invalid options or mesh, a landmark list that is not 68 vertices of the
  /// mesh, a missing skin material, or lids whose landmarks the skin's edges do not join.
  EyelidClosure(const Mesh& rest, const std::vector<Index>& ibug68, const EyelidClosureOptions& options = {});

  /// The eyes set up (0 or 2).
  Index eye_count() const { return static_cast<Index>(eyes_.size()); }
  /// Each eye's closure at `positions`: 1 - (posed / rest) mean distance of its opposite lid landmarks.
  std::vector<double> closure(PositionsRef positions) const;
  /// Moves the lids of `positions` (#V x 3, the rest mesh's order, posed by an expression) towards
  /// each other where an eye is closing (the header's rule). Returns how many vertices moved.
  /// \throws InvalidInput on a vertex-count mismatch.
  Index resolve(MatrixX3fR& positions) const;

private:
  struct Margin {
    std::vector<Index> vertices;  // sorted along the eye
    std::vector<double> place;    // rest projection on the corner axis, in [0, 1] (corners 0 and 1)
  };
  struct Eye {
    std::array<Index, 4> gap_pairs{};  // two pairs of opposite lid landmark vertices
    double rest_gap = 0;
    Eigen::Vector3d up = Eigen::Vector3d::UnitY();  // across the eye, lower to upper lid, at rest
    double overlap = 0;                             // mesh units
    Margin upper, lower;
    // the skin that follows: vertex, the margin vertex it follows (index into upper or lower), which
    // margin, weight
    std::vector<Index> followers, leader;
    std::vector<char> follows_upper;
    std::vector<float> weight;
  };
  Index vertex_count_ = 0;
  EyelidClosureOptions options_;
  std::vector<Eye> eyes_;
};

}  // namespace furrow
