// furrow build-maps, furrow graft, furrow viz maps: how an identity's wrinkle maps come to exist.
#include "commands.h"
#include "common.h"

#include <furrow/core/color.h>
#include <furrow/core/error.h>
#include <furrow/eval/ced_plot.h>
#include <furrow/geometry/tension_calibration.h>
#include <furrow/io/expression_set.h>
#include <furrow/io/gltf.h>
#include <furrow/io/identity.h>
#include <furrow/io/image_io.h>
#include <furrow/render/contact_sheet.h>
#include <furrow/texture/fixtures.h>
#include <furrow/texture/graft.h>
#include <furrow/texture/texel_map.h>
#include <furrow/texture/wrinkle_map_builder.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>

namespace furrow::cli {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The neutral and UV mesh paths of an identity directory, resolved, as its manifest names them.
struct IdentityPaths {
  fs::path neutral_mesh, uv_mesh;
};

IdentityPaths identity_paths(const fs::path& dir) {
  const fs::path manifest = dir / "identity.json";
  std::ifstream in(manifest, std::ios::binary);
  if (!in) throw IoError("cannot open " + manifest.string() + ": an identity directory needs an identity.json");
  std::ostringstream text;
  text << in.rdbuf();
  const IdentityManifest m = parse_identity_manifest(text.str(), manifest.string());
  auto resolve = [&](const std::string& p) {
    const fs::path path(p);
    return fs::absolute(path.is_absolute() ? path : dir / path).lexically_normal();
  };
  return {resolve(m.neutral_mesh), resolve(m.uv_mesh.empty() ? m.neutral_mesh : m.uv_mesh)};
}

// A file-name-safe version of an expression name.
std::string file_stem(const std::string& name) {
  std::string s;
  for (char c : name) s += (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.') ? c : '_';
  return s;
}

// The calibration's record in the manifest (its quantiles go to tension_calibration.json).
json calibration_json(const TensionCalibration& c, bool used, double strength) {
  json expressions = json::array();
  for (const ExpressionTensionStatistics& e : c.expressions) {
    expressions.push_back({{"name", e.name},
                           {"compressed_vertices", e.compressed_vertices},
                           {"stretched_vertices", e.stretched_vertices},
                           {"compress_percentile", e.compress_percentile},
                           {"stretch_percentile", e.stretch_percentile},
                           {"max_compress", e.max_compress},
                           {"max_stretch", e.max_stretch},
                           {"counted", e.counted}});
  }
  return {{"rule", "strength = target_weight / median over the expressions of the percentile of the merged compression "
                   "over the vertices each compresses (docs/maps.md#calibration)"},
          {"percentile", c.percentile},
          {"target_weight", c.target_weight},
          {"reference_tension", c.reference_tension},
          {"calibrated_strength", c.strength},
          {"fallback", c.fallback},
          {"strength", strength},
          {"strength_source", used ? "calibrated" : "given (--strength)"},
          {"counted_vertices", c.counted_vertices},
          {"expressions", expressions},
          {"quantiles", "tension_calibration.json"},
          {"picture", "tension_calibration.png"}};
}

// A legend label: "browDown_L+browDown_R" -> "browDown" (both sides named once).
std::string short_label(const std::string& name) {
  std::vector<std::string> parts;
  std::stringstream in(name);
  for (std::string p; std::getline(in, p, '+');) {
    if (p.size() > 2 && (p.substr(p.size() - 2) == "_L" || p.substr(p.size() - 2) == "_R")) p = p.substr(0, p.size() - 2);
    if (std::find(parts.begin(), parts.end(), p) == parts.end()) parts.push_back(p);
  }
  std::string out;
  for (const std::string& p : parts) out += (out.empty() ? "" : "+") + p;
  return out;
}

// Cumulative histograms of each expression's compression, as the calibration reads them.
Image8 calibration_picture(const TensionCalibration& c, double strength) {
  std::vector<CedCurve> curves;
  double hi = 0;
  for (const ExpressionTensionStatistics& e : c.expressions) {
    if (e.compress_quantiles.empty()) continue;
    curves.push_back({short_label(e.name), e.compress_quantiles});
    hi = std::max(hi, e.compress_quantiles[99]);
  }
  if (curves.empty()) curves.push_back({"(no compression)", {0.0}});
  CedPlotOptions o;
  o.width = 720;
  o.max_error = hi > 0 ? std::ceil(hi * 50.0) / 50.0 : 0.1;
  o.percent = false;
  std::ostringstream x;
  x << std::setprecision(3) << "COMPRESSION M: S = " << strength << ", P" << c.percentile << " MEDIAN " << c.reference_tension;
  o.x_label = x.str();
  o.y_label = "COMPRESSED VERTICES";
  return plot_ced(curves, o);
}

// Positions of one expression scan, checked against the neutral's topology.
MatrixX3fR expression_positions(const ExpressionScan& e, const Mesh& neutral) {
  const std::string ext = extension_of(e.mesh);
  Mesh m;
  MatrixX3fR p;
  if (!e.target.empty()) {
    require(ext == ".glb" || ext == ".gltf", "expression " + e.name + ": 'target' needs a glTF mesh; " +
                                                 e.mesh.string() + " is not one");
    const GltfMesh g = read_gltf(e.mesh);
    VectorXf w = VectorXf::Zero(static_cast<Eigen::Index>(g.targets.size()));
    w[find_morph_target(g, e.target)] = 1.0f;
    p = morph_positions(g, w);
    m = g.mesh;
  } else {
    m = read_mesh(e.mesh);
    p = m.positions;
  }
  if (m.vertex_count() != neutral.vertex_count()) {
    throw InvalidInput("expression " + e.name + ": " + e.mesh.string() + " has " + std::to_string(m.vertex_count()) +
                       " vertices; the identity's neutral mesh has " + std::to_string(neutral.vertex_count()) +
                       " (expression scans must be registered to the identity's topology)");
  }
  require_same_faces(neutral, m, "the identity's neutral mesh", "expression " + e.name + " (" + e.mesh.string() + ")");
  return p;
}

void check_texture(const fs::path& path, const ImageF& neutral, const std::string& what, bool colour) {
  const ImageInfo info = read_image_info(path);
  if (info.width != neutral.width || info.height != neutral.height) {
    throw InvalidInput(what + " " + path.string() + " is " + std::to_string(info.width) + " x " +
                       std::to_string(info.height) + "; the identity's neutral map is " + std::to_string(neutral.width) +
                       " x " + std::to_string(neutral.height) + " (all textures share the UV layout and size)");
  }
  if (colour && info.channels != neutral.channels) {
    throw InvalidInput(what + " " + path.string() + " has " + std::to_string(info.channels) + " channels; the neutral albedo has " +
                       std::to_string(neutral.channels));
  }
}

// --- furrow build-maps ---

struct BuildMapsCommand {
  std::string neutral, expressions, output, name;
  TensionFlags tension;
  TensionCalibrationOptions calibration;
  double temperature = std::nan(""), neutral_score = 0.02;  // NaN: the aggregation's default T
  std::string aggregation = "furrow";
  Index gutter = 4;
  bool no_weight_maps = false, copy_meshes = false, force = false, quiet = false;
};

void run_build_maps(const BuildMapsCommand& cmd) {
  require(cmd.gutter >= 0 && cmd.gutter <= 64, "--gutter must be 0 to 64");
  WrinkleMapOptions options;
  options.tension = cmd.tension.to_options();
  if (cmd.aggregation == "paper") {
    options.aggregation = WrinkleAggregation::paper;
    if (!std::isnan(cmd.temperature)) options.paper_temperature = cmd.temperature;
  } else {
    require(cmd.aggregation == "furrow", "--aggregation " + cmd.aggregation + ": expected furrow or paper");
    if (!std::isnan(cmd.temperature)) options.temperature = cmd.temperature;
  }
  options.neutral_score = cmd.neutral_score;
  options.keep_weights = !cmd.no_weight_maps;
  validate(options);
  validate(cmd.calibration);
  prepare_output_dir(cmd.output, cmd.force);
  const Identity id = load_identity(cmd.neutral);
  const IdentityPaths paths = identity_paths(cmd.neutral);
  if (cmd.copy_meshes) {
    for (const fs::path& mesh : {paths.neutral_mesh, paths.uv_mesh}) {
      const std::string ext = extension_of(mesh.string());
      require(ext == ".obj" || ext == ".glb",
              "--copy-meshes copies one file per mesh; " + mesh.string() +
                  " is not .obj or .glb (a .gltf may keep its buffers in other files)");
    }
  }
  const ExpressionSet set = load_expression_set(cmd.expressions);
  options.texels.gutter = cmd.gutter;
  options.texels.materials = id.uv_materials;

  // Everything is checked before any work: file names, meshes (topology) and texture headers (sizes).
  std::map<std::string, std::string> stems;
  for (const ExpressionScan& e : set.expressions) {
    const auto [it, fresh] = stems.emplace(file_stem(e.name), e.name);
    if (!fresh) {
      throw InvalidInput("expressions " + it->second + " and " + e.name + " map to the same file name " + it->first +
                         "; rename one");
    }
  }
  std::vector<MatrixX3fR> meshes;
  for (const ExpressionScan& e : set.expressions) {
    meshes.push_back(expression_positions(e, id.neutral));
    if (!e.albedo.empty()) check_texture(e.albedo, id.maps.albedo_neutral, "expression " + e.name + " albedo", true);
    if (!e.displacement.empty()) {
      check_texture(e.displacement, id.maps.displacement_neutral, "expression " + e.name + " displacement", false);
    }
  }

  // The strength: calibrated from these expressions unless given (docs/maps.md#calibration).
  TensionCalibrationOptions co = cmd.calibration;
  co.vertices = material_vertices(id.neutral, id.uv_materials);
  std::vector<std::string> names;
  for (const ExpressionScan& e : set.expressions) names.push_back(e.name);
  const TensionCalibration calibration = calibrate_tension(id.neutral, names, meshes, options.tension, co);
  const bool calibrated = !cmd.tension.strength.has_value();
  if (calibrated) options.tension.strength = calibration.strength;

  StagedDir out(cmd.output, cmd.force);
  WrinkleMapBuilder builder(id.neutral, id.maps.albedo_neutral, id.maps.displacement_neutral, options);
  const ColorSpace neutral_space = id.maps.albedo_neutral.color_space;
  const ColorSpace file_space = set.albedo_linear ? ColorSpace::linear : ColorSpace::srgb;
  json expressions = json::array();
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t k = 0; k < set.expressions.size(); ++k) {
    const ExpressionScan& e = set.expressions[k];
    ImageF albedo, disp;
    if (!e.albedo.empty()) {
      albedo = read_image(e.albedo, file_space);
      if (file_space != neutral_space) albedo = neutral_space == ColorSpace::srgb ? to_srgb(albedo) : to_linear(albedo);
    }
    if (!e.displacement.empty()) {
      const ImageF raw = read_image(e.displacement, ColorSpace::data);
      disp = ImageF(raw.height, raw.width, 1, ColorSpace::data);
      for (std::size_t p = 0; p < disp.pixels.size(); ++p) {
        disp.pixels[p] = static_cast<float>((double(raw.pixels[p * raw.channels]) - set.displacement_mid_level) *
                                            set.displacement_scale);
      }
    }
    const ExpressionSummary s = builder.add(e.name, meshes[k], albedo, disp);
    json j = {{"name", e.name},
              {"mesh", fs::absolute(e.mesh).lexically_normal().string()},
              {"albedo", e.albedo.empty() ? "" : fs::absolute(e.albedo).lexically_normal().string()},
              {"displacement", e.displacement.empty() ? "" : fs::absolute(e.displacement).lexically_normal().string()},
              {"compressed_vertices", s.compressed_vertices},
              {"expanded_vertices", s.expanded_vertices},
              {"max_w_compress", s.max_compress},
              {"max_w_stretch", s.max_expand}};
    if (!e.target.empty()) j["target"] = e.target;
    if (s.compressed_vertices == 0 && s.expanded_vertices == 0) {
      std::cerr << "build-maps: warning: expression " << e.name << " has no tension against the neutral; it takes no part\n";
    }
    expressions.push_back(std::move(j));
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!cmd.quiet) {
      std::cerr << "build-maps: " << (k + 1) << "/" << set.expressions.size() << " " << e.name << " (" << std::fixed
                << std::setprecision(1) << secs << " s)\n";
    }
  }

  Identity built;
  built.name = cmd.name.empty() ? fs::path(cmd.output).filename().string() : cmd.name;
  built.neutral = id.neutral;
  built.maps = builder.finish();
  built.uv_materials = id.uv_materials;
  // The wrinkle maps are the expressions' textures blended: scanned, or generated by furrow
  // (make-expression-maps' procedural creases; make-fixture-expressions on a fixture identity: fixtures).
  built.neutral_origin = id.neutral_origin;
  built.wrinkle_origin = !set.generated                          ? MapOrigin::scanned
                         : id.neutral_origin == MapOrigin::fixture ? MapOrigin::fixture
                                                                   : MapOrigin::generated;
  built.displacement_units = id.displacement_units;
  built.albedo_format = id.albedo_format == PixelFormat::uint16 ? PixelFormat::uint16 : PixelFormat::uint8;
  built.has_tension = true;
  built.tension = options.tension;
  built.tension_calibration = calibration_json(calibration, calibrated, options.tension.strength).dump();
  {
    json quantiles = json::array();
    for (const ExpressionTensionStatistics& e : calibration.expressions) {
      quantiles.push_back({{"name", e.name}, {"compress", e.compress_quantiles}, {"stretch", e.stretch_quantiles}});
    }
    const json q = {{"furrow_tension_calibration", 1},
                    {"about", "quantiles 0, 1, ..., 100 % of the merged compression m (over the compressed vertices of the "
                              "maps' faces) and of -m (over the stretched ones), per expression, at strength 1"},
                    {"expressions", quantiles}};
    write_file_atomically(out.path() / "tension_calibration.json", Overwrite::forbid,
                          [&](std::ostream& o) { o << q.dump(1) << "\n"; });
    write_image(out.path() / "tension_calibration.png", calibration_picture(calibration, options.tension.strength),
                Overwrite::forbid);
  }

  json weight_files = json::object();
  float view_scale = 0;
  for (const auto& e : expressions) {
    view_scale = std::max({view_scale, e["max_w_compress"].get<float>(), e["max_w_stretch"].get<float>()});
  }
  if (!(view_scale > 0)) view_scale = 1.0f;
  if (options.keep_weights) {
    fs::create_directories(out.path() / "weights");
    fs::create_directories(out.path() / "tension");
    auto write_weights = [&](const ExpressionWeightMaps& w) {
      const std::string stem = file_stem(w.name);
      write_image(out.path() / "weights" / (stem + ".compress.png"), w.compress, PixelFormat::uint16, Overwrite::forbid);
      write_image(out.path() / "weights" / (stem + ".expand.png"), w.expand, PixelFormat::uint16, Overwrite::forbid);
      weight_files[w.name] = {{"compress", "weights/" + stem + ".compress.png"},
                              {"expand", "weights/" + stem + ".expand.png"},
                              {"tension", "tension/" + stem + ".png"}};
      // Red = the baked compression weight, green = expansion (the paper's Figure 3 colours), full
      // colour at the largest weight of any expression, so the pictures compare across expressions.
      write_image(out.path() / "tension" / (stem + ".png"), signed_view(w.tension, view_scale), Overwrite::forbid);
    };
    for (Index j = 0; j < builder.expression_count(); ++j) write_weights(builder.weight_maps(j));
    const ExpressionWeightMaps n = builder.neutral_weight_maps();
    write_image(out.path() / "weights" / "(neutral).compress.png", n.compress, PixelFormat::uint16, Overwrite::forbid);
    write_image(out.path() / "weights" / "(neutral).expand.png", n.expand, PixelFormat::uint16, Overwrite::forbid);
    weight_files["(neutral)"] = {{"compress", "weights/(neutral).compress.png"},
                                 {"expand", "weights/(neutral).expand.png"}};
  }
  json prov = {{"made_by", "furrow build-maps"},
               {"neutral_identity", fs::absolute(cmd.neutral).lexically_normal().string()},
               {"expression_list", fs::absolute(cmd.expressions).lexically_normal().string()},
               {"generated_textures", set.generated},
               {"aggregation", cmd.aggregation},
               {"temperature", options.aggregation == WrinkleAggregation::paper ? options.paper_temperature : options.temperature},
               {"neutral_score", options.aggregation == WrinkleAggregation::paper ? nlohmann::json(nullptr) : nlohmann::json(options.neutral_score)},
               {"gutter", options.texels.gutter},
               {"tension", json::parse(tension_settings_json(options.tension))},
               {"expressions", expressions},
               {"weight_maps", weight_files},
               {"tension_view_scale", view_scale}};
  built.provenance = prov.dump();
  if (cmd.copy_meshes) {
    // The meshes inside the new directory (named relatively by write_identity): it stands alone.
    const auto copy = [&](const fs::path& from, const std::string& stem) {
      const fs::path to = out.path() / (stem + extension_of(from.string()));
      std::error_code ec;
      fs::copy_file(from, to, ec);
      if (ec) throw IoError("cannot copy " + from.string() + " into " + cmd.output + ": " + ec.message());
      return to;
    };
    const fs::path neutral_copy = copy(paths.neutral_mesh, "neutral");
    const fs::path uv_copy = paths.uv_mesh != paths.neutral_mesh ? copy(paths.uv_mesh, "uv") : neutral_copy;
    write_identity(out.path(), built, neutral_copy, uv_copy, Overwrite::allow);
  } else {
    write_identity(out.path(), built, paths.neutral_mesh, paths.uv_mesh, Overwrite::allow);
  }
  out.commit();
  if (calibrated && calibration.fallback) {
    std::cerr << "build-maps: warning: no expression compresses " << co.min_vertices
              << " vertices of the maps' faces; strength 1 (the add-on's), not calibrated\n";
  }
  if (!cmd.quiet) {
    std::cerr << "build-maps: strength " << options.tension.strength
              << (calibrated ? (calibration.fallback ? " (fallback)" : " (calibrated)") : " (given)") << "; calibration: P"
              << co.percentile << " median " << calibration.reference_tension << " -> " << calibration.strength << "\n";
  }
  std::cout << "wrote identity " << built.name << " with wrinkle maps from " << set.expressions.size() << " expression"
            << (set.expressions.size() == 1 ? "" : "s") << (set.generated ? " (generated textures)" : "") << " to "
            << cmd.output << "\n";
}

// --- furrow graft ---

struct GraftCommand {
  std::vector<std::string> sources;
  std::string target, output, region, name;
  Index gutter = 4;
  bool force = false;
};

void run_graft(const GraftCommand& cmd) {
  require(!cmd.sources.empty(), "--sources needs at least one identity directory with wrinkle maps");
  prepare_output_dir(cmd.output, cmd.force);
  const Identity target = load_identity(cmd.target);
  const IdentityPaths paths = identity_paths(cmd.target);
  std::vector<Identity> sources;
  for (const std::string& s : cmd.sources) {
    sources.push_back(load_identity(s));
    if (!sources.back().has_wrinkle_maps) {
      throw InvalidInput("source " + s + " has only neutral maps; a graft source needs wrinkle maps (build them with build-maps)");
    }
  }
  GraftOptions options;
  std::string region_name;
  if (!cmd.region.empty()) {
    options.region = read_image(cmd.region, ColorSpace::data);
    if (options.region.channels > 1) {
      ImageF first(options.region.height, options.region.width, 1, ColorSpace::data);
      for (std::size_t p = 0; p < first.pixels.size(); ++p) first.pixels[p] = options.region.pixels[p * options.region.channels];
      options.region = std::move(first);
    }
    const ImageF& r = options.region;
    const ImageF& a = target.maps.albedo_neutral;
    if (r.width != a.width || r.height != a.height) {
      throw InvalidInput("region mask " + cmd.region + " is " + std::to_string(r.width) + " x " + std::to_string(r.height) +
                         "; the target's neutral albedo is " + std::to_string(a.width) + " x " + std::to_string(a.height));
    }
    for (std::size_t i = 0; i < r.pixels.size(); ++i) {
      if (!std::isfinite(r.pixels[i])) {
        throw InvalidInput("region mask " + cmd.region + " has a non-finite value at texel (x " +
                           std::to_string(i % static_cast<std::size_t>(r.width)) + ", y " +
                           std::to_string(i / static_cast<std::size_t>(r.width)) + ")");
      }
    }
    region_name = fs::absolute(cmd.region).lexically_normal().string();
  } else {
    // Default region: the texels inside the target's UV islands (its face material, where it has one).
    TexelMapOptions to;
    to.gutter = 0;
    to.materials = target.uv_materials;
    const TexelMap tm(target.neutral, target.maps.albedo_neutral.width, target.maps.albedo_neutral.height, to);
    options.region = ImageF(tm.height(), tm.width(), 1, ColorSpace::data, 0.0f);
    for (std::size_t i = 0; i < options.region.pixels.size(); ++i) {
      options.region.pixels[i] = tm.coverage()[i] == TexelMap::inside ? 1.0f : 0.0f;
    }
    region_name = "uv islands";
  }
  std::vector<GraftSource> candidates;
  for (std::size_t k = 0; k < sources.size(); ++k) candidates.push_back({sources[k].name, &sources[k].maps});
  const GraftChoice choice = choose_graft_source(target.maps.albedo_neutral, candidates, options);
  const Identity& src = sources[static_cast<std::size_t>(choice.source)];

  Identity out_id;
  out_id.name = cmd.name.empty() ? fs::path(cmd.output).filename().string() : cmd.name;
  out_id.neutral = target.neutral;
  out_id.maps = graft_wrinkle_maps(target.maps.albedo_neutral, target.maps.displacement_neutral, src.maps);
  out_id.uv_materials = target.uv_materials;
  out_id.neutral_origin = target.neutral_origin;  // the target's maps, with the source's wrinkle deltas
  out_id.wrinkle_origin = src.wrinkle_origin;
  out_id.displacement_units = target.displacement_units;
  out_id.albedo_format = target.albedo_format == PixelFormat::uint16 ? PixelFormat::uint16 : PixelFormat::uint8;
  // The maps are the source's deltas: they are weighted as the source's were built.
  out_id.has_tension = src.has_tension;
  out_id.tension = src.tension;
  out_id.tension_calibration = src.tension_calibration;
  json cands = json::array();
  for (std::size_t k = 0; k < sources.size(); ++k) {
    cands.push_back({{"name", sources[k].name},
                     {"dir", fs::absolute(cmd.sources[k]).lexically_normal().string()},
                     {"mse", choice.mse_per_source[k]}});
  }
  json prov = {{"made_by", "furrow graft"},
               {"target_identity", fs::absolute(cmd.target).lexically_normal().string()},
               {"source", src.name},
               {"source_dir", fs::absolute(cmd.sources[static_cast<std::size_t>(choice.source)]).lexically_normal().string()},
               {"mse", choice.mse},
               {"distance", "mean squared error of the neutral albedos in linear colour, per channel, over the region"},
               {"region", region_name},
               {"region_texels", choice.region_texels},
               {"candidates", cands},
               {"tension", src.has_tension ? "the source's recorded settings"
                                           : "none recorded by the source (add-on defaults apply)"}};
  out_id.provenance = prov.dump();
  StagedDir out(cmd.output, cmd.force);
  write_identity(out.path(), out_id, paths.neutral_mesh, paths.uv_mesh, Overwrite::allow);
  out.commit();
  std::cout << "grafted the wrinkles of " << src.name << " (neutral-albedo MSE " << std::setprecision(4) << choice.mse
            << " over " << choice.region_texels << " texels) onto " << target.name << ": " << cmd.output << "\n";
}

// --- furrow viz maps ---

struct VizMapsCommand {
  std::string identity, output;
  Index tile = 256;
  Index per_row = 8;
  bool force = false;
};

ImageF difference(const ImageF& a, const ImageF& b, Index channel) {
  ImageF d(a.height, a.width, 1, ColorSpace::data);
  const bool lin = a.color_space == ColorSpace::srgb;
  for (std::size_t p = 0; p < d.pixels.size(); ++p) {
    float x = a.pixels[p * a.channels + channel], y = b.pixels[p * b.channels + channel];
    if (lin) {
      x = srgb_to_linear(x);
      y = srgb_to_linear(y);
    }
    d.pixels[p] = y - x;
  }
  return d;
}

float max_abs(const ImageF& d) {
  float m = 0;
  for (float v : d.pixels) m = std::max(m, std::abs(v));
  return m > 0 ? m : 1.0f;
}

void run_viz_maps(const VizMapsCommand& cmd) {
  const std::string ext = extension_of(cmd.output);
  require(ext == ".png" || ext == ".jpg" || ext == ".tif" || ext == ".tiff", "-o must be an image (.png); got " + cmd.output);
  require(cmd.per_row >= 1 && cmd.per_row <= 64, "--per-row must be 1 to 64");
  check_output_path(cmd.output, overwrite_flag(cmd.force));
  const fs::path dir = cmd.identity;
  const Identity id = load_identity(dir);
  const WrinkleMaps& m = id.maps;
  std::vector<SheetRow> rows;
  float lo = m.displacement_neutral.pixels[0], hi = lo;
  for (const ImageF* d : {&m.displacement_neutral, &m.displacement_compressed, &m.displacement_expanded}) {
    for (float v : d->pixels) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  rows.push_back({"ALBEDO", {{"NEUTRAL", color_view(m.albedo_neutral)},
                             {"COMPRESSED", color_view(m.albedo_compressed)},
                             {"EXPANDED", color_view(m.albedo_expanded)}}});
  rows.push_back({"DISPLACEMENT", {{"NEUTRAL", grey_view(m.displacement_neutral, lo, hi)},
                                   {"COMPRESSED", grey_view(m.displacement_compressed, lo, hi)},
                                   {"EXPANDED", grey_view(m.displacement_expanded, lo, hi)}}});
  const ImageF dca = difference(m.albedo_neutral, m.albedo_compressed, 0), dea = difference(m.albedo_neutral, m.albedo_expanded, 0);
  const ImageF dcd = difference(m.displacement_neutral, m.displacement_compressed, 0);
  const ImageF ded = difference(m.displacement_neutral, m.displacement_expanded, 0);
  rows.push_back({"DELTAS", {{"C-N ALBEDO R", signed_view(dca, max_abs(dca))},
                             {"E-N ALBEDO R", signed_view(dea, max_abs(dea))},
                             {"C-N DISP", signed_view(dcd, max_abs(dcd))},
                             {"E-N DISP", signed_view(ded, max_abs(ded))}}});
  // What build-maps or graft recorded.
  if (!id.provenance.empty()) {
    const json prov = json::parse(id.provenance);
    if (prov.value("made_by", "") == "furrow build-maps" && prov.contains("weight_maps")) {
      SheetRow tension{"TENSION", {}}, compress{"W COMPRESS", {}}, expand{"W EXPAND", {}};
      for (const auto& e : prov["expressions"]) {
        const std::string name = e.value("name", "");
        if (!prov["weight_maps"].contains(name)) continue;
        const json& w = prov["weight_maps"][name];
        if (w.contains("tension")) tension.tiles.push_back({name, read_image8(dir / w["tension"].get<std::string>())});
        const ImageF wc = read_image(dir / w["compress"].get<std::string>(), ColorSpace::data);
        const ImageF we = read_image(dir / w["expand"].get<std::string>(), ColorSpace::data);
        compress.tiles.push_back({name, grey_view(wc, 0, 1)});
        expand.tiles.push_back({name, grey_view(we, 0, 1)});
      }
      for (SheetRow* r : {&tension, &compress, &expand}) {
        for (std::size_t k = 0; k < r->tiles.size(); k += static_cast<std::size_t>(cmd.per_row)) {
          SheetRow part{k == 0 ? r->title : "", {}};
          for (std::size_t t = k; t < std::min(r->tiles.size(), k + static_cast<std::size_t>(cmd.per_row)); ++t) {
            part.tiles.push_back(r->tiles[t]);
          }
          rows.push_back(std::move(part));
        }
      }
    } else if (prov.value("made_by", "") == "furrow graft") {
      SheetRow g{"GRAFT", {}};
      try {
        const Identity src = load_identity(prov.value("source_dir", ""));
        g.tiles.push_back({"SOURCE " + src.name, color_view(src.maps.albedo_neutral)});
        g.tiles.push_back({"SOURCE COMPRESSED", color_view(src.maps.albedo_compressed)});
      } catch (const std::exception& e) {
        std::cerr << "viz maps: the graft source is not readable (" << e.what() << "); showing the target only\n";
      }
      g.tiles.push_back({"TARGET BEFORE", color_view(m.albedo_neutral)});
      g.tiles.push_back({"TARGET AFTER", color_view(m.albedo_compressed)});
      rows.push_back(std::move(g));
    }
  }
  ContactSheetOptions o;
  o.tile = cmd.tile;
  write_image(cmd.output, make_contact_sheet(rows, o), overwrite_flag(cmd.force));
  std::cout << "wrote " << cmd.output << "\n";
}

// --- furrow make-fixture-expressions ---

struct FixtureExpressionsCommand {
  std::string identity, output;
  std::vector<std::string> meshes;
  bool force = false;
};

void run_fixture_expressions(const FixtureExpressionsCommand& cmd) {
  require(!cmd.meshes.empty(), "--meshes needs at least one expression mesh");
  prepare_output_dir(cmd.output, cmd.force);
  const Identity id = load_identity(cmd.identity);
  ExpressionSet set;
  set.generated = true;
  set.albedo_linear = id.maps.albedo_neutral.color_space == ColorSpace::linear;
  std::map<std::string, std::string> seen;
  for (const std::string& m : cmd.meshes) {
    ExpressionScan e;
    e.name = fs::path(m).stem().string();
    if (!seen.emplace(file_stem(e.name), m).second) throw InvalidInput("two meshes are named " + e.name + ": " + m);
    e.mesh = fs::absolute(m).lexically_normal();
    expression_positions(e, id.neutral);  // the topology must match before anything is written
    set.expressions.push_back(e);
  }
  StagedDir out(cmd.output, cmd.force);
  const PixelFormat af = id.albedo_format == PixelFormat::uint16 ? PixelFormat::uint16 : PixelFormat::uint8;
  for (std::size_t k = 0; k < set.expressions.size(); ++k) {
    ExpressionScan& e = set.expressions[k];
    std::string label;
    for (char c : e.name) label += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    const FixtureExpressionTextures f =
        make_fixture_expression(id.maps.albedo_neutral, id.maps.displacement_neutral, static_cast<Index>(k), label);
    const std::string stem = file_stem(e.name);
    write_image(out.path() / (stem + ".albedo" + (set.albedo_linear ? ".exr" : ".png")), f.albedo,
                set.albedo_linear ? PixelFormat::float32 : af, Overwrite::forbid);
    write_image(out.path() / (stem + ".displacement.exr"), f.displacement, PixelFormat::float32, Overwrite::forbid);
    e.albedo = stem + ".albedo" + (set.albedo_linear ? ".exr" : ".png");
    e.displacement = stem + ".displacement.exr";
  }
  write_expression_set(out.path() / "expressions.json", set);
  out.commit();
  std::cout << "wrote " << set.expressions.size() << " fixture expression texture pairs (labelled TEST patterns, not skin) and "
            << (fs::path(cmd.output) / "expressions.json").string() << "\n";
}

}  // namespace

void add_maps_commands(CLI::App& app) {
  {
    auto cmd = std::make_shared<FixtureExpressionsCommand>();
    CLI::App* sub = app.add_subcommand("make-fixture-expressions",
                                       "Labelled TEST textures (not skin) per expression mesh, and their expression list");
    sub->add_option("--identity", cmd->identity, "Identity directory whose neutral maps the textures start from")->required();
    sub->add_option("--meshes", cmd->meshes, "Expression meshes registered to the identity (.obj, .glb)")->required();
    sub->add_option("-o,--output", cmd->output, "Folder to create: textures and expressions.json")->required();
    sub->add_flag("--force", cmd->force, "Replace the output folder if it exists");
    sub->callback([cmd] { run_fixture_expressions(*cmd); });
  }
  {
    auto cmd = std::make_shared<BuildMapsCommand>();
    CLI::App* sub = app.add_subcommand("build-maps",
                                       "Aggregate an identity's expression scans into compressed and expanded wrinkle maps");
    sub->add_option("--neutral", cmd->neutral, "Identity directory with the neutral mesh and maps")->required();
    sub->add_option("--expressions", cmd->expressions, "Expression list (.json, docs/maps.md)")->required();
    sub->add_option("--aggregation", cmd->aggregation,
                    "furrow (default: logits c/T + ln c, the neutral a candidate of score s) or paper (the paper's "
                    "section 4.3 as written: softmax of c/T over every expression, no neutral; docs/maps.md#aggregation)")
        ->check(CLI::IsMember({"furrow", "paper"}));
    sub->add_option("--temperature", cmd->temperature, "Softmax temperature T in weight units (default 0.05; 1 with --aggregation paper)");
    sub->add_option("--neutral-score", cmd->neutral_score, "The neutral's score s (default 0.02; 0 = only where nothing compresses; furrow's aggregation only)");
    sub->add_option("--gutter", cmd->gutter, "Gutter texels around the UV islands (default 4)");
    sub->add_option("--name", cmd->name, "Identity name (default: the folder name)");
    sub->add_flag("--no-weight-maps", cmd->no_weight_maps, "Do not write the per-expression weight and tension maps");
    sub->add_flag("--copy-meshes", cmd->copy_meshes,
                  "Copy the neutral (and UV) mesh into the new directory, named relatively, so it stands alone "
                  "(default: it names the neutral identity's meshes)");
    sub->add_flag("--quiet", cmd->quiet, "No progress lines (warnings and errors still go to stderr)");
    cmd->tension.add_to(*sub, TensionFlags::Defaults::calibrated);
    sub->add_option("--calibration-percentile", cmd->calibration.percentile,
                    "Calibration: percentile P of each expression's compression that reaches the target weight (default 75)");
    sub->add_option("--calibration-target", cmd->calibration.target_weight,
                    "Calibration: the weight that percentile reaches, (0, 1] (default 1)");
    sub->add_option("-o,--output", cmd->output, "Identity directory to create")->required();
    sub->add_flag("--force", cmd->force, "Replace the output folder if it exists");
    sub->callback([cmd] { run_build_maps(*cmd); });
  }
  {
    auto cmd = std::make_shared<GraftCommand>();
    CLI::App* sub = app.add_subcommand("graft", "Give an identity without expression scans the wrinkles of its nearest source");
    sub->add_option("--sources", cmd->sources, "Identity directories with wrinkle maps")->required();
    sub->add_option("--target", cmd->target, "Identity directory with neutral maps")->required();
    sub->add_option("--region", cmd->region, "Mask (UV space, white = compare) for the distance; default: the UV islands");
    sub->add_option("--name", cmd->name, "Identity name (default: the folder name)");
    sub->add_option("-o,--output", cmd->output, "Identity directory to create")->required();
    sub->add_flag("--force", cmd->force, "Replace the output folder if it exists");
    sub->callback([cmd] { run_graft(*cmd); });
  }
}

void add_viz_maps_command(CLI::App& viz) {
  auto cmd = std::make_shared<VizMapsCommand>();
  CLI::App* sub = viz.add_subcommand("maps", "Contact sheet of an identity's wrinkle maps (and build-maps/graft records)");
  sub->add_option("IDENTITY", cmd->identity, "Identity directory")->required();
  sub->add_option("-o,--output", cmd->output, "Output image (.png)")->required();
  sub->add_option("--tile", cmd->tile, "Thumbnail size in pixels (default 256)");
  sub->add_option("--per-row", cmd->per_row, "Expressions per row (default 8)");
  sub->add_flag("--force", cmd->force, "Overwrite the output if it exists");
  sub->callback([cmd] { run_viz_maps(*cmd); });
}

}  // namespace furrow::cli
