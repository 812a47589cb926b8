// furrow build-identity: the paper's route from scans to wrinkle maps in one command (docs/fitting.md#build-identity):
// the neutral scan fitted (furrow fit), each expression scan fitted with that identity held and its
// texture moved and cleaned (furrow fit-expressions), the expressions aggregated (furrow build-maps),
// with a report and pictures of each step. The steps are the commands themselves, run in this
// process; the report gives each one's command line. The work goes to OUT.partial, one finished step
// at a time, so a run that stops is resumed by running it again; the finished folder is renamed to OUT.
#include "commands.h"
#include "common.h"

#include <furrow/core/atomic_file.h>
#include <furrow/core/error.h>
#include <furrow/io/expression_set.h>
#include <furrow/io/identity.h>
#include <furrow/io/image_io.h>
#include <furrow/io/output_dir.h>
#include <furrow/render/contact_sheet.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <sstream>

namespace furrow::cli {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct BuildIdentityCommand {
  std::string model, identity_modes, neutral, neutral_landmarks, neutral_texture, neutral_displacement, expressions, output, name;
  std::string scan_units = "unknown", displacement_units = "scan", aggregation = "furrow";
  std::optional<std::string> stiffness;
  std::optional<double> displacement_mid_level, displacement_scale, temperature;
  std::optional<int> iterations, identity_iterations, expression_iterations;
  std::optional<Index> texture_size;
  bool detect_landmarks = false, flip_texture_v = false, no_residual = false, force = false, quiet = false;
};

// One scan and the files beside it.
struct ScanFiles {
  std::string name;
  fs::path mesh, landmarks, texture, displacement;  // landmarks empty = detect
};

const std::vector<std::string> kMeshExtensions = {".obj", ".gltf", ".glb"};
const std::vector<std::string> kLandmarkSuffixes = {".ljson", ".landmarks.json", ".json"};
const std::vector<std::string> kTextureSuffixes = {".albedo.png", ".albedo.jpg", ".albedo.jpeg", ".albedo.tif", ".albedo.tiff",
                                                   ".png", ".jpg", ".jpeg", ".tif", ".tiff"};
const std::vector<std::string> kDisplacementSuffixes = {".displacement.exr", ".displacement.tif", ".displacement.tiff",
                                                        ".displacement.png"};

// The first of `stem + suffix` beside `mesh` that is a file, or empty.
fs::path beside(const fs::path& mesh, const std::vector<std::string>& suffixes) {
  for (const std::string& s : suffixes) {
    const fs::path p = mesh.parent_path() / (mesh.stem().string() + s);
    std::error_code ec;
    if (fs::is_regular_file(p, ec)) return p;
  }
  return {};
}

std::string suffix_list(const std::vector<std::string>& suffixes) {
  std::string s;
  for (std::size_t k = 0; k < suffixes.size(); ++k) s += (k ? ", " : "") + std::string("NAME") + suffixes[k];
  return s;
}

bool file_safe(const std::string& name) {
  return !name.empty() && name[0] != '.' &&
         name.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-.") == std::string::npos;
}

json file_record(const fs::path& p) {
  if (p.empty()) return nullptr;
  std::error_code ec;
  const auto size = fs::file_size(p, ec);
  const auto time = fs::last_write_time(p, ec);
  return {{"path", fs::absolute(p).lexically_normal().string()},
          {"bytes", static_cast<long long>(size)},
          {"modified", static_cast<long long>(time.time_since_epoch().count())}};
}

// Runs one furrow command in this process, as the CLI would: its own options, checks and output.
void run_step(const std::vector<std::string>& args) {
  CLI::App app{"furrow"};
  app.require_subcommand(1);
  add_fit_command(app);
  add_fit_expressions_command(app);
  add_maps_commands(app);
  add_viz_command(app);
  std::vector<std::string> reversed(args.rbegin(), args.rend());
  try {
    app.parse(reversed);
  } catch (const CLI::ParseError& e) {
    throw InvalidInput("furrow " + args.front() + ": " + e.what());
  }
}

std::string command_line(const std::vector<std::string>& args) {
  std::string s = "furrow";
  for (const std::string& a : args) {
    const bool plain = !a.empty() && a.find_first_not_of(
                                         "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-.,/=+:") == std::string::npos;
    if (plain) {
      s += " " + a;
    } else {
      std::string q = "'";
      for (char c : a) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
      s += " " + q + "'";
    }
  }
  return s;
}

bool finished(const fs::path& step) {
  std::error_code ec;
  return fs::is_regular_file(step / kOutputMarker, ec);
}

// A step's folder that a killed run left under its staging or aside name (output_dir.h: DIR.tmp-PID,
// DIR.old-PID). Only inside furrow's own OUT.partial.
bool is_stale_staging(const std::string& name) {
  static const std::regex re(R"(.+\.(tmp|old)-[0-9]+)");
  return std::regex_match(name, re);
}

void remove_stale_staging(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  std::vector<fs::path> stale;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (is_stale_staging(e.path().filename().string())) stale.push_back(e.path());
  }
  for (const fs::path& p : stale) {
    fs::remove_all(p, ec);
    if (ec) throw IoError("cannot remove " + p.string() + " (left by a run that stopped): " + ec.message());
  }
}

Image8 read_picture(const fs::path& p) {
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) return {};
  return read_image8(p);
}

void add_tile(SheetRow& row, const std::string& label, const fs::path& picture) {
  Image8 img = read_picture(picture);
  if (img.width > 0) row.tiles.push_back({label, std::move(img)});
}

double get_or(const json& j, const std::vector<std::string>& path, double fallback) {
  const json* at = &j;
  for (const std::string& k : path) {
    if (!at->is_object() || !at->contains(k)) return fallback;
    at = &(*at)[k];
  }
  return at->is_number() ? at->get<double>() : fallback;
}

void run_build_identity(const BuildIdentityCommand& cmd) {
  const auto start = std::chrono::steady_clock::now();
  auto say = [&](const std::string& what) {
    if (cmd.quiet) return;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::cerr << "build-identity: " << what << " (" << std::fixed << std::setprecision(1) << s << " s)\n";
  };
  // Options and every input file before any work.
  require(cmd.scan_units == "unknown" || cmd.scan_units == "mm" || cmd.scan_units == "cm" || cmd.scan_units == "m",
          "--scan-units must be mm, cm, m or unknown");
  require(cmd.displacement_units == "scan" || cmd.displacement_units == "mm" || cmd.displacement_units == "cm" ||
              cmd.displacement_units == "m",
          "--displacement-units must be scan, mm, cm or m");
  require(!cmd.expression_iterations || (*cmd.expression_iterations >= 1 && *cmd.expression_iterations <= 100),
          "--expression-iterations must be 1 to 100");
  require(!cmd.iterations || (*cmd.iterations >= 1 && *cmd.iterations <= 100), "--iterations must be 1 to 100");
  require(!cmd.identity_iterations || (*cmd.identity_iterations >= 0 && *cmd.identity_iterations <= 100),
          "--identity-iterations must be 0 to 100");
  require(!cmd.texture_size || (*cmd.texture_size >= 16 && *cmd.texture_size <= 8192), "--texture-size must be 16 to 8192");
  require(!cmd.temperature || (std::isfinite(*cmd.temperature) && *cmd.temperature > 0), "--temperature must be > 0");
  require(!cmd.displacement_scale || (std::isfinite(*cmd.displacement_scale) && *cmd.displacement_scale != 0),
          "--displacement-scale must be finite and not 0");
  require(!cmd.displacement_mid_level || std::isfinite(*cmd.displacement_mid_level), "--displacement-mid-level must be finite");
  if (cmd.stiffness) {
    std::stringstream s(*cmd.stiffness);
    std::string item;
    int count = 0;
    while (std::getline(s, item, ',')) {
      std::size_t used = 0;
      double v = 0;
      try {
        v = std::stod(item, &used);
      } catch (const std::logic_error&) {
        used = 0;
      }
      require(used == item.size() && used > 0 && std::isfinite(v) && v > 0,
              "--stiffness '" + *cmd.stiffness + "' must be a comma-separated list of positive numbers");
      ++count;
    }
    require(count > 0, "--stiffness is empty");
  }
  std::error_code ec;
  require(fs::is_directory(cmd.model, ec), "--model " + cmd.model + " is not a folder");
  require(fs::is_regular_file(cmd.neutral, ec), "--neutral " + cmd.neutral + " does not exist or is not a file");
  require(std::find(kMeshExtensions.begin(), kMeshExtensions.end(), extension_of(cmd.neutral)) != kMeshExtensions.end(),
          "--neutral " + cmd.neutral + " is not a mesh (.obj, .gltf, .glb)");
  require(fs::is_directory(cmd.expressions, ec), "--expressions " + cmd.expressions + " is not a folder");

  ScanFiles neutral;
  neutral.name = "neutral";
  neutral.mesh = cmd.neutral;
  neutral.landmarks = !cmd.neutral_landmarks.empty() ? fs::path(cmd.neutral_landmarks) : beside(neutral.mesh, kLandmarkSuffixes);
  neutral.texture = !cmd.neutral_texture.empty() ? fs::path(cmd.neutral_texture) : beside(neutral.mesh, kTextureSuffixes);
  neutral.displacement =
      !cmd.neutral_displacement.empty() ? fs::path(cmd.neutral_displacement) : beside(neutral.mesh, kDisplacementSuffixes);
  for (const auto& [flag, p] : {std::pair<std::string, std::string>{"--neutral-landmarks", cmd.neutral_landmarks},
                                {"--neutral-texture", cmd.neutral_texture},
                                {"--neutral-displacement", cmd.neutral_displacement}}) {
    require(p.empty() || fs::is_regular_file(p, ec), flag + " " + p + " does not exist or is not a file");
  }
  require(!neutral.landmarks.empty() || cmd.detect_landmarks,
          "the neutral scan " + cmd.neutral + " has no landmarks beside it (" + suffix_list(kLandmarkSuffixes) +
              "): pass --neutral-landmarks FILE or --detect-landmarks");
  require(!neutral.landmarks.empty() || !neutral.texture.empty(),
          "--detect-landmarks renders the neutral scan with its texture, and " + cmd.neutral + " has none beside it (" +
              suffix_list(kTextureSuffixes) + "): pass --neutral-texture FILE");

  // The expression scans: every mesh in the folder but the neutral, by name.
  std::vector<ScanFiles> scans;
  const fs::path neutral_canonical = fs::weakly_canonical(neutral.mesh, ec);
  std::vector<fs::path> meshes;
  for (const auto& e : fs::directory_iterator(cmd.expressions, ec)) {
    if (!e.is_regular_file(ec)) continue;
    const std::string ext = extension_of(e.path());
    if (std::find(kMeshExtensions.begin(), kMeshExtensions.end(), ext) == kMeshExtensions.end()) continue;
    if (fs::weakly_canonical(e.path(), ec) == neutral_canonical) continue;
    meshes.push_back(e.path());
  }
  if (ec) throw IoError("cannot list " + cmd.expressions + ": " + ec.message());
  std::sort(meshes.begin(), meshes.end());
  require(!meshes.empty(), "--expressions " + cmd.expressions + " holds no expression scan (.obj, .gltf, .glb other than the neutral)");
  std::map<std::string, fs::path> by_name;
  std::vector<std::string> no_landmarks;
  bool any_map = !neutral.texture.empty() || !neutral.displacement.empty();
  for (const fs::path& m : meshes) {
    ScanFiles s;
    s.name = m.stem().string();
    s.mesh = m;
    require(file_safe(s.name), "expression scan " + m.string() + ": its name '" + s.name +
                                   "' must be letters, digits, '_', '-' or '.' (it names its files)");
    require(s.name != "neutral", "expression scan " + m.string() + " is named neutral, the name of the neutral's step; rename it");
    const auto [it, fresh] = by_name.emplace(s.name, m);
    require(fresh, "expression scans " + it->second.string() + " and " + m.string() + " have the same name " + s.name +
                       "; keep one per name");
    s.landmarks = beside(m, kLandmarkSuffixes);
    s.texture = beside(m, kTextureSuffixes);
    s.displacement = beside(m, kDisplacementSuffixes);
    if (s.landmarks.empty()) {
      no_landmarks.push_back(m.filename().string());
      require(!cmd.detect_landmarks || !s.texture.empty(),
              "expression scan " + m.string() + " has neither landmarks nor a texture beside it (" + suffix_list(kTextureSuffixes) +
                  "): --detect-landmarks needs the texture");
    }
    require(s.texture.empty() == neutral.texture.empty(),
            "expression scan " + m.string() + (s.texture.empty() ? " has no texture beside it" : " has a texture") +
                " and the neutral " + (neutral.texture.empty() ? "has none" : "has one") +
                ": every scan needs one (" + suffix_list(kTextureSuffixes) + "), or none does");
    require(s.displacement.empty() == neutral.displacement.empty(),
            "expression scan " + m.string() + (s.displacement.empty() ? " has no displacement map beside it" : " has a displacement map") +
                " and the neutral " + (neutral.displacement.empty() ? "has none" : "has one") + ": every scan needs one (" +
                suffix_list(kDisplacementSuffixes) + "), or none does");
    any_map |= !s.texture.empty() || !s.displacement.empty();
    scans.push_back(s);
  }
  require(no_landmarks.empty() || cmd.detect_landmarks,
          "expression scan" + std::string(no_landmarks.size() > 1 ? "s " : " ") + some_names(no_landmarks) +
              " in " + cmd.expressions + " " + (no_landmarks.size() > 1 ? "have" : "has") + " no landmarks beside " +
              (no_landmarks.size() > 1 ? "them" : "it") + " (" + suffix_list(kLandmarkSuffixes) +
              "): add them or pass --detect-landmarks");
  require(any_map, "no scan has a texture or a displacement map beside it: there is nothing to make wrinkle maps from");

  // The output: OUT must be new (or --force), OUT.partial holds the work of this command only.
  const fs::path out = cmd.output;
  check_output_dir(out, overwrite_flag(cmd.force));
  fs::path work = out;
  work += ".partial";
  const std::string name = cmd.name.empty() ? out.filename().string() : cmd.name;
  json settings = {{"furrow_build_identity", 1},
                   {"model", fs::absolute(cmd.model).lexically_normal().string()},
                   {"identity_modes", cmd.identity_modes.empty() ? json(nullptr) : file_record(cmd.identity_modes)},
                   {"name", name},
                   {"scan_units", cmd.scan_units},
                   {"displacement_units", cmd.displacement_units},
                   {"detect_landmarks", cmd.detect_landmarks},
                   {"flip_texture_v", cmd.flip_texture_v},
                   {"no_residual", cmd.no_residual},
                   {"aggregation", cmd.aggregation}};
  const auto put = [&](const char* key, const auto& v) { settings[key] = v ? json(*v) : json(nullptr); };
  put("stiffness", cmd.stiffness);
  put("displacement_mid_level", cmd.displacement_mid_level);
  put("displacement_scale", cmd.displacement_scale);
  put("temperature", cmd.temperature);
  put("iterations", cmd.iterations);
  put("identity_iterations", cmd.identity_iterations);
  put("expression_iterations", cmd.expression_iterations);
  put("texture_size", cmd.texture_size);
  const auto scan_json = [](const ScanFiles& s) {
    return json{{"name", s.name},
                {"mesh", file_record(s.mesh)},
                {"landmarks", s.landmarks.empty() ? json("detect") : file_record(s.landmarks)},
                {"texture", file_record(s.texture)},
                {"displacement", file_record(s.displacement)}};
  };
  settings["neutral"] = scan_json(neutral);
  settings["expressions"] = json::array();
  for (const ScanFiles& s : scans) settings["expressions"].push_back(scan_json(s));

  const fs::path settings_path = work / "build_identity.json";
  if (fs::exists(fs::symlink_status(work, ec))) {
    require(fs::is_directory(work, ec), work.string() + " exists and is not a folder");
    json old;
    try {
      std::ifstream in(settings_path, std::ios::binary);
      if (!in) throw IoError("");
      old = json::parse(in);
    } catch (const std::exception&) {
      throw IoError(work.string() + " exists but holds no build-identity settings (build_identity.json): furrow did not make it; "
                    "move it away");
    }
    remove_stale_staging(work);
    remove_stale_staging(work / "fits");
    if (old != settings) {
      std::string what = "its inputs or options";
      for (const auto& [k, v] : settings.items()) {
        if (!old.contains(k) || old[k] != v) {
          what = "'" + k + "'";
          break;
        }
      }
      require(cmd.force, work.string() + " holds an unfinished build-identity run whose settings differ (" + what +
                             "); run that command again to resume it, or pass --force to start over");
      if (!remove_output_dir(work)) {
        throw IoError(work.string() + " holds files furrow did not write (" + some_names([&] {
                        std::vector<std::string> left;
                        for (const auto& e : fs::recursive_directory_iterator(work, ec)) {
                          if (e.is_regular_file(ec)) left.push_back(e.path().lexically_relative(work).generic_string());
                        }
                        return left;
                      }()) + "); move them out before starting over with --force");
      }
      say("started over: " + work.string() + " held a run with other settings");
    } else {
      std::vector<std::string> done;
      if (finished(work / "neutral")) done.push_back("the neutral fit");
      Index fits = 0;
      for (const ScanFiles& s : scans) fits += finished(work / "fits" / s.name);
      if (fits > 0) done.push_back(std::to_string(fits) + " of " + std::to_string(scans.size()) + " expression fits");
      if (finished(work / "identity")) done.push_back("the maps");
      say("resuming " + work.string() + (done.empty() ? std::string(": nothing was finished") : ": keeping " + some_names(done)));
    }
  }
  if (!fs::exists(settings_path, ec)) {
    fs::create_directories(work, ec);
    if (ec) throw IoError("cannot create " + work.string() + ": " + ec.message());
    write_file_atomically(settings_path, Overwrite::forbid, [&](std::ostream& o) { o << settings.dump(2) << "\n"; });
    write_output_marker(work);
  }

  json steps = json::array();
  const auto step = [&](const std::string& what, const fs::path& folder, const std::vector<std::string>& args) {
    const bool reuse = finished(folder);
    if (reuse) {
      say(what + ": kept from the earlier run");
    } else {
      say(what + "...");
      const auto t0 = std::chrono::steady_clock::now();
      run_step(args);
      write_output_marker(work);
      say(what + ": done in " + std::to_string(std::lround(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count())) +
          " s");
    }
    steps.push_back({{"step", what}, {"folder", folder.lexically_relative(work).generic_string()}, {"command", command_line(args)},
                     {"resumed", reuse}});
  };
  const std::vector<std::string> quiet = cmd.quiet ? std::vector<std::string>{"--quiet"} : std::vector<std::string>{};
  const auto with = [](std::vector<std::string>& a, const std::string& flag, const auto& v) {
    if (!v) return;
    std::ostringstream s;
    s << std::setprecision(17) << *v;
    a.push_back(flag);
    a.push_back(s.str());
  };

  // 1. The neutral scan.
  std::vector<std::string> fit = {"fit", "--model", cmd.model, "--scan", neutral.mesh.string(), "--scan-units", cmd.scan_units};
  if (!cmd.identity_modes.empty()) fit.insert(fit.end(), {"--identity-modes", cmd.identity_modes});
  if (neutral.landmarks.empty()) {
    fit.push_back("--detect-landmarks");
  } else {
    fit.insert(fit.end(), {"--landmarks", neutral.landmarks.string()});
  }
  if (!neutral.texture.empty()) fit.insert(fit.end(), {"--texture", neutral.texture.string()});
  if (!neutral.displacement.empty()) {
    fit.insert(fit.end(), {"--displacement", neutral.displacement.string(), "--displacement-units", cmd.displacement_units});
  }
  with(fit, "--displacement-mid-level", cmd.displacement_mid_level);
  with(fit, "--displacement-scale", cmd.displacement_scale);
  with(fit, "--texture-size", cmd.texture_size);
  with(fit, "--stiffness", cmd.stiffness);
  with(fit, "--iterations", cmd.iterations);
  with(fit, "--identity-iterations", cmd.identity_iterations);
  if (cmd.flip_texture_v) fit.push_back("--flip-texture-v");
  fit.insert(fit.end(), {"--previews", "--name", name, "-o", (work / "neutral").string()});
  fit.insert(fit.end(), quiet.begin(), quiet.end());
  step("neutral fit", work / "neutral", fit);

  // 2. Each expression scan, one folder each (a stopped run loses at most the one it was fitting).
  fs::create_directories(work / "fits", ec);
  for (std::size_t k = 0; k < scans.size(); ++k) {
    const ScanFiles& s = scans[k];
    std::vector<std::string> a = {"fit-expressions", "--identity", (work / "neutral").string(), "--model", cmd.model,
                                  "--neutral-scan", neutral.mesh.string(), "--scan-units", cmd.scan_units,
                                  "--scans", s.mesh.string(), "--landmarks", s.landmarks.empty() ? "detect" : s.landmarks.string(),
                                  "--names", s.name};
    if (!s.texture.empty()) a.insert(a.end(), {"--textures", s.texture.string()});
    if (!s.displacement.empty()) {
      a.insert(a.end(), {"--displacements", s.displacement.string(), "--displacement-units", cmd.displacement_units});
    }
    with(a, "--displacement-mid-level", cmd.displacement_mid_level);
    with(a, "--displacement-scale", cmd.displacement_scale);
    with(a, "--iterations", cmd.expression_iterations);
    if (cmd.flip_texture_v) a.push_back("--flip-texture-v");
    if (cmd.no_residual) a.push_back("--no-residual");
    a.insert(a.end(), {"--previews", "-o", (work / "fits" / s.name).string()});
    a.insert(a.end(), quiet.begin(), quiet.end());
    step("expression fit " + std::to_string(k + 1) + "/" + std::to_string(scans.size()) + " " + s.name, work / "fits" / s.name, a);
  }

  // 3. The expression list of all fits (paths relative to it), then the maps.
  ExpressionSet set;
  json fit_reports = json::array();
  for (const ScanFiles& s : scans) {
    const fs::path dir = work / "fits" / s.name;
    const ExpressionSet one = load_expression_set(dir / "expressions.json");
    require(one.expressions.size() == 1, (dir / "expressions.json").string() + " should list one expression");
    ExpressionScan e = one.expressions[0];
    const auto rel = [&](const fs::path& p) {
      return p.empty() ? p : fs::absolute(p).lexically_normal().lexically_relative(fs::absolute(work).lexically_normal());
    };
    e.mesh = rel(e.mesh);
    e.albedo = rel(e.albedo);
    e.displacement = rel(e.displacement);
    set.displacement_mid_level = one.displacement_mid_level;
    set.displacement_scale = one.displacement_scale;
    set.expressions.push_back(e);
    std::ifstream in(dir / "fit_report.json", std::ios::binary);
    const json r = json::parse(in);
    fit_reports.push_back(r.at("expressions").at(0));
  }
  write_expression_set(work / "expressions.json", set, true);
  std::vector<std::string> maps = {"build-maps", "--neutral", (work / "neutral").string(), "--expressions",
                                   (work / "expressions.json").string(), "--aggregation", cmd.aggregation, "--copy-meshes",
                                   "--name", name};
  with(maps, "--temperature", cmd.temperature);
  maps.insert(maps.end(), {"-o", (work / "identity").string()});
  if (cmd.quiet) maps.push_back("--quiet");
  step("wrinkle maps", work / "identity", maps);

  // 4. Pictures: the maps' sheet (viz maps) and one sheet of every step.
  fs::create_directories(work / "pictures", ec);
  const std::vector<std::string> viz = {"viz", "maps", (work / "identity").string(), "--force", "-o",
                                        (work / "pictures" / "maps.png").string()};
  if (cmd.quiet) {
    // viz maps prints one line; the run stays quiet.
    std::streambuf* old = std::cout.rdbuf(nullptr);
    try {
      run_step(viz);
    } catch (...) {
      std::cout.rdbuf(old);
      throw;
    }
    std::cout.rdbuf(old);
  } else {
    run_step(viz);
  }
  steps.push_back({{"step", "maps picture"}, {"folder", "pictures"}, {"command", command_line(viz)}, {"resumed", false}});
  const Identity built = load_identity(work / "identity");
  const json maps_prov = json::parse(built.provenance);
  std::vector<SheetRow> rows;
  {
    SheetRow r{"NEUTRAL FIT", {}};
    const fs::path p = work / "neutral" / "previews";
    add_tile(r, "SCAN", p / "scan.png");
    add_tile(r, "MEAN FACE 0-5MM", p / "before.png");
    add_tile(r, "FIT 0-5MM", p / "after.png");
    add_tile(r, "ALBEDO ON FIT", p / "albedo_on_fit.png");
    add_tile(r, "LANDMARKS", p / "detected_landmarks.png");
    rows.push_back(std::move(r));
  }
  for (const ScanFiles& s : scans) {
    SheetRow r{s.name, {}};
    const fs::path p = work / "fits" / s.name / "previews";
    add_tile(r, "SCAN", p / (s.name + ".scan.png"));
    add_tile(r, "FIT 0-5MM", p / (s.name + ".fit.png"));
    add_tile(r, "TENSION", p / (s.name + ".tension.png"));
    add_tile(r, "CLEANED ALBEDO", p / (s.name + ".albedo.png"));
    add_tile(r, "LANDMARKS", p / (s.name + ".detected_landmarks.png"));
    if (maps_prov.contains("weight_maps") && maps_prov["weight_maps"].contains(s.name)) {
      const json& w = maps_prov["weight_maps"][s.name];
      if (w.contains("tension")) add_tile(r, "TENSION UV", work / "identity" / w["tension"].get<std::string>());
      if (w.contains("compress")) {
        r.tiles.push_back({"W COMPRESS UV", grey_view(read_image(work / "identity" / w["compress"].get<std::string>(), ColorSpace::data), 0, 1)});
      }
    }
    rows.push_back(std::move(r));
  }
  {
    SheetRow r{"CLEANING", {}};
    const fs::path first = work / "fits" / scans.front().name;
    add_tile(r, "COARSE MASK", first / "previews" / "coarse_mask.png");
    add_tile(r, "COARSE MASK UV", first / "coarse_mask.png");
    rows.push_back(std::move(r));
  }
  rows.push_back({"MAPS", {{"NEUTRAL", color_view(built.maps.albedo_neutral)},
                           {"COMPRESSED", color_view(built.maps.albedo_compressed)},
                           {"EXPANDED", color_view(built.maps.albedo_expanded)}}});
  rows.erase(std::remove_if(rows.begin(), rows.end(), [](const SheetRow& r) { return r.tiles.empty(); }), rows.end());
  ContactSheetOptions so;
  so.tile = 192;
  write_image(work / "pictures" / "steps.png", make_contact_sheet(rows, so), Overwrite::allow);

  // 5. The report.
  json expressions = json::array();
  const json& built_expressions = maps_prov.contains("expressions") ? maps_prov["expressions"] : json::array();
  for (std::size_t k = 0; k < scans.size(); ++k) {
    json e = fit_reports[k];
    for (const json& b : built_expressions) {
      if (b.value("name", "") != scans[k].name) continue;
      e["maps"] = {{"compressed_vertices", b.value("compressed_vertices", 0)}, {"expanded_vertices", b.value("expanded_vertices", 0)},
                   {"max_w_compress", b.value("max_w_compress", 0.0)}, {"max_w_stretch", b.value("max_w_stretch", 0.0)}};
    }
    e["pictures"] = {{"scan", "fits/" + scans[k].name + "/previews/" + scans[k].name + ".scan.png"},
                     {"fit", "fits/" + scans[k].name + "/previews/" + scans[k].name + ".fit.png"},
                     {"tension", "fits/" + scans[k].name + "/previews/" + scans[k].name + ".tension.png"}};
    expressions.push_back(std::move(e));
  }
  std::ifstream nin(work / "neutral" / "identity.json", std::ios::binary);
  const json neutral_manifest = json::parse(nin);
  const json& np = neutral_manifest.at("provenance");
  json report = {{"made_by", "furrow build-identity"},
                 {"name", name},
                 {"identity", "identity (an identity directory with wrinkle maps; furrow render / dataset take it)"},
                 {"neutral", {{"scan", fs::absolute(neutral.mesh).lexically_normal().string()},
                              {"landmarks", np.contains("landmarks") ? np["landmarks"].value("kind", "") : ""},
                              {"scan_to_fit_mm", np.contains("scan_to_fit") ? np["scan_to_fit"]["after"] : json(nullptr)},
                              {"landmark_error_mm", np.contains("landmark_error") ? np["landmark_error"]["after"] : json(nullptr)}}},
                 {"expressions", expressions},
                 {"maps", {{"aggregation", maps_prov.value("aggregation", "")},
                           {"tension", maps_prov.contains("tension") ? maps_prov["tension"] : json(nullptr)}}},
                 {"pictures", {{"steps", "pictures/steps.png"}, {"maps", "pictures/maps.png"},
                               {"neutral", "neutral/previews"}, {"tension_uv", "identity/tension"}}},
                 {"steps", steps},
                 {"settings", "build_identity.json"}};
  write_file_atomically(work / "report.json", Overwrite::allow, [&](std::ostream& o) { o << report.dump(2) << "\n"; });
  {
    std::ostringstream md;
    md << std::fixed << std::setprecision(2);
    md << "# " << name << ": wrinkle maps from scans (furrow build-identity)\n\n"
       << "The identity directory is `identity/`. Every step's own output is kept beside it; `report.json` holds the\n"
       << "figures below and each step's command line.\n\n"
       << "![every step](pictures/steps.png)\n\n"
       << "## Neutral fit\n\nScan to fit " << get_or(np, {"scan_to_fit", "after", "mean_mm"}, 0) << " mm mean, "
       << get_or(np, {"scan_to_fit", "after", "p95_mm"}, 0) << " mm p95; landmarks "
       << get_or(np, {"landmark_error", "after", "mean_mm"}, 0) << " mm mean (`neutral/`).\n\n"
       << "## Expression fits\n\n"
       << "| expression | scan to neutral, mm | scan to fit, mm | landmarks, mm | tension sensitivity (mean) | max compression weight | largest weights |\n"
       << "|---|---|---|---|---|---|---|\n";
    for (const json& e : expressions) {
      std::vector<std::pair<double, std::string>> w;
      for (const auto& [shape, v] : e["weights"].items()) w.emplace_back(v.get<double>(), shape);
      std::sort(w.rbegin(), w.rend());
      std::string top;
      for (std::size_t k = 0; k < w.size() && k < 3; ++k) {
        std::ostringstream t;
        t << std::fixed << std::setprecision(2) << w[k].second << " " << w[k].first;
        top += (k ? ", " : "") + t.str();
      }
      md << "| " << e.value("name", "") << " | " << get_or(e, {"scan_to_neutral", "mean_mm"}, 0) << " | "
         << get_or(e, {"scan_to_fit", "mean_mm"}, 0) << " | " << get_or(e, {"landmark_error", "mean_mm"}, 0) << " | "
         << std::setprecision(4) << get_or(e, {"tension_sensitivity", "mean"}, 0) << std::setprecision(2) << " | "
         << get_or(e, {"maps", "max_w_compress"}, 0) << " | " << top << " |\n";
    }
    md << "\n## Steps\n\n";
    for (const json& s : steps) {
      md << "- " << s["step"].get<std::string>() << (s["resumed"].get<bool>() ? " (kept from an earlier run)" : "") << ": `"
         << s["command"].get<std::string>() << "`\n";
    }
    md << "\nPictures: `pictures/maps.png` (the maps, per-expression tension and weights in the UV layout), `neutral/previews/`,\n"
       << "`fits/NAME/previews/` (scan, fit distance 0-5 mm, tension on the fit, cleaned albedo, coarse mask),\n"
       << "`identity/tension/` and `identity/weights/`.\n";
    write_file_atomically(work / "report.md", Overwrite::allow, [&](std::ostream& o) { o << md.str(); });
  }

  // 6. OUT.partial becomes OUT.
  write_output_marker(work);
  const std::optional<fs::path> left = swap_output_dir(work, out, overwrite_flag(cmd.force));
  if (left) {
    std::cerr << "warning: the old " << out.string() << " held files furrow did not write; they are in " << left->string() << "\n";
  }
  say("finished");
  std::cout << "built identity " << name << " from " << scans.size() << " expression scan" << (scans.size() == 1 ? "" : "s")
            << " and the neutral " << neutral.mesh.string() << "; wrote " << (out / "identity").string() << " and "
            << (out / "report.md").string() << "\n";
}

}  // namespace

void add_build_identity_command(CLI::App& app) {
  auto cmd = std::make_shared<BuildIdentityCommand>();
  CLI::App* sub = app.add_subcommand(
      "build-identity",
      "From a neutral scan and a folder of expression scans to an identity with wrinkle maps: fit, fit-expressions and "
      "build-maps in one run, with a report and pictures of each step (resumed when run again)");
  sub->add_option("--model", cmd->model, "ICT-FaceKit model folder (with vertex_indices.json)")->required();
  add_identity_modes_option(*sub, cmd->identity_modes);
  sub->add_option("--neutral", cmd->neutral,
                  "the neutral scan (.obj, .gltf, .glb); its landmarks, texture and displacement beside it "
                  "(NAME.ljson, NAME.png, NAME.displacement.exr, ...) unless given")
      ->required();
  sub->add_option("--neutral-landmarks", cmd->neutral_landmarks, "the neutral scan's 68 landmarks (menpo LJSON or a JSON list)");
  sub->add_option("--neutral-texture", cmd->neutral_texture, "the neutral scan's albedo (in its UVs)");
  sub->add_option("--neutral-displacement", cmd->neutral_displacement, "the neutral scan's displacement map (in its UVs)");
  sub->add_option("--expressions", cmd->expressions,
                  "folder of expression scans: every .obj/.gltf/.glb but the neutral, each NAME with NAME.ljson (or "
                  ".landmarks.json, .json), NAME.png (or .jpg, .tif; or NAME.albedo.*) and optionally NAME.displacement.exr")
      ->required();
  sub->add_flag("--detect-landmarks", cmd->detect_landmarks,
                "scans without a landmark file get dlib's, found on a frontal textured render");
  sub->add_option("--scan-units", cmd->scan_units, "the scans' length unit for the reported distances: mm, cm, m or unknown");
  sub->add_flag("--flip-texture-v", cmd->flip_texture_v, "the scans' texture images are stored upside down relative to their UVs");
  sub->add_option("--displacement-mid-level", cmd->displacement_mid_level, "file value of zero height (default 0.5)");
  sub->add_option("--displacement-scale", cmd->displacement_scale, "height = (value - mid level) * scale (default 1)");
  sub->add_option("--displacement-units", cmd->displacement_units, "unit of the heights: scan (default), mm, cm or m");
  sub->add_option("--texture-size", cmd->texture_size, "size of the identity's maps (furrow fit's default 1024)");
  sub->add_option("--stiffness", cmd->stiffness, "the neutral fit's non-rigid ICP stiffness schedule (furrow fit's default)");
  sub->add_option("--iterations", cmd->iterations, "the neutral fit's ICP iterations per stiffness step (furrow fit's default)");
  sub->add_option("--identity-iterations", cmd->identity_iterations, "the neutral fit's identity alternations (furrow fit's default)");
  sub->add_option("--expression-iterations", cmd->expression_iterations,
                  "pose and coefficient steps per expression scan (furrow fit-expressions' default 10)");
  sub->add_flag("--no-residual", cmd->no_residual, "the expression fits stop after the model's coefficients");
  sub->add_option("--aggregation", cmd->aggregation, "build-maps' aggregation: furrow (default) or paper")
      ->check(CLI::IsMember({"furrow", "paper"}));
  sub->add_option("--temperature", cmd->temperature, "build-maps' softmax temperature (its default per aggregation)");
  sub->add_option("--name", cmd->name, "identity name (default: the output folder's name)");
  sub->add_option("-o,--output", cmd->output,
                  "folder to create: identity/, neutral/, fits/NAME/, pictures/, report.md, report.json")
      ->required();
  sub->add_flag("--force", cmd->force, "replace an existing output, or start over an unfinished one with other settings");
  sub->add_flag("--quiet", cmd->quiet, "no progress lines");
  sub->callback([cmd] { run_build_identity(*cmd); });
}

}  // namespace furrow::cli
