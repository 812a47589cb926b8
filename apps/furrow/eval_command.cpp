// furrow eval landmarks --pred DIR|FILE --gt DIR|FILE [--subset LIST] [--labels eyes.csv] --out report.json
// furrow eval normals --pred DIR --gt DIR [--mask DIR] [--out report.json] [--csv images.csv]
#include "commands.h"
#include "common.h"

#include <furrow/core/error.h>
#include <furrow/eval/ced_plot.h>
#include <furrow/eval/evaluation.h>
#include <furrow/eval/landmarks.h>
#include <furrow/eval/normals.h>
#include <furrow/io/image_io.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <optional>
#include <sstream>

namespace furrow::cli {
namespace {
namespace fs = std::filesystem;
using ordered_json = nlohmann::ordered_json;

// Several outputs written one after another: if a later one fails, the earlier ones are removed, so a
// failed run leaves nothing behind.
class OutputBatch {
public:
  ~OutputBatch() {
    if (committed_) return;
    for (const auto& p : written_) {
      std::error_code ec;
      fs::remove(p, ec);
    }
  }
  void wrote(const fs::path& p) { written_.push_back(p); }
  void commit() { committed_ = true; }

private:
  std::vector<fs::path> written_;
  bool committed_ = false;
};

std::string fmt(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string fmt_opt(const std::optional<double>& v, double scale, int decimals) {
  return v ? fmt(*v * scale, decimals) : std::string("-");
}

std::string g9(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

ordered_json json_opt(const std::optional<double>& v) { return v ? ordered_json(*v) : ordered_json(nullptr); }

std::string pad(const std::string& s, std::size_t width, bool right = true) {
  if (s.size() >= width) return s;
  return right ? std::string(width - s.size(), ' ') + s : s + std::string(width - s.size(), ' ');
}

fs::path with_suffix(const fs::path& out, const std::string& suffix) {
  fs::path p = out;
  p.replace_filename(out.stem().string() + suffix);
  return p;
}

bool is_single_face_file(const fs::path& p) {
  std::error_code ec;
  if (fs::is_directory(p, ec)) return false;
  std::string low = p.filename().string();
  for (char& c : low) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return low.ends_with(".pts") || low.ends_with("_ldmks.txt");
}

LandmarkTable map_wflw(const LandmarkTable& table, const std::string& what) {
  LandmarkTable out;
  for (const auto& [key, l] : table) {
    out.emplace(key, l.rows() == kWflw98 ? wflw98_to_ibug70(l, what + " '" + key + "'") : l);
  }
  return out;
}

// ---- eval landmarks ---------------------------------------------------------------------------------

struct LandmarksCommand {
  std::string pred, gt, labels, out, csv, plot;
  std::vector<std::string> subsets;
  std::string normalization = "inter_ocular";
  double threshold = 0.10;
  bool wflw98 = false;
  bool missing_excluded = false;
  bool force = false;
};

std::string status_csv(const LandmarkEvaluation& ev, const EyeLabels& labels) {
  struct Row {
    std::string status;
    std::optional<ImageLandmarkScore> score;
    std::optional<EyeLabel> label;
    std::optional<double> opening;
  };
  std::map<std::string, Row> rows;
  for (const auto& s : ev.scores) {
    rows[s.image].status = "scored";
    rows[s.image].score = s;
  }
  for (const auto& i : ev.missing_predictions) rows[i].status = "missing_prediction";
  for (const auto& i : ev.degenerate_ground_truth) rows[i].status = "degenerate_ground_truth";
  for (const auto& [image, label] : labels) {
    Row& r = rows[image];
    r.label = label;
    if (r.status.empty()) r.status = "labelled";
  }
  for (const auto& e : ev.eye_opening) rows[e.image].opening = e.error;
  for (const auto& x : ev.labels_without_prediction) {
    if (rows[x.image].status == "labelled") rows[x.image].status = "missing_prediction";
  }
  std::ostringstream s;
  s << "image,status,normalizer_px,nme,eyelid_error,eye_label,eye_opening_error\n";
  for (const auto& [image, r] : rows) {
    s << image << "," << r.status << ",";
    if (r.score) s << g9(r.score->normalizer) << "," << g9(r.score->nme) << "," << g9(r.score->eyelid_error);
    else s << ",,";
    s << "," << (r.label ? std::string(to_string(*r.label)) : std::string()) << ",";
    if (r.opening) s << g9(*r.opening);
    s << "\n";
  }
  return s.str();
}

ordered_json summary_json(const LandmarkSummary& s) {
  ordered_json j;
  j["subset"] = s.subset;
  j["ground_truth_images"] = s.ground_truth_images;
  j["scored"] = s.scored;
  j["missing_predictions"] = s.missing_predictions;
  j["degenerate_ground_truth"] = s.degenerate;
  j["not_in_data"] = s.not_in_data;
  j["mean_nme"] = json_opt(s.mean_nme);
  j["median_nme"] = json_opt(s.median_nme);
  j["failure_rate"] = json_opt(s.failure_rate);
  j["auc"] = json_opt(s.auc);
  j["mean_eyelid_error"] = json_opt(s.mean_eyelid_error);
  j["eye_opening"] = {
      {"closed", {{"images", s.closed_images}, {"missing_predictions", s.closed_missing},
                  {"mean_error", json_opt(s.mean_closed_opening_error)}}},
      {"wink", {{"images", s.wink_images}, {"missing_predictions", s.wink_missing},
                {"mean_error", json_opt(s.mean_wink_opening_error)}}}};
  return j;
}

void run_landmarks(const LandmarksCommand& cmd) {
  const Overwrite overwrite = overwrite_flag(cmd.force);
  if (extension_of(cmd.out) != ".json") throw InvalidInput("--out must be a .json path; got " + cmd.out);
  const fs::path csv_path = cmd.csv.empty() ? with_suffix(cmd.out, ".csv") : fs::path(cmd.csv);
  const fs::path plot_path = cmd.plot.empty() ? with_suffix(cmd.out, "_ced.png") : fs::path(cmd.plot);
  if (extension_of(csv_path) != ".csv") throw InvalidInput("--csv must be a .csv path; got " + csv_path.string());
  const std::string plot_ext = extension_of(plot_path);
  if (plot_ext != ".png" && plot_ext != ".tif" && plot_ext != ".tiff") {
    throw InvalidInput("--plot must be a .png or .tif path; got " + plot_path.string());
  }
  if (csv_path == fs::path(cmd.out) || plot_path == fs::path(cmd.out) || csv_path == plot_path) {
    throw InvalidInput("--out, --csv and --plot must be three different files");
  }
  LandmarkEvaluationOptions options;
  options.normalization = parse_nme_normalization(cmd.normalization);
  require(std::isfinite(cmd.threshold) && cmd.threshold > 0 && cmd.threshold <= 1,
          "--threshold must be in (0, 1]; got " + std::to_string(cmd.threshold));
  options.threshold = cmd.threshold;
  options.missing_as_failures = !cmd.missing_excluded;
  for (const fs::path& p : {fs::path(cmd.out), csv_path, plot_path}) check_output_path(p, overwrite);

  LandmarkTable gt = read_landmarks(cmd.gt);
  LandmarkTable pred = read_landmarks(cmd.pred);
  if (cmd.wflw98) {
    gt = map_wflw(gt, "ground truth");
    pred = map_wflw(pred, "prediction");
  }
  // One file against one file: compare them whatever their names.
  if (is_single_face_file(cmd.pred) && is_single_face_file(cmd.gt) && pred.size() == 1 && gt.size() == 1 &&
      pred.begin()->first != gt.begin()->first) {
    Landmarks l = pred.begin()->second;
    pred = {{gt.begin()->first, std::move(l)}};
  }
  EyeLabels labels;
  if (!cmd.labels.empty()) labels = read_eye_labels(cmd.labels);
  std::vector<Subset> subsets;
  for (const auto& path : cmd.subsets) {
    Subset subset = read_subset(path);
    if (subset.name == "all") throw InvalidInput("a subset may not be named 'all' (the file stem of " + path + ")");
    for (const auto& other : subsets) {
      if (other.name == subset.name) {
        throw InvalidInput("two subsets are named '" + subset.name + "' (a subset is named by its file stem)");
      }
    }
    subsets.push_back(std::move(subset));
  }

  const LandmarkEvaluation ev = evaluate_landmarks(pred, gt, labels, options);
  if (ev.scores.empty() && ev.eye_opening.empty()) {
    std::string msg = "no image could be scored: " + std::to_string(gt.size()) + " ground-truth image" +
                      (gt.size() == 1 ? "" : "s") + " and " + std::to_string(pred.size()) + " prediction" +
                      (pred.size() == 1 ? "" : "s");
    if (!ev.unmatched_predictions.empty()) {
      msg += "; no prediction matches a ground-truth name (e.g. prediction '" + ev.unmatched_predictions.front() +
             "', ground truth '" + gt.begin()->first + "')";
    } else if (!ev.degenerate_ground_truth.empty()) {
      msg += "; every matched ground truth has a zero normaliser";
    }
    throw InvalidInput(msg);
  }
  std::vector<LandmarkSummary> summaries;
  summaries.push_back(summarize_landmarks(ev, "all", nullptr, options));
  for (const auto& s : subsets) summaries.push_back(summarize_landmarks(ev, s.name, &s.images, options));

  // Build every output in memory first.
  const std::string csv_text = status_csv(ev, labels);
  std::vector<CedCurve> curves;
  for (const auto& s : summaries) {
    if (!s.ced_errors.empty()) curves.push_back({s.subset, s.ced_errors});
  }
  CedPlotOptions plot_options;
  plot_options.max_error = options.threshold;
  plot_options.x_label = std::string("NME / ") +
                         (options.normalization == NmeNormalization::inter_ocular  ? "INTER-OCULAR"
                          : options.normalization == NmeNormalization::inter_pupil ? "INTER-PUPIL"
                                                                                   : "BOX DIAGONAL");
  if (curves.empty()) curves.push_back({"", {}});
  const Image8 plot = plot_ced(curves, plot_options);

  ordered_json report;
  report["prediction"] = cmd.pred;
  report["ground_truth"] = cmd.gt;
  report["labels"] = cmd.labels.empty() ? ordered_json(nullptr) : ordered_json(cmd.labels);
  report["normalization"] = std::string(to_string(options.normalization));
  report["threshold"] = options.threshold;
  report["auc_step"] = options.auc_step;
  report["missing_predictions_are_failures"] = options.missing_as_failures;
  report["summaries"] = ordered_json::array();
  for (const auto& s : summaries) report["summaries"].push_back(summary_json(s));
  ordered_json labelled_missing = ordered_json::array();
  for (const auto& x : ev.labels_without_prediction) labelled_missing.push_back(x.image);
  report["excluded"] = {{"missing_predictions", ev.missing_predictions},
                        {"degenerate_ground_truth", ev.degenerate_ground_truth},
                        {"unmatched_predictions", ev.unmatched_predictions},
                        {"labels_without_prediction", labelled_missing},
                        {"open_labels", ev.open_labels}};
  report["images_csv"] = csv_path.string();
  report["ced_plot"] = plot_path.string();
  // File names may not be UTF-8: replaced (U+FFFD) in the report rather than failing the run.
  const std::string json_text = report.dump(2, ' ', false, ordered_json::error_handler_t::replace) + "\n";

  OutputBatch batch;
  write_file_atomically(csv_path, overwrite, [&](std::ostream& o) { o << csv_text; });
  batch.wrote(csv_path);
  write_image(plot_path, plot, overwrite);
  batch.wrote(plot_path);
  write_file_atomically(cmd.out, overwrite, [&](std::ostream& o) { o << json_text; });
  batch.commit();

  // The table (the paper's Tables 1 and 2).
  const std::string x = fmt(options.threshold * 100, options.threshold * 100 == std::round(options.threshold * 100) ? 0 : 1);
  std::cout << "landmarks: NME over the " << to_string(options.normalization) << " normaliser"
            << (options.normalization == NmeNormalization::inter_ocular ? " (outer eye corners 36-45)" : "")
            << ", FR@" << x << "% and AUC@" << x << "% over ground-truth images"
            << (options.missing_as_failures ? " (missing predictions count as failures)" : "") << "\n";
  std::cout << pad("subset", 14, false) << pad("images", 8) << pad("scored", 8) << pad("missing", 9)
            << pad("excluded", 10) << pad("NME %", 9) << pad("FR@" + x + "% (%)", 13) << pad("AUC@" + x + "%", 10)
            << pad("eyelid %", 10) << "\n";
  for (const auto& s : summaries) {
    std::cout << pad(s.subset, 14, false) << pad(std::to_string(s.ground_truth_images), 8)
              << pad(std::to_string(s.scored), 8) << pad(std::to_string(s.missing_predictions), 9)
              << pad(std::to_string(s.degenerate), 10) << pad(fmt_opt(s.mean_nme, 100, 2), 9)
              << pad(fmt_opt(s.failure_rate, 100, 2), 13) << pad(fmt_opt(s.auc, 1, 4), 10)
              << pad(fmt_opt(s.mean_eyelid_error, 100, 2), 10) << "\n";
  }
  if (!labels.empty()) {
    std::cout << "eye opening (no ground-truth landmarks): predicted aperture over the predicted box diagonal; "
                 "closed = both eyes, wink = the closed eye\n";
    std::cout << pad("subset", 14, false) << pad("closed", 8) << pad("missing", 9) << pad("error %", 9)
              << pad("wink", 8) << pad("missing", 9) << pad("error %", 9) << "\n";
    for (const auto& s : summaries) {
      std::cout << pad(s.subset, 14, false) << pad(std::to_string(s.closed_images), 8)
                << pad(std::to_string(s.closed_missing), 9) << pad(fmt_opt(s.mean_closed_opening_error, 100, 2), 9)
                << pad(std::to_string(s.wink_images), 8) << pad(std::to_string(s.wink_missing), 9)
                << pad(fmt_opt(s.mean_wink_opening_error, 100, 2), 9) << "\n";
    }
  }
  for (const auto& s : summaries) {
    if (s.not_in_data > 0) {
      std::cerr << "warning: subset '" << s.subset << "' names " << s.not_in_data
                << " image(s) with neither ground truth nor an eye label\n";
    }
  }
  if (!ev.unmatched_predictions.empty()) {
    std::cerr << "warning: " << ev.unmatched_predictions.size()
              << " prediction(s) have no ground truth or label and were ignored (e.g. '"
              << ev.unmatched_predictions.front() << "')\n";
  }
  std::cout << "wrote " << cmd.out << ", " << csv_path.string() << ", " << plot_path.string() << "\n";
}

// ---- eval normals -----------------------------------------------------------------------------------

struct NormalsCommand {
  std::string pred, gt, mask, out, csv;
  std::string encoding = "auto";
  double unit_tolerance = 0.25;
  bool force = false;
};

bool is_image_file(const fs::path& p) {
  static const char* const kExt[] = {".png", ".exr", ".tif", ".tiff", ".jpg", ".jpeg", ".hdr", ".ppm", ".pgm", ".pnm"};
  const std::string ext = extension_of(p);
  for (const char* e : kExt) {
    if (ext == e) return true;
  }
  return false;
}

// Image files of a folder by key, or a single file.
std::map<std::string, fs::path> image_files(const fs::path& path, const std::string& what) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError("cannot open " + what + " " + path.string() + ": no such file or folder");
  std::map<std::string, fs::path> files;
  if (!fs::is_directory(path, ec)) {
    files[landmark_key(path.filename().string())] = path;
    return files;
  }
  std::vector<fs::path> entries;
  for (const auto& e : fs::directory_iterator(path, ec)) {
    if (e.is_regular_file(ec) && is_image_file(e.path())) entries.push_back(e.path());
  }
  std::sort(entries.begin(), entries.end());
  for (const auto& p : entries) {
    const std::string key = landmark_key(p.filename().string());
    if (files.count(key)) {
      throw InvalidInput(what + " folder " + path.string() + " has two images for '" + key + "': " +
                         files[key].filename().string() + " and " + p.filename().string());
    }
    files[key] = p;
  }
  if (files.empty()) throw InvalidInput(what + " folder " + path.string() + " has no images (.png, .exr, .tif, ...)");
  return files;
}

ImageF read_normals(const fs::path& path, const std::string& encoding) {
  ImageFileF file = read_image_float(path);
  if (file.image.channels < 3) {
    throw InvalidInput(path.string() + " has " + std::to_string(file.image.channels) +
                       " channels; a normal map needs 3 (x, y, z)");
  }
  NormalEncoding e = NormalEncoding::signed_unit;
  if (encoding == "unsigned" || (encoding == "auto" && !file.floating_point)) e = NormalEncoding::unsigned_unit;
  return decode_normal_map(file.image, e);
}

ordered_json stats_json(const NormalErrorStats& s) {
  return {{"pixels", s.pixels},           {"mean_deg", s.mean_deg},       {"median_deg", s.median_deg},
          {"under_11_25", s.under_11_25}, {"under_22_5", s.under_22_5}, {"under_30", s.under_30},
          {"mean_cosine", s.mean_cosine}};
}

void run_normals(const NormalsCommand& cmd) {
  const Overwrite overwrite = overwrite_flag(cmd.force);
  if (!cmd.out.empty() && extension_of(cmd.out) != ".json") throw InvalidInput("--out must be a .json path; got " + cmd.out);
  if (!cmd.csv.empty() && extension_of(cmd.csv) != ".csv") throw InvalidInput("--csv must be a .csv path; got " + cmd.csv);
  if (!cmd.out.empty() && cmd.out == cmd.csv) throw InvalidInput("--out and --csv must be different files");
  NormalErrorOptions options;
  options.unit_tolerance = cmd.unit_tolerance;
  require(std::isfinite(options.unit_tolerance) && options.unit_tolerance > 0 && options.unit_tolerance < 1,
          "--unit-tolerance must be in (0, 1); got " + std::to_string(options.unit_tolerance));
  if (!cmd.out.empty()) check_output_path(cmd.out, overwrite);
  if (!cmd.csv.empty()) check_output_path(cmd.csv, overwrite);

  const auto gt_files = image_files(cmd.gt, "ground-truth");
  const auto pred_files = image_files(cmd.pred, "prediction");
  std::map<std::string, fs::path> mask_files;
  if (!cmd.mask.empty()) mask_files = image_files(cmd.mask, "mask");
  const bool single = gt_files.size() == 1 && pred_files.size() == 1 && !fs::is_directory(cmd.gt) &&
                      !fs::is_directory(cmd.pred);

  struct ImageRow {
    std::string image;
    NormalErrors errors;
    std::optional<NormalErrorStats> stats;
  };
  std::vector<ImageRow> rows;
  std::vector<std::string> missing;
  NormalErrors pooled;
  for (const auto& [key, gt_path] : gt_files) {
    auto p = single ? pred_files.begin() : pred_files.find(key);
    if (p == pred_files.end()) {
      missing.push_back(key);
      continue;
    }
    const ImageF gt = read_normals(gt_path, cmd.encoding);
    const ImageF pred = read_normals(p->second, cmd.encoding);
    ImageRow row{key, {}, std::nullopt};
    try {
      if (!cmd.mask.empty()) {
        auto m = single && mask_files.size() == 1 ? mask_files.begin() : mask_files.find(key);
        if (m == mask_files.end()) throw IoError("mask folder " + cmd.mask + " has no image for '" + key + "'");
        row.errors = normal_errors(pred, gt, read_image8(m->second), options);
      } else {
        row.errors = normal_errors(pred, gt, options);
      }
    } catch (const InvalidInput& e) {
      throw InvalidInput("'" + key + "': " + e.what());
    }
    if (row.errors.scored() > 0) row.stats = summarize_normal_errors(row.errors);
    pooled.append(row.errors);
    rows.push_back(std::move(row));
  }
  if (rows.empty()) {
    throw InvalidInput("no prediction matches a ground-truth image (e.g. ground truth '" + gt_files.begin()->first +
                       "', prediction '" + pred_files.begin()->first + "')");
  }
  if (pooled.scored() == 0) {
    throw InvalidInput("no pixel could be scored: " + std::to_string(pooled.outside_mask) + " outside the mask, " +
                       std::to_string(pooled.invalid_ground_truth) + " without a unit ground-truth normal, " +
                       std::to_string(pooled.invalid_prediction) + " with an invalid prediction");
  }
  const NormalErrorStats all = summarize_normal_errors(pooled);

  std::string csv_text = "image,pixels,outside_mask,invalid_ground_truth,invalid_prediction,mean_deg,median_deg,"
                         "under_11_25,under_22_5,under_30,mean_cosine\n";
  for (const auto& r : rows) {
    csv_text += r.image + "," + std::to_string(r.errors.scored()) + "," + std::to_string(r.errors.outside_mask) + "," +
                std::to_string(r.errors.invalid_ground_truth) + "," + std::to_string(r.errors.invalid_prediction);
    if (r.stats) {
      csv_text += "," + g9(r.stats->mean_deg) + "," + g9(r.stats->median_deg) + "," + g9(r.stats->under_11_25) + "," +
                  g9(r.stats->under_22_5) + "," + g9(r.stats->under_30) + "," + g9(r.stats->mean_cosine);
    } else {
      csv_text += ",,,,,,";
    }
    csv_text += "\n";
  }
  ordered_json report;
  report["prediction"] = cmd.pred;
  report["ground_truth"] = cmd.gt;
  report["mask"] = cmd.mask.empty() ? ordered_json(nullptr) : ordered_json(cmd.mask);
  report["encoding"] = cmd.encoding;
  report["unit_tolerance"] = options.unit_tolerance;
  report["all"] = stats_json(all);
  report["excluded"] = {{"missing_predictions", missing},
                        {"outside_mask_pixels", pooled.outside_mask},
                        {"invalid_ground_truth_pixels", pooled.invalid_ground_truth},
                        {"invalid_prediction_pixels", pooled.invalid_prediction}};
  report["images"] = ordered_json::array();
  for (const auto& r : rows) {
    ordered_json j = r.stats ? stats_json(*r.stats) : ordered_json{{"pixels", 0}};
    j["image"] = r.image;
    report["images"].push_back(j);
  }

  OutputBatch batch;
  if (!cmd.csv.empty()) {
    write_file_atomically(cmd.csv, overwrite, [&](std::ostream& o) { o << csv_text; });
    batch.wrote(cmd.csv);
  }
  if (!cmd.out.empty()) {
    write_file_atomically(cmd.out, overwrite, [&](std::ostream& o) {
      o << report.dump(2, ' ', false, ordered_json::error_handler_t::replace) << "\n";
    });
  }
  batch.commit();

  std::cout << "normals: " << rows.size() << " image" << (rows.size() == 1 ? "" : "s") << ", " << all.pixels
            << " pixels scored (" << pooled.outside_mask << " outside the mask, " << pooled.invalid_ground_truth
            << " without a unit ground-truth normal, " << pooled.invalid_prediction << " invalid predictions)";
  if (!missing.empty()) std::cout << "; " << missing.size() << " ground-truth image(s) without a prediction";
  std::cout << "\n";
  std::cout << pad("image", 16, false) << pad("pixels", 10) << pad("mean deg", 10) << pad("median", 9)
            << pad("<11.25 %", 10) << pad("<22.5 %", 9) << pad("<30 %", 8) << pad("cosine", 9) << "\n";
  auto line = [&](const std::string& name, const NormalErrorStats& s) {
    std::cout << pad(name, 16, false) << pad(std::to_string(s.pixels), 10) << pad(fmt(s.mean_deg, 2), 10)
              << pad(fmt(s.median_deg, 2), 9) << pad(fmt(s.under_11_25 * 100, 1), 10)
              << pad(fmt(s.under_22_5 * 100, 1), 9) << pad(fmt(s.under_30 * 100, 1), 8) << pad(fmt(s.mean_cosine, 4), 9)
              << "\n";
  };
  if (rows.size() > 1) {
    for (const auto& r : rows) {
      if (r.stats) line(r.image, *r.stats);
    }
  }
  line("all", all);
}

}  // namespace

void add_eval_command(CLI::App& app) {
  CLI::App* eval = app.add_subcommand("eval", "Score predictions against ground truth (docs/eval.md)");
  eval->require_subcommand(1);

  auto lm = std::make_shared<LandmarksCommand>();
  CLI::App* l = eval->add_subcommand(
      "landmarks", "Landmark NME, FR@x, AUC@x, eyelid and eye-opening errors, per subset; a table, JSON, CSV and CED plot");
  l->add_option("--pred", lm->pred, "Predictions: a folder of .pts / _ldmks.txt, or a .pts, _ldmks.txt, .json, .csv")
      ->required();
  l->add_option("--gt", lm->gt, "Ground truth: a folder or file, as --pred")->required();
  l->add_option("--subset", lm->subsets,
                "Subset list files (one image name per line; the subset is named by the file stem); "
                "repeat or separate with commas")
      ->delimiter(',');
  l->add_option("--labels", lm->labels, "Eye labels CSV 'image,label' (open, closed, wink_left, wink_right)");
  l->add_option("--out", lm->out, "Report JSON")->required();
  l->add_option("--csv", lm->csv, "Per-image CSV (default: --out with .csv)");
  l->add_option("--plot", lm->plot, "CED plot PNG (default: --out's stem + _ced.png)");
  l->add_option("--normalization", lm->normalization, "inter_ocular (default), inter_pupil or bbox_diagonal");
  l->add_option("--threshold", lm->threshold, "x of FR@x and AUC@x as a fraction of the normaliser (default 0.10)");
  l->add_flag("--wflw98", lm->wflw98, "Map 98-point (WFLW) sets to iBUG 68 + pupils first (docs/eval.md)");
  l->add_flag("--missing-excluded", lm->missing_excluded,
              "Leave missing predictions out of FR and AUC (default: they count as failures)");
  l->add_flag("--force", lm->force, "Overwrite outputs that exist");
  l->callback([lm] { run_landmarks(*lm); });

  auto nm = std::make_shared<NormalsCommand>();
  CLI::App* n = eval->add_subcommand(
      "normals", "Surface-normal angular error: mean, median, % under 11.25/22.5/30 degrees, mean cosine");
  n->add_option("--pred", nm->pred, "Predicted normal maps: a folder (matched to --gt by file stem) or one file")
      ->required();
  n->add_option("--gt", nm->gt, "Ground-truth normal maps: a folder or one file")->required();
  n->add_option("--mask", nm->mask, "Masks (folder or file; a pixel counts where the first channel >= 128)");
  n->add_option("--encoding", nm->encoding,
                "auto (default: float files signed, 8/16-bit files (n+1)/2), signed or unsigned")
      ->check(CLI::IsMember({"auto", "signed", "unsigned"}));
  n->add_option("--unit-tolerance", nm->unit_tolerance,
                "Ground-truth normals whose length differs from 1 by more than this are not surface (default 0.25)");
  n->add_option("--out", nm->out, "Report JSON");
  n->add_option("--csv", nm->csv, "Per-image CSV");
  n->add_flag("--force", nm->force, "Overwrite outputs that exist");
  n->callback([nm] { run_normals(*nm); });

  add_eval_wrinkles_command(*eval);
}

}  // namespace furrow::cli
