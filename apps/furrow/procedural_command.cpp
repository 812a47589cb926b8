// furrow make-expression-maps: procedural expression textures (furrows from the deformation) for an
// identity without expression scans, written as an expression list for build-maps (docs/procedural.md).
#include "commands.h"
#include "common.h"

#include <furrow/core/error.h>
#include <furrow/io/expression_set.h>
#include <furrow/io/face_model_io.h>
#include <furrow/io/identity.h>
#include <furrow/io/image_io.h>
#include <furrow/io/obj.h>
#include <furrow/io/vertex_mask.h>
#include <furrow/model/face_model.h>
#include <furrow/texture/furrows.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>

namespace furrow::cli {
namespace fs = std::filesystem;

namespace {

struct ProceduralCommand {
  std::string identity, model, output, landmarks;
  bool no_regions = false;
  std::vector<std::string> expressions;
  FurrowOptions furrows;
  Index gutter = 4;
  bool fields = false, force = false, quiet = false;
};

std::string stem_of(const std::string& name) {
  std::string s;
  for (char c : name) {
    if (c == '+') {
      s += "_and_";
    } else {
      s += (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.') ? c : '_';
    }
  }
  return s;
}

// Furrow direction as a colour: hue = angle (mod 180 degrees), value = 1 where there are furrows.
ImageF orientation_picture(const FurrowMaps& f) {
  ImageF img(f.orientation.height, f.orientation.width, 3, ColorSpace::srgb, 0.0f);
  for (std::size_t i = 0; i < static_cast<std::size_t>(img.width) * img.height; ++i) {
    const float ox = f.orientation.pixels[2 * i], oy = f.orientation.pixels[2 * i + 1];
    if (ox == 0 && oy == 0) continue;
    double angle = std::atan2(-oy, ox);  // y down in texels: up is positive
    if (angle < 0) angle += M_PI;
    const double h = 6.0 * angle / M_PI;  // [0, 6): hue over 180 degrees
    const int sector = static_cast<int>(h) % 6;
    const float t = static_cast<float>(h - std::floor(h));
    const float rgb[6][3] = {{1, t, 0}, {1 - t, 1, 0}, {0, 1, t}, {0, 1 - t, 1}, {t, 0, 1}, {1, 0, 1 - t}};
    for (int c = 0; c < 3; ++c) img.pixels[3 * i + c] = rgb[sector][c];
  }
  return img;
}

void run(const ProceduralCommand& cmd) {
  require(!cmd.expressions.empty(), "--expressions needs at least one expression name");
  require(cmd.gutter >= 0 && cmd.gutter <= 64, "--gutter must be 0 to 64");
  FurrowOptions options = cmd.furrows;
  options.texels.gutter = cmd.gutter;
  validate(options);
  prepare_output_dir(cmd.output, cmd.force);
  const Identity id = load_identity(cmd.identity);
  const FaceModel model = read_face_model(cmd.model);
  if (model.vertex_count() != id.neutral.vertex_count()) {
    throw InvalidInput("the model " + cmd.model + " has " + std::to_string(model.vertex_count()) +
                       " vertices; the identity's neutral mesh has " + std::to_string(id.neutral.vertex_count()) +
                       " (the identity must be in the model's topology: fit it first)");
  }
  options.texels.materials = id.uv_materials;
  // Every name is checked before anything is computed or written.
  std::vector<std::string> names;
  std::vector<VectorXf> weights;
  std::map<std::string, std::string> stems;
  std::vector<std::string> list = cmd.expressions;
  if (list.size() == 1 && list[0] == "all") list = model.expression_names();
  for (const std::string& e : list) {
    weights.push_back(expression_weights(model, e));
    const auto [it, fresh] = stems.emplace(stem_of(e), e);
    if (!fresh) throw InvalidInput("expressions '" + it->second + "' and '" + e + "' are listed twice");
    names.push_back(e);
  }

  // The face regions, from the model's landmark vertices (docs/regions.md).
  FaceRegions regions;
  std::string regions_source = "none (--no-regions): the skin and microrelief profiles everywhere";
  if (!cmd.no_regions) {
    const fs::path lm = cmd.landmarks.empty() ? fs::path(cmd.model) / "vertex_indices.json" : fs::path(cmd.landmarks);
    if (!fs::exists(lm)) {
      throw InvalidInput("the face regions need the model's 68 landmark vertices: " + lm.string() +
                         " does not exist (give --landmarks FILE, or --no-regions)");
    }
    const std::vector<Index> ibug68 = read_vertex_mask(lm, "idx_to_landmark_verts");
    FaceRegionOptions ro;
    ro.materials = id.uv_materials;
    regions = face_regions(id.neutral, ibug68, ro);
    regions_source = lm.string();
  }
  const FurrowGenerator generator(id.neutral, id.maps.albedo_neutral, id.maps.displacement_neutral, options,
                                  cmd.no_regions ? nullptr : &regions);
  StagedDir out(cmd.output, cmd.force);
  ExpressionSet set;
  set.generated = true;
  set.albedo_linear = id.maps.albedo_neutral.color_space == ColorSpace::linear;
  const PixelFormat af = id.albedo_format == PixelFormat::uint16 ? PixelFormat::uint16 : PixelFormat::uint8;
  const VectorXf no_identity = VectorXf::Zero(model.identity_count());
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t k = 0; k < names.size(); ++k) {
    // The identity's neutral moved by the model's expression deltas.
    Mesh mesh = id.neutral;
    mesh.positions = model.apply_to(id.neutral.positions, no_identity, weights[k]);
    const std::string stem = stem_of(names[k]);
    const FurrowMaps f = generator.generate(mesh.positions, k);
    write_obj(out.path() / (stem + ".obj"), mesh);
    const std::string albedo = stem + ".albedo" + (set.albedo_linear ? ".exr" : ".png");
    write_image(out.path() / albedo, f.albedo, set.albedo_linear ? PixelFormat::float32 : af);
    write_image(out.path() / (stem + ".displacement.exr"), f.displacement, PixelFormat::float32);
    if (cmd.fields) {
      write_image(out.path() / (stem + ".furrow_height.exr"), f.height, PixelFormat::float32);
      write_image(out.path() / (stem + ".strain.exr"), f.strain, PixelFormat::float32);
      write_image(out.path() / (stem + ".stretch.exr"), f.stretch, PixelFormat::float32);
      write_image(out.path() / (stem + ".orientation.png"), orientation_picture(f), PixelFormat::uint8);
    }
    ExpressionScan e;
    e.name = names[k];
    e.mesh = stem + ".obj";
    e.albedo = albedo;
    e.displacement = stem + ".displacement.exr";
    set.expressions.push_back(e);
    if (!cmd.quiet) {
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::cerr << "make-expression-maps: " << (k + 1) << "/" << names.size() << " " << names[k] << " (" << std::fixed
                << std::setprecision(1) << secs << " s)\n";
    }
  }
  write_expression_set(out.path() / "expressions.json", set);
  {
    nlohmann::json profiles = nlohmann::json::array();
    for (const FurrowProfile& p : options.profiles) {
      auto range = [](const SeverityRange& r) { return nlohmann::json::array({r.young, r.deep}); };
      profiles.push_back({{"region", p.region}, {"fold", p.fold}, {"spacing_mm", p.spacing_mm}, {"width_mm", range(p.width_mm)},
                          {"depth_mm", range(p.depth_mm)}, {"coverage", range(p.coverage)}, {"onset", range(p.onset)},
                          {"full_strain", p.full_strain}, {"darkening", range(p.darkening)}, {"elongation", p.elongation},
                          {"undulation", p.undulation}, {"unfold_mm", p.unfold_mm},
                          {"driver", p.driver == FurrowDriver::stretch ? "stretch" : "compression"},
                          {"overlay", p.overlay}});
    }
    const nlohmann::json j = {
        {"furrow_procedural_furrows", 1},
        {"generated", "procedural creases (GENERATED, not scanned): docs/procedural.md"},
        {"identity", fs::absolute(cmd.identity).lexically_normal().string()},
        {"model", fs::absolute(cmd.model).lexically_normal().string()},
        {"regions", regions_source},
        {"severity", options.severity},
        {"seed", options.seed},
        {"units_per_mm", options.units_per_mm},
        {"window_spacings", options.window_spacings},
        {"neutral_modulation", options.neutral_modulation},
        {"stretch", {{"full", options.stretch_full}, {"smoothing", options.stretch_smoothing},
                     {"lightening", options.stretch_lightening}, {"blur_mm", options.stretch_blur_mm}}},
        {"profiles", profiles},
        {"expressions", names}};
    write_file_atomically(out.path() / "furrows.json", Overwrite::forbid, [&](std::ostream& o) { o << j.dump(1) << "\n"; });
  }
  out.commit();
  std::cout << "wrote procedural furrow textures for " << names.size() << " expressions (generated, not scanned) and "
            << (fs::path(cmd.output) / "expressions.json").string() << "\n";
}

}  // namespace

void add_procedural_command(CLI::App& app) {
  auto cmd = std::make_shared<ProceduralCommand>();
  CLI::App* sub = app.add_subcommand(
      "make-expression-maps",
      "Procedural furrow textures per model expression for an identity without expression scans (for build-maps)");
  sub->add_option("--identity", cmd->identity, "Identity directory (neutral mesh in the model's topology, neutral maps)")
      ->required();
  sub->add_option("--model", cmd->model, "Face model whose expression shapes move the identity (ICT-FaceKit folder, glTF)")
      ->required();
  sub->add_option("--expressions", cmd->expressions,
                  "Model expression names; A+B applies shapes together (browDown_L+browDown_R); 'all' = every shape")
      ->required();
  sub->add_option("-o,--output", cmd->output, "Folder to create: meshes, textures and expressions.json")->required();
  FurrowOptions& o = cmd->furrows;
  sub->add_option("--units-per-mm", o.units_per_mm, "Mesh units per millimetre (default 0.1: centimetres, ICT-FaceKit)");
  sub->add_option("--seed", o.seed, "Seed of the furrow pattern (default 0); the identity's own detail also varies it");
  sub->add_option("--severity", o.severity,
                  "0 (young skin: few shallow lines) to 1 (deep wrinkles); default 0.5 (docs/procedural.md#severity)");
  sub->add_option("--landmarks", cmd->landmarks,
                  "JSON with idx_to_landmark_verts for the face regions (default: MODEL/vertex_indices.json)");
  sub->add_flag("--no-regions", cmd->no_regions, "No face regions: the skin and microrelief profiles everywhere");
  sub->add_option("--neutral-modulation", o.neutral_modulation,
                  "How much the neutral displacement's detail modulates the crease depth (default 0.3)");
  sub->add_option("--gutter", cmd->gutter, "Gutter texels around the UV islands (default 4)");
  sub->add_flag("--fields", cmd->fields, "Also write each expression's furrow height, strain and orientation picture");
  sub->add_flag("--force", cmd->force, "Replace the output folder if it exists");
  sub->add_flag("--quiet", cmd->quiet, "No progress lines");
  sub->callback([cmd] { run(*cmd); });
}

}  // namespace furrow::cli
