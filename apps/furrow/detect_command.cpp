// furrow detect --images DIR -o DIR [--model PATH] [--upsample N] [--one-based] [--force]
// dlib's face detector + 68-point shape predictor; one .pts per image with a face (the largest one).
#include "commands.h"
#include "common.h"

#include <furrow/core/error.h>
#include <furrow/detect/face_landmarks.h>
#include <furrow/eval/landmarks.h>
#include <furrow/io/image_io.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <map>

namespace furrow::cli {
namespace {
namespace fs = std::filesystem;

struct DetectCommand {
  std::string images, output, model;
  int upsample = 1;
  double adjust_threshold = 0.0;
  bool one_based = false;
  bool force = false;
};

bool is_photo(const fs::path& p) {
  static const char* const kExt[] = {".png", ".jpg", ".jpeg", ".ppm", ".pgm", ".pnm", ".tif", ".tiff"};
  const std::string ext = extension_of(p);
  for (const char* e : kExt) {
    if (ext == e) return true;
  }
  return false;
}

void run(const DetectCommand& cmd) {
  const Overwrite overwrite = overwrite_flag(cmd.force);
  std::error_code ec;
  const fs::path input = cmd.images;
  if (!fs::exists(input, ec)) throw IoError("cannot open " + cmd.images + ": no such file or folder");
  std::vector<fs::path> images;
  if (fs::is_directory(input, ec)) {
    for (const auto& e : fs::directory_iterator(input, ec)) {
      if (e.is_regular_file(ec) && is_photo(e.path())) images.push_back(e.path());
    }
    if (ec) throw IoError("cannot list " + cmd.images + ": " + ec.message());
    std::sort(images.begin(), images.end());
    if (images.empty()) {
      throw InvalidInput("folder " + cmd.images + " has no images (.png, .jpg, .jpeg, .ppm, .pgm, .pnm, .tif)");
    }
  } else {
    if (!is_photo(input)) throw InvalidInput(cmd.images + ": not an image file (.png, .jpg, .ppm, .tif, ...)");
    images.push_back(input);
  }
  std::map<std::string, fs::path> keys;
  for (const auto& p : images) {
    const std::string key = landmark_key(p.filename().string());
    if (keys.count(key)) {
      throw InvalidInput("two images would write " + key + ".pts: " + keys[key].filename().string() + " and " +
                         p.filename().string());
    }
    keys[key] = p;
  }

  const fs::path out_dir = cmd.output;
  if (fs::exists(out_dir, ec) && !fs::is_directory(out_dir, ec)) {
    throw IoError("-o " + cmd.output + " is a file; expected a folder");
  }
  const fs::path parent = out_dir.has_parent_path() ? out_dir.parent_path() : fs::path(".");
  const bool create_dir = !fs::exists(out_dir, ec);
  if (create_dir && !fs::is_directory(parent, ec)) throw IoError("output folder " + parent.string() + " does not exist");
  if (!create_dir) {
    for (const auto& [key, p] : keys) check_output_path(out_dir / (key + ".pts"), overwrite);
  }

  FaceDetectorOptions options;
  if (!cmd.model.empty()) options.shape_predictor = cmd.model;
  options.upsample = cmd.upsample;
  options.adjust_threshold = cmd.adjust_threshold;
  FaceLandmarkDetector detector(options);

  // Detect everything first; write only when every image was read and processed.
  struct Result {
    std::string key;
    fs::path image;
    std::size_t faces = 0;
    FaceDetection face;
  };
  std::vector<Result> results;
  for (const auto& [key, path] : keys) {
    const Image8 image = read_image8(path);
    std::vector<FaceDetection> faces;
    try {
      faces = detector.detect(image);
    } catch (const InvalidInput& e) {
      throw InvalidInput(path.string() + ": " + e.what());
    }
    Result r{key, path, faces.size(), {}};
    if (!faces.empty()) r.face = faces.front();
    results.push_back(std::move(r));
  }

  if (create_dir) {
    fs::create_directory(out_dir, ec);
    if (ec) throw IoError("cannot create " + out_dir.string() + ": " + ec.message());
  }
  std::vector<fs::path> written;
  try {
    for (const auto& r : results) {
      if (r.faces == 0) continue;
      const fs::path pts = out_dir / (r.key + ".pts");
      write_pts(pts, cmd.one_based ? Landmarks(r.face.landmarks.array() + 1.0) : r.face.landmarks, overwrite);
      written.push_back(pts);
    }
  } catch (...) {
    for (const auto& p : written) fs::remove(p, ec);
    if (create_dir) fs::remove(out_dir, ec);
    throw;
  }

  std::size_t with_face = 0;
  for (const auto& r : results) {
    if (r.faces == 0) {
      std::cout << r.image.filename().string() << ": no face found\n";
      continue;
    }
    ++with_face;
    char box[160];
    std::snprintf(box, sizeof box, "box (%.0f, %.0f)-(%.0f, %.0f), score %.3f", r.face.left, r.face.top, r.face.right,
                  r.face.bottom, r.face.score);
    std::cout << r.image.filename().string() << ": " << r.faces << " face" << (r.faces == 1 ? "" : "s") << ", wrote "
              << (out_dir / (r.key + ".pts")).string() << (r.faces > 1 ? " (the largest) " : " ") << box << "\n";
  }
  std::cout << "detect: " << with_face << " of " << results.size() << " image" << (results.size() == 1 ? "" : "s")
            << " with a face\n";
}

}  // namespace

void add_detect_command(CLI::App& app) {
  auto cmd = std::make_shared<DetectCommand>();
  CLI::App* sub = app.add_subcommand(
      "detect", "68-point landmarks with dlib's face detector and shape predictor: one .pts per image with a face");
  sub->add_option("--images", cmd->images, "A folder of images (.png, .jpg, .ppm, .tif, ...) or one image")->required();
  sub->add_option("-o,--output", cmd->output, "Output folder for <image stem>.pts (created if missing)")->required();
  sub->add_option("--model", cmd->model,
                  "dlib shape predictor (default " + default_dlib_shape_predictor().string() + ", package libdlib-data)");
  sub->add_option("--upsample", cmd->upsample, "Times to double the image before detection, 0 to 3 (default 1)");
  sub->add_option("--adjust-threshold", cmd->adjust_threshold,
                  "Added to the detector's threshold; negative finds more faces (default 0)");
  sub->add_flag("--one-based", cmd->one_based,
                "Write 1-based coordinates (x + 1, y + 1), 300-W's Matlab convention, instead of dlib's 0-based pixels");
  sub->add_flag("--force", cmd->force, "Overwrite .pts files that exist");
  sub->callback([cmd] { run(*cmd); });
}

}  // namespace furrow::cli
