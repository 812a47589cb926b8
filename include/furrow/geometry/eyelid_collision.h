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

#include <furrow/core/mesh.h>
#include <furrow/core/types.h>

#include <array>
#include <limits>
#include <string>
#include <vector>

namespace furrow {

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

}  // namespace furrow
