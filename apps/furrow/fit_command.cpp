// furrow fit: a scan fitted into a face model's topology (landmark similarity, identity fit,
// non-rigid ICP) and its textures moved into the model's UV layout, written as an identity
// directory (docs/fitting.md, docs/texture.md#identity-directory).
#include "commands.h"
#include "common.h"

#include <furrow/core/color.h>
#include <furrow/core/error.h>
#include <furrow/fit/expression_fit.h>
#include <furrow/fit/fit_scan.h>
#include <furrow/fit/scan_landmarks.h>
#include <furrow/fit/synthetic_scan.h>
#include <furrow/fit/texture_transfer.h>
#include <furrow/geometry/face_regions.h>
#include <furrow/geometry/tension.h>
#include <furrow/geometry/weld.h>
#include <furrow/io/expression_set.h>
#include <furrow/io/face_model_io.h>
#include <furrow/io/identity.h>
#include <furrow/io/image_io.h>
#include <furrow/io/obj.h>
#include <furrow/model/sampling.h>
#include <furrow/render/preview.h>
#include <furrow/texture/clean.h>
#include <furrow/texture/texel_map.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <set>
#include <sstream>

namespace furrow::cli {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct FitCommand {
  std::string model, identity_modes, scan, landmarks, texture, displacement, output, name;
  std::string displacement_units = "scan", scan_units = "unknown", stiffness = "50,20,10,5,2.5,1.5";
  std::string preview_expressions = "eyeBlink_L,jawOpen,browInnerUp_L,mouthSmile_L";
  bool detect_landmarks = false, previews = false, flip_texture_v = false, no_nonrigid = false, force = false, quiet = false;
  double displacement_mid_level = 0.5, displacement_scale = 1.0, max_distance = 1.5, identity_regularization = 2.0;
  double boundary_margin = 2.0;  // model units: 2 cm for ICT-FaceKit (the rim of a scan: collar, backdrop)
  double hole_perimeter = 10.0;  // model units: boundary loops shorter than 10 cm are holes, not the rim
  int iterations = 3, identity_iterations = 4, detect_size = 640;
  Index texture_size = 1024, gutter = 4;
};

std::string read_text_file(const fs::path& path, const std::string& what) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError("cannot open " + what + " " + path.string() + ": no such file");
  if (fs::is_directory(path, ec)) throw InvalidInput(what + " " + path.string() + " is a folder, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot open " + what + " " + path.string());
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw IoError("cannot read " + what + " " + path.string());
  return s.str();
}

// The model's 68 landmark vertices: ICT-FaceKit's vertex_indices.json `idx_to_landmark_verts`.
std::vector<Index> landmark_vertices(const fs::path& model_dir, Index vertex_count) {
  const fs::path p = model_dir / "vertex_indices.json";
  std::error_code ec;
  require(fs::is_directory(model_dir, ec) && fs::exists(p, ec),
          "--model " + model_dir.string() + " has no vertex_indices.json (an ICT-FaceKit folder names its 68 landmark vertices there)");
  json j;
  try {
    j = json::parse(read_text_file(p, "vertex_indices.json"));
  } catch (const json::exception& e) {
    throw InvalidInput(p.string() + " is not valid JSON (" + e.what() + ")");
  }
  require(j.is_object() && j.contains("idx_to_landmark_verts") && j["idx_to_landmark_verts"].is_array(),
          p.string() + " has no idx_to_landmark_verts list");
  std::vector<Index> v;
  for (const json& x : j["idx_to_landmark_verts"]) {
    require(x.is_number_integer(), p.string() + ": idx_to_landmark_verts holds a value that is not an integer");
    const long long k = x.get<long long>();
    require(k >= 0 && k < vertex_count, p.string() + ": landmark vertex " + std::to_string(k) + " is outside the model's " +
                                            std::to_string(vertex_count) + " vertices");
    v.push_back(static_cast<Index>(k));
  }
  return v;
}

std::vector<double> parse_list(const std::string& text, const std::string& flag) {
  std::vector<double> out;
  std::stringstream s(text);
  std::string item;
  while (std::getline(s, item, ',')) {
    try {
      std::size_t used = 0;
      out.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::logic_error&) {
      throw InvalidInput(flag + " '" + text + "' must be a comma-separated list of numbers");
    }
  }
  require(!out.empty(), flag + " is empty");
  return out;
}

double unit_mm(const std::string& u) {
  if (u == "mm") return 1.0;
  if (u == "cm") return 10.0;
  if (u == "m") return 1000.0;
  return 0.0;
}

json stats_json(const DistanceStats& s, double to_mm) {
  return {{"mean_mm", s.mean * to_mm}, {"p95_mm", s.p95 * to_mm}, {"max_mm", s.max * to_mm}, {"points", s.count}};
}

// Blue (0) -> cyan -> yellow -> red (>= hi).
Eigen::RowVector3f heat(double t) {
  t = std::clamp(t, 0.0, 1.0);
  if (t < 1.0 / 3) return {0.0f, float(3 * t), 1.0f};
  if (t < 2.0 / 3) return {float(3 * t - 1), 1.0f, float(2 - 3 * t)};
  return {1.0f, float(3 - 3 * t), 0.0f};
}

ColorsF distance_colors(PositionsRef positions, const SurfaceQuery& scan, double to_mm, double hi_mm) {
  ColorsF c(positions.rows(), 3);
  for (Eigen::Index v = 0; v < positions.rows(); ++v) {
    const SurfacePoint s = scan.closest_point(positions.row(v).transpose());
    if (!s.found || s.on_boundary) {
      c.row(v) << 0.75f, 0.75f, 0.75f;
    } else {
      c.row(v) = heat(s.distance * to_mm / hi_mm);
    }
  }
  return c;
}

ColorsF albedo_colors(const Mesh& mesh, const ImageF& albedo) {
  // Vertex colours from the transferred albedo at each vertex's (first) UV; sRGB -> linear.
  ColorsF c = ColorsF::Constant(mesh.vertex_count(), 3, 0.5f);
  std::vector<char> done(mesh.vertex_count(), 0);
  for (Index k = 0; k < mesh.corner_count(); ++k) {
    const Index v = mesh.face_vertices[k];
    if (done[v]) continue;
    done[v] = 1;
    float s[4] = {0, 0, 0, 0};
    const auto uv = mesh.uvs.row(mesh.face_uvs[k]);
    if (uv[0] < 0 || uv[0] > 1 || uv[1] < 0 || uv[1] > 1) continue;
    sample_bilinear(albedo, uv[0], uv[1], s);
    for (int j = 0; j < 3; ++j) {
      c(v, j) = srgb_to_linear(s[std::min<Index>(j, albedo.channels - 1)]);
    }
  }
  return c;
}

// Preview settings for a fit of the model's topology: the skin and eyes (faces before the teeth)
// drawn, framed on the narrow face (ICT-FaceKit's faces 0:6560) when the skin is there.
PreviewOptions skin_preview_options(const Mesh& fitted) {
  PreviewOptions po;
  po.width = po.height = 512;
  Index skin_last = 0;
  for (Index f = 0; f < fitted.face_count(); ++f) {
    const std::string& m = fitted.face_materials.empty() ? std::string() : fitted.material_names[fitted.face_materials[f]];
    if (m == "M_Face" || m == "M_BackHead") skin_last = f + 1;
  }
  po.faces_last = skin_last > 0 ? skin_last : fitted.face_count();
  po.fit_first = 0;
  po.fit_last = skin_last > 0 ? std::min<Index>(6560, skin_last) : 0;
  return po;
}

// The frontal render dlib saw, with its 68 detections as green squares.
Image8 detections_picture(const ScanLandmarks& detected) {
  Image8 img = detected.render.image;
  for (Eigen::Index l = 0; l < detected.pixels.rows(); ++l) {
    const int cx = static_cast<int>(std::lround(detected.pixels(l, 0))), cy = static_cast<int>(std::lround(detected.pixels(l, 1)));
    for (int dy = -2; dy <= 2; ++dy) {
      for (int dx = -2; dx <= 2; ++dx) {
        const int x = cx + dx, y = cy + dy;
        if (x < 0 || y < 0 || x >= img.width || y >= img.height) continue;
        img.at(y, x, 0) = 0;
        img.at(y, x, 1) = 255;
        img.at(y, x, 2) = 0;
      }
    }
  }
  return img;
}

// Landmarks detected on a textured scan: dlib on a frontal orthographic render, lifted by ray casts.
ScanLandmarks detect_landmarks_on(const Mesh& scan, const ImageF& texture, int size) {
  const Mesh welded = weld_by_position(scan).mesh;
  const SurfaceQuery q(welded);
  ScanLandmarkOptions lo;
  lo.render.size = size;
  return detect_scan_landmarks(welded, q, texture, lo);
}

json detection_json(const ScanLandmarks& detected, int size) {
  return {{"kind", "detected"},
          {"detector", "dlib HOG face detector + 68-point shape predictor"},
          {"render", {{"view", "orthographic along -Z, +Y up"}, {"size", size}}},
          {"detector_score", detected.detector_score}};
}

// A scan's maps as read for fitting: albedo (sRGB) and displacement heights in the scan's units
// ((value - mid level) x scale), flipped in V when asked. Either may be empty.
struct ScanMaps {
  ImageF texture, displacement;
};

ScanMaps read_scan_maps(const Mesh& scan, const std::string& scan_path, const std::string& texture_path,
                        const std::string& displacement_path, double mid_level, double scale, bool flip_v) {
  ScanMaps m;
  if (!texture_path.empty()) {
    require(scan.has_uvs(), "scan " + scan_path + " has no UVs, so --texture cannot be transferred");
    m.texture = read_image(texture_path, ColorSpace::srgb);
  }
  if (!displacement_path.empty()) {
    require(scan.has_uvs(), "scan " + scan_path + " has no UVs, so --displacement cannot be transferred");
    const ImageF raw = read_image(displacement_path, ColorSpace::data);
    m.displacement = ImageF(raw.height, raw.width, 1, ColorSpace::data);
    for (std::size_t p = 0; p < m.displacement.pixels.size(); ++p) {
      m.displacement.pixels[p] = static_cast<float>((raw.pixels[p * raw.channels] - mid_level) * scale);
    }
  }
  if (flip_v) {
    for (ImageF* img : {&m.texture, &m.displacement}) {
      const std::size_t row = static_cast<std::size_t>(img->width) * img->channels;
      for (Index y = 0; y < img->height / 2; ++y) {
        std::swap_ranges(img->pixels.begin() + static_cast<std::ptrdiff_t>(y * row),
                         img->pixels.begin() + static_cast<std::ptrdiff_t>((y + 1) * row),
                         img->pixels.begin() + static_cast<std::ptrdiff_t>((img->height - 1 - y) * row));
      }
    }
  }
  return m;
}

// A scan's maps moved into the layout of `fitted` (the model's topology at its fitted positions):
// the faces that own the UV tile (ICT-FaceKit's M_Face when present), texels that show an eye
// (ScanEyes) filled from the skin around them. Albedo loses a 4th (alpha) channel.
struct TransferredMaps {
  TexelMapOptions texels;
  TextureTransferOptions transfer;
  TexelProjection projection;
  ImageF albedo, displacement;  // empty where the scan had none
};

TransferredMaps transfer_scan_maps(const Mesh& fitted, const Mesh& scan_model_frame, const MatrixX3dR& scan_landmarks_model,
                                   const ScanMaps& maps, Index size, Index gutter, double max_distance, double boundary_margin,
                                   double hole_perimeter) {
  TransferredMaps t;
  t.texels.gutter = gutter;
  t.texels.materials = {"M_Face"};
  if (std::find(fitted.material_names.begin(), fitted.material_names.end(), "M_Face") == fitted.material_names.end()) {
    t.texels.materials.clear();
  }
  const SurfaceQuery scan_query(scan_model_frame);
  t.transfer.max_distance = max_distance;
  t.transfer.boundary_margin = boundary_margin;
  t.transfer.hole_perimeter = hole_perimeter;
  // Where the scan shows an eye (ScanEyes), the skin around gives the texels: the lids close over them.
  const auto eyes = std::make_shared<const ScanEyes>(fitted, fitted.positions, scan_landmarks_model);
  if (eyes->eye_count() > 0) t.transfer.reject_point = [eyes](const Eigen::Vector3f& p) { return eyes->is_eye(p); };
  const TexelMap map(fitted, size, size, t.texels);
  t.projection = project_texels(map, fitted, scan_query, t.transfer);
  if (!maps.texture.empty()) {
    const ImageF a = transfer_texture(t.projection, scan_query, scan_model_frame, maps.texture, t.transfer).image;
    if (a.channels == 4) {  // alpha is not albedo
      t.albedo = ImageF(a.height, a.width, 3, a.color_space);
      for (std::size_t p = 0; p < t.albedo.pixels.size() / 3; ++p) {
        for (int c = 0; c < 3; ++c) t.albedo.pixels[p * 3 + c] = a.pixels[p * 4 + c];
      }
    } else {
      t.albedo = a;
    }
  }
  if (!maps.displacement.empty()) {
    t.displacement = transfer_texture(t.projection, scan_query, scan_model_frame, maps.displacement, t.transfer).image;
  }
  return t;
}

void run_fit(const FitCommand& cmd) {
  const auto start = std::chrono::steady_clock::now();
  auto say = [&](const std::string& what) {
    if (cmd.quiet) return;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::cerr << "fit: " << what << " (" << std::fixed << std::setprecision(1) << s << " s)\n";
  };
  // Options first: a typo costs nothing.
  require(cmd.landmarks.empty() != !cmd.detect_landmarks, "pass exactly one of --landmarks FILE and --detect-landmarks");
  require(!cmd.detect_landmarks || !cmd.texture.empty(), "--detect-landmarks renders the scan with its texture: pass --texture");
  require(cmd.texture_size >= 16 && cmd.texture_size <= 8192, "--texture-size must be 16 to 8192");
  require(cmd.gutter >= 0 && cmd.gutter <= 64, "--gutter must be 0 to 64");
  require(cmd.iterations >= 1 && cmd.iterations <= 100, "--iterations must be 1 to 100");
  require(cmd.identity_iterations >= 0 && cmd.identity_iterations <= 100, "--identity-iterations must be 0 to 100");
  require(cmd.detect_size >= 128 && cmd.detect_size <= 4096, "--detect-size must be 128 to 4096");
  require(std::isfinite(cmd.displacement_scale) && cmd.displacement_scale != 0, "--displacement-scale must be finite and not 0");
  require(std::isfinite(cmd.displacement_mid_level), "--displacement-mid-level must be finite");
  require(cmd.max_distance > 0 && std::isfinite(cmd.max_distance), "--max-distance must be > 0");
  require(cmd.boundary_margin >= 0 && std::isfinite(cmd.boundary_margin), "--boundary-margin must be >= 0");
  require(cmd.hole_perimeter >= 0 && std::isfinite(cmd.hole_perimeter), "--hole-perimeter must be >= 0");
  require(cmd.displacement_units == "scan" || unit_mm(cmd.displacement_units) > 0,
          "--displacement-units must be scan, mm, cm or m");
  require(cmd.scan_units == "unknown" || unit_mm(cmd.scan_units) > 0, "--scan-units must be mm, cm, m or unknown");
  FitOptions options;
  options.icp.stiffness = parse_list(cmd.stiffness, "--stiffness");
  options.icp.iterations_per_step = cmd.iterations;
  options.identity_iterations = cmd.identity_iterations;
  require(std::isfinite(cmd.identity_regularization) && cmd.identity_regularization >= 0, "--identity-regularization must be >= 0");
  options.identity_regularization = cmd.identity_regularization;
  options.max_distance = cmd.max_distance;
  options.nonrigid = !cmd.no_nonrigid;
  prepare_output_dir(cmd.output, cmd.force);

  // Inputs: the scan and landmarks first (cheap), then the model.
  const Mesh scan = read_mesh(cmd.scan);
  require(scan.face_count() > 0, "scan " + cmd.scan + " has no faces (a scan to fit needs a surface)");
  validate(scan, "scan " + cmd.scan);
  MatrixX3dR scan_landmarks;
  if (!cmd.landmarks.empty()) {
    scan_landmarks = parse_scan_landmarks(read_text_file(cmd.landmarks, "landmarks"), "landmarks " + cmd.landmarks);
    require(scan_landmarks.rows() == 68,
            "landmarks: expected 68 points (iBUG order), found " + std::to_string(scan_landmarks.rows()) + " in " + cmd.landmarks);
  }
  const ScanMaps scan_maps = read_scan_maps(scan, cmd.scan, cmd.texture, cmd.displacement, cmd.displacement_mid_level,
                                            cmd.displacement_scale, cmd.flip_texture_v);
  const ImageF& texture = scan_maps.texture;
  const ImageF& displacement = scan_maps.displacement;
  const FaceModel model = read_model(cmd.model, cmd.identity_modes);
  const std::vector<Index> lm_vertices = landmark_vertices(cmd.model, model.vertex_count());
  require(lm_vertices.size() == 68, "the model names " + std::to_string(lm_vertices.size()) +
                                        " landmark vertices in vertex_indices.json; furrow fit needs the 68 iBUG points");
  say("read scan " + cmd.scan + " (" + std::to_string(scan.vertex_count()) + " vertices) and model " + model.source);

  json landmark_source;
  ScanLandmarks detected;
  if (cmd.detect_landmarks) {
    detected = detect_landmarks_on(scan, texture, cmd.detect_size);
    scan_landmarks = detected.points;
    landmark_source = detection_json(detected, cmd.detect_size);
    say("detected 68 landmarks on a frontal render (score " + std::to_string(detected.detector_score) + ")");
  } else {
    landmark_source = {{"kind", "file"}, {"file", fs::absolute(cmd.landmarks).lexically_normal().string()}};
  }

  const FitResult r = fit_scan(model, lm_vertices, scan, scan_landmarks, options);
  say("fitted " + std::to_string(r.fitted_vertices) + " skin vertices (" + std::to_string(r.icp_steps.size()) +
      " ICP steps)");

  // Model units -> mm: through the scan's stated unit and the similarity's scale when known, else
  // the model's own unit (the scan is then measured at the size the landmarks gave it).
  double to_mm = 0;
  std::string conversion;
  if (unit_mm(cmd.scan_units) > 0) {
    to_mm = unit_mm(cmd.scan_units) / r.scan_to_model.scale;
    conversion = "scan units are " + cmd.scan_units + "; a model-frame length L is L / " +
                 std::to_string(r.scan_to_model.scale) + " scan " + cmd.scan_units + " (the landmark similarity's scale)";
  } else if (unit_mm(model.unit) > 0) {
    to_mm = unit_mm(model.unit);
    conversion = "the scan has no calibrated unit: distances are measured in the model's frame (" + model.unit +
                 ") after the landmark similarity scaled the scan to the model's size";
  } else {
    to_mm = 1;
    conversion = "neither the scan nor the model states a unit: distances are in model units, not mm";
  }

  // Texture transfer into the model's layout.
  Mesh fitted = model.mean();
  fitted.positions = r.positions;
  const TransferredMaps moved = transfer_scan_maps(fitted, r.scan, r.scan_landmarks, scan_maps, cmd.texture_size, cmd.gutter,
                                                   cmd.max_distance, cmd.boundary_margin, cmd.hole_perimeter);
  const TexelProjection& proj = moved.projection;
  const TextureTransferOptions& tto = moved.transfer;
  Identity id;
  id.name = cmd.name.empty() ? fs::path(cmd.output).filename().string() : cmd.name;
  id.neutral = fitted;
  id.uv_materials = moved.texels.materials;
  id.has_wrinkle_maps = false;
  id.maps.albedo_neutral =
      moved.albedo.empty() ? ImageF(cmd.texture_size, cmd.texture_size, 3, ColorSpace::srgb, 0.5f) : moved.albedo;
  double disp_to_model = 1;
  if (!displacement.empty()) {
    ImageF disp = moved.displacement;
    disp_to_model = cmd.displacement_units == "scan" ? r.scan_to_model.scale
                                                      : unit_mm(cmd.displacement_units) / std::max(unit_mm(model.unit), 1e-300);
    require(cmd.displacement_units == "scan" || unit_mm(model.unit) > 0,
            "--displacement-units " + cmd.displacement_units + " needs a model that states its unit; use --displacement-units scan");
    for (float& v : disp.pixels) v = static_cast<float>(v * disp_to_model);
    id.maps.displacement_neutral = disp;
  } else {
    id.maps.displacement_neutral = ImageF(cmd.texture_size, cmd.texture_size, 1, ColorSpace::data, 0.0f);
  }
  id.maps.albedo_compressed = id.maps.albedo_expanded = id.maps.albedo_neutral;
  id.maps.displacement_compressed = id.maps.displacement_expanded = id.maps.displacement_neutral;
  id.displacement_units = model.unit;
  say("transferred textures (" + std::to_string(proj.projected_texels) + " of " + std::to_string(proj.layout_texels) +
      " layout texels found the scan; " + std::to_string(proj.rejected_texels) + " showed an eye and take the skin around)");

  json prov;
  prov["made_by"] = "furrow fit";
  prov["scan"] = {{"mesh", fs::absolute(cmd.scan).lexically_normal().string()},
                  {"vertices", scan.vertex_count()},
                  {"units", cmd.scan_units},
                  {"texture", cmd.texture.empty() ? "" : fs::absolute(cmd.texture).lexically_normal().string()},
                  {"displacement", cmd.displacement.empty() ? "" : fs::absolute(cmd.displacement).lexically_normal().string()},
                  {"textures_flipped_v", cmd.flip_texture_v}};
  prov["model"] = {{"source", model.source}, {"unit", model.unit}, {"vertices", model.vertex_count()}};
  prov["landmarks"] = landmark_source;
  json lm_model = json::array();
  for (Eigen::Index l = 0; l < r.scan_landmarks.rows(); ++l) {
    lm_model.push_back({r.scan_landmarks(l, 0), r.scan_landmarks(l, 1), r.scan_landmarks(l, 2)});
  }
  prov["landmarks"]["points_model_frame"] = lm_model;
  json rot = json::array();
  for (int i = 0; i < 3; ++i) rot.push_back({r.scan_to_model.rotation(i, 0), r.scan_to_model.rotation(i, 1), r.scan_to_model.rotation(i, 2)});
  prov["scan_to_model"] = {{"scale", r.scan_to_model.scale},
                           {"rotation", rot},
                           {"translation", {r.scan_to_model.translation[0], r.scan_to_model.translation[1], r.scan_to_model.translation[2]}}};
  json beta = json::array();
  for (Eigen::Index k = 0; k < r.identity.size(); ++k) beta.push_back(r.identity[k]);
  prov["identity_coefficients"] = beta;
  prov["identity_names"] = model.identity_names();
  prov["distance_conversion"] = conversion;
  json setback = json::array();
  for (double s : r.eyeball_setback) setback.push_back(s * to_mm);
  prov["eyeball_setback_mm"] = {{"left_right", setback},
                                {"rule", "each eyeball moved back along its axis until its eye contour's clearance "
                                         "matches the model's identity fit (FitOptions::seat_eyeballs)"}};
  prov["texels_showing_an_eye"] = {{"count", proj.rejected_texels},
                                   {"rule", "scan points within 10 % of an eyeball's radius of the fitted eyeball's surface "
                                            "(or inside it) and inside the scan's eye contour are eye, not skin: "
                                            "those texels take the skin around (fit/fit_scan.h ScanEyes)"}};
  prov["mm_per_model_unit"] = to_mm;
  prov["scan_to_fit"] = {{"region", "scan vertices whose closest point on the fit's narrow face area (ICT faces 0:6560) is not on its boundary"},
                         {"before", stats_json(r.distance_before, to_mm)},
                         {"identity", stats_json(r.distance_identity, to_mm)},
                         {"after", stats_json(r.distance_after, to_mm)}};
  // The 51 inner landmarks (17..67: brows, nose, eyes, mouth) without the jaw contour, whose 2D
  // detections slide along the silhouette.
  auto inner = [&](PositionsRef p) {
    MatrixX3dR a(51, 3), b(51, 3);
    for (int l = 17; l < 68; ++l) {
      a.row(l - 17) = p.row(lm_vertices[l]).cast<double>();
      b.row(l - 17) = r.scan_landmarks.row(l);
    }
    return point_distance(a, b);
  };
  prov["landmark_error_inner"] = {{"landmarks", "17..67"},
                                  {"before", stats_json(inner(r.aligned_mean), to_mm)},
                                  {"after", stats_json(inner(r.positions), to_mm)}};
  prov["landmark_error"] = {{"before", stats_json(r.landmarks_before, to_mm)},
                            {"identity", stats_json(r.landmarks_identity, to_mm)},
                            {"after", stats_json(r.landmarks_after, to_mm)}};
  json steps = json::array();
  for (const IcpStep& s : r.icp_steps) {
    steps.push_back({{"stiffness", s.stiffness}, {"landmark_weight", s.landmark_weight}, {"iterations", s.iterations},
                     {"correspondences", s.correspondences}, {"mean_distance_mm", s.mean_distance * to_mm},
                     {"landmark_rms_mm", s.landmark_rms * to_mm}});
  }
  prov["icp"] = {{"steps", steps}, {"fitted_vertices", r.fitted_vertices}, {"max_distance_model_units", cmd.max_distance}};
  prov["texture_transfer"] = {{"size", cmd.texture_size}, {"gutter", cmd.gutter}, {"projected_texels", proj.projected_texels},
                              {"layout_texels", proj.layout_texels}, {"fill_radius", tto.fill_radius},
                              {"boundary_margin_model_units", tto.boundary_margin}, {"margin_texels", proj.margin_texels},
                              {"hole_perimeter_model_units", tto.hole_perimeter}};
  if (!displacement.empty()) {
    prov["displacement"] = {{"mid_level", cmd.displacement_mid_level}, {"scale", cmd.displacement_scale},
                            {"units", cmd.displacement_units}, {"to_model_units", disp_to_model}, {"written_units", model.unit}};
  }
  id.provenance = prov.dump();

  StagedDir staged(cmd.output, cmd.force);
  const fs::path tmp = staged.path();
  write_file_atomically(tmp / "neutral.obj", Overwrite::forbid, [&](std::ostream& o) { write_obj(o, fitted); });
  // The manifest names the mesh relative to the directory (write_identity), so the directory can move.
  write_identity(tmp, id, tmp / "neutral.obj", tmp / "neutral.obj", Overwrite::allow);
  if (cmd.previews) {
    fs::create_directories(tmp / "previews");
    const SurfaceQuery scan_query(r.scan);
    Mesh scan_view = r.scan;
    const ColorsF grey = ColorsF::Constant(scan_view.vertex_count(), 3, 0.7f);
    write_image(tmp / "previews" / "scan.png", render_preview(scan_view, scan_view.positions, grey, {512, 512}), Overwrite::forbid);
    // The skin and eyes (faces before the teeth), coloured by distance to the scan (0 .. 5 mm).
    PreviewOptions po = skin_preview_options(fitted);
    write_image(tmp / "previews" / "before.png",
                render_preview(fitted, r.aligned_mean, distance_colors(r.aligned_mean, scan_query, to_mm, 5.0), po), Overwrite::forbid);
    write_image(tmp / "previews" / "identity.png",
                render_preview(fitted, r.identity_positions, distance_colors(r.identity_positions, scan_query, to_mm, 5.0), po),
                Overwrite::forbid);
    write_image(tmp / "previews" / "after.png",
                render_preview(fitted, r.positions, distance_colors(r.positions, scan_query, to_mm, 5.0), po), Overwrite::forbid);
    po.specular = 0.05f;
    write_image(tmp / "previews" / "albedo_on_fit.png",
                render_preview(fitted, r.positions, albedo_colors(fitted, id.maps.albedo_neutral), po), Overwrite::forbid);
    PreviewOptions tq = po;
    tq.view = PreviewView::three_quarter;
    write_image(tmp / "previews" / "albedo_on_fit_three_quarter.png",
                render_preview(fitted, r.positions, albedo_colors(fitted, id.maps.albedo_neutral), tq), Overwrite::forbid);
    // Tension of the fitted neutral under ICT expressions (the model's deltas added to the fit).
    std::vector<std::string> names;
    std::stringstream ss(cmd.preview_expressions);
    for (std::string e; std::getline(ss, e, ',');) {
      if (!e.empty()) names.push_back(e);
    }
    po.specular = 0.15f;
    const TensionEvaluator tension(fitted);
    for (const std::string& e : names) {
      const Index k = model.find_expression(e);
      MatrixX3fR posed = r.positions;
      const ShapeDeltas& X = model.expression_deltas();
      for (Index v = 0; v < posed.rows(); ++v) {
        for (int a = 0; a < 3; ++a) posed(v, a) += X(3 * v + a, k);
      }
      const TensionResult t = tension.evaluate(posed);
      write_image(tmp / "previews" / ("tension_" + e + ".png"),
                  render_preview(fitted, posed, tension_colors(t.w_stretch, t.w_compress), po), Overwrite::forbid);
    }
    if (cmd.detect_landmarks) {
      write_image(tmp / "previews" / "detected_landmarks.png", detections_picture(detected), Overwrite::forbid);
    }
    say("wrote previews");
  }
  staged.commit();
  if (!cmd.quiet) {
    std::cout << std::fixed << std::setprecision(2) << "fitted " << cmd.scan << " into " << model.source << ": scan-to-fit "
              << r.distance_after.mean * to_mm << " mm mean, " << r.distance_after.p95 * to_mm << " mm p95 (before "
              << r.distance_before.mean * to_mm << " / " << r.distance_before.p95 * to_mm << "); landmarks "
              << r.landmarks_after.mean * to_mm << " mm mean (before " << r.landmarks_before.mean * to_mm << "); wrote "
              << cmd.output << "\n";
  }
}

// furrow fit-expressions: expression scans of an identity made by furrow fit, fitted with the
// identity held (fit/expression_fit.h) and their textures moved into its layout: an expression list
// that build-maps takes (docs/fitting.md#expressions).
struct FitExpressionsCommand {
  std::string identity, model, neutral_scan, output;
  std::vector<std::string> scans, landmarks, textures, displacements, names;
  std::string displacement_units = "scan", scan_units = "unknown";
  double displacement_mid_level = 0.5, displacement_scale = 1.0, max_distance = 1.5, boundary_margin = 2.0;
  double hole_perimeter = 10.0;
  bool flip_texture_v = false, no_residual = false, no_neutral_offsets = false, no_clean = false, previews = false, force = false,
       quiet = false;
  int iterations = 10, detect_size = 640;
  Index gutter = 4;
};

// The word that stands for a landmark file in fit-expressions' --landmarks: detect them on that scan.
constexpr const char* kDetect = "detect";

Similarity similarity_from_json(const json& j, const std::string& where) {
  require(j.is_object() && j.contains("scale") && j.contains("rotation") && j.contains("translation"),
          where + ": scan_to_model needs scale, rotation and translation");
  Similarity s;
  try {
    s.scale = j["scale"].get<double>();
    for (int i = 0; i < 3; ++i) {
      for (int k = 0; k < 3; ++k) s.rotation(i, k) = j["rotation"].at(i).at(k).get<double>();
      s.translation[i] = j["translation"].at(i).get<double>();
    }
  } catch (const json::exception& e) {
    throw InvalidInput(where + ": scan_to_model is malformed (" + e.what() + ")");
  }
  require(std::isfinite(s.scale) && s.scale > 0 && s.rotation.allFinite() && s.translation.allFinite(),
          where + ": scan_to_model holds a non-finite or non-positive value");
  return s;
}

json weights_json(const FaceModel& model, const VectorXf& w) {
  json out = json::object();
  for (Index j = 0; j < model.expression_count(); ++j) {
    if (w[j] > 1e-4f) out[model.expression_names()[static_cast<std::size_t>(j)]] = w[j];
  }
  return out;
}

// Pictures of one expression fit (512 px, frontal): the scan in the model's frame, the fit coloured by
// its distance to the scan (0 .. 5 mm), its tension against the neutral (add-on defaults: red
// compression, green expansion) and, when the scan had one, its cleaned albedo on the fit.
void write_expression_previews(const fs::path& dir, const std::string& name, const Mesh& fitted, PositionsRef neutral,
                               const ExpressionFitResult& r, const ImageF& albedo, double to_mm) {
  const ColorsF grey = ColorsF::Constant(r.scan.vertex_count(), 3, 0.7f);
  PreviewOptions so;
  so.width = so.height = 512;
  write_image(dir / (name + ".scan.png"), render_preview(r.scan, r.scan.positions, grey, so), Overwrite::forbid);
  PreviewOptions po = skin_preview_options(fitted);
  const SurfaceQuery scan_query(r.scan);
  write_image(dir / (name + ".fit.png"), render_preview(fitted, r.positions, distance_colors(r.positions, scan_query, to_mm, 5.0), po),
              Overwrite::forbid);
  Mesh rest = fitted;
  rest.positions = neutral;
  // Full colour at the 99th percentile of the weights over the drawn faces' vertices (add-on defaults
  // give weights of a few hundredths: build-maps' calibration scales them).
  const TensionResult t = TensionEvaluator(rest).evaluate(r.positions);
  std::vector<float> w;
  std::vector<char> drawn(static_cast<std::size_t>(fitted.vertex_count()), 0);
  for (Index f = po.fit_first; f < (po.fit_last > 0 ? po.fit_last : fitted.face_count()); ++f) {
    for (Index k = fitted.face_offsets[f]; k < fitted.face_offsets[f + 1]; ++k) drawn[static_cast<std::size_t>(fitted.face_vertices[k])] = 1;
  }
  for (Index v = 0; v < fitted.vertex_count(); ++v) {
    if (drawn[static_cast<std::size_t>(v)]) w.push_back(std::max(t.w_stretch[v], t.w_compress[v]));
  }
  float scale = 1;
  if (!w.empty()) {
    std::nth_element(w.begin(), w.begin() + static_cast<std::ptrdiff_t>(0.99 * double(w.size() - 1)), w.end());
    const float p99 = w[static_cast<std::size_t>(0.99 * double(w.size() - 1))];
    if (p99 > 0) scale = 1.0f / p99;
  }
  po.specular = 0.15f;
  const VectorXf ws = (t.w_stretch * scale).cwiseMin(1.0f), wc = (t.w_compress * scale).cwiseMin(1.0f);
  write_image(dir / (name + ".tension.png"), render_preview(fitted, r.positions, tension_colors(ws, wc), po), Overwrite::forbid);
  if (!albedo.empty()) {
    po.specular = 0.05f;
    write_image(dir / (name + ".albedo.png"), render_preview(fitted, r.positions, albedo_colors(fitted, albedo), po), Overwrite::forbid);
  }
}

void run_fit_expressions(const FitExpressionsCommand& cmd) {
  const auto start = std::chrono::steady_clock::now();
  auto say = [&](const std::string& what) {
    if (cmd.quiet) return;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::cerr << "fit-expressions: " << what << " (" << std::fixed << std::setprecision(1) << s << " s)\n";
  };
  const std::size_t n = cmd.scans.size();
  require(n > 0, "--scans names no scan");
  require(cmd.landmarks.size() == n, "--landmarks names " + std::to_string(cmd.landmarks.size()) + " files for " +
                                         std::to_string(n) + " scans (one per scan, in the same order)");
  require(cmd.textures.empty() || cmd.textures.size() == n,
          "--textures names " + std::to_string(cmd.textures.size()) + " files for " + std::to_string(n) + " scans");
  require(cmd.displacements.empty() || cmd.displacements.size() == n,
          "--displacements names " + std::to_string(cmd.displacements.size()) + " files for " + std::to_string(n) + " scans");
  require(cmd.names.empty() || cmd.names.size() == n,
          "--names gives " + std::to_string(cmd.names.size()) + " names for " + std::to_string(n) + " scans");
  require(cmd.iterations >= 1 && cmd.iterations <= 100, "--iterations must be 1 to 100");
  require(cmd.gutter >= 0 && cmd.gutter <= 64, "--gutter must be 0 to 64");
  require(cmd.detect_size >= 128 && cmd.detect_size <= 4096, "--detect-size must be 128 to 4096");
  require(std::isfinite(cmd.displacement_scale) && cmd.displacement_scale != 0, "--displacement-scale must be finite and not 0");
  require(std::isfinite(cmd.displacement_mid_level), "--displacement-mid-level must be finite");
  require(cmd.max_distance > 0 && std::isfinite(cmd.max_distance), "--max-distance must be > 0");
  require(cmd.boundary_margin >= 0 && std::isfinite(cmd.boundary_margin), "--boundary-margin must be >= 0");
  require(cmd.hole_perimeter >= 0 && std::isfinite(cmd.hole_perimeter), "--hole-perimeter must be >= 0");
  require(cmd.displacement_units == "scan" || unit_mm(cmd.displacement_units) > 0, "--displacement-units must be scan, mm, cm or m");
  std::vector<std::string> names = cmd.names;
  if (names.empty()) {
    for (const std::string& p : cmd.scans) names.push_back(fs::path(p).stem().string());
  }
  std::set<std::string> seen;
  for (const std::string& name : names) {
    require(!name.empty() && name.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-.") ==
                                 std::string::npos && name[0] != '.',
            "expression name '" + name + "' must be letters, digits, '_', '-' or '.' (it names its files)");
    require(seen.insert(name).second, "two scans are named " + name + " (pass --names)");
  }
  // Every input file before any work: a missing fifth landmark file costs nothing.
  std::vector<MatrixX3dR> file_landmarks(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::error_code ec;
    require(fs::is_regular_file(cmd.scans[i], ec), "scan " + cmd.scans[i] + " does not exist or is not a file");
    if (!cmd.textures.empty()) {
      require(fs::is_regular_file(cmd.textures[i], ec), "texture " + cmd.textures[i] + " (of scan " + cmd.scans[i] +
                                                            ") does not exist or is not a file");
    }
    if (!cmd.displacements.empty()) {
      require(fs::is_regular_file(cmd.displacements[i], ec), "displacement " + cmd.displacements[i] + " (of scan " + cmd.scans[i] +
                                                                 ") does not exist or is not a file");
    }
    if (cmd.landmarks[i] == kDetect) {
      require(!cmd.textures.empty(), std::string("--landmarks ") + kDetect + " (scan " + cmd.scans[i] +
                                         ") renders the scan with its texture: pass --textures");
      continue;
    }
    file_landmarks[i] = parse_scan_landmarks(read_text_file(cmd.landmarks[i], "landmarks"), "landmarks " + cmd.landmarks[i]);
    require(file_landmarks[i].rows() == 68, "landmarks: expected 68 points (iBUG order), found " +
                                                std::to_string(file_landmarks[i].rows()) + " in " + cmd.landmarks[i]);
  }
  require(cmd.scan_units == "unknown" || unit_mm(cmd.scan_units) > 0, "--scan-units must be mm, cm, m or unknown");
  prepare_output_dir(cmd.output, cmd.force);

  // The identity, and the neutral scan its fit was made from (provenance of furrow fit).
  const Identity id = load_identity(cmd.identity);
  const FaceModel model = read_model(cmd.model, "");
  require(id.neutral.vertex_count() == model.vertex_count(),
          "identity " + cmd.identity + " has " + std::to_string(id.neutral.vertex_count()) + " vertices; the model " + cmd.model +
              " has " + std::to_string(model.vertex_count()));
  const std::vector<Index> lm_vertices = landmark_vertices(cmd.model, model.vertex_count());
  require(lm_vertices.size() == 68, "the model names " + std::to_string(lm_vertices.size()) +
                                        " landmark vertices in vertex_indices.json; furrow fit-expressions needs the 68 iBUG points");
  json prov = id.provenance.empty() ? json::object() : json::parse(id.provenance);
  const std::string where = "identity " + cmd.identity;
  require(prov.is_object() && prov.value("made_by", "") == "furrow fit" && prov.contains("scan_to_model"),
          where + " was not made by furrow fit (its provenance has no scan_to_model): the expression fit needs the "
                  "neutral fit's pose and scale");
  const Similarity neutral_pose = similarity_from_json(prov["scan_to_model"], where);
  ExpressionFitOptions options;
  options.scale = neutral_pose.scale;
  options.iterations = cmd.iterations;
  options.landmark_iterations = std::min(options.landmark_iterations, cmd.iterations);
  options.residual = !cmd.no_residual;
  options.max_distance = cmd.max_distance;
  json neutral_json = {{"offsets", "none (--no-neutral-offsets)"}};
  if (!cmd.no_neutral_offsets) {
    std::string scan_path = cmd.neutral_scan;
    if (scan_path.empty()) {
      scan_path = prov.contains("scan") && prov["scan"].contains("mesh") ? prov["scan"]["mesh"].get<std::string>() : "";
    }
    std::error_code ec;
    require(!scan_path.empty() && fs::exists(scan_path, ec),
            where + " names its neutral scan " + (scan_path.empty() ? "nowhere" : scan_path + ", which does not exist") +
                ": pass --neutral-scan FILE (the scan it was fitted to) or --no-neutral-offsets");
    require(prov.contains("landmarks") && prov["landmarks"].contains("points_model_frame") &&
                prov["landmarks"]["points_model_frame"].is_array() && prov["landmarks"]["points_model_frame"].size() == 68,
            where + ": provenance has no 68 landmarks.points_model_frame");
    MatrixX3dR neutral_lm(68, 3);
    for (int l = 0; l < 68; ++l) {
      for (int a = 0; a < 3; ++a) neutral_lm(l, a) = prov["landmarks"]["points_model_frame"][static_cast<std::size_t>(l)][static_cast<std::size_t>(a)].get<double>();
    }
    options.neutral_scan_landmarks = neutral_lm;
    Mesh neutral_scan = weld_by_position(read_mesh(scan_path)).mesh;
    neutral_scan.positions = neutral_pose.apply_float(neutral_scan.positions);
    options.neutral_offsets = neutral_scan_offsets(model, id.neutral.positions, neutral_scan, neutral_lm, options);
    std::vector<double> mag;
    for (Eigen::Index v = 0; v < options.neutral_offsets.size(); ++v) {
      if (options.neutral_offsets[v] != 0) mag.push_back(std::abs(options.neutral_offsets[v]));
    }
    const DistanceStats st = distance_stats(mag);
    neutral_json = {{"scan", fs::absolute(scan_path).lexically_normal().string()},
                    {"offsets", "the neutral fit's residual against its scan, kept out of every expression "
                                "(ExpressionFitOptions::neutral_offsets)"},
                    {"mean_model_units", st.mean}, {"p95_model_units", st.p95}, {"max_model_units", st.max}};
    say("measured the neutral fit's own residual on " + scan_path);
  }
  const double to_mm = unit_mm(cmd.scan_units) > 0 ? unit_mm(cmd.scan_units) / neutral_pose.scale
                                                   : (unit_mm(model.unit) > 0 ? unit_mm(model.unit) : 1.0);
  const Index size = id.maps.albedo_neutral.width;

  // The coarse mask (geometry/face_regions.h expression_area): outside it an expression texture takes
  // the neutral's, so hair, ears and the backdrop do not enter the wrinkle maps.
  std::vector<std::string> face_materials, other_skin;
  for (const std::string& name : {std::string("M_Face"), std::string("M_BackHead")}) {
    if (std::find(id.neutral.material_names.begin(), id.neutral.material_names.end(), name) == id.neutral.material_names.end()) continue;
    (name == "M_Face" ? face_materials : other_skin).push_back(name);
  }
  std::vector<Index> keep;
  if (!cmd.no_clean) {
    const std::vector<float> area = expression_area(id.neutral, lm_vertices, {face_materials, other_skin});
    for (std::size_t v = 0; v < area.size(); ++v)
      if (area[v] >= 0.5f) keep.push_back(static_cast<Index>(v));
  }
  const auto coarse_for = [&](Index w, Index h) {
    TexelMapOptions o;
    o.gutter = cmd.gutter;
    o.materials = id.uv_materials;
    return coarse_mask_from_vertices(TexelMap(id.neutral, w, h, o), keep);
  };

  StagedDir staged(cmd.output, cmd.force);
  const fs::path tmp = staged.path();
  ImageF coarse_albedo, coarse_displacement;
  if (!cmd.no_clean) {
    coarse_albedo = coarse_for(size, size);
    write_image(tmp / "coarse_mask.png", coarse_albedo, PixelFormat::uint8, Overwrite::forbid);
  }
  if (cmd.previews) {
    fs::create_directories(tmp / "previews");
    // The coarse mask on the neutral: its albedo where the expressions' textures are kept, grey where
    // they take the neutral's.
    ColorsF c = albedo_colors(id.neutral, id.maps.albedo_neutral);
    std::vector<char> kept(static_cast<std::size_t>(id.neutral.vertex_count()), cmd.no_clean ? 1 : 0);
    for (Index v : keep) kept[static_cast<std::size_t>(v)] = 1;
    for (Index v = 0; v < id.neutral.vertex_count(); ++v) {
      if (!kept[static_cast<std::size_t>(v)]) c.row(v) << 0.25f, 0.25f, 0.3f;
    }
    PreviewOptions po = skin_preview_options(id.neutral);
    po.specular = 0.05f;
    write_image(tmp / "previews" / "coarse_mask.png", render_preview(id.neutral, id.neutral.positions, c, po), Overwrite::forbid);
  }
  // A texture cleaned against the neutral's by the coarse mask alone (no fine mask: the identity's
  // neutral is both the raw and the clean one here). Sizes follow the neutral map's.
  const auto clean = [&](const ImageF& raw, const ImageF& neutral_map, ImageF& coarse) {
    if (cmd.no_clean) return raw;
    require(raw.width == neutral_map.width && raw.height == neutral_map.height,
            "identity " + cmd.identity + ": its neutral maps are " + std::to_string(neutral_map.width) + " x " +
                std::to_string(neutral_map.height) + " and the transferred ones " + std::to_string(raw.width) + " x " +
                std::to_string(raw.height) + "; pass --no-clean or give the identity square maps of one size");
    if (coarse.empty()) coarse = coarse_for(raw.width, raw.height);
    ImageF neutral_same = neutral_map;
    neutral_same.color_space = raw.color_space;
    return clean_texture(raw, neutral_same, coarse, ImageF(raw.height, raw.width, 1, ColorSpace::data, 0.0f));
  };
  ExpressionSet set;
  set.displacement_mid_level = 0.0;
  set.displacement_scale = 1.0;
  json report = json::array();
  for (std::size_t i = 0; i < n; ++i) {
    const std::string& name = names[i];
    const Mesh scan = read_mesh(cmd.scans[i]);
    require(scan.face_count() > 0, "scan " + cmd.scans[i] + " has no faces (a scan to fit needs a surface)");
    validate(scan, "scan " + cmd.scans[i]);
    const ScanMaps maps = read_scan_maps(scan, cmd.scans[i], cmd.textures.empty() ? "" : cmd.textures[i],
                                         cmd.displacements.empty() ? "" : cmd.displacements[i], cmd.displacement_mid_level,
                                         cmd.displacement_scale, cmd.flip_texture_v);
    MatrixX3dR lm = file_landmarks[i];
    json landmark_source = {{"kind", "file"}, {"file", fs::absolute(cmd.landmarks[i]).lexically_normal().string()}};
    ScanLandmarks detected;
    if (cmd.landmarks[i] == kDetect) {
      detected = detect_landmarks_on(scan, maps.texture, cmd.detect_size);
      lm = detected.points;
      landmark_source = detection_json(detected, cmd.detect_size);
      say("detected 68 landmarks on " + name + " (score " + std::to_string(detected.detector_score) + ")");
    }
    const ExpressionFitResult r = fit_expression_scan(model, id.neutral.positions, lm_vertices, scan, lm, options);
    Mesh fitted = id.neutral;
    fitted.positions = r.positions;
    ExpressionScan e;
    e.name = name;
    e.mesh = name + ".obj";
    write_file_atomically(tmp / e.mesh, Overwrite::forbid, [&](std::ostream& o) { write_obj(o, fitted); });
    const TransferredMaps moved =
        transfer_scan_maps(fitted, r.scan, r.scan_landmarks, maps, size, cmd.gutter, cmd.max_distance, cmd.boundary_margin,
                           cmd.hole_perimeter);
    ImageF albedo;
    if (!moved.albedo.empty()) {
      albedo = clean(moved.albedo, id.maps.albedo_neutral, coarse_albedo);
      e.albedo = name + ".albedo.png";
      write_image(tmp / e.albedo, albedo, PixelFormat::uint8, Overwrite::forbid);
    }
    if (!moved.displacement.empty()) {
      require(cmd.displacement_units == "scan" || unit_mm(model.unit) > 0,
              "--displacement-units " + cmd.displacement_units + " needs a model that states its unit; use --displacement-units scan");
      const double k = cmd.displacement_units == "scan" ? r.scan_to_model.scale : unit_mm(cmd.displacement_units) / unit_mm(model.unit);
      ImageF d = moved.displacement;
      for (float& v : d.pixels) v = static_cast<float>(v * k);
      e.displacement = name + ".displacement.exr";
      write_image(tmp / e.displacement, clean(d, id.maps.displacement_neutral, coarse_displacement), PixelFormat::float32,
                  Overwrite::forbid);
    }
    if (cmd.previews) {
      write_expression_previews(tmp / "previews", name, fitted, id.neutral.positions, r, albedo, to_mm);
      if (cmd.landmarks[i] == kDetect) {
        write_image(tmp / "previews" / (name + ".detected_landmarks.png"), detections_picture(detected), Overwrite::forbid);
      }
    }
    set.expressions.push_back(e);
    report.push_back({{"name", name},
                      {"scan", fs::absolute(cmd.scans[i]).lexically_normal().string()},
                      {"landmarks", landmark_source},
                      {"weights", weights_json(model, r.expression)},
                      {"scan_to_neutral", stats_json(r.distance_neutral, to_mm)},
                      {"scan_to_coefficients", stats_json(r.distance_coefficients, to_mm)},
                      {"scan_to_fit", stats_json(r.distance_after, to_mm)},
                      {"landmark_error", stats_json(r.landmarks_after, to_mm)},
                      {"residual", stats_json(r.residual, to_mm)},
                      {"tension_sensitivity", {{"mean", r.tension_sensitivity.mean}, {"p95", r.tension_sensitivity.p95},
                                               {"max", r.tension_sensitivity.max}, {"vertices", r.tension_sensitivity.count}}},
                      {"correspondences", r.correspondences},
                      {"texels_from_scan", moved.projection.projected_texels}});
    say("fitted " + name + ": scan to fit " + std::to_string(r.distance_after.mean * to_mm) + " mm mean, tension sensitivity " +
        std::to_string(r.tension_sensitivity.mean));
  }
  write_expression_set(tmp / "expressions.json", set);
  json full = {{"made_by", "furrow fit-expressions"},
               {"identity", fs::absolute(cmd.identity).lexically_normal().string()},
               {"model", model.source},
               {"units", {{"mm_per_model_unit", to_mm}, {"scan_units", cmd.scan_units}}},
               {"neutral", neutral_json},
               {"settings", {{"iterations", options.iterations}, {"landmark_iterations", options.landmark_iterations},
                             {"residual", options.residual}, {"residual_smoothness", options.residual_smoothness},
                             {"robust_scale", options.robust_scale}, {"max_distance_model_units", options.max_distance},
                             {"gaze", "eyeLook* shapes held at 0 (a scan looks ahead)"}}},
               {"clean", cmd.no_clean ? json{{"coarse_mask", "none (--no-clean)"}}
                                      : json{{"coarse_mask", "coarse_mask.png: furrow's expression area (the face's hockey mask and "
                                                             "the neck, geometry/face_regions.h expression_area); outside it "
                                                             "the textures are the neutral's"},
                                             {"kept_vertices", keep.size()}}},
               {"expressions", report}};
  if (cmd.previews) {
    full["previews"] = {{"folder", "previews"},
                        {"per_expression", {"NAME.scan.png", "NAME.fit.png (distance to the scan, 0 blue .. 5 mm red)",
                                            "NAME.tension.png (against the neutral, add-on defaults: red compression, green expansion; full colour at the "
                                            "99th percentile of the weights over the face)",
                                            "NAME.albedo.png (the cleaned albedo on the fit)", "NAME.detected_landmarks.png (detected only)"}},
                        {"coarse_mask", "coarse_mask.png (the neutral's albedo where expression textures are kept, dark where not)"}};
  }
  write_file_atomically(tmp / "fit_report.json", Overwrite::forbid, [&](std::ostream& o) { o << full.dump(2) << "\n"; });
  staged.commit();
  if (!cmd.quiet) {
    std::cout << "fitted " << n << " expression scan" << (n == 1 ? "" : "s") << " of " << cmd.identity << "; wrote "
              << (fs::path(cmd.output) / "expressions.json").string() << " and fit_report.json\n";
  }
}

// furrow make-synthetic-scans: labelled synthetic expression scans of an identity made by furrow fit
// (fit/synthetic_scan.h): its raw scan's own mesh carried by model expressions, known wrinkles
// painted into its texture, perturbed like a sensor, in the scanner's frame, with landmarks.
struct SyntheticScansCommand {
  std::string identity, model, scan, texture, output;
  std::vector<std::string> expressions;
  double noise_mm = 0.2, hole_fraction = 0.02, hole_radius_mm = 2.0, bumps_mm = 0.0, turn_degrees = 4.0, landmark_noise_mm = 0.5;
  std::uint64_t seed = 1;
  bool no_paint = false, force = false, quiet = false;
};

// "NAME=shape[:w]+shape[:w]..." as a name and the model's weights.
std::pair<std::string, VectorXf> parse_pose(const FaceModel& model, const std::string& spec) {
  const std::size_t eq = spec.find('=');
  require(eq != std::string::npos && eq > 0 && eq + 1 < spec.size(),
          "--expressions '" + spec + "': expected NAME=shape[:weight]+shape[:weight]...");
  const std::string name = spec.substr(0, eq);
  require(name.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-") == std::string::npos,
          "--expressions '" + spec + "': the name " + name + " must be letters, digits, '_' or '-' (it names files)");
  VectorXf w = VectorXf::Zero(model.expression_count());
  std::stringstream ss(spec.substr(eq + 1));
  for (std::string item; std::getline(ss, item, '+');) {
    const std::size_t colon = item.find(':');
    const std::string shape = item.substr(0, colon);
    double weight = 1.0;
    if (colon != std::string::npos) {
      std::size_t used = 0;
      try {
        weight = std::stod(item.substr(colon + 1), &used);
      } catch (const std::logic_error&) {
        used = 0;
      }
      require(used > 0 && used == item.size() - colon - 1 && weight >= 0 && weight <= 1,
              "--expressions '" + spec + "': the weight of " + shape + " must be a number in [0, 1]");
    }
    const Index k = model.find_expression(shape);
    require(k >= 0, "--expressions '" + spec + "': the model has no expression " + shape);
    w[k] += static_cast<float>(weight);
  }
  return {name, w};
}

void run_synthetic_scans(const SyntheticScansCommand& cmd) {
  require(!cmd.expressions.empty(), "--expressions names no pose");
  require(std::isfinite(cmd.noise_mm) && cmd.noise_mm >= 0, "--noise-mm must be >= 0");
  require(std::isfinite(cmd.hole_fraction) && cmd.hole_fraction >= 0 && cmd.hole_fraction <= 0.5, "--hole-fraction must be in [0, 0.5]");
  require(std::isfinite(cmd.hole_radius_mm) && cmd.hole_radius_mm > 0, "--hole-radius-mm must be > 0");
  require(std::isfinite(cmd.bumps_mm) && cmd.bumps_mm >= 0, "--bumps-mm must be >= 0");
  require(std::isfinite(cmd.turn_degrees) && cmd.turn_degrees >= 0 && cmd.turn_degrees <= 30, "--turn-degrees must be in [0, 30]");
  require(std::isfinite(cmd.landmark_noise_mm) && cmd.landmark_noise_mm >= 0, "--landmark-noise-mm must be >= 0");
  prepare_output_dir(cmd.output, cmd.force);
  const Identity id = load_identity(cmd.identity);
  const std::string where = "identity " + cmd.identity;
  const json prov = id.provenance.empty() ? json::object() : json::parse(id.provenance);
  require(prov.is_object() && prov.value("made_by", "") == "furrow fit" && prov.contains("scan_to_model"),
          where + " was not made by furrow fit (its provenance has no scan_to_model): the synthetic scans carry its raw scan");
  const Similarity to_model = similarity_from_json(prov["scan_to_model"], where);
  const auto named = [&](const char* key) {
    return prov.contains("scan") && prov["scan"].contains(key) ? prov["scan"][key].get<std::string>() : std::string();
  };
  const std::string scan_path = cmd.scan.empty() ? named("mesh") : cmd.scan;
  const std::string texture_path = cmd.texture.empty() ? named("texture") : cmd.texture;
  std::error_code ec;
  require(!scan_path.empty() && fs::is_regular_file(scan_path, ec),
          where + ": its raw scan " + (scan_path.empty() ? "is not named" : scan_path + " does not exist") + "; pass --scan FILE");
  require(!texture_path.empty() && fs::is_regular_file(texture_path, ec),
          where + ": its scan's texture " + (texture_path.empty() ? "is not named" : texture_path + " does not exist") +
              "; pass --texture FILE");
  const bool flipped = prov.contains("scan") && prov["scan"].value("textures_flipped_v", false);
  require(!flipped, where + " was fitted with --flip-texture-v; make-synthetic-scans takes textures stored the UVs' way up");
  const FaceModel model = read_model(cmd.model, "");
  require(id.neutral.vertex_count() == model.vertex_count(),
          where + " has " + std::to_string(id.neutral.vertex_count()) + " vertices; the model " + cmd.model + " has " +
              std::to_string(model.vertex_count()));
  const double mm_per_unit = unit_mm(model.unit);
  require(mm_per_unit > 0, "the model " + cmd.model + " states no length unit; the noise is given in mm");
  const std::vector<Index> lm_vertices = landmark_vertices(cmd.model, model.vertex_count());
  std::vector<std::pair<std::string, VectorXf>> poses;
  std::set<std::string> seen;
  for (const std::string& spec : cmd.expressions) {
    poses.push_back(parse_pose(model, spec));
    require(seen.insert(poses.back().first).second, "--expressions names " + poses.back().first + " twice");
  }

  // The raw scan (welded, in the model's frame) attached to the fitted neutral.
  Mesh raw = weld_by_position(read_mesh(scan_path)).mesh;
  require(raw.has_uvs(), "scan " + scan_path + " has no UVs: its texture cannot carry painted wrinkles");
  raw.positions = to_model.apply_float(raw.positions);
  const SurfaceAttachment attach(id.neutral, raw.positions);
  // The landmarks follow the neutral scan's own convention (where its landmarks sat on the skin, in the
  // provenance's points_model_frame), carried with the skin; the model's landmark vertices without it.
  MatrixX3fR neutral_lm(static_cast<Eigen::Index>(lm_vertices.size()), 3);
  const bool has_lm = prov.contains("landmarks") && prov["landmarks"].contains("points_model_frame") &&
                      prov["landmarks"]["points_model_frame"].is_array() &&
                      prov["landmarks"]["points_model_frame"].size() == lm_vertices.size();
  for (std::size_t l = 0; l < lm_vertices.size(); ++l) {
    for (int a = 0; a < 3; ++a) {
      neutral_lm(static_cast<Eigen::Index>(l), a) =
          has_lm ? prov["landmarks"]["points_model_frame"][l][static_cast<std::size_t>(a)].get<float>()
                 : id.neutral.positions(lm_vertices[l], a);
    }
  }
  const SurfaceAttachment lm_attach(id.neutral, neutral_lm);
  const ImageF photo = read_image(texture_path, ColorSpace::srgb);
  const TensionEvaluator tension(id.neutral);
  const double unit = 1.0 / mm_per_unit;  // model units per mm

  StagedDir staged(cmd.output, cmd.force);
  const fs::path tmp = staged.path();
  json scans = json::array();
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const auto& [name, w] = poses[k];
    Rng rng = Rng::for_stream(cmd.seed, 24, k);
    MatrixX3fR truth = model.apply_to(id.neutral.positions, VectorXf::Zero(model.identity_count()), w);
    if (cmd.bumps_mm > 0) {
      SmoothDeformationOptions so;
      so.amplitude = cmd.bumps_mm * unit;
      so.seed = rng.next();
      truth += smooth_normal_deformation(id.neutral, truth, so);
    }
    Mesh scan = raw;
    scan.positions = attach.carry(truth);
    ImageF texture = photo;
    if (!cmd.no_paint) {
      const TensionResult t = tension.evaluate(truth);
      MatrixXfR tw(id.neutral.vertex_count(), 2);
      tw.col(0) = t.w_compress;
      tw.col(1) = t.w_stretch;
      const MatrixXfR on_scan = attach.interpolate(tw);
      texture = paint_tension_wrinkles(scan, photo, on_scan.col(0), on_scan.col(1));
    }
    SensorNoiseOptions no;
    no.normal_sigma = cmd.noise_mm * unit;
    no.hole_fraction = cmd.hole_fraction;
    no.hole_radius = cmd.hole_radius_mm * unit;
    no.seed = rng.next();
    const std::vector<std::uint8_t> hidden = attach.covered(truth, {"M_Face", "M_BackHead"}, 2.0);
    SensorNoiseResult noisy = perturb_like_a_sensor(scan, no, hidden);
    // Into the scanner's frame, the head turned a little (about an axis drawn near +Y) from the neutral's capture.
    Similarity to_scanner = to_model.inverse();
    const Eigen::Vector3d axis = Eigen::Vector3d(rng.uniform(-0.3, 0.3), 1.0, rng.uniform(-0.3, 0.3)).normalized();
    const double angle = rng.uniform(-1.0, 1.0) * cmd.turn_degrees * M_PI / 180.0;
    to_scanner.rotation = to_scanner.rotation * Eigen::AngleAxisd(angle, axis).toRotationMatrix();
    noisy.mesh.positions = to_scanner.apply_float(noisy.mesh.positions);
    json lm = json::array();
    const MatrixX3fR carried_lm = lm_attach.carry(truth);
    for (Eigen::Index l = 0; l < carried_lm.rows(); ++l) {
      const Eigen::Vector3d jitter(rng.normal(), rng.normal(), rng.normal());
      const Eigen::Vector3d p =
          to_scanner.apply(carried_lm.row(l).cast<double>().transpose() + cmd.landmark_noise_mm * unit * jitter);
      lm.push_back({p.x(), p.y(), p.z()});
    }
    write_file_atomically(tmp / (name + ".obj"), Overwrite::forbid, [&](std::ostream& o) {
      o << "# furrow make-synthetic-scans: SYNTHETIC expression scan " << name << " (generated data, not a capture)\n";
      write_obj(o, noisy.mesh);
    });
    write_file_atomically(tmp / (name + ".json"), Overwrite::forbid, [&](std::ostream& o) { o << lm.dump() << "\n"; });
    write_image(tmp / (name + ".png"), texture, PixelFormat::uint8, Overwrite::forbid);
    scans.push_back({{"name", name},
                     {"weights", weights_json(model, w)},
                     {"bumps_mm", cmd.bumps_mm},
                     {"head_turn_degrees", angle * 180.0 / M_PI},
                     {"removed_area_fraction", noisy.removed_area_fraction},
                     {"holes", noisy.holes},
                     {"hidden_faces", noisy.hidden_faces},
                     {"files", {name + ".obj", name + ".json", name + ".png"}}});
    if (!cmd.quiet) std::cerr << "make-synthetic-scans: " << (k + 1) << "/" << poses.size() << " " << name << "\n";
  }
  const json record = {
      {"made_by", "furrow make-synthetic-scans"},
      {"generated", true},
      {"about", "SYNTHETIC expression scans (generated data, not captures): the fitted identity posed with the model's "
                "expressions, carried onto its raw scan's own mesh (fit/synthetic_scan.h SurfaceAttachment), known "
                "wrinkles painted into the scan's texture where the pose compresses or stretches the skin "
                "(paint_tension_wrinkles), landmarks where the neutral scan's sat on the skin, carried with it; "
                "faces behind closed lids removed, perturbed like a sensor "
                "(perturb_like_a_sensor), then put in the scanner's frame with the head turned a little"},
      {"identity", fs::absolute(cmd.identity).lexically_normal().string()},
      {"raw_scan", fs::absolute(scan_path).lexically_normal().string()},
      {"texture", fs::absolute(texture_path).lexically_normal().string()},
      {"model", model.source},
      {"painted_wrinkles", !cmd.no_paint},
      {"noise", {{"normal_sigma_mm", cmd.noise_mm}, {"hole_fraction", cmd.hole_fraction}, {"hole_radius_mm", cmd.hole_radius_mm},
                 {"landmark_sigma_mm", cmd.landmark_noise_mm}, {"turn_degrees", cmd.turn_degrees}}},
      {"seed", cmd.seed},
      {"scans", scans}};
  write_file_atomically(tmp / "synthetic.json", Overwrite::forbid, [&](std::ostream& o) { o << record.dump(2) << "\n"; });
  staged.commit();
  if (!cmd.quiet) {
    std::cout << "wrote " << poses.size() << " SYNTHETIC expression scan" << (poses.size() == 1 ? "" : "s") << " of "
              << cmd.identity << " to " << cmd.output << " (generated data; synthetic.json says how)\n";
  }
}

}  // namespace

void add_fit_command(CLI::App& app) {
  auto cmd = std::make_shared<FitCommand>();
  CLI::App* sub = app.add_subcommand(
      "fit", "Fit a scan into a face model's topology and move its textures into the model's UV layout (an identity directory)");
  sub->add_option("--model", cmd->model, "ICT-FaceKit model folder (with vertex_indices.json)")->required();
  add_identity_modes_option(*sub, cmd->identity_modes);
  sub->add_option("--scan", cmd->scan, "scan mesh (.obj, .gltf, .glb), facing +Z with +Y up")->required();
  sub->add_option("--landmarks", cmd->landmarks, "68 3D landmarks of the scan in iBUG order (menpo LJSON or a JSON list)");
  sub->add_flag("--detect-landmarks", cmd->detect_landmarks,
                "find the landmarks with dlib on a frontal textured render of the scan, lifted by ray casts");
  sub->add_option("--texture", cmd->texture, "the scan's albedo (in its UVs)");
  sub->add_option("--displacement", cmd->displacement, "the scan's displacement map (in its UVs), first channel");
  sub->add_option("--displacement-mid-level", cmd->displacement_mid_level, "file value of zero height (default 0.5)");
  sub->add_option("--displacement-scale", cmd->displacement_scale, "height = (value - mid level) * scale (default 1)");
  sub->add_option("--displacement-units", cmd->displacement_units,
                  "unit of the heights: scan (the scan's own unit; default), mm, cm or m");
  sub->add_flag("--flip-texture-v", cmd->flip_texture_v,
                "the scan's texture images are stored upside down relative to its UVs (Lee Perry-Smith's, made for three.js's flipY)");
  sub->add_option("--scan-units", cmd->scan_units, "the scan's length unit for the reported distances: mm, cm, m or unknown");
  sub->add_option("--texture-size", cmd->texture_size, "size of the transferred maps (default 1024)");
  sub->add_option("--gutter", cmd->gutter, "texels of gutter around the UV islands (default 4)");
  sub->add_option("--stiffness", cmd->stiffness, "non-rigid ICP stiffness schedule (default 50,20,10,5,2.5,1.5)");
  sub->add_option("--iterations", cmd->iterations, "non-rigid ICP iterations per stiffness step (default 3)");
  sub->add_option("--identity-iterations", cmd->identity_iterations, "identity / similarity alternations (default 4)");
  sub->add_option("--identity-regularization", cmd->identity_regularization,
                  "weight of the identity prior |beta|^2 (default 2; docs/fitting.md)");
  sub->add_option("--max-distance", cmd->max_distance, "correspondences farther than this are rejected, model units (default 1.5)");
  sub->add_option("--boundary-margin", cmd->boundary_margin,
                  "texels whose scan point lies nearer than this to the scan's open boundary, along its surface, are filled "
                  "from the skin around them (a capture's rim: collar, backdrop), model units")
      ->capture_default_str();
  sub->add_option("--hole-perimeter", cmd->hole_perimeter,
                  "boundary loops of the scan shorter than this are holes, not its rim: no margin around them, model units")
      ->capture_default_str();
  sub->add_flag("--no-nonrigid", cmd->no_nonrigid, "stop after the identity fit");
  sub->add_option("--detect-size", cmd->detect_size, "render size for --detect-landmarks (default 640)");
  sub->add_flag("--previews", cmd->previews, "also write pictures of the fit to IDENTITY_DIR/previews");
  sub->add_option("--preview-expressions", cmd->preview_expressions, "expressions whose tension the previews show");
  sub->add_option("--name", cmd->name, "identity name (default: the output folder's name)");
  sub->add_option("-o,--output", cmd->output, "identity directory to write")->required();
  sub->add_flag("--force", cmd->force, "overwrite an existing output");
  sub->add_flag("--quiet", cmd->quiet, "no progress lines");
  sub->callback([cmd] { run_fit(*cmd); });
}

void add_synthetic_scans_command(CLI::App& app) {
  auto cmd = std::make_shared<SyntheticScansCommand>();
  CLI::App* sub = app.add_subcommand(
      "make-synthetic-scans",
      "SYNTHETIC expression scans of an identity made by furrow fit, with landmarks and painted wrinkles (generated data, "
      "for trying fit-expressions and build-identity)");
  sub->add_option("--identity", cmd->identity, "identity directory written by furrow fit")->required();
  sub->add_option("--model", cmd->model, "ICT-FaceKit model folder the identity was fitted to")->required();
  sub->add_option("--expressions", cmd->expressions,
                  "poses, NAME=shape[:weight]+shape[:weight]... (e.g. frown=browDown_L+browDown_R)")
      ->required();
  sub->add_option("--scan", cmd->scan, "the raw scan (default: the one the identity's provenance names)");
  sub->add_option("--texture", cmd->texture, "the raw scan's albedo (default: the one the provenance names)");
  sub->add_option("--noise-mm", cmd->noise_mm, "Gaussian noise along the normals, mm")->capture_default_str();
  sub->add_option("--hole-fraction", cmd->hole_fraction, "share of the surface removed in holes")->capture_default_str();
  sub->add_option("--hole-radius-mm", cmd->hole_radius_mm, "radius of each hole, mm")->capture_default_str();
  sub->add_option("--bumps-mm", cmd->bumps_mm, "a smooth random deformation along the normals, mm (0 = none)")->capture_default_str();
  sub->add_option("--turn-degrees", cmd->turn_degrees, "largest head turn from the neutral's capture")->capture_default_str();
  sub->add_option("--landmark-noise-mm", cmd->landmark_noise_mm, "Gaussian noise of each landmark, mm")->capture_default_str();
  sub->add_option("--seed", cmd->seed, "seed of the noise, holes, bumps and turns")->capture_default_str();
  sub->add_flag("--no-paint", cmd->no_paint, "keep the texture as it is (no painted wrinkles)");
  sub->add_option("-o,--output", cmd->output, "folder to create: NAME.obj, NAME.json (landmarks), NAME.png, synthetic.json")
      ->required();
  sub->add_flag("--force", cmd->force, "overwrite an existing output");
  sub->add_flag("--quiet", cmd->quiet, "no progress lines");
  sub->callback([cmd] { run_synthetic_scans(*cmd); });
}

void add_fit_expressions_command(CLI::App& app) {
  auto cmd = std::make_shared<FitExpressionsCommand>();
  CLI::App* sub = app.add_subcommand(
      "fit-expressions",
      "Fit expression scans of an identity made by furrow fit (the identity held) and move their textures into its layout: "
      "an expression list for build-maps");
  sub->add_option("--identity", cmd->identity, "identity directory written by furrow fit")->required();
  sub->add_option("--model", cmd->model, "ICT-FaceKit model folder (with vertex_indices.json) the identity was fitted to")->required();
  sub->add_option("--scans", cmd->scans, "expression scan meshes (.obj, .gltf, .glb)")->required();
  sub->add_option("--landmarks", cmd->landmarks,
                  "68 3D landmarks per scan, in the scans' order (menpo LJSON or a JSON list); the word detect for a scan "
                  "whose landmarks dlib finds on a frontal textured render (needs --textures)")
      ->required();
  sub->add_option("--textures", cmd->textures, "each scan's albedo (in its UVs), in the scans' order");
  sub->add_option("--displacements", cmd->displacements, "each scan's displacement map (in its UVs), first channel");
  sub->add_option("--displacement-mid-level", cmd->displacement_mid_level, "file value of zero height (default 0.5)");
  sub->add_option("--displacement-scale", cmd->displacement_scale, "height = (value - mid level) * scale (default 1)");
  sub->add_option("--displacement-units", cmd->displacement_units, "unit of the heights: scan (default), mm, cm or m");
  sub->add_flag("--flip-texture-v", cmd->flip_texture_v, "the scans' texture images are stored upside down relative to their UVs");
  sub->add_option("--names", cmd->names, "expression names, in the scans' order (default: the scan files' stems)");
  sub->add_option("--neutral-scan", cmd->neutral_scan,
                  "the neutral scan the identity was fitted to (default: the one its provenance names)");
  sub->add_flag("--no-neutral-offsets", cmd->no_neutral_offsets,
                "do not keep the neutral fit's own residual out of the expressions (no neutral scan needed)");
  sub->add_option("--scan-units", cmd->scan_units, "the scans' length unit for the reported distances: mm, cm, m or unknown");
  sub->add_option("--iterations", cmd->iterations, "pose and coefficient steps (default 10)");
  sub->add_flag("--no-residual", cmd->no_residual, "stop after the expression coefficients");
  sub->add_flag("--no-clean", cmd->no_clean,
                "keep each transferred texture whole (default: outside furrow's expression area, the face and the neck, "
                "it takes the neutral's)");
  sub->add_option("--max-distance", cmd->max_distance, "closest points farther than this are rejected, model units (default 1.5)");
  sub->add_option("--boundary-margin", cmd->boundary_margin,
                  "texels whose scan point lies nearer than this to the scan's open boundary are filled from the skin around, "
                  "model units")
      ->capture_default_str();
  sub->add_option("--hole-perimeter", cmd->hole_perimeter,
                  "boundary loops of a scan shorter than this are holes, not its rim: no margin around them, model units")
      ->capture_default_str();
  sub->add_option("--gutter", cmd->gutter, "texels of gutter around the UV islands (default 4)");
  sub->add_option("--detect-size", cmd->detect_size, "render size for --landmarks detect (default 640)");
  sub->add_flag("--previews", cmd->previews,
                "also write pictures of each fit to OUT/previews (scan, distance, tension, albedo; the coarse mask)");
  sub->add_option("-o,--output", cmd->output, "folder to write: meshes, maps, expressions.json, fit_report.json")->required();
  sub->add_flag("--force", cmd->force, "overwrite an existing output");
  sub->add_flag("--quiet", cmd->quiet, "no progress lines");
  sub->callback([cmd] { run_fit_expressions(*cmd); });
}

}  // namespace furrow::cli
