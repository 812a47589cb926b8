// furrow tension REST DEFORMED [options] --output OUT.csv|OUT.ply
#include "commands.h"
#include "common.h"

#include <furrow/core/error.h>
#include <furrow/io/ply.h>
#include <furrow/io/tension_csv.h>
#include <furrow/render/preview.h>

#include <cmath>

namespace furrow::cli {
namespace {

struct TensionCommand {
  FrameFlags frame;
  TensionFlags tension;
  std::string output;
  bool force = false;
  bool verbose = false;
};

ColorsU8 to_bytes(const ColorsF& c) {
  ColorsU8 out(c.rows(), 3);
  for (Eigen::Index v = 0; v < c.rows(); ++v) {
    for (int k = 0; k < 3; ++k) out(v, k) = static_cast<std::uint8_t>(std::lround(std::clamp(c(v, k), 0.0f, 1.0f) * 255.0f));
  }
  return out;
}

void run(const TensionCommand& cmd) {
  const std::string ext = extension_of(cmd.output);
  if (ext != ".csv" && ext != ".ply") {
    throw InvalidInput("--output must end in .csv (per-vertex table) or .ply (coloured mesh); got " + cmd.output);
  }
  check_output_path(cmd.output, overwrite_flag(cmd.force));
  const TensionOptions options = cmd.tension.to_options();
  const FramePair pair = load_frame_pair(cmd.frame);
  const TensionResult result = evaluate_pair(pair, options, cmd.verbose);
  if (ext == ".csv") {
    write_tension_csv(cmd.output, result, options.threshold, overwrite_flag(cmd.force));
  } else {
    write_ply(cmd.output, pair.rest, pair.deformed, to_bytes(tension_colors(result.w_stretch, result.w_compress)),
              overwrite_flag(cmd.force));
  }
}

}  // namespace

void add_tension_command(CLI::App& app) {
  auto cmd = std::make_shared<TensionCommand>();
  CLI::App* sub = app.add_subcommand("tension", "Per-vertex mesh tension of a deformed mesh against its rest mesh");
  cmd->frame.add_to(*sub);
  cmd->tension.add_to(*sub);
  sub->add_option("-o,--output", cmd->output,
                  "OUT.csv: vertex_index,t_initial,t_stretch,t_compress,t_merged,w_stretch,w_compress; "
                  "OUT.ply: the deformed mesh coloured by tension (red compression, green stretch)")
      ->required();
  sub->add_flag("--force", cmd->force, "Overwrite OUT if it exists");
  sub->add_flag("-v,--verbose", cmd->verbose, "Print a summary (counts, time) to stderr");
  sub->callback([cmd] { run(*cmd); });
}

}  // namespace furrow::cli
