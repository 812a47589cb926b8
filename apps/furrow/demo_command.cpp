// furrow demo: the main job on a default input. ICT-FaceKit's neutral head and expressions from
// ../shared/data when present; otherwise a built-in bent and squashed cylinder, said so.
#include "commands.h"
#include "common.h"

#include <furrow/core/color.h>
#include <furrow/core/error.h>
#include <furrow/geometry/primitives.h>
#include <furrow/io/image_io.h>
#include <furrow/io/obj.h>
#include <furrow/io/tension_csv.h>
#include <furrow/render/preview.h>
#include <furrow/texture/fixtures.h>
#include <furrow/texture/wrinkle_synthesis.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <unistd.h>

namespace furrow::cli {
namespace fs = std::filesystem;
namespace {

struct DemoCommand {
  std::string data;
  std::string output = "furrow-demo";
  std::vector<std::string> expressions = {"eyeBlink_L", "jawOpen", "browDown_L", "mouthSmile_R"};
  TensionFlags tension;
  bool force = false;
};

struct Frame {
  std::string name;
  MatrixX3fR positions;
};

fs::path find_data(const std::string& given) {
  if (!given.empty()) return given;
  if (const char* env = std::getenv("FURROW_DATA"); env && *env) return env;
  const fs::path compiled = fs::path(FURROW_DEFAULT_SHARED_DIR) / "data";
  std::error_code ec;
  if (fs::is_directory(compiled / "ict-facekit", ec)) return compiled;
  return fs::path("..") / "shared" / "data";
}

// Bend along z around the x axis by `angle` radians over the height (SimpleDeform BEND-like).
MatrixX3fR bend(const MatrixX3fR& p, double angle, double height) {
  MatrixX3fR out = p;
  const double R = height / angle;
  for (Eigen::Index v = 0; v < p.rows(); ++v) {
    const double y = p(v, 1), z = p(v, 2), phi = z / R;
    out(v, 1) = float(R - (R - y) * std::cos(phi));
    out(v, 2) = float((R - y) * std::sin(phi));
  }
  return out;
}

MatrixX3fR squash(const MatrixX3fR& p, double factor) {
  MatrixX3fR out = p;
  const float radial = float(1.0 / std::sqrt(factor));
  out.col(0) *= radial;
  out.col(1) *= radial;
  out.col(2) *= float(factor);
  return out;
}

void commit_into(const fs::path& staging, const fs::path& out_dir);
void write_outputs(const TensionOptions& options, const Mesh& rest,
                   const std::vector<Frame>& frames, const std::string& source, Index fit_last,
                   const fs::path& out_dir);

void run(const DemoCommand& cmd) {
  const fs::path out_dir = cmd.output;
  std::error_code ec;
  if (fs::exists(out_dir, ec) && !fs::is_empty(out_dir, ec) && !cmd.force) {
    throw IoError(out_dir.string() + " already exists and is not empty; pass --force to overwrite its files");
  }
  const TensionOptions options = cmd.tension.to_options();
  const fs::path data = find_data(cmd.data);
  const fs::path ict = data / "ict-facekit" / "FaceXModel";

  Mesh rest;
  std::vector<Frame> frames;
  std::string source;
  Index fit_last = 0;  // ICT: frame the pictures on the narrow face area (polygons 0..6559)
  if (fs::exists(ict / "generic_neutral_mesh.obj", ec)) {
    source = "ICT-FaceKit (" + ict.string() + ")";
    std::cout << "furrow demo: tension of ICT-FaceKit expressions from " << ict.string() << "\n";
    rest = read_obj(ict / "generic_neutral_mesh.obj");
    fit_last = std::min<Index>(6560, rest.face_count());
    for (const std::string& name : cmd.expressions) {
      const fs::path p = ict / (name + ".obj");
      if (!fs::exists(p, ec)) throw IoError("expression " + name + " not found: " + p.string());
      Mesh m = read_obj(p);
      require_same_faces(rest, m, "generic_neutral_mesh.obj", p.filename().string());
      frames.push_back({name, std::move(m.positions)});
    }
  } else {
    source = "built-in example";
    std::cout << "furrow demo: no ICT-FaceKit data at " << ict.string()
              << "; running the built-in example instead (a capped cylinder, bent and squashed).\n"
                 "  Point furrow at real data with --data DIR or FURROW_DATA=DIR, where DIR holds "
                 "ict-facekit/FaceXModel/ (the project's ../shared/data).\n";
    rest = make_cylinder(0.5f, 2.0f, 32, 41);
    frames.push_back({"cylinder_bend", bend(rest.positions, std::numbers::pi / 2, 2.0)});
    frames.push_back({"cylinder_squash", squash(rest.positions, 0.7)});
  }

  // Everything is written into a temporary sibling folder, then moved into place: a failed run (a
  // full disk, say) leaves neither a partial folder nor partly replaced files.
  const fs::path parent = out_dir.has_parent_path() ? out_dir.parent_path() : fs::path(".");
  if (!fs::is_directory(parent, ec)) throw IoError("output folder " + parent.string() + " does not exist");
  if (fs::exists(out_dir, ec) && !fs::is_directory(out_dir, ec)) {
    throw IoError(out_dir.string() + " is a file; expected a folder");
  }
  fs::path staging = out_dir;
  staging += ".tmp-" + std::to_string(::getpid());
  fs::remove_all(staging, ec);
  if (!fs::create_directory(staging, ec) || ec) {
    throw IoError("cannot create " + staging.string() + ": " + (ec ? ec.message() : std::string("it exists")));
  }
  try {
    write_outputs(options, rest, frames, source, fit_last, staging);
  } catch (...) {
    fs::remove_all(staging, ec);
    throw;
  }
  commit_into(staging, out_dir);
  std::cout << "wrote " << frames.size() << " tension CSVs, their pictures and summary.json to " << out_dir.string()
            << "\n";
}

// Moves every file of `staging` into `out_dir` (created if missing), replacing files of the same name,
// then removes `staging`. Renames within one file system need no space.
void commit_into(const fs::path& staging, const fs::path& out_dir) {
  std::error_code ec;
  if (!fs::exists(out_dir, ec)) {
    fs::rename(staging, out_dir, ec);
    if (ec) {
      fs::remove_all(staging, ec);
      throw IoError("cannot move " + staging.string() + " to " + out_dir.string());
    }
    return;
  }
  for (const auto& e : fs::directory_iterator(staging, ec)) {
    fs::rename(e.path(), out_dir / e.path().filename(), ec);
    if (ec) {
      const std::string message = "cannot move " + e.path().string() + " into " + out_dir.string() + ": " + ec.message();
      fs::remove_all(staging, ec);
      throw IoError(message);
    }
  }
  fs::remove_all(staging, ec);
}

void write_outputs(const TensionOptions& options, const Mesh& rest,
                   const std::vector<Frame>& frames, const std::string& source, Index fit_last,
                   const fs::path& out_dir) {
  const Overwrite ow = Overwrite::allow;  // a fresh staging folder

  const auto t0 = std::chrono::steady_clock::now();
  const TensionEvaluator evaluator(rest, options);
  const double setup_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

  nlohmann::json summary;
  summary["source"] = source;
  summary["vertices"] = rest.vertex_count();
  summary["edges"] = evaluator.edge_count();
  summary["setup_ms"] = setup_ms;
  std::cout << std::left << std::setw(18) << "expression" << std::right << std::setw(10) << "stretch" << std::setw(10)
            << "compress" << std::setw(12) << "max w_c" << std::setw(12) << "max w_s" << std::setw(12) << "eval ms"
            << "\n";
  for (const Frame& f : frames) {
    const auto s = std::chrono::steady_clock::now();
    const TensionResult r = evaluator.evaluate(f.positions);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - s).count();
    write_tension_csv(out_dir / ("tension_" + f.name + ".csv"), r, options.threshold, ow);
    const ColorsF colors = tension_colors(r.w_stretch, r.w_compress);
    // Front, and the side the expression acts on (_L = the subject's left = +X).
    const bool right = f.name.size() > 2 && f.name.compare(f.name.size() - 2, 2, "_R") == 0;
    for (const char* view : {"front", right ? "right" : "left"}) {
      PreviewOptions po;
      po.view = parse_preview_view(view);
      po.fit_last = fit_last;
      write_image(out_dir / ("tension_" + f.name + "_" + view + ".png"), render_preview(rest, f.positions, colors, po), ow);
    }
    const int ns = r.in_stretch.cast<int>().sum(), nc = r.in_compress.cast<int>().sum();
    std::cout << std::left << std::setw(18) << f.name << std::right << std::setw(10) << ns << std::setw(10) << nc
              << std::setw(12) << std::fixed << std::setprecision(3) << r.w_compress.maxCoeff() << std::setw(12)
              << r.w_stretch.maxCoeff() << std::setw(12) << ms << "\n";
    summary["frames"].push_back({{"name", f.name},
                                 {"in_stretch", ns},
                                 {"in_compress", nc},
                                 {"max_w_compress", r.w_compress.maxCoeff()},
                                 {"max_w_stretch", r.w_stretch.maxCoeff()},
                                 {"evaluate_ms", ms}});
  }
  // Wrinkle synthesis of every expression over 1K fixture maps (generated TEST patterns, not skin:
  // public data has no wrinkle maps), so the run shows where each expression puts its wrinkles.
  if (rest.has_uvs()) {
    SynthesisOptions so;
    so.tension = options;
    if (fit_last > 0) so.texels.materials = {"M_Face"};
    const WrinkleSynthesizer synth(rest, make_fixture_maps(1024, 1024, 1), so);
    WrinkleFrame frame;
    for (const Frame& f : frames) {
      synth.synthesize(f.positions, Ablation::full, frame);
      ImageF weights(frame.w_compress.height, frame.w_compress.width, 3, ColorSpace::data);
      ImageF albedo = frame.albedo;
      for (std::size_t i = 0; i < frame.w_compress.pixels.size(); ++i) {
        weights.pixels[3 * i] = frame.w_compress.pixels[i];
        weights.pixels[3 * i + 1] = frame.w_expand.pixels[i];
      }
      for (float& v : albedo.pixels) v = linear_to_srgb8(v) / 255.0f;
      albedo.color_space = ColorSpace::srgb;
      write_image(out_dir / ("wrinkles_" + f.name + "_weights.png"), weights, PixelFormat::uint8, ow);
      write_image(out_dir / ("wrinkles_" + f.name + "_albedo.png"), albedo, PixelFormat::uint8, ow);
    }
    summary["wrinkle_maps"] = "1024 x 1024 fixture maps (make_fixture_maps, test patterns, not skin)";
    std::cout << "wrinkle synthesis over 1K fixture maps (test patterns, not skin): wrinkles_<expression>_weights.png "
                 "(red = compression, green = expansion) and _albedo.png\n";
  } else {
    std::cout << "the built-in example has no UV layout: no wrinkle synthesis\n";
  }
  write_file_atomically(out_dir / "summary.json", ow, [&](std::ostream& o) {
    o << summary.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  });
}

}  // namespace

void add_demo_command(CLI::App& app) {
  auto cmd = std::make_shared<DemoCommand>();
  CLI::App* sub = app.add_subcommand("demo", "The main job on the default input: tension of ICT-FaceKit "
                                             "expressions, as CSVs and pictures (built-in example without data)");
  sub->add_option("--data", cmd->data, "Folder holding ict-facekit/ (default: $FURROW_DATA, then ../shared/data)");
  sub->add_option("-o,--output", cmd->output, "Output folder (default furrow-demo)");
  sub->add_option("--expressions", cmd->expressions, "ICT-FaceKit expression names")->delimiter(',');
  cmd->tension.add_to(*sub);
  sub->add_flag("--force", cmd->force, "Write into an existing, non-empty output folder");
  sub->callback([cmd] { run(*cmd); });
}

}  // namespace furrow::cli
