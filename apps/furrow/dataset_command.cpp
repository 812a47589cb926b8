// furrow dataset / furrow check / furrow viz dataset: generating, validating and looking at datasets
// (docs/dataset.md).
#include "commands.h"
#include "common.h"

#include <furrow/core/error.h>
#include <furrow/dataset/dataset.h>
#include <furrow/eval/landmarks.h>
#include <furrow/io/image_io.h>
#include <furrow/render/contact_sheet.h>

#include <nlohmann/json.hpp>

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

namespace furrow::cli {
namespace fs = std::filesystem;
namespace {

struct DatasetCommand {
  std::string config, out, shard = "0/1";
  int jobs = 1;
  bool ablation_pairs = false, force = false, quiet = false;
};

std::string duration_text(double s) {
  if (!std::isfinite(s) || s < 0) return "--";
  const auto t = static_cast<long long>(std::llround(s));
  char b[64];
  if (t >= 3600) std::snprintf(b, sizeof b, "%lldh%02lldm", t / 3600, (t / 60) % 60);
  else if (t >= 60) std::snprintf(b, sizeof b, "%lldm%02llds", t / 60, t % 60);
  else std::snprintf(b, sizeof b, "%llds", t);
  return b;
}

// A bar with rate and ETA on a terminal; a plain line every 10 s (and at the end) otherwise.
class ProgressPrinter {
public:
  explicit ProgressPrinter(bool quiet) : quiet_(quiet), tty_(::isatty(STDERR_FILENO) == 1) {}
  void operator()(const DatasetProgress& p) {
    if (quiet_) return;
    const bool last = p.done == p.total;
    const double rate = p.seconds > 0 ? p.done / p.seconds : 0;
    const double eta = rate > 0 ? (p.total - p.done) / rate : -1;
    char tail[160];
    std::snprintf(tail, sizeof tail, "%lld/%lld samples, %.2f/s, ETA %s", static_cast<long long>(p.done),
                  static_cast<long long>(p.total), rate, duration_text(eta).c_str());
    if (tty_) {
      const int width = 30;
      const int filled = p.total > 0 ? static_cast<int>(width * p.done / p.total) : width;
      std::cerr << "\rdataset [" << std::string(filled, '#') << std::string(width - filled, '.') << "] " << tail << "   "
                << (last ? "\n" : "") << std::flush;
      return;
    }
    if (p.done == 0) {
      std::cerr << "dataset: " << p.total << " samples to render, " << p.skipped << " already finished\n";
      last_ = p.seconds;
      return;
    }
    if (last || p.seconds - last_ >= 10) {
      const double pct = p.total > 0 ? 100.0 * p.done / p.total : 100.0;
      std::cerr << "dataset: " << tail << " (" << std::fixed;
      std::cerr.precision(1);
      std::cerr << pct << "%)\n";
      std::cerr.unsetf(std::ios::fixed);
      last_ = p.seconds;
    }
  }

private:
  bool quiet_, tty_;
  double last_ = 0;
};

void run_dataset(const DatasetCommand& cmd) {
  const DatasetConfig config = read_dataset_config(cmd.config);
  GenerateOptions o;
  o.shard = parse_shard(cmd.shard);
  o.jobs = cmd.jobs;
  require(cmd.jobs >= 1 && cmd.jobs <= 1024, "--jobs must be 1 to 1024");
  o.ablation_pairs = cmd.ablation_pairs;
  o.force = cmd.force;
  auto printer = std::make_shared<ProgressPrinter>(cmd.quiet);
  o.progress = [printer](const DatasetProgress& p) { (*printer)(p); };
  const GenerateResult r = generate_dataset(config, cmd.out, o);
  if (!cmd.quiet) {
    std::cout << "dataset " << cmd.out << ": shard " << cmd.shard << " rendered " << r.rendered << ", skipped "
              << r.skipped << " finished; " << r.identities << " identities wearing " << r.texture_sources
              << " texture sources" << (r.manifest_written ? "; wrote manifest.json" : "") << "\n";
  }
}

struct CheckCommand {
  std::string dir;
  bool quiet = false;
};

void run_check(const CheckCommand& cmd) {
  const DatasetCheck c = check_dataset(cmd.dir);
  for (const std::string& p : c.problems) std::cout << p << "\n";
  if (!c.ok()) {
    throw InvalidInput(cmd.dir + ": " + std::to_string(c.complete) + " of " + std::to_string(c.samples) +
                       " samples complete; " + std::to_string(c.problems.size()) + " problem(s) listed above");
  }
  if (!cmd.quiet) std::cout << cmd.dir << ": ok, " << c.samples << " samples complete, manifest consistent\n";
}

struct VizDatasetCommand {
  std::string dir, output, variant;
  int count = 16, columns = 4, tile = 192;
  bool force = false;
};

void draw_point(Image8& img, double x, double y, const std::uint8_t rgb[3], int r) {
  const auto cx = static_cast<Index>(std::floor(x)), cy = static_cast<Index>(std::floor(y));
  for (Index dy = -r; dy <= r; ++dy)
    for (Index dx = -r; dx <= r; ++dx) {
      if (dx * dx + dy * dy > r * r) continue;
      const Index px = cx + dx, py = cy + dy;
      if (px < 0 || py < 0 || px >= img.width || py >= img.height) continue;
      for (int c = 0; c < 3; ++c) img.at(py, px, c) = rgb[c];
    }
}

void run_viz_dataset(const VizDatasetCommand& cmd) {
  require(cmd.count >= 1 && cmd.count <= 1024, "--count must be 1 to 1024");
  require(cmd.columns >= 1 && cmd.columns <= 64, "--columns must be 1 to 64");
  require(cmd.tile >= 16 && cmd.tile <= 4096, "--tile must be 16 to 4096 pixels");
  check_output_path(cmd.output, overwrite_flag(cmd.force));
  const fs::path dir = cmd.variant.empty() ? fs::path(cmd.dir) : fs::path(cmd.dir) / cmd.variant;
  if (!fs::exists(fs::path(cmd.dir) / "dataset.json"))
    throw InvalidInput(cmd.dir + ": no dataset.json (not a furrow dataset)");
  std::vector<SheetRow> rows;
  int found = 0;
  for (std::int64_t i = 0; found < cmd.count; ++i) {
    const std::vector<std::string> files = sample_files(i);
    if (!fs::exists(dir / files[0])) {
      if (i == 0 && !cmd.variant.empty()) throw InvalidInput(dir.string() + ": no samples (is --variant right?)");
      if (i == 0 && fs::is_directory(fs::path(cmd.dir) / "full"))
        throw InvalidInput(cmd.dir + " holds ablation pairs: give --variant full, none, displacement or albedo");
      break;
    }
    if (!fs::exists(dir / files.back())) continue;  // unfinished
    Image8 img = read_image8(dir / files[0]);
    if (img.channels < 3) {
      Image8 rgb(img.height, img.width, 3, ColorSpace::srgb);
      for (Index y = 0; y < img.height; ++y)
        for (Index x = 0; x < img.width; ++x)
          for (int c = 0; c < 3; ++c) rgb.at(y, x, c) = img.at(y, x, 0);
      img = std::move(rgb);
    }
    const Landmarks l = read_ldmks_txt(dir / files[2]);
    const int radius = std::max<int>(1, static_cast<int>(img.width / 128));
    for (Index k = 0; k < l.rows(); ++k) {
      static const std::uint8_t green[3] = {60, 255, 60}, red[3] = {255, 60, 60};
      draw_point(img, l(k, 0), l(k, 1), k >= 68 ? red : green, radius);
    }
    if (rows.empty() || static_cast<int>(rows.back().tiles.size()) == cmd.columns) rows.push_back({"", {}});
    rows.back().tiles.push_back({files[0].substr(0, files[0].size() - 4), std::move(img)});
    ++found;
  }
  if (rows.empty()) throw InvalidInput(dir.string() + ": no finished samples to show");
  ContactSheetOptions o;
  o.tile = cmd.tile;
  o.title_width = 0;
  write_image(cmd.output, make_contact_sheet(rows, o), overwrite_flag(cmd.force));
  std::cout << "wrote " << cmd.output << " (" << found << " samples)\n";
}

}  // namespace

void add_dataset_commands(CLI::App& app) {
  {
    auto cmd = std::make_shared<DatasetCommand>();
    CLI::App* sub = app.add_subcommand("dataset", "Render a dataset from a config (deterministic, resumable, sharded)");
    sub->add_option("--config", cmd->config, "Dataset config (JSON; docs/dataset.md)")->required();
    sub->add_option("--out", cmd->out, "Output folder (resumed when it holds this config's dataset)")->required();
    sub->add_option("--shard", cmd->shard, "Shard I/N: samples [I*count/N, (I+1)*count/N)")->capture_default_str();
    sub->add_option("--jobs", cmd->jobs, "Samples rendered at once (each with cores/jobs threads)")->capture_default_str();
    sub->add_flag("--ablation-pairs", cmd->ablation_pairs,
                  "Render every sample with full, none, displacement-only and albedo-only wrinkles (folders full/ none/ ...)");
    sub->add_flag("--force", cmd->force, "Remove the output folder first");
    sub->add_flag("--quiet", cmd->quiet, "No progress");
    sub->callback([cmd] { run_dataset(*cmd); });
  }
  {
    auto cmd = std::make_shared<CheckCommand>();
    CLI::App* sub = app.add_subcommand("check", "Validate a dataset folder: every sample complete, landmarks in range, manifest consistent");
    sub->add_option("dir", cmd->dir, "Dataset folder")->required();
    sub->add_flag("--quiet", cmd->quiet, "Print only problems");
    sub->callback([cmd] { run_check(*cmd); });
  }
}

void add_viz_dataset_command(CLI::App& viz) {
  auto cmd = std::make_shared<VizDatasetCommand>();
  CLI::App* sub = viz.add_subcommand("dataset", "Contact sheet of a dataset's samples with their landmarks drawn");
  sub->add_option("dir", cmd->dir, "Dataset folder")->required();
  sub->add_option("-o,--output", cmd->output, "Output image (.png)")->required();
  sub->add_option("--count", cmd->count, "Samples to show (the first finished ones)")->capture_default_str();
  sub->add_option("--columns", cmd->columns, "Tiles per row")->capture_default_str();
  sub->add_option("--tile", cmd->tile, "Tile size, pixels")->capture_default_str();
  sub->add_option("--variant", cmd->variant, "With ablation pairs: full, none, displacement or albedo");
  sub->add_flag("--force", cmd->force, "Overwrite the output if it exists");
  sub->callback([cmd] { run_viz_dataset(*cmd); });
}

}  // namespace furrow::cli
