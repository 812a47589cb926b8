#include "common.h"

#include <furrow/core/error.h>
#include <furrow/geometry/subdivision.h>
#include <furrow/io/face_model_io.h>
#include <furrow/io/gltf.h>
#include <furrow/io/image_io.h>
#include <furrow/io/obj.h>
#include <furrow/io/vertex_mask.h>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <sstream>

namespace furrow::cli {
namespace fs = std::filesystem;

void TensionFlags::add_to(CLI::App& app, Defaults defaults) {
  const std::string dflt = defaults == Defaults::identity ? "the identity's recorded value" : "add-on default";
  const std::string strength_default = defaults == Defaults::calibrated
                                           ? "default: calibrated from the expressions, docs/maps.md#calibration"
                                           : defaults == Defaults::identity ? "default: the identity's recorded value"
                                                                            : "add-on default 1";
  app.add_option("--strength", strength, "Strength s: weights = clamp(s*m + b) (" + strength_default + ")");
  auto* b = app.add_option("--bias", bias, "Bias b in the paper's sign, w_compress = clamp(s*m + b) (" + dflt +
                                               (defaults == Defaults::identity ? ")" : " 0)"));
  auto* ab = app.add_option("--addon-bias", addon_bias,
                            "Bias in the Blender add-on's sign (its value beta is furrow's b = -beta)");
  b->excludes(ab);
  app.add_option("--stretch-iterations", stretch_iterations, "Stretch-map propagation: > 0 dilate, < 0 erode (" + dflt +
                                                                 (defaults == Defaults::identity ? ")" : " 0)"));
  app.add_option("--compress-iterations", compress_iterations,
                 "Compression-map propagation: > 0 dilate, < 0 erode (" + dflt + (defaults == Defaults::identity ? ")" : " 0)"));
  app.add_option("--threshold", threshold, "A vertex enters a map where |t| > threshold (" + dflt +
                                               (defaults == Defaults::identity ? ")" : " 1e-3)"));
  app.add_option("--propagation", propagation, "addon (the add-on's rule) or morphology (textbook) (" + dflt +
                                                   (defaults == Defaults::identity ? ")" : " addon)"))
      ->check(CLI::IsMember({"addon", "morphology"}));
  app.add_option("--mask", mask_path,
                 "Vertex mask JSON: an array of vertex indices or {\"mask_vertex_indices\": [...]}" +
                     std::string(defaults == Defaults::identity ? " (default: the identity's recorded mask)" : ""));
}

TensionOverrides TensionFlags::overrides() const {
  TensionOverrides o;
  o.strength = strength;
  if (bias) o.bias = *bias;
  if (addon_bias) o.bias = -*addon_bias;
  o.stretch_iterations = stretch_iterations;
  o.compress_iterations = compress_iterations;
  o.threshold = threshold;
  if (propagation) o.propagation = parse_propagation(*propagation);
  if (!mask_path.empty()) o.vertex_mask = read_vertex_mask(mask_path);
  return o;
}

void SurfaceFlags::add_to(CLI::App& app) {
  app.add_flag("--bump,!--no-bump", bump,
               "Also shade the displacement by bump (the default; --no-bump: not): the undisplaced surface's normals "
               "bent by the whole map, on the displaced geometry, so detail finer than the mesh shows (docs/render.md#bump)");
  app.add_option("--pixels-per-edge", pixels_per_edge,
                 "With the bump and --subdivision auto: the level at which a subdivided edge spans at most this many "
                 "pixels, if below the texel density's (0 = the texel density alone; docs/render.md#levels)")
      ->capture_default_str();
  app.add_flag("--meso,!--no-meso", meso,
               "With the bump, add meso-scale detail from the albedo (pores and fine lines as recesses, generated; off "
               "by default; docs/texture.md#meso)");
  app.add_option("--meso-depth", meso_depth, "Depth of the meso detail at full contrast, mm")->capture_default_str();
  app.add_option("--iris-melanin", eyes.iris_melanin,
                 "The irises' melanin, 0 (blue) to 1 (dark brown) (docs/render.md#eyes)")
      ->capture_default_str();
  app.add_option("--pupil", eyes.pupil, "Pupil radius over the iris radius, 0.1 to 0.7")->capture_default_str();
  app.add_option("--eye-seed", eyes.seed, "Seed of the irises' and scleras' pattern")->capture_default_str();
  app.add_flag("--hair,!--no-hair", hair,
               "Eyelashes, eyebrows and short scalp hair as strands with a hair BSDF (generated; off by default; "
               "docs/hair.md)");
  app.add_option("--hair-length", hair_length, "With --hair: the scalp hair's length along the head, mm (0 = none)")
      ->capture_default_str();
  app.add_option("--hair-strands", hair_strands, "With --hair: the scalp's strands")->capture_default_str();
  app.add_option("--beard", beard_length,
                 "With --hair: a beard (stubble below 4) of this length, mm, in the hair's melanin (0 = none)")
      ->capture_default_str();
  app.add_option("--hair-melanin", hair_melanin, "With --hair: the scalp hair's eumelanin, 0 (white) to 8 (black)")
      ->capture_default_str();
  app.add_option("--lash-melanin", lash_melanin, "With --hair: the lashes' eumelanin, 0 (white) to 8 (black)")
      ->capture_default_str();
  app.add_option("--brow-melanin", brow_melanin, "With --hair: the brows' eumelanin, 0 (white) to 8 (black)")
      ->capture_default_str();
  app.add_option("--hair-seed", hair_seed, "With --hair: seed of the strands' placement, lengths and colour")
      ->capture_default_str();
}

void SurfaceFlags::validate() const {
  require(std::isfinite(pixels_per_edge) && pixels_per_edge >= 0, "--pixels-per-edge must be >= 0");
  require(std::isfinite(meso_depth) && meso_depth >= 0 && meso_depth <= 10, "--meso-depth must be 0 to 10 mm");
  require(std::isfinite(eyes.iris_melanin) && eyes.iris_melanin >= 0 && eyes.iris_melanin <= 1,
          "--iris-melanin must be 0 to 1; found " + std::to_string(eyes.iris_melanin));
  require(std::isfinite(eyes.pupil) && eyes.pupil >= 0.1 && eyes.pupil <= 0.7,
          "--pupil must be 0.1 to 0.7 (of the iris radius); found " + std::to_string(eyes.pupil));
  require(std::isfinite(lash_melanin) && lash_melanin >= 0 && lash_melanin <= 20,
          "--lash-melanin must be 0 to 20; found " + std::to_string(lash_melanin));
  require(std::isfinite(brow_melanin) && brow_melanin >= 0 && brow_melanin <= 20,
          "--brow-melanin must be 0 to 20; found " + std::to_string(brow_melanin));
  require(std::isfinite(hair_melanin) && hair_melanin >= 0 && hair_melanin <= 20,
          "--hair-melanin must be 0 to 20; found " + std::to_string(hair_melanin));
  require(std::isfinite(hair_length) && hair_length >= 0 && hair_length <= 120,
          "--hair-length must be 0 (none) to 120 mm; found " + std::to_string(hair_length));
  require(hair_strands >= 0 && hair_strands <= 400000, "--hair-strands must be 0 to 400000; found " + std::to_string(hair_strands));
  require(std::isfinite(beard_length) && beard_length >= 0 && beard_length <= 60,
          "--beard must be 0 (none) to 60 mm; found " + std::to_string(beard_length));
}

void SurfaceFlags::apply(FaceRendererOptions& o) const {
  o.bump = bump;
  o.pixels_per_edge = pixels_per_edge;
  o.meso.enabled = meso;
  o.meso.depth_mm = meso_depth;
  o.materials.eyes = eyes;
  o.hair = hair;
  o.groom.lashes.material.eumelanin = lash_melanin;
  o.groom.brows.material.eumelanin = brow_melanin;
  o.groom.seed = hair_seed;
  o.groom.scalp.enabled = hair_length > 0 && hair_strands > 0;
  if (o.groom.scalp.enabled) o.groom.scalp.length_mm = hair_length;
  o.groom.scalp.strands = hair_strands;
  o.groom.scalp.material.eumelanin = hair_melanin;
  o.groom.beard.enabled = beard_length > 0;
  if (o.groom.beard.enabled) o.groom.beard.length_mm = beard_length;
  o.groom.beard.material.eumelanin = hair_melanin;
}

nlohmann::json SurfaceFlags::hair_record(const Groom& groom) const {
  if (!hair) return false;
  const GroomOptions g;
  return {{"lashes", groom.lash_count()}, {"brows", groom.brow_count()}, {"scalp_strands", groom.scalp_count()},
          {"beard_strands", groom.beard_count()}, {"beard_length_mm", beard_length},
          {"lash_eumelanin", lash_melanin}, {"brow_eumelanin", brow_melanin}, {"hair_eumelanin", hair_melanin},
          {"hair_length_mm", hair_length},
          {"upper_lash_length_mm", g.lashes.upper.length_mm}, {"lower_lash_length_mm", g.lashes.lower.length_mm},
          {"brow_length_mm", g.brows.length_mm}, {"brow_density_per_mm2", g.brows.density_per_mm2},
          {"seed", hair_seed}, {"bsdf", "Chiang et al. 2016 (Principled Hair, melanin)"}, {"origin", "generated"}};
}

nlohmann::json SurfaceFlags::eyes_record() const {
  return {{"iris_melanin", eyes.iris_melanin}, {"pupil", eyes.pupil}, {"central_pigment", eyes.central_pigment},
          {"limbal_ring", eyes.limbal_ring}, {"sclera_tint", eyes.sclera_tint}, {"vessels", eyes.vessels},
          {"seed", eyes.seed}, {"cornea_ior", FaceMaterialOptions{}.cornea_ior}, {"origin", "generated"}};
}

nlohmann::json SurfaceFlags::meso_record(bool applied) const {
  if (!applied) return false;
  return {{"depth_mm", meso_depth}, {"sigma_mm", MesoOptions{}.sigma_mm}, {"origin", "generated"}};
}

int parse_subdivision_level(const std::string& text) {
  if (text == "auto") return -1;
  const std::string what = "--subdivision " + text + ": expected 'auto' or a level 0 to " + std::to_string(kMaxSubdivisionLevel);
  int level = -1;
  try {
    std::size_t used = 0;
    level = std::stoi(text, &used);
    require(used == text.size(), what);
  } catch (const std::logic_error&) {
    throw InvalidInput(what);
  }
  require(level >= 0 && level <= kMaxSubdivisionLevel, what);
  return level;
}

std::filesystem::path resolve_environment(const std::string& name) {
  const std::filesystem::path p(name);
  if (p.has_extension() || name.find('/') != std::string::npos) return p;
  const std::filesystem::path s = std::filesystem::path(kStudiolights) / (name + ".exr");
  if (!std::filesystem::exists(s)) {
    throw InvalidInput("--env " + name + ": not a file, and " + s.string() +
                       " does not exist (install Debian's blender-data, or give a path to an equirectangular .exr/.hdr)");
  }
  return s;
}

Environment load_environment(const std::filesystem::path& path, double strength, double rotation_deg) {
  ImageF map = read_image_float(path).image;
  map.color_space = ColorSpace::linear;
  return Environment(map, static_cast<float>(strength), rotation_deg);
}

void add_identity_modes_option(CLI::App& app, std::string& file) {
  app.add_option("--identity-modes", file,
                 "ICT-FaceKit: a float32 .npy (modes, vertices, 3) of the identity modes' positions, read instead of "
                 "identityNNN.obj (../shared/data/ict-facekit/derived/identity_modes_100.npy holds all 100)");
}

FaceModel read_model(const std::string& model, const std::string& identity_modes_file) {
  IctModelOptions o;
  o.identity_modes_file = identity_modes_file;
  return read_face_model(model, o);
}

VectorXf expression_weights(const FaceModel& model, const std::string& spec, float weight) {
  VectorXf w = VectorXf::Zero(model.expression_count());
  if (spec.empty() || spec.front() == '+' || spec.back() == '+' || spec.find("++") != std::string::npos) {
    throw InvalidInput("expression '" + spec + "' has an empty shape name (use A+B to combine shapes)");
  }
  std::stringstream in(spec);
  for (std::string name; std::getline(in, name, '+');) w(model.find_expression(name)) += weight;  // throws listing the names
  return w;
}

void FrameFlags::add_to(CLI::App& app) {
  app.add_option("REST", rest, "Rest mesh (.obj, .gltf, .glb)")->required();
  app.add_option("DEFORMED", deformed, "Deformed mesh with the same topology (omit with --target or --frame)");
  auto* t = app.add_option("--target", target, "glTF morph target to apply at weight 1 (REST is a glTF)");
  auto* f = app.add_option("--frame", frame, "Key of the glTF's morph-weight animation, 0-based (REST is a glTF)");
  t->excludes(f);
  app.add_option("--mesh", mesh_name, "glTF mesh name (default: the first mesh with morph targets)");
  app.add_flag("--weld", weld,
               "Weld vertices at identical positions before computing tension (meshes split along UV seams); "
               "results are mapped back to the input's vertices");
  app.add_option("--weld-tolerance", weld_tolerance, "With --weld: merge vertices closer than this distance");
}

std::vector<std::string> split_materials(const std::string& text) {
  std::vector<std::string> names;
  std::stringstream in(text);
  for (std::string m; std::getline(in, m, ',');) names.push_back(m);
  return names;
}

std::string extension_of(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

FramePair load_frame_pair(const FrameFlags& flags) {
  FramePair pair;
  const bool morph = !flags.target.empty() || flags.frame >= 0;
  if (morph) {
    if (!flags.deformed.empty()) {
      throw InvalidInput("give either DEFORMED or --target/--frame, not both");
    }
    const std::string ext = extension_of(flags.rest);
    if (ext != ".gltf" && ext != ".glb") {
      throw InvalidInput("--target and --frame need a glTF rest mesh (.gltf or .glb); got " + flags.rest);
    }
    GltfMesh g = read_gltf(flags.rest, {flags.mesh_name});
    if (!flags.target.empty()) {
      const Index t = find_morph_target(g, flags.target);
      VectorXf w = VectorXf::Zero(static_cast<Eigen::Index>(g.targets.size()));
      w[t] = 1.0f;
      pair.deformed = morph_positions(g, w);
      pair.deformed_name = flags.rest + " target " + flags.target;
    } else {
      pair.deformed = animation_frame_positions(g, flags.frame);
      pair.deformed_name = flags.rest + " frame " + std::to_string(flags.frame);
    }
    pair.rest = std::move(g.mesh);
  } else {
    if (flags.deformed.empty()) {
      throw InvalidInput("missing DEFORMED: give a deformed mesh, or --target NAME / --frame K with a glTF");
    }
    pair.rest = read_mesh(flags.rest, flags.mesh_name);
    Mesh deformed = read_mesh(flags.deformed, flags.mesh_name);
    if (deformed.vertex_count() != pair.rest.vertex_count()) {
      throw InvalidInput(flags.deformed + " has " + std::to_string(deformed.vertex_count()) + " vertices; " +
                         flags.rest + " has " + std::to_string(pair.rest.vertex_count()));
    }
    require_same_faces(pair.rest, deformed, flags.rest, flags.deformed);
    pair.deformed = std::move(deformed.positions);
    pair.deformed_name = flags.deformed;
  }
  if (flags.weld) pair.weld = weld_by_position(pair.rest, flags.weld_tolerance);
  return pair;
}

TensionResult evaluate_pair(const FramePair& pair, TensionOptions options, bool verbose) {
  const auto start = std::chrono::steady_clock::now();
  TensionResult result;
  Index edges = 0, degenerate = 0;
  if (pair.weld) {
    options.vertex_mask = options.vertex_mask.empty() ? options.vertex_mask
                                                      : weld_vertex_mask(*pair.weld, options.vertex_mask);
    const TensionEvaluator evaluator(pair.weld->mesh, options);
    result = unweld_tension(*pair.weld, evaluator.evaluate(weld_positions(*pair.weld, pair.deformed)));
    edges = evaluator.edge_count();
    degenerate = evaluator.degenerate_edge_count();
  } else {
    const TensionEvaluator evaluator(pair.rest, options);
    result = evaluator.evaluate(pair.deformed);
    edges = evaluator.edge_count();
    degenerate = evaluator.degenerate_edge_count();
  }
  if (degenerate > 0) {
    std::cerr << "warning: " << degenerate << " rest edge" << (degenerate == 1 ? " has" : "s have")
              << " zero length; left out of their vertices' mean tension\n";
  }
  if (verbose) {
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    std::cerr << "tension: " << result.vertex_count() << " vertices, " << edges << " edges"
              << (pair.weld ? " (welded: " + std::to_string(pair.weld->mesh.vertex_count()) + " vertices)" : "")
              << ", " << result.in_stretch.cast<int>().sum() << " in the stretch map, "
              << result.in_compress.cast<int>().sum() << " in the compression map, " << ms << " ms\n";
  }
  return result;
}

Overwrite overwrite_flag(bool force) { return force ? Overwrite::allow : Overwrite::forbid; }

// --- output folders: furrow/io/output_dir.h ---

void prepare_output_dir(const fs::path& dir, bool force) { check_output_dir(dir, overwrite_flag(force)); }

StagedDir::StagedDir(const fs::path& out, bool force) : StagedOutputDir(out, overwrite_flag(force)) {}

void StagedDir::commit() {
  StagedOutputDir::commit();
  if (leftover())
    std::cerr << "warning: the old " << target().string() << " held files furrow did not write; they are in "
              << leftover()->string() << "\n";
}

}  // namespace furrow::cli
