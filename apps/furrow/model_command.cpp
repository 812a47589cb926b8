// furrow sample: faces drawn from a blendshape model's priors, or a captured weight animation
// replayed on it, written as OBJ meshes (the model's topology and UVs) plus a JSON of coefficients.
#include "commands.h"
#include "common.h"

#include <furrow/core/error.h>
#include <furrow/io/face_model_io.h>
#include <furrow/io/image_io.h>
#include <furrow/io/obj.h>
#include <furrow/model/face_model.h>
#include <furrow/model/sampling.h>
#include <furrow/render/preview.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

namespace furrow::cli {
namespace fs = std::filesystem;
namespace {

struct SampleCommand {
  std::string model, identity_modes, output, replay, frames;
  std::int64_t count = 1, first = 0;
  std::uint64_t seed = 0;
  double identity_scale = 1.0, identity_truncation = 3.0;
  bool no_identity = false, no_expression = false, no_pose = false, sample_identity = false;
  bool contact_sheet = false, force = false, quiet = false;
};

std::string numbered(const char* prefix, std::int64_t k, int width, const char* ext) {
  std::ostringstream s;
  s << prefix << std::setw(width) << std::setfill('0') << k << ext;
  return s.str();
}

nlohmann::json vector_json(const VectorXf& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Index k = 0; k < static_cast<Index>(v.size()); ++k) a.push_back(v[k]);
  return a;
}

nlohmann::json active_json(const VectorXf& w, const std::vector<std::string>& names) {
  nlohmann::json o = nlohmann::json::object();
  for (Index k = 0; k < static_cast<Index>(w.size()); ++k) {
    if (w[k] != 0.0f) o[names[k]] = w[k];
  }
  return o;
}

nlohmann::json pose_json(const HeadPose& p) {
  const Eigen::Matrix3d r = rotation_matrix(p);
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) rows.push_back({r(i, 0), r(i, 1), r(i, 2)});
  return {{"yaw_deg", p.yaw_deg}, {"pitch_deg", p.pitch_deg}, {"roll_deg", p.roll_deg}, {"rotation", rows}};
}

// A grid of front views of the first meshes (posed), for looking at what was drawn.
class ContactSheet {
public:
  ContactSheet(const FaceModel& model, std::int64_t count) : model_(model) {
    tiles_ = static_cast<Index>(std::min<std::int64_t>(count, 16));
    cols_ = std::min<Index>(tiles_, 4);
    rows_ = (tiles_ + cols_ - 1) / cols_;
    sheet_ = Image8(rows_ * kTile, cols_ * kTile, 3, ColorSpace::srgb, 235);
    options_.width = options_.height = kTile;
    // ICT-FaceKit: fit the view to the face area (polygons 0-9229) but draw everything (eyes, teeth).
    if (model.vertex_count() == 26719 && model.mean().face_count() == 26384) {
      options_.fit_first = 0;
      options_.fit_last = 9230;
    }
    colors_ = ColorsF::Constant(model.vertex_count(), 3, 0.0f);
    colors_.col(0).setConstant(0.80f);
    colors_.col(1).setConstant(0.66f);
    colors_.col(2).setConstant(0.58f);
  }
  bool wants(Index k) const { return k < tiles_; }
  void add(Index k, const MatrixX3fR& positions, const HeadPose& pose) {
    const Eigen::Matrix3f r = rotation_matrix(pose).cast<float>();
    const MatrixX3fR posed = positions * r.transpose();
    const Image8 tile = render_preview(model_.mean(), posed, colors_, options_);
    const Index y0 = (k / cols_) * kTile, x0 = (k % cols_) * kTile;
    for (Index y = 0; y < kTile; ++y) {
      std::copy_n(tile.pixels.begin() + static_cast<std::ptrdiff_t>(y) * kTile * 3, kTile * 3,
                  sheet_.pixels.begin() + (static_cast<std::ptrdiff_t>(y0 + y) * sheet_.width + x0) * 3);
    }
  }
  void write(const fs::path& path) const { write_image(path, sheet_, Overwrite::allow); }

private:
  static constexpr Index kTile = 320;
  const FaceModel& model_;
  Index tiles_ = 0, cols_ = 1, rows_ = 1;
  Image8 sheet_;
  PreviewOptions options_;
  ColorsF colors_;
};

void progress(const char* what, std::int64_t done, std::int64_t total, std::chrono::steady_clock::time_point start,
              bool quiet) {
  if (quiet || total < 2) return;
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::cerr << "\rsample: " << what << " " << done << "/" << total << " (" << std::fixed << std::setprecision(1)
            << (s > 0 ? done / s : 0.0) << " meshes/s)" << std::flush;
  if (done == total) std::cerr << "\n";
}

void write_mesh(const fs::path& path, const Mesh& mesh) {
  write_file_atomically(path, Overwrite::forbid, [&](std::ostream& o) { write_obj(o, mesh); });
}

void run_sample(const SampleCommand& cmd) {
  const bool replay = !cmd.replay.empty();
  require(replay || (cmd.count >= 1 && cmd.count <= 1000000), "--count must be 1 to 1000000; got " + std::to_string(cmd.count));
  require(cmd.first >= 0, "--first must be >= 0; got " + std::to_string(cmd.first));
  require(std::isfinite(cmd.identity_scale) && cmd.identity_scale >= 0, "--identity-scale must be >= 0");
  require(std::isfinite(cmd.identity_truncation) && cmd.identity_truncation > 0, "--identity-truncation must be > 0");
  require(replay || cmd.frames.empty(), "--frames needs --replay ANIM");
  require(replay || !cmd.sample_identity, "--sample-identity needs --replay ANIM");
  prepare_output_dir(cmd.output, cmd.force);

  const FaceModel model = read_model(cmd.model, cmd.identity_modes);
  SamplingOptions so;
  so.identity.scale = cmd.identity_scale;
  so.identity.truncation = cmd.identity_truncation;
  so.sample_identity = !cmd.no_identity;
  so.sample_expression = !cmd.no_expression;
  so.sample_pose = !cmd.no_pose;
  const FaceSampler sampler(model, so);

  // Replay input, checked before anything is written.
  WeightAnimation anim;
  ExpressionMapping mapping;
  Index f0 = 0, f1 = 0;
  if (replay) {
    anim = read_weight_animation(cmd.replay);
    mapping = map_expressions(anim.names, model.expression_names());
    require(mapping.unmapped_source.size() < anim.names.size(),
            cmd.replay + ": none of its " + std::to_string(anim.names.size()) +
                " blendshape names matches an expression of the model (" + model.source + ")");
    f1 = static_cast<Index>(anim.weights.rows());
    if (!cmd.frames.empty()) {
      Index a = 0, b = 0;
      parse_face_range(cmd.frames, a, b);
      require(b <= f1, "--frames " + cmd.frames + " is past the animation's " + std::to_string(f1) + " frames");
      f0 = a;
      f1 = b;
    }
  }

  const fs::path out = cmd.output;
  StagedDir staged(out, cmd.force);  // removed again unless committed
  const fs::path tmp = staged.path();
  {
    nlohmann::json j;
    j["furrow_samples"] = 1;
    j["model"] = {{"source", model.source},
                  {"unit", model.unit},
                  {"vertices", model.vertex_count()},
                  {"identity_names", model.identity_names()},
                  {"expression_names", model.expression_names()}};
    j["pose_applied_to_meshes"] = false;
    Mesh mesh = model.mean();
    const auto start = std::chrono::steady_clock::now();
    const std::int64_t total = replay ? f1 - f0 : cmd.count;
    ContactSheet sheet(model, total);
    nlohmann::json items = nlohmann::json::array();
    if (!replay) {
      j["seed"] = cmd.seed;
      j["first"] = cmd.first;
      j["count"] = cmd.count;
      j["prior"] = {{"identity", {{"distribution", "normal, truncated"},
                                  {"scale", so.identity.scale},
                                  {"truncation", so.identity.truncation},
                                  {"sampled", so.sample_identity}}},
                    {"expression", {{"prior", "furrow ARKit defaults (docs/model.md)"}, {"sampled", so.sample_expression}}},
                    {"pose", {{"yaw", {so.pose.yaw.sigma_deg, so.pose.yaw.limit_deg}},
                              {"pitch", {so.pose.pitch.sigma_deg, so.pose.pitch.limit_deg}},
                              {"roll", {so.pose.roll.sigma_deg, so.pose.roll.limit_deg}},
                              {"sampled", so.sample_pose}}}};
      for (std::int64_t i = 0; i < cmd.count; ++i) {
        const std::int64_t index = cmd.first + i;
        const FaceSample s = sampler.sample(cmd.seed, index);
        model.evaluate(s.identity, s.expression, mesh.positions);
        const std::string name = numbered("sample_", index, 6, ".obj");
        write_mesh(tmp / name, mesh);
        if (cmd.contact_sheet && sheet.wants(static_cast<Index>(i))) sheet.add(static_cast<Index>(i), mesh.positions, s.pose);
        items.push_back({{"index", index},
                         {"mesh", name},
                         {"identity", vector_json(s.identity)},
                         {"expression", vector_json(s.expression)},
                         {"active_expressions", active_json(s.expression, model.expression_names())},
                         {"pose", pose_json(s.pose)}});
        progress("mesh", i + 1, cmd.count, start, cmd.quiet);
      }
      j["samples"] = items;
    } else {
      VectorXf identity = VectorXf::Zero(model.identity_count());
      if (cmd.sample_identity) identity = sampler.sample(cmd.seed, cmd.first).identity;
      j["replay"] = {{"animation", anim.source},
                     {"frames", {f0, f1}},
                     {"identity", cmd.sample_identity ? "sample " + std::to_string(cmd.first) + " of seed " + std::to_string(cmd.seed)
                                                      : std::string("the model's mean")},
                     {"unmapped_source", mapping.unmapped_source},
                     {"undriven_target", mapping.undriven_target}};
      j["identity"] = vector_json(identity);
      for (Index f = f0; f < f1; ++f) {
        const VectorXf w = mapping.apply(anim.weights.row(f).transpose());
        model.evaluate(identity, w, mesh.positions);
        const std::string name = numbered("frame_", f, 4, ".obj");
        write_mesh(tmp / name, mesh);
        if (cmd.contact_sheet && sheet.wants(f - f0)) sheet.add(f - f0, mesh.positions, HeadPose{});
        nlohmann::json item = {{"frame", f},
                               {"time", anim.times[static_cast<std::size_t>(f)]},
                               {"mesh", name},
                               {"expression", vector_json(w)},
                               {"active_expressions", active_json(w, model.expression_names())}};
        if (!anim.head_rotation.empty()) {
          const Eigen::Vector4f& q = anim.head_rotation[static_cast<std::size_t>(f)];
          item["capture_head_rotation_xyzw"] = {q[0], q[1], q[2], q[3]};
        }
        items.push_back(item);
        progress("frame", f - f0 + 1, f1 - f0, start, cmd.quiet);
      }
      if (!anim.head_rotation.empty()) j["capture_head_rotation_track"] = anim.head_rotation_track;
      j["frames"] = items;
    }
    if (cmd.contact_sheet) sheet.write(tmp / "contact_sheet.png");
    write_file_atomically(tmp / (replay ? "frames.json" : "samples.json"), Overwrite::forbid,
                          [&](std::ostream& o) { o << j.dump(1) << "\n"; });
  }
  staged.commit();
  if (!cmd.quiet) {
    std::cout << "wrote " << (replay ? f1 - f0 : cmd.count) << (replay ? " replayed frames" : " sampled faces") << " of "
              << model.source << " to " << out.string() << "\n";
  }
}

}  // namespace

void add_model_commands(CLI::App& app) {
  auto cmd = std::make_shared<SampleCommand>();
  CLI::App* sub = app.add_subcommand(
      "sample", "Faces drawn from a blendshape model's priors (or a captured animation replayed): OBJ meshes + JSON");
  sub->add_option("--model", cmd->model, "ICT-FaceKit folder, Surrey Face Model (.bin or folder), or glTF with morph targets")
      ->required();
  add_identity_modes_option(*sub, cmd->identity_modes);
  CLI::Option* count = sub->add_option("--count", cmd->count, "Number of faces (default 1)");
  sub->add_option("--seed", cmd->seed, "Seed (default 0): sample i of a seed is the same on every run and machine");
  sub->add_option("--first", cmd->first, "Index of the first sample (default 0), for shards");
  sub->add_option("--identity-scale", cmd->identity_scale, "Standard deviation of identity coefficients (default 1)");
  sub->add_option("--identity-truncation", cmd->identity_truncation, "Truncate identity coefficients at this many sigma (default 3)");
  sub->add_flag("--no-identity", cmd->no_identity, "Keep the mean identity");
  sub->add_flag("--no-expression", cmd->no_expression, "Keep the neutral expression");
  CLI::Option* no_pose = sub->add_flag("--no-pose", cmd->no_pose, "Keep the head pose at 0");
  CLI::Option* no_expression = sub->get_option("--no-expression");
  // A replay writes the captured frames (no count) with the capture's expressions and no sampled pose:
  // these flags would be silently ignored, so they are refused.
  sub->add_option("--replay", cmd->replay, "Captured weights (facecap-style JSON, or a glTF's weight animation) to replay")
      ->excludes(count)
      ->excludes(no_pose)
      ->excludes(no_expression);
  sub->add_option("--frames", cmd->frames, "With --replay: frames FIRST:END, END excluded (default all)");
  sub->add_flag("--sample-identity", cmd->sample_identity, "With --replay: use the identity of sample --first of --seed");
  sub->add_flag("--contact-sheet", cmd->contact_sheet, "Also write contact_sheet.png: front views of the first 16 (posed)");
  sub->add_option("-o,--output", cmd->output, "Output folder")->required();
  sub->add_flag("--force", cmd->force, "Replace the output folder if it exists");
  sub->add_flag("--quiet", cmd->quiet, "No progress or summary");
  sub->callback([cmd] { run_sample(*cmd); });
}

}  // namespace furrow::cli
