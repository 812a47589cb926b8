// furrow clean: the coarse and fine masks of an identity, applied to its raw expression textures
// (SPEC section 5, docs/clean.md).
#include "commands.h"
#include "common.h"

#include <furrow/core/error.h>
#include <furrow/io/image_io.h>
#include <furrow/io/vertex_mask.h>
#include <furrow/texture/clean.h>
#include <furrow/texture/texel_map.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <iostream>
#include <set>
#include <sstream>

namespace furrow::cli {
namespace fs = std::filesystem;
namespace {

struct CleanCommand {
  std::string raw_neutral, clean_neutral, coarse_mask, coarse_regions, regions_key = "mask_vertex_indices", uv_mesh,
      materials, output;
  std::vector<std::string> expressions;
  int background_median = 0;
  Index gutter = 4;
  bool data = false, force = false;
  CleanOptions options;
};

/// The file names written besides the cleaned textures.
const char* const kMaskFiles[] = {"coarse_mask.png", "fine_mask.png", "combined_mask.png", "clean.json"};

struct Texture {
  ImageF image;
  PixelFormat format = PixelFormat::uint8;
};

/// Reads a texture as float, keeping its storage format. Colour space: data with --data, else linear
/// for half/float files (as they store scene-linear values), else sRGB.
Texture read_texture(const fs::path& path, bool data) {
  Texture t;
  t.image = read_image(path, ColorSpace::srgb, &t.format);
  if (data) {
    t.image.color_space = ColorSpace::data;
  } else if (t.format == PixelFormat::half || t.format == PixelFormat::float32) {
    t.image.color_space = ColorSpace::linear;
  }
  return t;
}

std::string describe(const ImageF& image) {
  const char* space = image.color_space == ColorSpace::data ? "data" : image.color_space == ColorSpace::linear ? "linear" : "sRGB";
  return std::to_string(image.width) + " x " + std::to_string(image.height) + " texels, " +
         std::to_string(image.channels) + " channel" + (image.channels == 1 ? "" : "s") + ", " + space;
}

void require_like(const ImageF& image, const std::string& name, const ImageF& reference, const std::string& reference_name) {
  if (image.width != reference.width || image.height != reference.height || image.channels != reference.channels ||
      image.color_space != reference.color_space) {
    throw InvalidInput(name + " is " + describe(image) + "; " + reference_name + " is " + describe(reference));
  }
}

ImageF to_picture(const ImageF& mask) {
  ImageF out = mask;
  out.color_space = ColorSpace::data;
  return out;
}

void run_clean(const CleanCommand& cmd) {
  // Everything is checked, and every input read once, before anything is written.
  require(!cmd.expressions.empty(), "no expression textures given: pass --expressions X1.png X2.png ...");
  require(cmd.background_median >= 0 && cmd.background_median <= 127, "--background-median must be 1 to 127 texels");
  require(std::isfinite(cmd.options.mid_level), "--mid-level must be finite");
  require(std::isfinite(cmd.options.scale) && cmd.options.scale > 0,
          "--scale must be > 0 (the heights' scale onto MOG2's levels); found " + std::to_string(cmd.options.scale));
  require(cmd.data || (cmd.options.mid_level == CleanOptions{}.mid_level && cmd.options.scale == CleanOptions{}.scale),
          "--mid-level and --scale are for data textures: add --data (displacement)");
  require(cmd.clean_neutral.empty() != (cmd.background_median == 0),
          cmd.clean_neutral.empty() ? "give the artist-cleaned neutral: --clean-neutral B (or --background-median R "
                                      "for a scan that has none)"
                                    : "give either --clean-neutral or --background-median, not both");
  const bool from_image = !cmd.coarse_mask.empty(), from_regions = !cmd.coarse_regions.empty();
  require(from_image || from_regions,
          "no coarse mask: give --coarse-mask M.png (white = keep) or --coarse-regions R.json --uv-mesh MESH");
  require(!(from_image && from_regions), "give either --coarse-mask or --coarse-regions, not both");
  require(!from_regions || !cmd.uv_mesh.empty(), "--coarse-regions needs --uv-mesh MESH (the UV layout to bake them into)");
  require(from_regions || (cmd.uv_mesh.empty() && cmd.materials.empty()),
          "--uv-mesh and --materials go with --coarse-regions");
  require(cmd.gutter >= 0 && cmd.gutter <= 64, "--gutter must be 0 to 64");

  const fs::path out = cmd.output;
  std::error_code ec;
  prepare_output_dir(out, cmd.force);

  std::set<std::string> names(std::begin(kMaskFiles), std::end(kMaskFiles));
  for (const std::string& e : cmd.expressions) {
    const std::string name = fs::path(e).filename().string();
    if (!names.insert(name).second) {
      throw InvalidInput("two outputs would be named " + name + " in " + out.string() + " (expression " + e +
                         "); give the expressions distinct file names, none of coarse_mask.png, fine_mask.png, "
                         "combined_mask.png, clean.json");
    }
  }

  const Texture raw = read_texture(cmd.raw_neutral, cmd.data);
  Texture clean;
  if (cmd.background_median > 0) {
    clean.image = median_background(raw.image, cmd.background_median, cmd.options);
    clean.format = raw.format;
  } else {
    clean = read_texture(cmd.clean_neutral, cmd.data);
    require_like(raw.image, "the raw neutral " + cmd.raw_neutral, clean.image, "the clean neutral " + cmd.clean_neutral);
  }
  const std::string reference = "the raw neutral " + cmd.raw_neutral;
  const Index W = raw.image.width, H = raw.image.height;

  ImageF coarse;
  std::size_t region_vertices = 0;
  if (from_image) {
    const ImageF m = read_image(cmd.coarse_mask, ColorSpace::data);
    if (m.width != W || m.height != H) {
      throw InvalidInput("the coarse mask " + cmd.coarse_mask + " is " + std::to_string(m.width) + " x " +
                         std::to_string(m.height) + " texels; " + reference + " is " + std::to_string(W) + " x " +
                         std::to_string(H));
    }
    coarse = coarse_mask_from_image(m);
  } else {
    const std::vector<Index> keep = read_vertex_mask(cmd.coarse_regions, cmd.regions_key);
    require(!keep.empty(), cmd.coarse_regions + ": the region list '" + cmd.regions_key + "' is empty");
    region_vertices = keep.size();
    const Mesh mesh = read_mesh(cmd.uv_mesh);
    require(mesh.has_uvs(), cmd.uv_mesh + " has no texture coordinates; baking regions needs a UV layout");
    TexelMapOptions to;
    to.gutter = cmd.gutter;
    to.materials = split_materials(cmd.materials);
    const TexelMap texels(mesh, W, H, to);
    try {
      coarse = coarse_mask_from_vertices(texels, keep);
    } catch (const InvalidInput& e) {
      throw InvalidInput(cmd.coarse_regions + " ('" + cmd.regions_key + "') against " + cmd.uv_mesh + ": " + e.what());
    }
  }

  // Every expression: readable, and laid out like the neutrals (read once here, again when cleaned,
  // so that only one texture is in memory at a time).
  for (const std::string& e : cmd.expressions) {
    const Texture t = read_texture(e, cmd.data);
    require_like(t.image, "expression " + e, raw.image, reference);
  }

  const ImageF fine = fine_mask(clean.image, raw.image, cmd.options);
  const ImageF combined = combined_mask(coarse, fine);
  double coarse_kept = 0, fine_count = 0, replaced = 0;
  for (std::size_t i = 0; i < combined.pixels.size(); ++i) {
    coarse_kept += coarse.pixels[i];
    fine_count += fine.pixels[i];
    replaced += combined.pixels[i];
  }

  StagedDir staged(out, cmd.force);  // removed again unless committed
  const fs::path& tmp = staged.path();
  {
    const Overwrite ow = Overwrite::allow;
    write_image(tmp / "coarse_mask.png", to_picture(coarse), PixelFormat::uint8, ow);
    write_image(tmp / "fine_mask.png", to_picture(fine), PixelFormat::uint8, ow);
    write_image(tmp / "combined_mask.png", to_picture(combined), PixelFormat::uint8, ow);
    nlohmann::json j;
    j["raw_neutral"] = cmd.raw_neutral;
    if (cmd.background_median > 0) {
      j["background_median_radius"] = cmd.background_median;
    } else {
      j["clean_neutral"] = cmd.clean_neutral;
    }
    j["coarse_mask"] = from_image ? nlohmann::json{{"image", cmd.coarse_mask}}
                                  : nlohmann::json{{"regions", cmd.coarse_regions},
                                                   {"key", cmd.regions_key},
                                                   {"vertices", region_vertices},
                                                   {"uv_mesh", cmd.uv_mesh}};
    j["texels"] = {{"width", W}, {"height", H}};
    j["fine_mask_options"] = {{"var_threshold", cmd.options.var_threshold},
                              {"var_init", cmd.options.var_init},
                              {"detect_shadows", cmd.options.detect_shadows},
                              {"open_radius", cmd.options.open_radius},
                              {"close_radius", cmd.options.close_radius},
                              {"dilate_radius", cmd.options.dilate_radius}};
    if (cmd.data) j["fine_mask_options"]["data_levels"] = {{"mid_level", cmd.options.mid_level}, {"scale", cmd.options.scale}};
    const double n = static_cast<double>(combined.pixels.size());
    j["coarse_kept_fraction"] = coarse_kept / n;
    j["fine_mask_fraction"] = fine_count / n;
    j["replaced_fraction"] = replaced / n;
    nlohmann::json files = nlohmann::json::array();
    for (const std::string& e : cmd.expressions) {
      const Texture t = read_texture(e, cmd.data);
      require_like(t.image, "expression " + e, raw.image, reference);  // unchanged since it was checked
      const std::string name = fs::path(e).filename().string();
      write_image(tmp / name, clean_texture(t.image, clean.image, coarse, fine), t.format, ow);
      files.push_back({{"input", e}, {"output", name}});
    }
    j["cleaned"] = files;
    write_file_atomically(tmp / "clean.json", ow, [&](std::ostream& o) { o << j.dump(2) << "\n"; });
  }
  staged.commit();
  std::cout << "cleaned " << cmd.expressions.size() << " texture" << (cmd.expressions.size() == 1 ? "" : "s") << " into "
            << out.string() << ": fine mask " << static_cast<long long>(fine_count) << " texels ("
            << 100.0 * fine_count / static_cast<double>(combined.pixels.size()) << " %), coarse mask keeps "
            << 100.0 * coarse_kept / static_cast<double>(combined.pixels.size()) << " %, replaced "
            << 100.0 * replaced / static_cast<double>(combined.pixels.size()) << " %\n";
}

}  // namespace

void add_clean_command(CLI::App& app) {
  auto cmd = std::make_shared<CleanCommand>();
  CLI::App* sub = app.add_subcommand(
      "clean",
      "Clean raw expression textures: texels outside the coarse mask or inside the fine mask (what MOG2 background "
      "subtraction finds in the raw neutral against the clean one) take the clean neutral's values");
  sub->add_option("--raw-neutral", cmd->raw_neutral, "The raw (uncleaned) neutral texture, as scanned")->required();
  sub->add_option("--clean-neutral", cmd->clean_neutral, "The artist-cleaned neutral texture: the MOG2 background");
  sub->add_option("--background-median", cmd->background_median,
                  "No cleaned neutral: use the raw neutral median-filtered with this radius (texels) as the background");
  sub->add_option("--coarse-mask", cmd->coarse_mask, "Coarse mask image in the UV layout, white = keep");
  sub->add_option("--coarse-regions", cmd->coarse_regions,
                  "Coarse mask from mesh regions: a vertex-list JSON (an array, or an object holding --regions-key)");
  sub->add_option("--regions-key", cmd->regions_key,
                  "The list to read from --coarse-regions, e.g. idx_to_fitting_verts of ICT-FaceKit's vertex_indices.json")
      ->capture_default_str();
  sub->add_option("--uv-mesh", cmd->uv_mesh, "Mesh (.obj, .gltf, .glb) whose UV layout the regions are baked into");
  sub->add_option("--materials", cmd->materials, "Comma-separated materials of --uv-mesh that take part (default all)");
  sub->add_option("--gutter", cmd->gutter, "Texels of gutter around the UV islands when baking regions")->capture_default_str();
  sub->add_option("--expressions", cmd->expressions, "Raw expression textures to clean (same layout as the neutrals)");
  sub->add_flag("--data", cmd->data, "The textures are data (displacement): no colour conversion for the fine mask");
  sub->add_option("--mid-level", cmd->options.mid_level,
                  "With --data: the value of height 0 (heights = (value - mid) x scale, [-0.5, 0.5] spanning MOG2's 8 bits; "
                  "0 for furrow's signed displacement)")
      ->capture_default_str();
  sub->add_option("--scale", cmd->options.scale,
                  "With --data: the heights' scale (0.5 / the largest |height|, e.g. 10 for +-0.05 cm)")
      ->capture_default_str();
  sub->add_option("--var-threshold", cmd->options.var_threshold, "MOG2 varThreshold")->capture_default_str();
  sub->add_option("--var-init", cmd->options.var_init, "MOG2 varInit, the learned variance (8-bit levels squared)")
      ->capture_default_str();
  sub->add_flag("--detect-shadows", cmd->options.detect_shadows,
                "MOG2 shadow detection: darker same-hue texels are kept (off by default, see docs/clean.md)");
  sub->add_option("--open", cmd->options.open_radius, "Opening radius of the fine mask (texels)")->capture_default_str();
  sub->add_option("--close", cmd->options.close_radius, "Closing radius of the fine mask (texels)")->capture_default_str();
  sub->add_option("--dilate", cmd->options.dilate_radius, "Dilation radius of the fine mask (texels)")->capture_default_str();
  sub->add_option("-o,--output", cmd->output, "Output folder (masks, cleaned textures under the inputs' names, clean.json)")
      ->required();
  sub->add_flag("--force", cmd->force, "Overwrite an existing output folder");
  sub->callback([cmd] { run_clean(*cmd); });
}

}  // namespace furrow::cli
