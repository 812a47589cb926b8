// furrow viz tension REST DEFORMED -o out.png [--view front|side|...] [tension options]
#include "commands.h"
#include "common.h"

#include <furrow/core/error.h>
#include <furrow/io/image_io.h>
#include <furrow/render/preview.h>

namespace furrow::cli {
namespace {

struct VizTensionCommand {
  FrameFlags frame;
  TensionFlags tension;
  std::string output;
  std::string view = "front";
  int size = 800;
  std::string faces, fit_faces;
  bool force = false;
};

void run(const VizTensionCommand& cmd) {
  const std::string ext = extension_of(cmd.output);
  if (ext != ".png" && ext != ".tif" && ext != ".tiff" && ext != ".jpg") {
    throw InvalidInput("-o must be an image path (.png, .tif or .jpg); got " + cmd.output);
  }
  PreviewOptions preview;
  preview.view = parse_preview_view(cmd.view);
  require(cmd.size >= 16 && cmd.size <= 8192, "--size must be between 16 and 8192; got " + std::to_string(cmd.size));
  preview.width = preview.height = cmd.size;
  if (!cmd.faces.empty()) parse_face_range(cmd.faces, preview.faces_first, preview.faces_last);
  if (!cmd.fit_faces.empty()) parse_face_range(cmd.fit_faces, preview.fit_first, preview.fit_last);
  check_output_path(cmd.output, overwrite_flag(cmd.force));
  const TensionOptions options = cmd.tension.to_options();
  const FramePair pair = load_frame_pair(cmd.frame);
  const TensionResult result = evaluate_pair(pair, options, false);
  const Image8 image =
      render_preview(pair.rest, pair.deformed, tension_colors(result.w_stretch, result.w_compress), preview);
  write_image(cmd.output, image, overwrite_flag(cmd.force));
}

}  // namespace

void add_viz_command(CLI::App& app) {
  CLI::App* viz = app.add_subcommand("viz", "Pictures of furrow's outputs");
  viz->require_subcommand(1);
  auto cmd = std::make_shared<VizTensionCommand>();
  CLI::App* sub = viz->add_subcommand(
      "tension", "Render the deformed mesh shaded by tension: red = compression, green = expansion, black = none");
  cmd->frame.add_to(*sub);
  cmd->tension.add_to(*sub);
  sub->add_option("-o,--output", cmd->output, "Output image (.png)")->required();
  sub->add_option("--view", cmd->view, "front, side (= left), left, right, back, top, bottom, three-quarter");
  sub->add_option("--size", cmd->size, "Image width and height in pixels (default 800)");
  sub->add_option("--faces", cmd->faces, "Draw only faces FIRST:LAST (0-based, LAST excluded)");
  sub->add_option("--fit-faces", cmd->fit_faces,
                  "Fit the view to faces FIRST:LAST, e.g. 0:6560 for ICT-FaceKit's narrow face area");
  sub->add_flag("--force", cmd->force, "Overwrite the output if it exists");
  sub->callback([cmd] { run(*cmd); });
  add_viz_maps_command(*viz);
  add_viz_dataset_command(*viz);
}

}  // namespace furrow::cli
