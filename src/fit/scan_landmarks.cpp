#include <furrow/core/error.h>
#include <furrow/detect/face_landmarks.h>
#include <furrow/fit/scan_landmarks.h>
#include <furrow/texture/texel_map.h>

#include <nlohmann/json.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <map>

namespace furrow {

using nlohmann::json;

namespace {

MatrixX3dR points_from(const json& list, const std::string& name) {
  require(list.is_array(), name + ": the point list is not a JSON array");
  MatrixX3dR p(static_cast<Eigen::Index>(list.size()), 3);
  for (std::size_t i = 0; i < list.size(); ++i) {
    const json& q = list[i];
    require(q.is_array() && q.size() == 3, name + ": point " + std::to_string(i) + " is not [x, y, z]");
    for (int k = 0; k < 3; ++k) {
      require(q[k].is_number(), name + ": point " + std::to_string(i) + " has a coordinate that is not a number");
      const double v = q[k].get<double>();
      require(std::isfinite(v), name + ": point " + std::to_string(i) + " is not finite");
      p(static_cast<Eigen::Index>(i), k) = v;
    }
  }
  return p;
}

// menpo's older per-part layout of the 68 points -> iBUG order.
MatrixX3dR reorder_menpo_parts(const MatrixX3dR& p, const json& labels) {
  std::map<std::string, std::vector<int>> parts;
  for (const json& l : labels) {
    if (!l.is_object() || !l.contains("label") || !l.contains("mask") || !l["label"].is_string() || !l["mask"].is_array()) return p;
    std::vector<int> mask;
    for (const json& m : l["mask"]) {
      if (!m.is_number_integer() || m.get<int>() < 0 || m.get<int>() >= p.rows()) return p;
      mask.push_back(m.get<int>());
    }
    parts[l["label"].get<std::string>()] = mask;
  }
  // iBUG part order and sizes, with the menpo label that holds each.
  const std::vector<std::pair<std::string, std::size_t>> order = {{"chin", 17},    {"leyebrow", 5}, {"reyebrow", 5},
                                                                  {"nose", 9},     {"leye", 6},     {"reye", 6},
                                                                  {"mouth", 20}};
  if (parts.size() != order.size()) return p;
  for (const auto& [label, size] : order) {
    const auto it = parts.find(label);
    if (it == parts.end() || it->second.size() != size) return p;
  }
  MatrixX3dR out(68, 3);
  Eigen::Index row = 0;
  for (const auto& [label, size] : order) {
    for (int m : parts[label]) out.row(row++) = p.row(m);
  }
  return out;
}

}  // namespace

MatrixX3dR parse_scan_landmarks(std::string_view text, const std::string& name) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw InvalidInput(name + ": not valid JSON (" + std::string(e.what()) + ")");
  }
  if (j.is_array()) return points_from(j, name);
  require(j.is_object(), name + ": expected a JSON list of [x, y, z] points or an object holding one");
  if (j.contains("groups") && j["groups"].is_object() && !j["groups"].empty()) {
    const json& g = j["groups"].begin().value();
    require(g.is_object() && g.contains("landmarks") && g["landmarks"].is_object() && g["landmarks"].contains("points"),
            name + ": LJSON group '" + j["groups"].begin().key() + "' has no landmarks.points");
    MatrixX3dR p = points_from(g["landmarks"]["points"], name);
    if (p.rows() == 68 && g.contains("labels") && g["labels"].is_array()) return reorder_menpo_parts(p, g["labels"]);
    return p;
  }
  for (const char* key : {"landmarks", "points"}) {
    if (!j.contains(key)) continue;
    const json& v = j[key];
    if (v.is_object() && v.contains("points")) return points_from(v["points"], name);
    return points_from(v, name);
  }
  throw InvalidInput(name + ": found no point list (expected a list, \"landmarks\", \"points\" or LJSON \"groups\")");
}

SurfacePoint ScanRender::lift(const SurfaceQuery& scan, double px, double py) const {
  const Eigen::Vector3f o(static_cast<float>(origin_x + px * pixel_size), static_cast<float>(origin_y - py * pixel_size),
                          static_cast<float>(z_start));
  return scan.intersect(o, Eigen::Vector3f(0, 0, -1));
}

ScanRender render_scan(const Mesh& scan, const SurfaceQuery& query, const ImageF& texture, const ScanRenderOptions& options) {
  require(options.size >= 16 && options.size <= 8192, "scan render: size must be 16 to 8192 pixels");
  require(options.margin >= 0 && options.margin < 10, "scan render: margin must be in [0, 10)");
  require(options.ambient >= 0 && options.ambient <= 1, "scan render: ambient must be in [0, 1]");
  require(texture.empty() || scan.has_uvs(), "scan render: a texture needs a scan with UVs");
  const Eigen::RowVector3f lo = scan.positions.colwise().minCoeff(), hi = scan.positions.colwise().maxCoeff();
  const double ext = std::max(hi[0] - lo[0], hi[1] - lo[1]);
  require(ext > 0, "scan render: the scan has no extent in X and Y");
  const double span = ext * (1 + 2 * options.margin);
  ScanRender r;
  r.pixel_size = span / options.size;
  const double cx = 0.5 * (lo[0] + hi[0]), cy = 0.5 * (lo[1] + hi[1]);
  r.origin_x = cx - 0.5 * span + 0.5 * r.pixel_size;
  r.origin_y = cy + 0.5 * span - 0.5 * r.pixel_size;
  r.z_start = hi[2] + 0.1 * ext + 1.0;
  r.image = Image8(options.size, options.size, 3, ColorSpace::srgb, 0);
  tbb::parallel_for(Index(0), options.size, [&](Index y) {
    float rgb[4] = {0.6f, 0.6f, 0.6f, 1.0f};
    for (Index x = 0; x < options.size; ++x) {
      const SurfacePoint s = r.lift(query, x, y);
      float col[3] = {0.0f, 0.0f, 0.0f};
      if (s.found) {
        if (!texture.empty()) {
          const auto& c = query.triangle_corners(s.triangle);
          const float b0 = 1 - s.b1 - s.b2;
          const Eigen::RowVector2f uv = b0 * scan.uvs.row(scan.face_uvs[c[0]]) + s.b1 * scan.uvs.row(scan.face_uvs[c[1]]) +
                                        s.b2 * scan.uvs.row(scan.face_uvs[c[2]]);
          float sample[16];
          sample_bilinear(texture, uv[0], uv[1], sample);
          for (int k = 0; k < 3; ++k) rgb[k] = sample[std::min<Index>(k, texture.channels - 1)];
        }
        const float shade = static_cast<float>(options.ambient + (1 - options.ambient) * std::abs(query.normal_at(s).z()));
        for (int k = 0; k < 3; ++k) col[k] = rgb[k] * shade;
      }
      for (int k = 0; k < 3; ++k) {
        r.image.at(y, x, k) = static_cast<std::uint8_t>(std::lround(std::clamp(col[k], 0.0f, 1.0f) * 255.0f));
      }
    }
  });
  return r;
}

ScanLandmarks detect_scan_landmarks(const Mesh& scan, const SurfaceQuery& query, const ImageF& texture,
                                    const ScanLandmarkOptions& options) {
  require(options.max_nudge_pixels >= 0, "landmark detection: max nudge must be >= 0 pixels");
  ScanLandmarks out;
  out.render = render_scan(scan, query, texture, options.render);
  FaceDetectorOptions d;
  if (!options.shape_predictor.empty()) d.shape_predictor = options.shape_predictor;
  d.upsample = options.upsample;
  FaceLandmarkDetector detector(d);
  const std::vector<FaceDetection> faces = detector.detect(out.render.image);
  require(!faces.empty(), "landmark detection: dlib found no face in the frontal render of the scan (" +
                              std::to_string(options.render.size) +
                              " pixels); pass --landmarks, or check that the scan faces +Z with +Y up");
  const FaceDetection& f = faces.front();
  out.detector_score = f.score;
  out.pixels = f.landmarks;
  const Eigen::RowVector2d centre = f.landmarks.colwise().mean();
  out.points.resize(f.landmarks.rows(), 3);
  for (Eigen::Index l = 0; l < f.landmarks.rows(); ++l) {
    Eigen::RowVector2d p = f.landmarks.row(l);
    SurfacePoint s = out.render.lift(query, p[0], p[1]);
    const Eigen::RowVector2d step = (centre - p).norm() > 0 ? Eigen::RowVector2d((centre - p).normalized()) : Eigen::RowVector2d(0, 0);
    for (int k = 1; !s.found && k <= options.max_nudge_pixels; ++k) s = out.render.lift(query, p[0] + k * step[0], p[1] + k * step[1]);
    require(s.found, "landmark detection: landmark " + std::to_string(l) + " at pixel (" + std::to_string(p[0]) + ", " +
                         std::to_string(p[1]) + ") does not lie on the scan");
    out.points.row(l) = s.point.cast<double>().transpose();
  }
  return out;
}

}  // namespace furrow
