#include <furrow/render/face_render.h>

#include <furrow/core/error.h>
#include <furrow/geometry/normals.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <numbers>
#include <string>

namespace furrow {

namespace {

// The camera's target and distance along +Z: the landmarks' box (or the whole base mesh's, without
// landmarks) of `box` spans `fill` of the image at the distance of the box's centre plus half the
// posed base mesh's depth. `box`'s first rows are the base vertices (the limit surface or the base).
struct Framing {
  Eigen::Vector3d target;
  double distance = 0;
};

Framing frame_face(PositionsRef box, PositionsRef posed_base, const std::vector<Index>& landmarks, const FaceView& view) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  auto extend = [&](Index v) {
    const Eigen::Vector3d p = box.row(v).cast<double>().transpose();
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  };
  if (landmarks.empty()) {
    for (Index v = 0; v < posed_base.rows(); ++v) extend(v);
  } else {
    for (Index v : landmarks) extend(v);
  }
  const double half = 0.5 * std::max(hi.x() - lo.x(), (hi.y() - lo.y()) * view.width / double(view.height));
  const double tan_half = std::tan(0.5 * view.fov_x_deg * std::numbers::pi / 180.0);
  const Eigen::Vector3d mlo = posed_base.colwise().minCoeff().cast<double>().transpose();
  const Eigen::Vector3d mhi = posed_base.colwise().maxCoeff().cast<double>().transpose();
  return {0.5 * (lo + hi), std::max(half, 1e-6) / (view.fill * tan_half) + 0.5 * (mhi.z() - mlo.z())};
}

}  // namespace

struct FaceRenderer::Impl {
  FaceRendererOptions options;
  Mesh neutral;  // corneas split
  std::unique_ptr<WrinkleSynthesizer> synth;
  AutoLevel auto_level;
  int level = 0;  // the given or texel-density level: the most a frame gets
  // The subdivision topology of each level frames have asked for (the image's level with the bump
  // may be below `level`), built once; evaluate() is const and thread-safe.
  mutable std::mutex subdividers_mutex;
  mutable std::map<int, std::unique_ptr<Subdivider>> subdividers;

  const Subdivider& subdivider(int at) const {
    const std::lock_guard<std::mutex> lock(subdividers_mutex);
    std::unique_ptr<Subdivider>& p = subdividers[at];
    if (!p) {
      SubdivisionOptions sub;
      sub.level = at;
      p = std::make_unique<Subdivider>(neutral, sub);
    }
    return *p;
  }
  ImageF meso;  // the meso heights at the displacement map's size; empty = none
  FaceLandmarkVertices landmarks;
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();
  EyelidCollision eyelids;
  EyelidClosure closure;
  std::vector<SegmentClass> base_segments;  // per base face; empty = the materials' classes
  Groom groom;  // empty without hair
};

FaceRenderer::FaceRenderer(const Mesh& neutral, WrinkleMaps maps, const FaceRendererOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.options = options;
  validate(neutral, "the identity's neutral mesh");
  require(neutral.has_uvs(), "face renderer: the neutral mesh has no UVs");
  require(options.subdivision_level >= -1 && options.subdivision_level <= kMaxSubdivisionLevel,
          "face renderer: subdivision level must be -1 (automatic) to " + std::to_string(kMaxSubdivisionLevel));
  require(options.max_auto_level >= 0 && options.max_auto_level <= kMaxSubdivisionLevel,
          "face renderer: the automatic level's cap must be 0 to " + std::to_string(kMaxSubdivisionLevel));
  require(std::isfinite(options.pixels_per_edge) && options.pixels_per_edge >= 0,
          "face renderer: pixels per edge must be >= 0 (0 = the texel density's level alone); found " +
              std::to_string(options.pixels_per_edge));
  require(options.landmark_vertices.empty() || options.landmark_vertices.size() == 68,
          "face renderer: " + std::to_string(options.landmark_vertices.size()) +
              " landmark vertices given; expected the 68 iBUG points");
  for (std::size_t k = 0; k < options.landmark_vertices.size(); ++k)
    require(options.landmark_vertices[k] >= 0 && options.landmark_vertices[k] < neutral.vertex_count(),
            "face renderer: landmark " + std::to_string(k) + " is vertex " + std::to_string(options.landmark_vertices[k]) +
                "; the mesh has " + std::to_string(neutral.vertex_count()) + " vertices");
  SynthesisOptions so = options.synthesis;
  so.texels.materials = options.uv_materials;
  const Index disp_w = maps.displacement_neutral.width, disp_h = maps.displacement_neutral.height;
  validate(options.meso);
  // The layout measured once (texels and mesh units per face side of the faces owning the maps): the
  // automatic level and the meso detail's scale both read it.
  const bool with_meso = options.bump && options.meso.enabled && options.meso.depth_mm > 0;
  if (options.subdivision_level < 0 || with_meso) {
    AutoLevelOptions ao;
    ao.max_level = options.max_auto_level;
    ao.materials = options.uv_materials;
    s.auto_level = auto_subdivision_level(neutral, disp_w, disp_h, ao);
  }
  if (with_meso) {
    const double texels_per_mm = s.auto_level.median_edge_texels / s.auto_level.median_edge_length * options.meso.units_per_mm;
    s.meso = meso_displacement(maps.albedo_neutral, disp_w, disp_h, texels_per_mm, options.meso);
  }
  s.synth = std::make_unique<WrinkleSynthesizer>(neutral, std::move(maps), so);

  s.eyelids = EyelidCollision(neutral, options.eyelid_collision);  // before the corneas leave the ball's material
  s.closure = EyelidClosure(neutral, options.landmark_vertices, options.eyelid_closure);
  s.neutral = neutral;
  split_corneas(s.neutral);
  s.landmarks.ibug68 = options.landmark_vertices;
  find_pupil_vertices(s.neutral, s.landmarks);
  if (!options.landmark_vertices.empty()) {
    // the parts on the maps' faces, the mouth socket and the neck also on the other skin materials
    const std::vector<SurfaceMaterial> materials = face_materials(s.neutral, nullptr, options.materials);
    FacePartOptions po;
    po.face_materials = options.uv_materials;
    if (!po.face_materials.empty())
      for (const SurfaceMaterial& m : materials)
        if (m.visible && m.segment == SegmentClass::skin &&
            std::find(po.face_materials.begin(), po.face_materials.end(), m.name) == po.face_materials.end())
          po.other_skin_materials.push_back(m.name);
    s.base_segments = face_segments(s.neutral, materials, face_parts(s.neutral, options.landmark_vertices, po));
  }

  if (options.hair) {
    require(!options.landmark_vertices.empty(),
            "face renderer: hair (scalp hair, beards, lashes, brows) grows from the face's 68 iBUG landmark vertices; none given");
    GroomOptions go = options.groom;
    if (go.skin_materials.empty()) go.skin_materials = options.uv_materials;
    if (go.other_skin_materials.empty() && !go.skin_materials.empty()) {
      // the scalp also lies on the other visible skin (ICT-FaceKit: M_BackHead)
      for (const SurfaceMaterial& m : face_materials(s.neutral, nullptr, options.materials))
        if (m.visible && m.segment == SegmentClass::skin &&
            std::find(go.skin_materials.begin(), go.skin_materials.end(), m.name) == go.skin_materials.end())
          go.other_skin_materials.push_back(m.name);
    }
    s.groom = Groom(neutral, options.landmark_vertices, go);
  }
  if (options.subdivision_level >= 0) {
    s.auto_level = AutoLevel{};  // the level was given: nothing measured for it
    s.auto_level.level = options.subdivision_level;
  }
  s.level = s.auto_level.level;
  // The level every frame gets is built now (a topology OpenSubdiv refuses fails here); with the
  // image's limit a frame's level is known at prepare(), which builds it then.
  if (options.subdivision_level >= 0 || !options.bump || options.pixels_per_edge == 0) (void)s.subdivider(s.level);
  const Eigen::Vector3d lo = neutral.positions.colwise().minCoeff().cast<double>().transpose();
  const Eigen::Vector3d hi = neutral.positions.colwise().maxCoeff().cast<double>().transpose();
  s.pivot = 0.5 * (lo + hi);
}

FaceRenderer::~FaceRenderer() = default;
FaceRenderer::FaceRenderer(FaceRenderer&&) noexcept = default;
FaceRenderer& FaceRenderer::operator=(FaceRenderer&&) noexcept = default;

int FaceRenderer::subdivision_level() const { return impl_->level; }
const AutoLevel& FaceRenderer::auto_level() const { return impl_->auto_level; }
const Mesh& FaceRenderer::neutral() const { return impl_->neutral; }
const Groom& FaceRenderer::groom() const { return impl_->groom; }
const WrinkleSynthesizer& FaceRenderer::synthesizer() const { return *impl_->synth; }

PreparedFace FaceRenderer::prepare(PositionsRef expression, const FaceView& view) const {
  const Impl& s = *impl_;
  validate_positions(expression, s.neutral.vertex_count(), "the frame");
  require(view.head_rotation.allFinite() &&
              (view.head_rotation * view.head_rotation.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-6 &&
              view.head_rotation.determinant() > 0,
          "face view: the head rotation must be a rotation matrix");
  require(std::isfinite(view.fill) && view.fill > 0.05 && view.fill <= 2, "face view: fill must be in (0.05, 2]");
  require(std::isfinite(view.fov_x_deg) && view.fov_x_deg > 1 && view.fov_x_deg < 120,
          "face view: field of view must be in (1, 120) degrees");
  PreparedFace f;
  f.pivot = s.pivot;
  // a closing eye's lids sealed, then kept outside the eyeballs (geometry/eyelid_collision.h), for the
  // wrinkles and the surface
  MatrixX3fR positions = expression;
  f.eyelid_vertices_closed = s.closure.resolve(positions);
  f.eyelid_vertices_moved = s.eyelids.resolve(positions);

  // wrinkles for this frame (tension of the unposed expression against the neutral)
  WrinkleFrame frame;
  f.tension = view.tension ? *view.tension : s.synth->tension().options();
  s.synth->synthesize(positions, view.ablation, f.tension, frame);
  auto albedo = std::make_shared<ImageF>(std::move(frame.albedo));
  albedo->color_space = ColorSpace::linear;
  if (albedo->channels == 4) {  // the renderer reads RGB
    ImageF rgb(albedo->height, albedo->width, 3, ColorSpace::linear);
    for (std::size_t i = 0, n = static_cast<std::size_t>(albedo->height) * albedo->width; i < n; ++i)
      for (int c = 0; c < 3; ++c) rgb.pixels[i * 3 + c] = albedo->pixels[i * 4 + c];
    *albedo = std::move(rgb);
  }
  f.albedo = albedo;
  f.displacement = std::move(frame.displacement);
  f.displacement.color_space = ColorSpace::data;

  // head pose about the head's centre
  f.posed = s.neutral;
  for (Index v = 0; v < f.posed.vertex_count(); ++v) {
    const Eigen::Vector3d p = positions.row(v).cast<double>().transpose();
    f.posed.positions.row(v) = (view.head_rotation * (p - s.pivot) + s.pivot).transpose().cast<float>();
  }

  // the level: with the bump and the automatic rule, no finer than the image shows (framed on the
  // base vertices here; the camera below frames the limit surface, which differs by far less than
  // the factor 2 between levels)
  f.subdivision_level = s.level;
  const double tan_half = std::tan(0.5 * view.fov_x_deg * std::numbers::pi / 180.0);
  if (s.options.subdivision_level < 0) {
    const Framing base = frame_face(f.posed.positions, f.posed.positions, s.landmarks.ibug68, view);
    const double pixels_per_unit = view.width / (2.0 * base.distance * tan_half);
    f.edge_pixels = s.auto_level.median_edge_length * pixels_per_unit;
    if (s.options.bump && s.options.pixels_per_edge > 0)
      f.subdivision_level = image_subdivision_level(s.auto_level.median_edge_length, pixels_per_unit,
                                                    s.options.pixels_per_edge, s.level);
  }

  // displaced geometry
  DisplacementOptions dopt;
  dopt.materials = s.options.uv_materials;
  SubdividedMesh refined = s.subdivider(f.subdivision_level).evaluate(f.posed.positions);
  f.geometry = displace(refined, f.displacement, dopt);
  f.face_parent = std::move(refined.face_parent);
  if (!s.groom.empty())  // grown from the rendered surface's base vertices, framed by the posed base normals
    f.strands = s.groom.pose(f.geometry.mesh.positions.topRows(f.posed.vertex_count()),
                             angle_weighted_normals(f.posed, f.posed.positions));
  FaceMaterialOptions material_options = s.options.materials;
  if (view.eyes) material_options.eyes = *view.eyes;
  f.materials = face_materials(f.geometry.mesh, f.albedo, material_options);
  if (!s.base_segments.empty()) {
    f.face_segments.resize(static_cast<std::size_t>(f.geometry.mesh.face_count()));
    for (std::size_t i = 0; i < f.face_segments.size(); ++i)
      f.face_segments[i] = s.base_segments[static_cast<std::size_t>(f.face_parent.empty() ? static_cast<Index>(i) : f.face_parent[i])];
  }
  if (s.options.bump) {
    // the maps' faces (those with the frame's albedo) shaded by the undisplaced surface's normals bent
    // by the displacement (mid-level 0, scale 1: the frame's heights are in mesh units)
    ImageF heights = f.displacement;
    if (!s.meso.pixels.empty()) {
      for (std::size_t i = 0; i < heights.pixels.size(); ++i) heights.pixels[i] += s.meso.pixels[i];
      f.meso = true;
    }
    const auto bump = std::make_shared<const ImageF>(std::move(heights));
    for (SurfaceMaterial& m : f.materials)
      if (m.albedo_map == f.albedo) {
        m.bump_map = bump;
        m.bump_scale = static_cast<float>(dopt.scale);
      }
    f.shading_normals = std::move(refined.normals);
  }

  // camera: in front of the face (+Z), looking at the landmarks' (or the mesh's) box centre
  f.sparse_vertices = s.landmarks.ibug68;
  if (s.landmarks.pupil_left >= 0 && s.landmarks.pupil_right >= 0) {
    f.sparse_vertices.push_back(s.landmarks.pupil_right);  // Face Synthetics: right pupil first
    f.sparse_vertices.push_back(s.landmarks.pupil_left);
  }
  // framed on the undisplaced surface, so that every ablation of a frame has the same camera
  const Framing fr = frame_face(refined.mesh.positions, f.posed.positions, s.landmarks.ibug68, view);
  f.camera = look_at_camera(fr.target + Eigen::Vector3d(0, 0, fr.distance), fr.target, {0, 1, 0}, view.width,
                            view.height, view.fov_x_deg);
  return f;
}

RenderedFace FaceRenderer::render(const PreparedFace& f, const Environment& env, const RenderOptions& options) const {
  const auto start = std::chrono::steady_clock::now();
  const RenderScene scene(f.geometry.mesh, f.materials, f.shading_normals.rows() > 0 ? f.shading_normals : f.geometry.normals,
                          f.face_segments, f.strands);
  RenderedFace out;
  out.scene_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  out.image = furrow::render(scene, f.camera, env, options);
  out.pixel_faces.resize(out.image.triangles.size());
  for (std::size_t i = 0; i < out.pixel_faces.size(); ++i) {
    const Index t = out.image.triangles[i];
    const Index face = t < 0 ? -1 : scene.triangle_face(t);
    out.pixel_faces[i] = face < 0 ? -1 : (f.face_parent.empty() ? face : f.face_parent[static_cast<std::size_t>(face)]);
  }
  MatrixX3dR sparse(static_cast<Index>(f.sparse_vertices.size()), 3);
  for (std::size_t k = 0; k < f.sparse_vertices.size(); ++k)
    sparse.row(static_cast<Index>(k)) = f.geometry.mesh.positions.row(f.sparse_vertices[k]).cast<double>();
  out.landmarks = project_points(scene, f.camera, sparse);
  out.dense = project_points(scene, f.camera, f.geometry.mesh.positions.topRows(f.posed.vertex_count()).cast<double>());
  return out;
}

}  // namespace furrow
