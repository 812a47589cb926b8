// furrow render: one synthesised frame of an identity, path traced under an HDR environment, with its
// ground truth (normals, depth, segmentation, 68 + 2 landmarks with visibility, dense landmarks, camera).
#include "commands.h"
#include "common.h"
#include "blender_scene.h"

#include <furrow/core/color.h>
#include <furrow/core/error.h>
#include <furrow/dataset/outputs.h>
#include <furrow/io/npy.h>
#include <furrow/geometry/displacement.h>
#include <furrow/geometry/subdivision.h>
#include <furrow/io/face_model_io.h>
#include <furrow/io/identity.h>
#include <furrow/io/image_io.h>
#include <furrow/io/obj.h>
#include <furrow/io/vertex_mask.h>
#include <furrow/model/face_model.h>
#include <furrow/model/sampling.h>
#include <furrow/render/face_render.h>
#include <furrow/render/face_scene.h>
#include <furrow/render/path_tracer.h>
#include <furrow/texture/wrinkle_synthesis.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

namespace furrow::cli {
namespace fs = std::filesystem;
namespace {

struct RenderCommand {
  std::string identity, expression, coeffs, shapes, model, identity_modes, env = "studio", landmarks, output, pose,
      ablation = "full";
  double shape_weight = 1.0;
  std::string subdivision = "auto";
  int max_level = 2;
  std::int64_t index = 0;
  double env_rotation = 0, env_strength = 1, fov = 30, fill = 0.6, noise = 0.02;
  Index size = 512;
  int spp = 256, min_spp = 16, bounces = 4;
  std::uint64_t seed = 0;
  TensionFlags tension;  ///< overrides of the identity's recorded tension settings
  bool random_pose = false, exr = false, transparent = false, force = false, quiet = false;
  bool export_blender = false;  ///< `furrow export-blender`: write the scene for Cycles instead of rendering
  SurfaceFlags surface;         ///< --bump, --pixels-per-edge, --meso, --meso-depth
  bool baked = false;           ///< export the displaced geometry itself instead of Blender modifiers
};

HeadPose parse_pose(const std::string& text) {
  HeadPose p;
  char c1 = 0, c2 = 0;
  std::istringstream in(text);
  if (!(in >> p.yaw_deg >> c1 >> p.pitch_deg >> c2 >> p.roll_deg) || c1 != ',' || c2 != ',' || !in.eof() ||
      !std::isfinite(p.yaw_deg) || !std::isfinite(p.pitch_deg) || !std::isfinite(p.roll_deg)) {
    throw InvalidInput("--pose " + text + ": expected YAW,PITCH,ROLL in degrees, e.g. 20,-5,0");
  }
  require(std::abs(p.yaw_deg) <= 90 && std::abs(p.pitch_deg) <= 90 && std::abs(p.roll_deg) <= 90,
          "--pose " + text + ": each angle must be within +-90 degrees");
  return p;
}

nlohmann::json matrix_json(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    nlohmann::json r = nlohmann::json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) r.push_back(m(i, j));
    rows.push_back(r);
  }
  return rows;
}

// The frame's expression (and identity) coefficients from a JSON: {"expression": [...], "identity": [...]}
// or a `furrow sample` file ({"furrow_samples": 1, "samples" | "frames": [...]}, entry --index).
void read_coefficients(const std::string& path, std::int64_t index, const FaceModel& model, VectorXf& beta,
                       VectorXf& psi, nlohmann::json& record) {
  std::ifstream in(path);
  if (!in) throw IoError("cannot read --coeffs " + path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw InvalidInput(path + ": not JSON (" + std::string(e.what()) + ")");
  }
  nlohmann::json entry = j;
  if (j.is_object() && j.contains("furrow_samples")) {
    const char* list = j.contains("samples") ? "samples" : "frames";
    require(j.contains(list) && j[list].is_array(), path + ": a furrow_samples file without samples or frames");
    require(index >= 0 && index < static_cast<std::int64_t>(j[list].size()),
            path + ": --index " + std::to_string(index) + " is outside its " + std::to_string(j[list].size()) + " " + list);
    entry = j[list][index];
    if (!entry.contains("identity") && j.contains("identity")) entry["identity"] = j["identity"];
  }
  require(entry.is_object() && entry.contains("expression"), path + ": expected an object with \"expression\"");
  auto read_vec = [&](const char* key, Index expected, VectorXf& out) {
    out = VectorXf::Zero(expected);
    if (!entry.contains(key)) return;
    const nlohmann::json& a = entry[key];
    require(a.is_array(), path + ": \"" + key + "\" must be an array of numbers");
    require(static_cast<Index>(a.size()) == expected, path + ": \"" + key + "\" has " + std::to_string(a.size()) +
                                                          " coefficients; the model has " + std::to_string(expected));
    for (Index k = 0; k < expected; ++k) {
      require(a[k].is_number() && std::isfinite(a[k].get<double>()),
              path + ": \"" + key + "\"[" + std::to_string(k) + "] is not a finite number");
      out[k] = a[k].get<float>();
    }
  };
  read_vec("expression", model.expression_count(), psi);
  read_vec("identity", model.identity_count(), beta);
  record = {{"file", path}, {"index", index}};
}

// OBJ with per-vertex normals (v, vt, vn, usemtl, f v/vt/vn): Blender's importer turns vn into
// custom normals, so Cycles shades the exported surface with furrow's normals.
void write_obj_with_normals(const fs::path& path, const Mesh& mesh, const MatrixX3fR& normals) {
  write_file_atomically(path, Overwrite::forbid, [&](std::ostream& o) {
    o << std::setprecision(9);
    for (Index v = 0; v < mesh.vertex_count(); ++v)
      o << "v " << mesh.positions(v, 0) << " " << mesh.positions(v, 1) << " " << mesh.positions(v, 2) << "\n";
    for (Index t = 0; t < static_cast<Index>(mesh.uvs.rows()); ++t) o << "vt " << mesh.uvs(t, 0) << " " << mesh.uvs(t, 1) << "\n";
    for (Index v = 0; v < mesh.vertex_count(); ++v)
      o << "vn " << normals(v, 0) << " " << normals(v, 1) << " " << normals(v, 2) << "\n";
    Index material = -2;
    for (Index f = 0; f < mesh.face_count(); ++f) {
      const Index m = mesh.face_materials.empty() ? -1 : mesh.face_materials[f];
      if (m != material && m >= 0) o << "usemtl " << mesh.material_names[m] << "\n";
      material = m;
      o << "f";
      for (Index c = mesh.face_offsets[f]; c < mesh.face_offsets[f + 1]; ++c) {
        const Index v = mesh.face_vertices[c] + 1;
        o << " " << v << "/";
        if (mesh.has_uvs()) o << mesh.face_uvs[c] + 1;
        o << "/" << v;
      }
      o << "\n";
    }
  });
}

// `furrow export-blender`: the same scene for Blender (docs/render.md#blender): mesh (with Subdivision
// Surface and Displace modifiers, or the displaced mesh itself with --baked), materials, camera,
// environment and integrator settings, in a folder with scene.py.
void write_blender_scene(const RenderCommand& cmd, const Identity& id, const PreparedFace& face, const fs::path& env_path,
                         const nlohmann::json& wrinkles) {
  StagedDir staged(cmd.output, cmd.force);
  const fs::path& dir = staged.path();
  const fs::path final_dir = fs::absolute(cmd.output);
  write_image(dir / "albedo.exr", *face.albedo, PixelFormat::float32);
  nlohmann::json geo;
  const bool bump = face.shading_normals.rows() > 0;
  if (cmd.baked) {
    // with the bump, the shading normals are the undisplaced surface's, bent in Cycles by a Bump node
    write_obj_with_normals(dir / "mesh.obj", face.geometry.mesh, bump ? face.shading_normals : face.geometry.normals);
    geo = {{"mode", "baked"}, {"level", face.subdivision_level}};
  } else {
    const Mesh& base = face.posed;
    write_obj(dir / "mesh.obj", base);
    write_image(dir / "displacement.exr", face.displacement, PixelFormat::float32);
    // the vertices the displacement moves: those of the faces that own the map's tile
    std::vector<char> used(base.vertex_count(), 0);
    for (Index f = 0; f < base.face_count(); ++f) {
      const bool owner = id.uv_materials.empty() || base.face_materials.empty() ||
                         std::find(id.uv_materials.begin(), id.uv_materials.end(),
                                   base.material_names[base.face_materials[f]]) != id.uv_materials.end();
      if (owner)
        for (Index c = base.face_offsets[f]; c < base.face_offsets[f + 1]; ++c) used[base.face_vertices[c]] = 1;
    }
    std::vector<Index> displaced_vertices;
    for (Index v = 0; v < base.vertex_count(); ++v)
      if (used[v]) displaced_vertices.push_back(v);
    geo = {{"mode", "modifiers"}, {"level", face.subdivision_level}, {"displacement", (final_dir / "displacement.exr").string()},
           {"mid_level", 0.0}, {"scale", 1.0}, {"displaced_vertices", displaced_vertices}};
  }
  geo["mesh"] = (final_dir / "mesh.obj").string();
  // the Bump node's heights: the frame's displacement, with the meso detail when it is on
  for (const SurfaceMaterial& m : face.materials)
    if (m.bump_map) {
      write_image(dir / "bump.exr", *m.bump_map, PixelFormat::float32);
      break;
    }
  nlohmann::json mats = nlohmann::json::array();
  for (std::size_t k = 0; k < face.materials.size(); ++k) {
    const SurfaceMaterial& m = face.materials[k];
    nlohmann::json e = {{"name", m.name}, {"albedo", {m.albedo.x(), m.albedo.y(), m.albedo.z()}},
                        {"roughness", m.roughness}, {"ior", m.ior}, {"specular", m.specular}, {"visible", m.visible}};
    if (m.albedo_map) e["albedo_map"] = (final_dir / "albedo.exr").string();
    if (m.eye) {  // the procedural eye, baked into the material's UV layout (generated)
      const std::string file = "eye_" + std::to_string(k) + ".exr";
      write_image(dir / file, bake_eye_albedo(face.posed, static_cast<Index>(k), *m.eye, 1024), PixelFormat::float32);
      e["albedo_map"] = (final_dir / file).string();
    }
    if (m.transmissive) e["transmissive"] = true;
    if (m.bump_map) e["bump"] = {{"map", (final_dir / "bump.exr").string()}, {"distance", m.bump_scale}};
    mats.push_back(e);
  }
  const nlohmann::json config = {
      {"furrow_blender_scene", 1},
      {"folder", final_dir.string()},
      {"geometry", geo},
      {"wrinkles", wrinkles},
      {"materials", mats},
      {"camera", {{"K", matrix_json(face.camera.intrinsics())}, {"world_to_camera", matrix_json(face.camera.world_to_camera())},
                  {"resolution", {face.camera.width, face.camera.height}}}},
      {"environment", {{"file", fs::absolute(env_path).string()}, {"rotation_deg", cmd.env_rotation}, {"strength", cmd.env_strength}}},
      {"render", {{"max_samples", cmd.spp}, {"max_bounces", cmd.bounces}, {"seed", cmd.seed % 2147483647},
                  {"transparent_background", cmd.transparent}}}};
  std::string script = kBlenderSceneScript;
  const std::string marker = "FURROW_CONFIG_JSON";
  const nlohmann::json as_string = config.dump(1, ' ', true);  // a JSON string literal is a Python one
  script.replace(script.find(marker), marker.size(), as_string.dump(-1, ' ', true));
  write_file_atomically(dir / "scene.py", Overwrite::forbid, [&](std::ostream& o) { o << script; });
  staged.commit();
  if (!cmd.quiet) std::cout << "wrote " << cmd.output << ": blender -b --factory-startup -P " << (final_dir / "scene.py").string() << "\n";
}

void run_render(const RenderCommand& cmd) {
  // --- check everything before any work ---
  require(int(!cmd.expression.empty()) + int(!cmd.coeffs.empty()) + int(!cmd.shapes.empty()) == 1,
          "give exactly one of --expression MESH, --coeffs JSON and --shapes A+B");
  require(cmd.coeffs.empty() || !cmd.model.empty(), "--coeffs needs --model DIR (the model the coefficients belong to)");
  require(cmd.shapes.empty() || !cmd.model.empty(), "--shapes needs --model DIR (the model the shapes belong to)");
  require(cmd.identity_modes.empty() || !cmd.model.empty(), "--identity-modes needs --model DIR (the model the modes belong to)");
  require(std::isfinite(cmd.shape_weight) && std::abs(cmd.shape_weight) <= 10, "--shape-weight must be within +-10");
  require(cmd.size >= 16 && cmd.size <= 8192, "--size must be 16 to 8192 pixels");
  require(cmd.fov > 1 && cmd.fov < 120, "--fov must be in (1, 120) degrees");
  require(cmd.fill > 0.05 && cmd.fill <= 2, "--fill must be in (0.05, 2]");
  require(cmd.spp >= 1 && cmd.min_spp >= 1 && cmd.min_spp <= cmd.spp, "--spp and --min-spp must be >= 1 with --min-spp <= --spp");
  require(cmd.noise >= 0 && std::isfinite(cmd.noise), "--noise must be >= 0");
  require(cmd.bounces >= 0 && cmd.bounces <= 64, "--bounces must be 0 to 64");
  require(std::isfinite(cmd.env_rotation), "--env-rotation must be finite");
  require(std::isfinite(cmd.env_strength) && cmd.env_strength >= 0, "--env-strength must be >= 0");
  require(!(cmd.random_pose && !cmd.pose.empty()), "give at most one of --pose and --random-pose");
  const int fixed_level = parse_subdivision_level(cmd.subdivision);
  require(cmd.max_level >= 0 && cmd.max_level <= kMaxSubdivisionLevel,
          "--max-level must be 0 to " + std::to_string(kMaxSubdivisionLevel));
  const Ablation ablation = parse_ablation(cmd.ablation);
  const HeadPose given_pose = cmd.pose.empty() ? HeadPose{} : parse_pose(cmd.pose);
  const fs::path env_path = resolve_environment(cmd.env);
  cmd.surface.validate();
  require(!(cmd.export_blender && cmd.surface.hair),
          "export-blender does not write strands yet: --hair renders with furrow only (docs/hair.md)");
  require(!(cmd.surface.hair && cmd.model.empty() && cmd.landmarks.empty()),
          "--hair grows the hair from the face's 68 landmarks: give --model (its vertex_indices.json) or --landmarks");
  const TensionOverrides overrides = cmd.tension.overrides();
  prepare_output_dir(cmd.output, cmd.force);

  const Identity id = load_identity(cmd.identity);
  const Mesh& topology = id.neutral;
  // The wrinkles are weighted as the identity's maps were built, unless told otherwise.
  const TensionOptions tension = apply_overrides(id.tension, overrides);
  nlohmann::json wrinkles = {{"ablation", ablation_name(ablation)},
                             {"tension", nlohmann::json::parse(tension_record_json(id.has_tension ? &id.tension : nullptr, tension, overrides.keys()))}};

  // --- the frame's positions ---
  MatrixX3fR positions;
  nlohmann::json frame_record;
  if (!cmd.expression.empty()) {
    Mesh m = read_mesh(cmd.expression);
    if (m.vertex_count() != topology.vertex_count()) {
      throw InvalidInput(cmd.expression + " has " + std::to_string(m.vertex_count()) + " vertices; identity " + id.name +
                         " has " + std::to_string(topology.vertex_count()));
    }
    require_same_faces(topology, m, "the identity's neutral mesh", cmd.expression);
    positions = std::move(m.positions);
    frame_record = {{"expression_mesh", cmd.expression}};
  } else {
    const FaceModel model = read_model(cmd.model, cmd.identity_modes);
    require(model.vertex_count() == topology.vertex_count(),
            "--model " + cmd.model + " has " + std::to_string(model.vertex_count()) + " vertices; identity " + id.name +
                " has " + std::to_string(topology.vertex_count()));
    VectorXf beta, psi;
    nlohmann::json rec;
    if (!cmd.shapes.empty()) {
      beta = VectorXf::Zero(model.identity_count());
      psi = expression_weights(model, cmd.shapes, static_cast<float>(cmd.shape_weight));
      rec = {{"shapes", cmd.shapes}, {"weight", cmd.shape_weight}};
    } else {
      read_coefficients(cmd.coeffs, cmd.index, model, beta, psi, rec);
    }
    // the identity's own neutral plus the model's offsets for these coefficients
    positions = model.apply_to(topology.positions, beta, psi);
    frame_record = {{"coefficients", rec}, {"model", cmd.model}, {"model_source", model.source}, {"identity_coefficients", std::vector<float>(beta.data(), beta.data() + beta.size())},
                    {"expression_coefficients", std::vector<float>(psi.data(), psi.data() + psi.size())}};
  }
  validate_positions(positions, topology.vertex_count(), "the frame");

  // --- landmarks on the template ---
  std::vector<Index> ibug68;
  std::string landmarks_source = cmd.landmarks;
  if (landmarks_source.empty() && !cmd.model.empty()) landmarks_source = (fs::path(cmd.model) / "vertex_indices.json").string();
  if (!landmarks_source.empty()) {
    ibug68 = read_vertex_mask(landmarks_source, "idx_to_landmark_verts");
    require(ibug68.size() == 68, landmarks_source + ": idx_to_landmark_verts has " + std::to_string(ibug68.size()) +
                                     " entries; expected the 68 iBUG points");
    for (std::size_t k = 0; k < 68; ++k)
      require(ibug68[k] >= 0 && ibug68[k] < topology.vertex_count(),
              landmarks_source + ": landmark " + std::to_string(k) + " is vertex " + std::to_string(ibug68[k]) +
                  "; the mesh has " + std::to_string(topology.vertex_count()) + " vertices");
  }

  const auto env_start = std::chrono::steady_clock::now();
  const Environment env = load_environment(env_path, cmd.env_strength, cmd.env_rotation);
  const double env_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - env_start).count();

  // --- head pose ---
  HeadPose pose = given_pose;
  if (cmd.random_pose) {
    Rng rng = Rng::for_stream(cmd.seed, 0x706f7365 /* "pose" */, 0);
    pose = draw_head_pose(PosePrior{}, rng);
  }
  const Eigen::Matrix3d rot = rotation_matrix(pose);

  // --- the frame: wrinkles, subdivision and displacement (docs/subdivision.md), pose, camera ---
  FaceRendererOptions fo;
  fo.subdivision_level = fixed_level;
  fo.max_auto_level = cmd.max_level;
  cmd.surface.apply(fo);
  fo.uv_materials = id.uv_materials;
  fo.landmark_vertices = ibug68;
  fo.synthesis.tension = tension;
  const FaceRenderer renderer(topology, id.maps, fo);
  FaceView view;
  view.head_rotation = rot;
  view.ablation = ablation;
  view.width = view.height = cmd.size;
  view.fov_x_deg = cmd.fov;
  view.fill = cmd.fill;
  const PreparedFace face = renderer.prepare(positions, view);
  const int level = face.subdivision_level;
  const Mesh& geometry = face.geometry.mesh;
  const Camera& camera = face.camera;
  if (!cmd.quiet) {
    std::cerr << (cmd.export_blender ? "export-blender" : "render") << ": subdivision level " << level
              << (fixed_level < 0 ? " (auto)" : "") << ", " << geometry.face_count() << " faces; displacement "
              << std::setprecision(3) << face.geometry.heights.minCoeff() << " to " << face.geometry.heights.maxCoeff()
              << " units\n";
  }
  if (cmd.export_blender) {
    write_blender_scene(cmd, id, face, env_path, wrinkles);
    return;
  }
  RenderOptions ro;
  ro.min_samples = cmd.min_spp;
  ro.max_samples = cmd.spp;
  ro.noise_target = cmd.noise;
  ro.max_bounces = cmd.bounces;
  ro.seed = cmd.seed;
  ro.transparent_background = cmd.transparent;
  const RenderedFace rendered = renderer.render(face, env, ro);
  const RenderResult& r = rendered.image;
  if (!cmd.quiet) {
    // What Cycles' render call does too: read the environment and build its tables, build the scene's
    // BVH, trace (docs/benchmarks.md#rendering-against-blender-cycles).
    std::cerr << "render: " << std::fixed << std::setprecision(3) << env_seconds + rendered.scene_seconds + r.seconds
              << " s (environment " << env_seconds << " s, scene " << rendered.scene_seconds << " s, tracing "
              << r.seconds << " s), " << std::setprecision(1) << r.mean_samples << " samples per pixel on average\n";
  }
  const std::vector<Index>& sparse = face.sparse_vertices;
  const bool pupils = sparse.size() == 70;
  const ProjectedPoints& sp = rendered.landmarks;
  const ProjectedPoints& dp = rendered.dense;
  const Eigen::Vector3d pivot = face.pivot;

  // --- write ---
  StagedDir staged(cmd.output, cmd.force);
  const fs::path& dir = staged.path();
  write_image(dir / "image.png", to_srgb8(r.color, cmd.transparent));
  if (cmd.exr) write_image(dir / "image.exr", r.color, PixelFormat::float32);
  write_image(dir / "normals.exr", r.normals, PixelFormat::float32);
  write_image(dir / "normals.png", normals_to_rgb8(r.normals, r.segmentation));
  write_image(dir / "depth.exr", r.depth, PixelFormat::float32);
  write_image(dir / "seg.png", r.segmentation);
  if (!sparse.empty()) {
    write_file_atomically(dir / "ldmks.txt", Overwrite::forbid, [&](std::ostream& o) {
      o << std::setprecision(9);
      for (Index k = 0; k < sp.pixels.rows(); ++k) o << sp.pixels(k, 0) << " " << sp.pixels(k, 1) << "\n";
    });
  }
  {
    std::vector<float> d(static_cast<std::size_t>(dp.pixels.rows()) * 3);
    for (Index k = 0; k < dp.pixels.rows(); ++k) {
      d[3 * k] = static_cast<float>(dp.pixels(k, 0));
      d[3 * k + 1] = static_cast<float>(dp.pixels(k, 1));
      d[3 * k + 2] = dp.visible[k] ? 1.0f : 0.0f;
    }
    write_npy(dir / "dense_landmarks.npy", d, static_cast<std::size_t>(dp.pixels.rows()), 3);
  }
  nlohmann::json j;
  j["furrow_render"] = 1;
  j["identity"] = {{"name", id.name}, {"dir", cmd.identity}, {"has_wrinkle_maps", id.has_wrinkle_maps}};
  j["frame"] = frame_record;
  j["wrinkles"] = wrinkles;
  j["geometry"] = {{"subdivision_level", level}, {"subdivision_auto", fixed_level < 0},
                   {"faces", geometry.face_count()}, {"vertices", geometry.vertex_count()},
                   {"displacement_min", face.geometry.heights.minCoeff()},
                   {"displacement_max", face.geometry.heights.maxCoeff()},
                   {"displacement_units", id.displacement_units},
                   {"eyelid_vertices_moved", face.eyelid_vertices_moved},
                   {"eyelid_vertices_closed", face.eyelid_vertices_closed},
                   {"bump", cmd.surface.bump},
                   {"meso", cmd.surface.meso_record(face.meso)}};
  j["eyes"] = cmd.surface.eyes_record();
  j["hair"] = cmd.surface.hair_record(renderer.groom());
  if (fixed_level < 0) {
    j["geometry"]["median_edge_texels"] = renderer.auto_level().median_edge_texels;
    j["geometry"]["texel_level"] = renderer.subdivision_level();  // the most the maps' density asks for
    j["geometry"]["edge_pixels"] = face.edge_pixels;  // the median base side at the face's centre
    if (cmd.surface.bump) j["geometry"]["pixels_per_edge"] = cmd.surface.pixels_per_edge;
  }
  j["camera"] = {{"K", matrix_json(camera.intrinsics())},
                 {"world_to_camera", matrix_json(camera.world_to_camera())},
                 {"resolution", {camera.width, camera.height}},
                 {"fov_x_deg", cmd.fov},
                 {"convention", "OpenCV: x right, y down, z forward; pixel (i, j) spans [i, i+1) x [j, j+1)"}};
  j["head_pose"] = {{"yaw_deg", pose.yaw_deg}, {"pitch_deg", pose.pitch_deg}, {"roll_deg", pose.roll_deg},
                    {"rotation", matrix_json(rot)}, {"pivot", {pivot.x(), pivot.y(), pivot.z()}},
                    {"sampled", cmd.random_pose}};
  j["environment"] = {{"file", env_path.string()}, {"rotation_deg", cmd.env_rotation}, {"strength", cmd.env_strength}};
  j["render"] = {{"seed", cmd.seed}, {"max_samples", cmd.spp}, {"min_samples", cmd.min_spp}, {"noise_target", cmd.noise},
                 {"max_bounces", cmd.bounces}, {"mean_samples", r.mean_samples},
                 {"nonfinite_samples", r.nonfinite_samples}, {"transparent_background", cmd.transparent},
                 {"faces", geometry.face_count()}};
  nlohmann::json classes = nlohmann::json::object();
  for (SegmentClass c : face_segment_classes()) classes[std::to_string(static_cast<int>(c))] = segment_class_name(c);
  if (renderer.groom().scalp_count() > 0) classes["13"] = segment_class_name(SegmentClass::hair);
  if (renderer.groom().beard_count() > 0) classes["14"] = segment_class_name(SegmentClass::beard);
  j["segmentation_classes"] = classes;
  nlohmann::json pts = nlohmann::json::array();
  for (Index k = 0; k < sp.pixels.rows(); ++k) {
    pts.push_back({{"index", k}, {"vertex", sparse[k]}, {"x", sp.pixels(k, 0)}, {"y", sp.pixels(k, 1)},
                   {"visible", sp.visible[k] != 0}});
  }
  j["landmarks"] = {{"source", landmarks_source}, {"points", pts},
                    {"order", pupils ? "68 iBUG (0-based), then right and left pupil" : "68 iBUG (0-based)"}};
  j["files"] = {"image.png", "normals.exr", "normals.png", "depth.exr", "seg.png", "ldmks.txt", "dense_landmarks.npy", "metadata.json"};
  write_file_atomically(dir / "metadata.json", Overwrite::forbid, [&](std::ostream& o) {
    o << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  });
  staged.commit();
  if (!cmd.quiet) std::cout << "wrote " << cmd.output << "\n";
}

void add_frame_flags(CLI::App* sub, const std::shared_ptr<RenderCommand>& cmd) {
  sub->add_option("--identity", cmd->identity, "Identity directory (identity.json)")->required();
  sub->add_option("--expression", cmd->expression, "Expression mesh in the identity's topology (.obj/.glb)");
  sub->add_option("--coeffs", cmd->coeffs, "Coefficients JSON ({\"expression\": [...]} or a `furrow sample` file)");
  sub->add_option("--index", cmd->index, "Entry of a `furrow sample` file given to --coeffs");
  sub->add_option("--shapes", cmd->shapes, "The model's shapes at --shape-weight, A+B (browDown_L+browDown_R); needs --model");
  sub->add_option("--shape-weight", cmd->shape_weight, "Weight of each --shapes shape")->capture_default_str();
  sub->add_option("--model", cmd->model, "The face model of --coeffs (its vertex_indices.json gives the landmarks)");
  add_identity_modes_option(*sub, cmd->identity_modes);
  sub->add_option("--landmarks", cmd->landmarks, "JSON with idx_to_landmark_verts (68 vertex ids); default: the model's");
  sub->add_option("--env", cmd->env, "Environment: a name in " + std::string(kStudiolights) + " or an .exr/.hdr path")
      ->capture_default_str();
  sub->add_option("--env-rotation", cmd->env_rotation, "Environment rotation about +Y, degrees")->capture_default_str();
  sub->add_option("--env-strength", cmd->env_strength, "Environment strength")->capture_default_str();
  sub->add_option("--size", cmd->size, "Image width and height, pixels")->capture_default_str();
  sub->add_option("--spp", cmd->spp, "Maximum samples per pixel")->capture_default_str();
  sub->add_option("--min-spp", cmd->min_spp, "Samples per pixel before the noise is judged")->capture_default_str();
  sub->add_option("--noise", cmd->noise, "Per-pixel noise target (relative standard error; 0 = always --spp)")
      ->capture_default_str();
  sub->add_option("--bounces", cmd->bounces, "Maximum bounces after the first hit")->capture_default_str();
  sub->add_option("--seed", cmd->seed, "Seed of the samples (and of --random-pose)")->capture_default_str();
  sub->add_option("--pose", cmd->pose, "Head pose YAW,PITCH,ROLL in degrees");
  sub->add_flag("--random-pose", cmd->random_pose, "Draw the head pose from the documented prior with --seed");
  sub->add_option("--fov", cmd->fov, "Horizontal field of view, degrees")->capture_default_str();
  sub->add_option("--fill", cmd->fill, "Share of the image the landmarks' bounding box spans")->capture_default_str();
  sub->add_option("--subdivision", cmd->subdivision,
                  "Catmull-Clark level, or 'auto': from the displacement map's texel density, and with the bump no finer "
                  "than the image shows (--pixels-per-edge)")
      ->capture_default_str();
  sub->add_option("--max-level", cmd->max_level, "Cap of the automatic level")->capture_default_str();
  sub->add_option("--ablation", cmd->ablation, "Wrinkles: full, albedo, displacement or none")->capture_default_str();
  cmd->surface.add_to(*sub);
  cmd->tension.add_to(*sub, TensionFlags::Defaults::identity);
  sub->add_flag("--exr", cmd->exr, "Also write the linear image.exr");
  sub->add_flag("--transparent", cmd->transparent, "Transparent background (alpha in image.png)");
  sub->add_option("-o,--output", cmd->output, "Output directory")->required();
  sub->add_flag("--force", cmd->force, "Overwrite the output directory");
  sub->add_flag("--quiet", cmd->quiet, "No progress lines");
}

}  // namespace

void add_render_command(CLI::App& app) {
  {
    auto cmd = std::make_shared<RenderCommand>();
    CLI::App* sub = app.add_subcommand("render", "Path-trace one frame of an identity with its ground truth");
    add_frame_flags(sub, cmd);
    sub->callback([cmd] { run_render(*cmd); });
  }
  {
    auto cmd = std::make_shared<RenderCommand>();
    cmd->export_blender = true;
    CLI::App* sub = app.add_subcommand(
        "export-blender", "Write the scene `furrow render` would render as a Blender script (Cycles): blender -b -P DIR/scene.py");
    add_frame_flags(sub, cmd);
    sub->add_flag("--baked", cmd->baked,
                  "Export furrow's subdivided, displaced mesh with its normals instead of Subdivision Surface and "
                  "Displace modifiers (the exact geometry, for comparisons)");
    sub->callback([cmd] { run_render(*cmd); });
  }
}
}  // namespace furrow::cli
