// furrow synth, furrow bake, furrow make-fixture-identity: texture-space commands.
#include "commands.h"
#include "common.h"

#include <furrow/core/color.h>
#include <furrow/core/error.h>
#include <furrow/io/gltf.h>
#include <furrow/io/identity.h>
#include <furrow/io/image_io.h>
#include <furrow/render/preview.h>
#include <furrow/texture/fixtures.h>
#include <furrow/texture/texel_map.h>
#include <furrow/texture/wrinkle_synthesis.h>

#include <nlohmann/json.hpp>

#include <charconv>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <unistd.h>

namespace furrow::cli {
namespace fs = std::filesystem;
namespace {

// --- furrow synth ---

struct SynthCommand {
  std::string identity, expression, target, frames, mesh_name, ablation = "full", output;
  int frame = -1;
  TensionFlags tension;
  Index gutter = 4;
  bool force = false;
};

ImageF weight_view(const ImageF& wc, const ImageF& we) {
  ImageF v(wc.height, wc.width, 3, ColorSpace::data);
  for (std::size_t i = 0; i < wc.pixels.size(); ++i) {
    v.pixels[3 * i] = wc.pixels[i];
    v.pixels[3 * i + 1] = we.pixels[i];
    v.pixels[3 * i + 2] = 0.0f;
  }
  return v;
}

ImageF encode_albedo(const ImageF& linear, ColorSpace target, PixelFormat format) {
  if (target == ColorSpace::linear) return linear;
  ImageF out = linear;
  out.color_space = ColorSpace::srgb;
  const Index colour = linear.channels == 4 ? 3 : linear.channels;
  for (std::size_t p = 0; p < out.pixels.size() / out.channels; ++p) {
    for (Index c = 0; c < colour; ++c) {
      float& v = out.pixels[p * out.channels + c];
      // 8-bit: the exact inverse of the decoding table, so untouched texels keep their bytes.
      v = format == PixelFormat::uint8 ? linear_to_srgb8(v) / 255.0f : linear_to_srgb(v);
    }
  }
  return out;
}

void write_frame(const fs::path& dir, const Identity& id, const WrinkleFrame& f, const std::string& expression,
                 Ablation ablation, const TensionOptions& options, const TensionOverrides& overrides) {
  const Overwrite ow = Overwrite::allow;
  const PixelFormat af = id.albedo_format == PixelFormat::uint16 ? PixelFormat::uint16 : PixelFormat::uint8;
  const bool linear_out = id.maps.albedo_neutral.color_space == ColorSpace::linear;
  if (linear_out) {
    write_image(dir / "albedo.exr", f.albedo, PixelFormat::float32, ow);
  } else {
    write_image(dir / "albedo.png", encode_albedo(f.albedo, ColorSpace::srgb, af), af, ow);
  }
  write_image(dir / "displacement.exr", f.displacement, PixelFormat::float32, ow);
  write_image(dir / "w_compress.png", f.w_compress, PixelFormat::uint8, ow);
  write_image(dir / "w_expand.png", f.w_expand, PixelFormat::uint8, ow);
  write_image(dir / "w_compress.exr", f.w_compress, PixelFormat::float32, ow);
  write_image(dir / "w_expand.exr", f.w_expand, PixelFormat::float32, ow);
  write_image(dir / "weights.png", weight_view(f.w_compress, f.w_expand), PixelFormat::uint8, ow);
  double sc = 0, se = 0;
  std::size_t nc = 0, ne = 0;
  for (std::size_t i = 0; i < f.w_compress.pixels.size(); ++i) {
    sc += f.w_compress.pixels[i];
    se += f.w_expand.pixels[i];
    nc += f.w_compress.pixels[i] > 0;
    ne += f.w_expand.pixels[i] > 0;
  }
  nlohmann::json j;
  j["identity"] = id.name;
  j["map_origin"] = {{"neutral", map_origin_name(id.neutral_origin)}, {"wrinkles", map_origin_name(id.wrinkle_origin)}};
  j["expression"] = expression;
  j["ablation"] = ablation_name(ablation);
  const nlohmann::json record = nlohmann::json::parse(tension_record_json(id.has_tension ? &id.tension : nullptr, options, overrides.keys()));
  j["tension"] = record["settings"];
  j["tension_record"] = record;
  j["texels"] = {{"width", f.w_compress.width}, {"height", f.w_compress.height}};
  j["compressed_texels"] = nc;
  j["expanded_texels"] = ne;
  j["mean_w_compress"] = sc / f.w_compress.pixels.size();
  j["mean_w_expand"] = se / f.w_expand.pixels.size();
  j["files"] = {linear_out ? "albedo.exr" : "albedo.png", "displacement.exr", "w_compress.png", "w_expand.png",
                "w_compress.exr", "w_expand.exr", "weights.png"};
  write_file_atomically(dir / "frame.json", ow, [&](std::ostream& o) {
    // Names from the command line may not be UTF-8: replaced (U+FFFD) in this record, not fatal.
    o << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  });
}

void run_synth(const SynthCommand& cmd) {
  const Ablation ablation = parse_ablation(cmd.ablation);
  require(cmd.gutter >= 0 && cmd.gutter <= 64, "--gutter must be 0 to 64");
  prepare_output_dir(cmd.output, cmd.force);
  const TensionOverrides overrides = cmd.tension.overrides();
  const Identity id = load_identity(cmd.identity);
  const TensionOptions options = apply_overrides(id.tension, overrides);

  // The frames to synthesise: one mesh, one glTF target or key, or a range of keys.
  std::vector<std::pair<std::string, MatrixX3fR>> frames;
  const std::string ext = extension_of(cmd.expression);
  const bool gltf = ext == ".glb" || ext == ".gltf";
  bool sequence = false;
  if (gltf) {
    const GltfMesh g = read_gltf(cmd.expression, {cmd.mesh_name});
    if (!cmd.target.empty()) {
      VectorXf w = VectorXf::Zero(static_cast<Eigen::Index>(g.targets.size()));
      w[find_morph_target(g, cmd.target)] = 1.0f;
      frames.emplace_back(cmd.expression + " target " + cmd.target, morph_positions(g, w));
    } else if (cmd.frame >= 0) {
      frames.emplace_back(cmd.expression + " frame " + std::to_string(cmd.frame), animation_frame_positions(g, cmd.frame));
    } else {
      require(!g.animations.empty(), cmd.expression + " has no morph-weight animation; give --target NAME or --frame K");
      Index first = 0, last = static_cast<Index>(g.animations[0].times.size());
      if (!cmd.frames.empty()) {
        try {
          parse_face_range(cmd.frames, first, last);  // same FIRST:LAST syntax
        } catch (const InvalidInput&) {
          throw InvalidInput("--frames '" + cmd.frames + "' must be FIRST:LAST with 0 <= FIRST < LAST (LAST excluded)");
        }
        require(last <= static_cast<Index>(g.animations[0].times.size()),
                "--frames " + cmd.frames + " is past the animation's " + std::to_string(g.animations[0].times.size()) + " frames");
      }
      for (Index k = first; k < last; ++k) {
        frames.emplace_back(cmd.expression + " frame " + std::to_string(k), animation_frame_positions(g, k));
      }
      sequence = true;
    }
    if (g.mesh.vertex_count() != id.neutral.vertex_count()) {
      throw InvalidInput(cmd.expression + " has " + std::to_string(g.mesh.vertex_count()) + " vertices; identity " +
                         id.name + " has " + std::to_string(id.neutral.vertex_count()));
    }
    require_same_faces(id.neutral, g.mesh, "the identity's neutral mesh", cmd.expression);
  } else {
    require(cmd.target.empty() && cmd.frame < 0 && cmd.frames.empty(),
            "--target, --frame and --frames need a glTF expression (.glb or .gltf)");
    Mesh m = read_mesh(cmd.expression);
    if (m.vertex_count() != id.neutral.vertex_count()) {
      throw InvalidInput(cmd.expression + " has " + std::to_string(m.vertex_count()) + " vertices; identity " + id.name +
                         " has " + std::to_string(id.neutral.vertex_count()));
    }
    require_same_faces(id.neutral, m, "the identity's neutral mesh", cmd.expression);
    frames.emplace_back(cmd.expression, std::move(m.positions));
  }

  SynthesisOptions so;
  so.tension = options;
  so.texels.gutter = cmd.gutter;
  so.texels.materials = id.uv_materials;
  const WrinkleSynthesizer synth(id.neutral, id.maps, so);

  const fs::path out = cmd.output;
  StagedDir staged(out, cmd.force);  // removed again unless committed
  const fs::path& tmp = staged.path();
  {
    WrinkleFrame f;
    const auto start = std::chrono::steady_clock::now();
    for (std::size_t k = 0; k < frames.size(); ++k) {
      synth.synthesize(frames[k].second, ablation, f);
      fs::path dir = tmp;
      if (sequence) {
        std::ostringstream name;
        name << "frame_" << std::setw(4) << std::setfill('0') << k;
        dir = tmp / name.str();
        fs::create_directories(dir);
      }
      write_frame(dir, id, f, frames[k].first, ablation, options, overrides);
      if (sequence) {
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::cerr << "\rsynth: frame " << (k + 1) << "/" << frames.size() << " (" << std::fixed << std::setprecision(1)
                  << (k + 1) / s << " frames/s)" << std::flush;
      }
    }
    if (sequence) std::cerr << "\n";
  }
  staged.commit();
  std::cout << "wrote " << frames.size() << " frame" << (frames.size() == 1 ? "" : "s") << " of " << id.name
            << (id.wrinkle_origin == MapOrigin::fixture ? " (fixture maps)" : "") << " to " << out.string() << "\n";
}

// --- furrow bake ---

struct BakeCommand {
  std::string mesh, values, column = "w_compress", output, materials, empty_as;
  Index size = 2048, width = 0, height = 0, gutter = 4;
  bool force = false;
};

void run_bake(const BakeCommand& cmd) {
  const std::string ext = extension_of(cmd.output);
  require(ext == ".exr" || ext == ".png" || ext == ".tif" || ext == ".tiff",
          "-o must be .exr (float), .tif (float) or .png (16-bit, clamped to [0, 1]); got " + cmd.output);
  for (const auto& [flag, v] : {std::pair<const char*, Index>{"--size", cmd.size}, {"--width", cmd.width},
                                {"--height", cmd.height}}) {
    // 0 = unset for --width/--height; the upper bound keeps the texel map within memory (16K x 16K).
    require((v >= 1 || (v == 0 && std::string(flag) != "--size")) && v <= 16384,
            std::string(flag) + " must be 1 to 16384; got " + std::to_string(v));
  }
  require(cmd.gutter >= 0 && cmd.gutter <= 64, "--gutter must be 0 to 64; got " + std::to_string(cmd.gutter));
  check_output_path(cmd.output, overwrite_flag(cmd.force));
  const Mesh mesh = read_mesh(cmd.mesh);
  require(mesh.has_uvs(), cmd.mesh + " has no texture coordinates; baking needs a UV layout");
  // The CSV: a header, one row per vertex (or a vertex_index column placing each row).
  std::error_code ec;
  if (fs::is_directory(cmd.values, ec)) throw IoError(cmd.values + " is a directory; expected a CSV file");
  std::ifstream in(cmd.values);
  if (!in) throw IoError("cannot open " + cmd.values + ": no such file or not readable");
  std::string line;
  if (!std::getline(in, line)) throw InvalidInput(cmd.values + " is empty; expected a header row");
  std::vector<std::string> header;
  {
    std::stringstream hs(line);
    std::string cell;
    while (std::getline(hs, cell, ',')) header.push_back(cell);
  }
  const auto col_it = std::find(header.begin(), header.end(), cmd.column);
  if (col_it == header.end()) throw InvalidInput(cmd.values + " has no column '" + cmd.column + "' (columns: " + line + ")");
  const std::size_t col = static_cast<std::size_t>(col_it - header.begin());
  const auto idx_it = std::find(header.begin(), header.end(), "vertex_index");
  const bool indexed = idx_it != header.end();
  const std::size_t idx_col = static_cast<std::size_t>(idx_it - header.begin());
  std::optional<float> empty_value;
  if (!cmd.empty_as.empty()) {
    float v = 0;
    const auto [p, e] = std::from_chars(cmd.empty_as.data(), cmd.empty_as.data() + cmd.empty_as.size(), v);
    require(e == std::errc() && p == cmd.empty_as.data() + cmd.empty_as.size() && std::isfinite(v),
            "--empty-as must be a number; got " + cmd.empty_as);
    empty_value = v;
  }
  const Index nv = mesh.vertex_count();
  MatrixXfR values = MatrixXfR::Constant(nv, 1, std::nanf(""));
  Index row = 0;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::stringstream ls(line);
    std::string cell;
    while (std::getline(ls, cell, ',')) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    const std::string where = cmd.values + " row " + std::to_string(row + 2);
    require(cells.size() == header.size(), where + " has " + std::to_string(cells.size()) + " cells; the header has " +
                                               std::to_string(header.size()));
    Index v = row;
    if (indexed) {
      long long k = -1;
      const auto [p, e] = std::from_chars(cells[idx_col].data(), cells[idx_col].data() + cells[idx_col].size(), k);
      require(e == std::errc() && k >= 0 && k < nv, where + ": vertex_index '" + cells[idx_col] + "' is not a vertex of " +
                                                        cmd.mesh + " (" + std::to_string(nv) + " vertices)");
      v = static_cast<Index>(k);
    }
    require(v < nv, where + ": more rows than the mesh's " + std::to_string(nv) + " vertices");
    const std::string& c = cells[col];
    if (c.empty()) {
      require(empty_value.has_value(), where + ": column '" + cmd.column + "' is empty; pass --empty-as VALUE to bake gaps");
      values(v, 0) = *empty_value;
    } else {
      float x = 0;
      const auto [p, e] = std::from_chars(c.data(), c.data() + c.size(), x);
      require(e == std::errc() && p == c.data() + c.size() && std::isfinite(x),
              where + ": '" + c + "' in column '" + cmd.column + "' is not a finite number");
      values(v, 0) = x;
    }
    ++row;
  }
  for (Index v = 0; v < nv; ++v) {
    require(!std::isnan(values(v, 0)), cmd.values + " has no value for vertex " + std::to_string(v) + " (" +
                                           std::to_string(row) + " rows for " + std::to_string(nv) + " vertices)");
  }
  TexelMapOptions to;
  to.gutter = cmd.gutter;
  to.materials = split_materials(cmd.materials);
  const Index w = cmd.width > 0 ? cmd.width : cmd.size, h = cmd.height > 0 ? cmd.height : cmd.size;
  const TexelMap map(mesh, w, h, to);
  const ImageF img = map.bake(values);
  write_image(cmd.output, img, ext == ".png" ? PixelFormat::uint16 : PixelFormat::float32, overwrite_flag(cmd.force));
}

// --- furrow make-fixture-identity ---

struct FixtureCommand {
  std::string mesh, uv_mesh, materials, output, name;
  Index size = 2048;
  std::uint64_t seed = 1;
  bool force = false, neutral_only = false;
};

void run_fixture(const FixtureCommand& cmd) {
  require(cmd.size >= 16 && cmd.size <= 16384, "--size must be 16 to 16384");
  prepare_output_dir(cmd.output, cmd.force);
  Identity id;
  id.name = cmd.name.empty() ? fs::path(cmd.output).filename().string() : cmd.name;
  id.neutral_origin = id.wrinkle_origin = MapOrigin::fixture;
  id.neutral = read_mesh(cmd.mesh);
  id.uv_materials = split_materials(cmd.materials);
  id.maps = make_fixture_maps(cmd.size, cmd.size, cmd.seed);
  id.has_wrinkle_maps = !cmd.neutral_only;
  const fs::path uv = cmd.uv_mesh.empty() ? fs::path(cmd.mesh) : fs::path(cmd.uv_mesh);
  StagedDir staged(cmd.output, cmd.force);  // removed again unless committed
  const fs::path& tmp = staged.path();
  {
    write_identity(tmp, id, cmd.mesh, uv, Overwrite::allow);
    // Read it back as synth will: the UV mesh has UVs and the topology, the materials exist.
    const Identity back = load_identity(tmp);
    TexelMapOptions to;
    to.materials = back.uv_materials;
    TexelMap(back.neutral, 16, 16, to);
  }
  staged.commit();
  std::cout << "wrote fixture identity " << id.name << " (" << cmd.size << " x " << cmd.size
            << " generated test maps, not skin) to " << cmd.output << "\n";
}

}  // namespace

void add_texture_commands(CLI::App& app) {
  {
    auto cmd = std::make_shared<SynthCommand>();
    CLI::App* sub = app.add_subcommand("synth", "Wrinkle textures of one expression frame (or a glTF animation) for an identity");
    sub->add_option("--identity", cmd->identity, "Identity directory (with identity.json)")->required();
    sub->add_option("--expression", cmd->expression, "Expression mesh (.obj) or glTF with morph targets")->required();
    auto* t = sub->add_option("--target", cmd->target, "glTF morph target at weight 1");
    auto* f = sub->add_option("--frame", cmd->frame, "One key of the glTF's weight animation");
    auto* fs_ = sub->add_option("--frames", cmd->frames, "Keys FIRST:LAST of the animation (default: all), one folder each");
    t->excludes(f);
    t->excludes(fs_);
    f->excludes(fs_);
    sub->add_option("--mesh", cmd->mesh_name, "glTF mesh name");
    sub->add_option("--ablation", cmd->ablation, "none, albedo, displacement or full (default)");
    sub->add_option("--gutter", cmd->gutter, "Gutter texels around the UV islands (default 4)");
    cmd->tension.add_to(*sub, TensionFlags::Defaults::identity);
    sub->add_option("-o,--output", cmd->output, "Output folder")->required();
    sub->add_flag("--force", cmd->force, "Replace the output folder if it exists");
    sub->callback([cmd] { run_synth(*cmd); });
  }
  {
    auto cmd = std::make_shared<BakeCommand>();
    CLI::App* sub = app.add_subcommand("bake", "Bake a per-vertex column of a CSV into the mesh's UV layout");
    sub->add_option("MESH", cmd->mesh, "Mesh with UVs (.obj, .glb)")->required();
    sub->add_option("VALUES", cmd->values, "CSV with a header; one row per vertex or a vertex_index column")->required();
    sub->add_option("-o,--output", cmd->output, "map.exr / map.tif (float) or map.png (16-bit)")->required();
    sub->add_option("--column", cmd->column, "Column to bake (default w_compress)");
    sub->add_option("--size", cmd->size, "Texture width and height (default 2048)");
    sub->add_option("--width", cmd->width, "Texture width (overrides --size)");
    sub->add_option("--height", cmd->height, "Texture height (overrides --size)");
    sub->add_option("--gutter", cmd->gutter, "Gutter texels (default 4)");
    sub->add_option("--materials", cmd->materials, "Only faces of these materials, comma-separated (e.g. M_Face)");
    sub->add_option("--empty-as", cmd->empty_as, "Value for empty cells (default: an empty cell is an error)");
    sub->add_flag("--force", cmd->force, "Overwrite the output");
    sub->callback([cmd] { run_bake(*cmd); });
  }
  {
    auto cmd = std::make_shared<FixtureCommand>();
    CLI::App* sub = app.add_subcommand("make-fixture-identity",
                                       "An identity with generated TEST maps (not skin) on a mesh's UV layout");
    sub->add_option("--mesh", cmd->mesh, "Neutral mesh with UVs")->required();
    sub->add_option("--uv-mesh", cmd->uv_mesh, "Mesh whose UVs define the layout (default --mesh)");
    sub->add_option("--materials", cmd->materials, "Faces that own the UV tile, comma-separated (ICT-FaceKit: M_Face)");
    sub->add_option("--size", cmd->size, "Map size (default 2048)");
    sub->add_option("--seed", cmd->seed, "Pattern seed (default 1)");
    sub->add_option("--name", cmd->name, "Identity name (default: the folder name)");
    sub->add_option("-o,--output", cmd->output, "Identity folder to create")->required();
    sub->add_flag("--neutral-only", cmd->neutral_only,
                  "Write only the neutral maps (an identity to build or graft wrinkle maps for)");
    sub->add_flag("--force", cmd->force, "Replace the folder if it exists");
    sub->callback([cmd] { run_fixture(*cmd); });
  }
}

}  // namespace furrow::cli
