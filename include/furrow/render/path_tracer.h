#pragma once
/// \file
/// The renderer of training images: a path tracer on Embree with HDR environment lighting, a skin
/// material, and per-pixel ground truth (docs/render.md).
///
/// Light transport: unidirectional path tracing; next-event estimation of the environment (importance
/// sampled) and BSDF sampling, combined by multiple importance sampling (power heuristic); Russian
/// roulette after three bounces. Surfaces are two-sided.
///
/// Material (the same node tree `furrow export-blender` writes for Cycles):
///
///     f = (1 - w) albedo / pi  +  w D G1(wo) G1(wi) / (4 |n.wo| |n.wi|),    w = specular x F(n.wo; ior)
///
/// with F the exact dielectric Fresnel reflectance, D the GGX distribution and G1 its separable Smith
/// masking term, alpha = roughness^2: Cycles' Mix Shader of a Diffuse BSDF (roughness 0) and a Glossy
/// BSDF (GGX), with the mix factor a Fresnel node times `specular`.
///
/// Strands (hair, brows, lashes: core/strands.h) are Embree round linear curves shaded by Chiang et
/// al.'s hair BSDF (render/hair_bsdf.h, Cycles' Principled Hair BSDF with its melanin
/// parametrisation), lit by the same next-event estimation and MIS. A ray that leaves a strand does not
/// meet that strand again (the BSDF accounts for the light's passage through its fibre).
/// The per-pixel ground truth and landmark visibility see the strands whose material is in the ground
/// truth (StrandMaterial::ground_truth: scalp hair) and not the others (lashes, brows); the faces
/// (RenderResult::triangles) are always the surfaces' (docs/hair.md#ground-truth).
///
/// Sampling: the pixel position and the first three bounces' light, lobe and direction choices come
/// from Owen-scrambled Sobol pairs (Burley 2020), each pair decorrelated by its own index shuffle;
/// deeper bounces from PCG32.
///
/// Determinism: every pixel's sample sequence depends only on (seed, pixel); pixels stop adaptively on
/// their own estimate; sums are per pixel in double. The same inputs give the same bytes on any number
/// of threads.

#include <furrow/core/image.h>
#include <furrow/core/mesh.h>
#include <furrow/core/strands.h>
#include <furrow/render/camera.h>
#include <furrow/render/environment.h>
#include <furrow/texture/eye_texture.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace furrow {

/// Segmentation classes, numbered as in Microsoft's Face Synthetics (`{id}_seg.png`).
enum class SegmentClass : std::uint8_t {
  background = 0,
  skin = 1,
  nose = 2,
  right_eye = 3,
  left_eye = 4,
  right_brow = 5,
  left_brow = 6,
  right_ear = 7,
  left_ear = 8,
  mouth_interior = 9,
  top_lip = 10,
  bottom_lip = 11,
  neck = 12,
  hair = 13,
  beard = 14,
  clothing = 15,
  glasses = 16,
  headwear = 17,
  facewear = 18,
  ignore = 255,
};

/// The snake_case name of a class ("left_eye"); "unknown" for values outside the list.
const char* segment_class_name(SegmentClass c);

/// An eye's procedural albedo (texture/eye_texture.h) on an iris or sclera material: the eye's frame
/// in world space and its texture's parameters.
struct EyeShading {
  enum class Part : std::uint8_t { iris, sclera };
  Part part = Part::iris;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();    ///< the eyeball's centre
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();     ///< unit, through the pupil
  Eigen::Vector3d reference = Eigen::Vector3d::UnitX();  ///< unit, orthogonal to axis: theta = 0
  EyeTextureParameters texture;
  /// The albedo at world point p, phi the angle of p - centre from the axis and L the iris' angle
  /// (texture.iris_angle_deg): on the iris part, within L the iris at r = tan(phi) / tan(L) (a flat
  /// iris), beyond it the sclera; on the sclera part the sclera, at a = (phi - L) / (pi / 2 - L).
  Eigen::Vector3f albedo(const Eigen::Vector3d& p) const;
};

/// One surface material (see the file comment for the BSDF).
struct SurfaceMaterial {
  std::string name;
  Eigen::Vector3f albedo{0.5f, 0.5f, 0.5f};   ///< linear RGB, where there is no albedo map
  std::shared_ptr<const ImageF> albedo_map;    ///< optional H x W x 3 linear RGB, looked up at the UVs
  /// Optional H x W x 1 height map (data) that bends the shading normal (bump mapping): a height
  /// h = bump_scale x value (world units, along the normal) looked up at the UVs as displacement maps
  /// are (geometry/displacement.h sample_height), its surface gradient grad h taken from central
  /// differences one texel apart and the triangle's UV Jacobian, and n' = normalize(n - grad h)
  /// (Mikkelsen 2020, "Surface gradient-based bump mapping framework"; to first order the normal of
  /// the surface displaced by h). The bent normal is the BSDF's, the Fresnel weight's and the
  /// ground-truth normal's. Empty = none.
  std::shared_ptr<const ImageF> bump_map;
  float bump_scale = 1.0f;                     ///< world units per bump-map unit, finite
  float roughness = 0.45f;                     ///< Cycles roughness in [0, 1]; GGX alpha = roughness^2
  float ior = 1.4f;                            ///< index of refraction of the Fresnel weight, > 1
  float specular = 1.0f;                       ///< scales the Fresnel weight, in [0, 1]; 0 = diffuse only
  /// A procedural eye albedo, in place of `albedo` and `albedo_map` (face_materials() sets it on
  /// ICT-FaceKit's irises and scleras).
  std::shared_ptr<const EyeShading> eye;
  /// true: a smooth dielectric of index `ior` (the cornea) in place of the BSDF above: Fresnel
  /// reflection and refraction (the side the ray comes from is read from the triangle's winding:
  /// counter-clockwise seen from outside). Shadow rays pass through it unrefracted and unattenuated,
  /// as Cycles renders a Glass BSDF mixed with a Transparent BSDF for shadow rays (docs/render.md#eyes).
  bool transmissive = false;
  SegmentClass segment = SegmentClass::skin;   ///< its class in the segmentation map
  bool visible = true;                         ///< false: left out of the scene entirely
  /// false: rendered, but not an occluder for landmark visibility (eyelashes in front of the eyelid
  /// landmarks, which annotators place on the lid line behind them)
  bool occludes_points = true;
};

/// A hair fibre material: Chiang et al. 2016's BSDF (render/hair_bsdf.h) with the absorption from
/// melanin, as Cycles' Principled Hair BSDF in its "Melanin concentration" mode.
struct StrandMaterial {
  std::string name;
  double eumelanin = 1.3;         ///< >= 0: 0 white, about 0.3 blond, 1.3 brown, 8 black (per unit radius)
  double pheomelanin = 0;         ///< >= 0: red hair's pigment
  double roughness = 0.3;         ///< longitudinal roughness beta_m, (0, 1]
  double radial_roughness = 0.3;  ///< azimuthal roughness beta_n, (0, 1]
  double offset_deg = 2;          ///< cuticle tilt alpha, degrees
  double ior = 1.55;              ///< the fibre's index of refraction
  SegmentClass segment = SegmentClass::hair;  ///< the class of the pixels it covers (with ground_truth)
  /// true: in the ground truth (scalp hair, beards): a pixel at least half of whose camera samples
  /// meet these strands first gets `segment`; the ray through a pixel's centre that meets them first
  /// takes its normal (the fibre's, facing the viewer) and depth from them; they hide landmarks.
  /// false (lashes, brows): left out of the ground truth, which is the surfaces' under them.
  bool ground_truth = false;
};

/// Strands with one material (a groom's lashes, its brows).
struct StrandGroup {
  Strands strands;           ///< world space; strands.melanin_scale varies the melanin per strand
  StrandMaterial material;
};

/// Geometry and materials, with Embree's acceleration structure built once.
class RenderScene {
public:
  /// `mesh`: polygons of any size (triangulated internally as fans), positions in world space.
  /// `materials`: one per `mesh.material_names` entry, or exactly one when the mesh has no materials.
  /// `vertex_normals`: #V x 3 shading normals, or empty for the mesh's angle-weighted vertex normals
  ///   (geometry/displacement.h, as Blender computes them).
  /// `face_segments`: optional class per face, overriding the material's.
  /// `strands`: optional hair (validated; an empty group is skipped).
  /// \throws InvalidInput for an invalid mesh, a material count mismatch, a material whose albedo map
  ///   is empty or not 3/4-channel, bad roughness/ior/specular, normals of the wrong size or non-finite,
  ///   invalid strands or strand materials.
  RenderScene(const Mesh& mesh, std::vector<SurfaceMaterial> materials, const MatrixX3fR& vertex_normals = {},
              std::vector<SegmentClass> face_segments = {}, std::vector<StrandGroup> strands = {});
  ~RenderScene();
  RenderScene(RenderScene&&) noexcept;
  RenderScene& operator=(RenderScene&&) noexcept;

  /// A ray hit on the surfaces (strands are not hit): distance, triangle and barycentrics
  /// (point = (1-b1-b2) p0 + b1 p1 + b2 p2).
  struct Hit {
    bool hit = false;
    double t = 0;
    Index triangle = -1;
    double b1 = 0, b2 = 0;
  };
  Hit intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_min, double t_max) const;
  bool occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_min, double t_max) const;

  Index triangle_count() const;
  Index strand_count() const;   ///< over all groups
  Index strand_segment_count() const;
  Index triangle_face(Index t) const;             ///< the mesh face triangle t came from
  const SurfaceMaterial& triangle_material(Index t) const;
  SegmentClass triangle_segment(Index t) const;
  /// Length of the diagonal of the visible geometry's bounding box (the scale of ray offsets).
  double extent() const;

  struct Impl;
  const Impl& impl() const { return *impl_; }

private:
  std::unique_ptr<Impl> impl_;
};

/// Settings of render().
struct RenderOptions {
  int min_samples = 16;        ///< samples every pixel takes before its noise is judged
  int max_samples = 256;       ///< at most this many per pixel
  double noise_target = 0.02;  ///< a pixel stops once the standard error of its luminance mean is at
                               ///< most noise_target x max(mean, 0.05); 0 = always max_samples
  int max_bounces = 4;         ///< surface interactions after the first (Cycles' Max Bounces)
  std::uint64_t seed = 0;      ///< the sample sequences
  bool transparent_background = false;  ///< true: background pixels get radiance 0 and alpha 0
};

/// An image and its per-pixel ground truth. Ground truth is that of the ray through the pixel centre,
/// but for the classes of ground-truth strands, which go by the share of the pixel's samples.
struct RenderResult {
  ImageF color;                 ///< H x W x 4: linear RGB and alpha (the share of samples hitting geometry)
  ImageF normals;               ///< H x W x 3: camera-space unit shading normals, facing the camera; 0 = none
  ImageF depth;                 ///< H x W x 1: camera-space z of the first hit (scene units); 0 = none
  Image8 segmentation;          ///< H x W x 1: SegmentClass values
  ImageF samples;               ///< H x W x 1: samples taken per pixel
  /// H x W, row-major: the scene triangle (RenderScene::triangle_face maps it to its mesh face) the
  /// ray through each pixel's centre hits first; -1 where it hits nothing.
  std::vector<Index> triangles;
  double mean_samples = 0;      ///< over all pixels
  /// Path samples whose radiance was not finite (NaN or infinite: a degenerate shading frame, a
  /// broken map); each is left out of its pixel's mean as radiance 0 and counted here. 0 in a sound scene.
  std::int64_t nonfinite_samples = 0;
  double seconds = 0;           ///< wall time of the render
};

/// Renders `scene` seen by `camera` under `environment`.
/// \throws InvalidInput for a bad camera or options.
RenderResult render(const RenderScene& scene, const Camera& camera, const Environment& environment,
                    const RenderOptions& options = {});

/// Points seen by the camera, with visibility.
struct ProjectedPoints {
  MatrixX2dR pixels;              ///< #N x 2: (u, v) image coordinates (pixel units; see camera.h)
  VectorXd depth;                 ///< #N: camera-space z
  std::vector<std::uint8_t> visible;  ///< #N: 1 when the point is in front of the camera, inside the image
                                      ///< and the first surface along its ray (within `tolerance`)
};

/// Projects world-space points (#N x 3, on or near the scene's surface) and tests their visibility by
/// a ray cast from the camera centre: visible when nothing is hit before `distance - tolerance`, with
/// tolerance = max(relative_tolerance x distance, 1e-6 x scene extent). Surfaces whose material has
/// occludes_points = false are passed through.
/// \throws InvalidInput for non-finite points or a bad camera.
ProjectedPoints project_points(const RenderScene& scene, const Camera& camera, const MatrixX3dR& points,
                               double relative_tolerance = 1e-3);

}  // namespace furrow
