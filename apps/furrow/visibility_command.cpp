// furrow eval wrinkles: how visible an identity's wrinkles are in its renders, per face region, over
// the render's own noise (docs/eval.md#wrinkle-visibility).
#include "commands.h"
#include "common.h"

#include <furrow/core/error.h>
#include <furrow/geometry/face_regions.h>
#include <furrow/io/face_model_io.h>
#include <furrow/io/identity.h>
#include <furrow/io/image_io.h>
#include <furrow/io/vertex_mask.h>
#include <furrow/render/wrinkle_visibility.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <sstream>

namespace furrow::cli {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The cases: each expression with both sides, and the regions it wrinkles.
const std::vector<std::string> kDefaultCases = {
    "raise=browInnerUp_L+browInnerUp_R+browOuterUp_L+browOuterUp_R", "frown=browDown_L+browDown_R",
    "squint=eyeSquint_L+eyeSquint_R+cheekSquint_L+cheekSquint_R", "blink=eyeBlink_L+eyeBlink_R",
    "smile=mouthSmile_L+mouthSmile_R"};

struct WrinklesCommand {
  std::string identity, model, landmarks, env = "studio", output, images;
  std::vector<std::string> cases = kDefaultCases;
  std::vector<double> weights{1.0, 0.5};
  std::vector<std::string> groups;
  Index size = 256;
  int spp = 64, min_spp = 16, bounces = 4, max_level = 2;
  double noise = 0.02, fov = 30, fill = 0.6, sigma = 0, env_rotation = 0, env_strength = 1;
  std::uint64_t seed = 0;
  std::string subdivision = "auto";
  SurfaceFlags surface;
  TensionFlags tension;
  bool force = false, quiet = false;
};

void run_wrinkles(const WrinklesCommand& cmd) {
  // --- check everything before any work ---
  require(cmd.size >= 16 && cmd.size <= 8192, "--size must be 16 to 8192 pixels");
  cmd.surface.validate();
  require(cmd.spp >= 1 && cmd.min_spp >= 1 && cmd.min_spp <= cmd.spp, "--spp and --min-spp must be >= 1 with --min-spp <= --spp");
  require(cmd.bounces >= 0 && cmd.bounces <= 64, "--bounces must be 0 to 64");
  require(std::isfinite(cmd.noise) && cmd.noise >= 0, "--noise must be >= 0");
  require(cmd.fov > 1 && cmd.fov < 120, "--fov must be in (1, 120) degrees");
  require(cmd.fill > 0.05 && cmd.fill <= 2, "--fill must be in (0.05, 2]");
  require(std::isfinite(cmd.sigma) && cmd.sigma >= 0, "--highpass-sigma must be >= 0 pixels");
  require(!cmd.weights.empty(), "--weights needs at least one expression weight");
  for (double w : cmd.weights) require(std::isfinite(w) && w > 0 && w <= 2, "--weights must be in (0, 2]");
  require(cmd.max_level >= 0 && cmd.max_level <= kMaxSubdivisionLevel,
          "--max-level must be 0 to " + std::to_string(kMaxSubdivisionLevel));
  const int level = parse_subdivision_level(cmd.subdivision);
  for (const std::string& g : cmd.groups) (void)face_region_group_members(g);
  const fs::path env_path = resolve_environment(cmd.env);
  const TensionOverrides overrides = cmd.tension.overrides();
  check_output_path(cmd.output, overwrite_flag(cmd.force));
  if (!cmd.images.empty()) prepare_output_dir(cmd.images, cmd.force);

  const Identity id = load_identity(cmd.identity);
  require(id.has_wrinkle_maps, "identity " + cmd.identity + " has only neutral maps: nothing to measure (build its wrinkle "
                               "maps with build-maps or graft)");
  const FaceModel model = read_face_model(cmd.model);
  require(model.vertex_count() == id.neutral.vertex_count(),
          "--model " + cmd.model + " has " + std::to_string(model.vertex_count()) + " vertices; identity " + id.name +
              " has " + std::to_string(id.neutral.vertex_count()));
  const std::string lm_path = cmd.landmarks.empty() ? (fs::path(cmd.model) / "vertex_indices.json").string() : cmd.landmarks;
  const std::vector<Index> ibug68 = read_vertex_mask(lm_path, "idx_to_landmark_verts");
  struct Case {
    std::string name;
    VectorXf psi;
  };
  std::vector<Case> cases;
  for (const std::string& spec : cmd.cases) {
    const std::size_t eq = spec.find('=');
    const std::string name = eq == std::string::npos ? spec : spec.substr(0, eq);
    const std::string shapes = eq == std::string::npos ? spec : spec.substr(eq + 1);
    require(!name.empty(), "--expressions " + spec + ": expected NAME=SHAPE+SHAPE or SHAPE+SHAPE");
    for (double w : cmd.weights) {
      std::ostringstream n;
      n << name << "_w" << w;  // not '@': image tools read it as a frame number
      cases.push_back({n.str(), expression_weights(model, shapes, static_cast<float>(w))});
    }
  }

  FaceRegionOptions ro;
  ro.materials = id.uv_materials;
  const FaceRegions regions = face_regions(id.neutral, ibug68, ro);
  FaceRendererOptions fo;
  fo.subdivision_level = level;
  fo.max_auto_level = cmd.max_level;
  cmd.surface.apply(fo);
  fo.uv_materials = id.uv_materials;
  fo.landmark_vertices = ibug68;
  fo.synthesis.tension = apply_overrides(id.tension, overrides);
  const FaceRenderer renderer(id.neutral, id.maps, fo);
  const Environment env = load_environment(env_path, cmd.env_strength, cmd.env_rotation);

  std::vector<VisibilityCase> frames;
  const VectorXf beta = VectorXf::Zero(model.identity_count());
  for (const Case& c : cases) frames.push_back({c.name, model.apply_to(id.neutral.positions, beta, c.psi)});
  WrinkleVisibilityOptions vo;
  vo.view.width = vo.view.height = cmd.size;
  vo.view.fov_x_deg = cmd.fov;
  vo.view.fill = cmd.fill;
  vo.render.min_samples = cmd.min_spp;
  vo.render.max_samples = cmd.spp;
  vo.render.noise_target = cmd.noise;
  vo.render.max_bounces = cmd.bounces;
  vo.render.seed = cmd.seed;
  vo.metric.highpass_sigma = cmd.sigma;
  vo.groups = cmd.groups;
  const auto t0 = std::chrono::steady_clock::now();
  vo.progress = [&](std::size_t k) {
    if (cmd.quiet) return;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cerr << "eval wrinkles: " << (k + 1) << "/" << frames.size() << " " << frames[k].name << " (" << std::fixed
              << std::setprecision(1) << s << " s)\n";
  };
  const std::vector<CaseVisibility> result = measure_wrinkle_visibility(renderer, regions, env, frames, vo);

  // --- report ---
  const double sigma = cmd.sigma > 0 ? cmd.sigma : std::max(0.5, cmd.size / 128.0);
  json j;
  j["furrow_wrinkle_visibility"] = 1;
  j["identity"] = {{"name", id.name}, {"dir", fs::absolute(cmd.identity).lexically_normal().string()}};
  j["tension"] = json::parse(tension_record_json(id.has_tension ? &id.tension : nullptr, fo.synthesis.tension, overrides.keys()));
  j["render"] = {{"size", cmd.size},      {"max_samples", cmd.spp}, {"min_samples", cmd.min_spp},
                 {"noise_target", cmd.noise}, {"bounces", cmd.bounces}, {"seeds", {cmd.seed, cmd.seed + 1}},
                 {"environment", env_path.string()}, {"fov_x_deg", cmd.fov}, {"fill", cmd.fill},
                 {"subdivision_level", result.empty() ? renderer.subdivision_level() : result.front().subdivision_level},
                 {"bump", cmd.surface.bump}, {"meso", cmd.surface.meso_record(cmd.surface.bump && cmd.surface.meso && cmd.surface.meso_depth > 0)}};
  if (cmd.surface.bump && level < 0) j["render"]["pixels_per_edge"] = cmd.surface.pixels_per_edge;
  j["metric"] = {{"definition", "RMS(with - without) / RMS(without - without at the second seed), 8-bit sRGB, over the "
                                "region's skin pixels; high-passed: each difference minus its Gaussian blur"},
                 {"highpass_sigma_px", sigma}};
  json rows = json::array();
  for (const CaseVisibility& c : result) {
    json g = json::object();
    for (const GroupVisibility& v : c.groups) {
      const Visibility& x = v.visibility;
      g[v.group] = {{"pixels", x.pixels},       {"plain", x.plain()},          {"highpassed", x.highpassed()},
                    {"signal_rms", x.signal_rms}, {"noise_rms", x.noise_rms}, {"signal_hp_rms", x.signal_hp_rms},
                    {"noise_hp_rms", x.noise_hp_rms}};
    }
    rows.push_back({{"case", c.name}, {"groups", g}});
  }
  j["cases"] = rows;
  if (!cmd.images.empty()) {
    StagedDir images(cmd.images, cmd.force);
    for (const CaseVisibility& c : result) {
      write_image(images.path() / (c.name + ".with.png"), c.with, Overwrite::forbid);
      write_image(images.path() / (c.name + ".without.png"), c.without, Overwrite::forbid);
      write_image(images.path() / (c.name + ".without_seed2.png"), c.without_other_seed, Overwrite::forbid);
    }
    images.commit();
  }
  write_file_atomically(cmd.output, overwrite_flag(cmd.force), [&](std::ostream& o) { o << j.dump(1) << "\n"; });

  // a table: plain / high-passed per case and group
  std::vector<std::string> groups = cmd.groups.empty() ? face_region_groups() : cmd.groups;
  std::cout << std::left << std::setw(14) << "case";
  for (const std::string& g : groups) std::cout << std::setw(15) << g;
  std::cout << "\n";
  for (const CaseVisibility& c : result) {
    std::cout << std::setw(14) << c.name;
    for (const GroupVisibility& v : c.groups) {
      char cell[32];
      std::snprintf(cell, sizeof cell, "%.2f / %.2f", v.visibility.plain(), v.visibility.highpassed());
      std::cout << std::setw(15) << cell;
    }
    std::cout << "\n";
  }
  std::cout << "(visibility plain / high-passed; wrote " << cmd.output << ")\n";
}

}  // namespace

void add_eval_wrinkles_command(CLI::App& eval) {
  auto cmd = std::make_shared<WrinklesCommand>();
  CLI::App* w = eval.add_subcommand(
      "wrinkles", "Visibility of an identity's wrinkles in its renders per face region, over the render's own noise");
  w->add_option("--identity", cmd->identity, "Identity directory with wrinkle maps")->required();
  w->add_option("--model", cmd->model, "Face model whose expression offsets pose the identity (its topology)")->required();
  w->add_option("--landmarks", cmd->landmarks, "JSON with idx_to_landmark_verts (default: MODEL/vertex_indices.json)");
  w->add_option("--expressions", cmd->cases,
                "Cases NAME=SHAPE+SHAPE (default: raise, frown, squint, blink and smile, both sides)");
  w->add_option("--weights", cmd->weights, "Expression weights of each case (default 1 0.5)");
  w->add_option("--groups", cmd->groups, "Region groups to report (default: all; docs/regions.md)");
  w->add_option("--size", cmd->size, "Image width and height, pixels")->capture_default_str();
  w->add_option("--spp", cmd->spp, "Maximum samples per pixel")->capture_default_str();
  w->add_option("--min-spp", cmd->min_spp, "Samples per pixel before the noise is judged")->capture_default_str();
  w->add_option("--noise", cmd->noise, "Per-pixel noise target (0 = always --spp)")->capture_default_str();
  w->add_option("--bounces", cmd->bounces, "Maximum bounces")->capture_default_str();
  w->add_option("--env", cmd->env, "Environment: a name in " + std::string(kStudiolights) + " or an .exr/.hdr path")
      ->capture_default_str();
  w->add_option("--env-rotation", cmd->env_rotation, "Environment rotation about +Y, degrees")->capture_default_str();
  w->add_option("--env-strength", cmd->env_strength, "Environment strength")->capture_default_str();
  w->add_option("--fov", cmd->fov, "Horizontal field of view, degrees")->capture_default_str();
  w->add_option("--fill", cmd->fill, "Share of the image the landmarks' box spans")->capture_default_str();
  w->add_option("--subdivision", cmd->subdivision, "Catmull-Clark level or 'auto'")->capture_default_str();
  w->add_option("--max-level", cmd->max_level, "Cap of the automatic level")->capture_default_str();
  cmd->surface.add_to(*w);
  w->add_option("--seed", cmd->seed, "First seed (the noise is the difference of seeds SEED and SEED + 1)")->capture_default_str();
  w->add_option("--highpass-sigma", cmd->sigma, "High-pass Gaussian sigma in pixels (default: size / 128)");
  cmd->tension.add_to(*w, TensionFlags::Defaults::identity);
  w->add_option("-o,--output", cmd->output, "Report JSON")->required();
  w->add_option("--images", cmd->images, "Also write each case's three renders (PNG) into this folder");
  w->add_flag("--force", cmd->force, "Overwrite outputs that exist");
  w->add_flag("--quiet", cmd->quiet, "No progress lines");
  w->callback([cmd] { run_wrinkles(*cmd); });
}

}  // namespace furrow::cli
