#pragma once
/// \file
/// One identity's frames from expression positions to a rendered image with ground truth: the
/// per-frame wrinkle maps, Catmull-Clark subdivision and displacement, the head pose, a camera framing
/// the face, the path tracer, and the 68 + 2 landmarks and dense landmarks with visibility
/// (docs/render.md). What is the same for every frame (texel maps, the subdivision topology, the
/// corneas, the landmark vertices) is built once, so a dataset pays it once per identity.

#include <furrow/core/mesh.h>
#include <furrow/geometry/displacement.h>
#include <furrow/geometry/eyelid_collision.h>
#include <furrow/geometry/subdivision.h>
#include <furrow/render/camera.h>
#include <furrow/render/environment.h>
#include <furrow/render/face_scene.h>
#include <furrow/render/groom.h>
#include <furrow/render/path_tracer.h>
#include <furrow/texture/meso.h>
#include <furrow/texture/wrinkle_synthesis.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace furrow {

/// Settings fixed per identity.
struct FaceRendererOptions {
  int subdivision_level = -1;   ///< Catmull-Clark level; -1 = from the displacement map's texel density
  int max_auto_level = 2;       ///< cap of the automatic level (2: a subdivided ICT-FaceKit face edge spans
                                ///< about 1 pixel at 512 x 512; raise it for larger images)
  std::vector<std::string> uv_materials;  ///< faces that own the maps' UV tile (ICT-FaceKit: M_Face); empty = all
  /// The 68 iBUG vertices (ICT: idx_to_landmark_verts), or empty. They also define the face's parts
  /// in the segmentation (nose, lips, brows, ears, neck: geometry/face_regions.h face_parts, on the
  /// uv_materials); without them the skin is one class.
  std::vector<Index> landmark_vertices;
  FaceMaterialOptions materials;
  SynthesisOptions synthesis;   ///< tension and texel-map settings of the wrinkle maps (uv_materials is applied)
  /// Lids kept outside the eyeballs after the expression (on by default; a mesh without the eye
  /// materials has none): the wrinkles and the surface both use the moved positions.
  EyelidCollisionOptions eyelid_collision;
  /// A closing eye's lids brought together before the collision, so that a blink shows no eyeball
  /// (geometry/eyelid_collision.h's EyelidClosure; on by default, needs landmark_vertices).
  EyelidClosureOptions eyelid_closure;
  /// Shade the frame's displacement by bump as well (render/path_tracer.h SurfaceMaterial::bump_map):
  /// the geometry stays displaced (silhouettes, occlusion, depth), and the shading normals of the
  /// maps' faces become the undisplaced subdivided surface's bent by the whole displacement map, so the
  /// map's detail finer than the mesh shows in the shading (a crease a texel wide on a level-1 mesh).
  /// The ground-truth normals are these normals; PreparedFace::shading_normals holds them (what
  /// `export-blender --bump` writes, with a Bump node on the displacement). On by default.
  bool bump = true;
  /// With the bump and the automatic level, a frame's level is also at most the image's: the
  /// smallest at which a subdivided face edge (AutoLevel::median_edge_length) spans at most this many
  /// pixels at the framed face's centre (geometry/subdivision.h image_subdivision_level), since finer
  /// geometry cannot change what a pixel sees and the bump keeps the map's finer detail in the
  /// shading. 1.5: ICT-FaceKit's face (median side 2.5 to 2.6 mm, about 2 px at 256 x 256 at the
  /// default framing) gets level 1 at 256 x 256 and 2 at 512 x 512, about 1 px per subdivided side
  /// (docs/render.md#levels). 0 = the texel density's level alone.
  double pixels_per_edge = 1.5;
  /// Meso-scale detail from the neutral albedo (texture/meso.h), built once per renderer at the
  /// displacement map's size and added to the bump map of every frame: shading only (the geometry,
  /// depth and classes are the same with it as without). Needs the bump; off by default.
  MesoOptions meso;
  /// Eyelashes and eyebrows as strands (render/groom.h, generated), rooted on the neutral and carried
  /// by every frame's skin; needs landmark_vertices; `groom.skin_materials` empty = uv_materials.
  /// Off by default (docs/hair.md): `export-blender` does not write strands yet.
  bool hair = false;
  GroomOptions groom;
};

/// Settings of one frame's view.
struct FaceView {
  Eigen::Matrix3d head_rotation = Eigen::Matrix3d::Identity();  ///< about the head's bounding-box centre
  Ablation ablation = Ablation::full;  ///< which maps the wrinkles change
  /// This frame's tension settings (strength, bias, propagation, mask); empty = the renderer's
  /// (FaceRendererOptions::synthesis.tension, normally the identity's recorded ones).
  std::optional<TensionOptions> tension;
  /// This frame's eyes (iris colour, pupil, pattern); empty = FaceRendererOptions::materials.eyes.
  std::optional<EyeTextureParameters> eyes;
  Index width = 512, height = 512;
  double fov_x_deg = 30;               ///< horizontal field of view
  double fill = 0.6;                   ///< share of the image the landmarks' (or mesh's) box spans, on the
                                       ///< undisplaced surface: every ablation gets the same camera
};

/// A frame ready to render or export: world-space geometry, materials and camera.
struct PreparedFace {
  Mesh posed;                  ///< the base mesh with the frame's posed positions (corneas split)
  DisplacedMesh geometry;      ///< subdivided and displaced; base vertex i is vertex i
  std::shared_ptr<const ImageF> albedo;  ///< the frame's linear RGB albedo
  ImageF displacement;         ///< the frame's heights (data, mid-level 0, scale 1)
  std::vector<SurfaceMaterial> materials;
  Camera camera;
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();  ///< centre of the head rotation
  int subdivision_level = 0;
  /// The median base face side (AutoLevel::median_edge_length) in pixels at the framed face's centre
  /// when the level is automatic (what FaceRendererOptions::pixels_per_edge is judged by); 0 otherwise.
  double edge_pixels = 0;
  bool meso = false;  ///< the bump map carries the meso detail (FaceRendererOptions::meso)
  std::vector<Index> sparse_vertices;  ///< 68 iBUG, then right and left pupil (when the model has eyes)
  TensionOptions tension;      ///< the tension settings this frame's wrinkles were blended with
  Index eyelid_vertices_moved = 0;  ///< skin vertices the eyelid collision moved out of an eyeball
  Index eyelid_vertices_closed = 0;  ///< skin vertices the eyelid closure moved to seal a blink
  /// #V x 3 of geometry.mesh: the shading normals the renderer uses; empty = geometry.normals (the
  /// displaced surface's). FaceRendererOptions::bump sets the undisplaced surface's.
  MatrixX3fR shading_normals;
  /// #F of geometry.mesh: the base face (of `posed`) each subdivided face comes from.
  std::vector<Index> face_parent;
  /// The frame's strands (FaceRendererOptions::hair): world space, grown from the displaced surface's
  /// base vertices; empty without hair.
  std::vector<StrandGroup> strands;
  /// #F of geometry.mesh: each face's segmentation class, its base face's (render/face_scene.h
  /// face_segments: the materials' classes, the skin refined into the face's parts where the
  /// renderer has landmark_vertices); empty = the materials' classes.
  std::vector<SegmentClass> face_segments;
};

/// A rendered frame and its 2D ground truth.
struct RenderedFace {
  RenderResult image;          ///< colour and per-pixel ground truth (image.seconds: the tracing alone)
  double scene_seconds = 0;    ///< wall time of building the render scene (Embree device and BVH), s
  ProjectedPoints landmarks;   ///< the sparse_vertices, projected, with visibility
  ProjectedPoints dense;       ///< every base vertex, projected, with visibility
  /// H x W, row-major: the base face (of PreparedFace::posed) the ray through each pixel's centre
  /// hits first, -1 where it hits nothing (the same ray as the other per-pixel ground truth).
  std::vector<Index> pixel_faces;
};

class FaceRenderer {
public:
  /// `neutral`: the identity's rest mesh with UVs (and materials); `maps`: its six wrinkle maps.
  /// \throws InvalidInput for invalid maps or options, landmark vertices out of range, or a level that
  ///   is out of range.
  FaceRenderer(const Mesh& neutral, WrinkleMaps maps, const FaceRendererOptions& options = {});
  ~FaceRenderer();
  FaceRenderer(FaceRenderer&&) noexcept;
  FaceRenderer& operator=(FaceRenderer&&) noexcept;

  /// The frame with expression positions `positions` (#V x 3, the neutral's topology), its lids
  /// first sealed where the eye closes (FaceRendererOptions::eyelid_closure) and then kept outside
  /// the eyeballs (FaceRendererOptions::eyelid_collision).
  /// The first frame at a level the constructor did not build (the image's, with the bump) builds
  /// its subdivision topology, once; prepare() may be called from several threads.
  /// \throws InvalidInput on a vertex-count mismatch, NaN, a bad view, or a topology that
  ///   OpenSubdiv refuses at that level.
  PreparedFace prepare(PositionsRef positions, const FaceView& view) const;
  /// Renders a prepared frame. \throws InvalidInput for bad options.
  RenderedFace render(const PreparedFace& face, const Environment& environment, const RenderOptions& options) const;

  /// The given level, or the automatic level from the maps' texel density: the most a frame gets
  /// (with the bump, a small image's frame gets less; PreparedFace::subdivision_level says which).
  int subdivision_level() const;
  /// The automatic level's measurement (median_edge_texels etc.); level only when the level was given.
  const AutoLevel& auto_level() const;
  const Mesh& neutral() const;  ///< with the corneas split
  const Groom& groom() const;   ///< empty without FaceRendererOptions::hair
  const WrinkleSynthesizer& synthesizer() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace furrow
