#include <furrow/core/error.h>
#include <furrow/io/gltf.h>
#include <furrow/io/identity.h>
#include <furrow/io/mesh_io.h>
#include <furrow/io/obj.h>
#include <furrow/io/vertex_mask.h>

#include "detail/json_keys.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

namespace furrow {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

ImageF read_map(const fs::path& dir, const std::string& file, ColorSpace space, const std::string& where,
                const std::string& which, PixelFormat* format) {
  const fs::path p = detail::resolve_path(dir, file);
  std::error_code ec;
  if (!fs::exists(p, ec)) throw IoError(where + " '" + which + "' map " + p.string() + " does not exist");
  if (fs::is_directory(p, ec)) throw IoError(where + " '" + which + "' map " + p.string() + " is a directory, not an image");
  return read_image(p, space, format);
}

}  // namespace

const char* map_origin_name(MapOrigin origin) {
  switch (origin) {
    case MapOrigin::scanned: return "scanned";
    case MapOrigin::generated: return "generated";
    case MapOrigin::fixture: return "fixture";
  }
  return "scanned";
}

MapOrigin parse_map_origin(const std::string& name) {
  if (name == "scanned") return MapOrigin::scanned;
  if (name == "generated") return MapOrigin::generated;
  if (name == "fixture") return MapOrigin::fixture;
  throw InvalidInput("'" + name + "' is not a map origin: expected scanned, generated or fixture");
}

IdentityManifest parse_identity_manifest(std::string_view text, const std::string& source) {
  json j;
  try {
    j = json::parse(text.begin(), text.end());
  } catch (const json::exception& e) {  // parse errors, and numbers out of range
    throw InvalidInput(source + ": not valid JSON (" + e.what() + ")");
  }
  const std::string& where = source;
  if (!j.is_object()) throw InvalidInput(where + ": the manifest must be a JSON object");
  detail::json_only_keys(j, {"furrow_identity", "name", "neutral_mesh", "uv_mesh", "uv_materials", "fixture", "origin",
                "albedo", "displacement", "tension", "provenance"},
            where);
  const json& version = detail::json_key(j, "furrow_identity", where);
  // Compare as JSON numbers: get<int>() would wrap 4294967297 to 1.
  if (!version.is_number_integer() || version != json(1)) {
    throw InvalidInput(where + ": 'furrow_identity' must be 1 (the format version); found " + version.dump());
  }

  IdentityManifest m;
  if (j.contains("name")) m.name = detail::json_string(j, "name", where);
  if (j.contains("fixture")) {
    if (!j["fixture"].is_boolean()) throw InvalidInput(where + ": 'fixture' must be true or false; found " + j["fixture"].dump());
    if (j.contains("origin")) throw InvalidInput(where + ": give 'origin' or the older 'fixture', not both");
    if (j["fixture"].get<bool>()) m.neutral_origin = m.wrinkle_origin = MapOrigin::fixture;
  }
  if (j.contains("origin")) {
    const json& o = j["origin"];
    if (!o.is_object()) throw InvalidInput(where + ": 'origin' must be an object {\"neutral\": ..., \"wrinkles\": ...}");
    detail::json_only_keys(o, {"neutral", "wrinkles"}, where + " origin");
    try {
      if (o.contains("neutral")) m.neutral_origin = parse_map_origin(detail::json_string(o, "neutral", where + " origin"));
      m.wrinkle_origin = o.contains("wrinkles") ? parse_map_origin(detail::json_string(o, "wrinkles", where + " origin"))
                                                : m.neutral_origin;
    } catch (const InvalidInput& e) {
      throw InvalidInput(where + " origin: " + e.what());
    }
  }
  if (j.contains("uv_materials")) {
    const json& mats = j["uv_materials"];
    if (!mats.is_array()) throw InvalidInput(where + ": 'uv_materials' must be an array of material names");
    for (const auto& e : mats) {
      if (!e.is_string()) throw InvalidInput(where + ": 'uv_materials' entries must be strings; found " + e.dump());
      m.uv_materials.push_back(e.get<std::string>());
    }
  }
  m.neutral_mesh = detail::json_string(j, "neutral_mesh", where);
  if (j.contains("uv_mesh")) m.uv_mesh = detail::json_string(j, "uv_mesh", where);

  const json& albedo = detail::json_key(j, "albedo", where);
  const std::string aw = where + " albedo";
  if (!albedo.is_object()) throw InvalidInput(aw + " must be an object");
  detail::json_only_keys(albedo, {"color_space", "neutral", "compressed", "expanded"}, aw);
  const std::string cs = albedo.contains("color_space") ? detail::json_string(albedo, "color_space", aw) : "srgb";
  if (cs != "srgb" && cs != "linear") throw InvalidInput(aw + ": color_space must be \"srgb\" or \"linear\"; found \"" + cs + "\"");
  m.albedo_color_space = cs == "srgb" ? ColorSpace::srgb : ColorSpace::linear;
  m.albedo_neutral = detail::json_string(albedo, "neutral", aw);
  // Either all four wrinkle maps are named, or none (a neutral-only identity).
  const json& disp_group = detail::json_key(j, "displacement", where);
  const int named = int(albedo.contains("compressed")) + int(albedo.contains("expanded")) +
                    int(disp_group.is_object() && disp_group.contains("compressed")) +
                    int(disp_group.is_object() && disp_group.contains("expanded"));
  if (named != 0 && named != 4) {
    throw InvalidInput(where + ": name all four wrinkle maps (albedo and displacement 'compressed' and "
                       "'expanded') or none of them (a neutral-only identity); " + std::to_string(named) + " are named");
  }
  m.has_wrinkle_maps = named == 4;
  if (m.has_wrinkle_maps) {
    m.albedo_compressed = detail::json_string(albedo, "compressed", aw);
    m.albedo_expanded = detail::json_string(albedo, "expanded", aw);
  }

  const json& disp = detail::json_key(j, "displacement", where);
  const std::string dw = where + " displacement";
  if (!disp.is_object()) throw InvalidInput(dw + " must be an object");
  detail::json_only_keys(disp, {"mid_level", "scale", "units", "neutral", "compressed", "expanded"}, dw);
  m.displacement_mid_level = detail::json_number(disp, "mid_level", 0.0, dw);
  m.displacement_scale = detail::json_number(disp, "scale", 1.0, dw);
  if (m.displacement_scale == 0.0) throw InvalidInput(dw + ": 'scale' must not be 0");
  if (disp.contains("units")) m.displacement_units = detail::json_string(disp, "units", dw);
  m.displacement_neutral = detail::json_string(disp, "neutral", dw);
  if (m.has_wrinkle_maps) {
    m.displacement_compressed = detail::json_string(disp, "compressed", dw);
    m.displacement_expanded = detail::json_string(disp, "expanded", dw);
  }
  if (j.contains("tension")) {
    const json& t = j["tension"];
    const std::string tw = where + " tension";
    if (!t.is_object()) throw InvalidInput(tw + " must be an object; found " + t.dump());
    detail::json_only_keys(t, {"strength", "bias", "stretch_iterations", "compress_iterations", "threshold",
                               "propagation", "vertex_mask", "calibration"},
                           tw);
    m.has_tension = true;
    m.tension.strength = detail::json_number(t, "strength", 1.0, tw);
    m.tension.bias = detail::json_number(t, "bias", 0.0, tw);
    auto iterations = [&](const char* key) {
      if (!t.contains(key)) return 0;
      const json& v = t[key];
      if (!v.is_number_integer() || v.get<std::int64_t>() < -kMaxPropagationIterations ||
          v.get<std::int64_t>() > kMaxPropagationIterations) {
        throw InvalidInput(tw + ": '" + key + "' must be an integer from -" + std::to_string(kMaxPropagationIterations) +
                           " to " + std::to_string(kMaxPropagationIterations) + "; found " + v.dump());
      }
      return static_cast<int>(v.get<std::int64_t>());
    };
    m.tension.stretch_iterations = iterations("stretch_iterations");
    m.tension.compress_iterations = iterations("compress_iterations");
    m.tension.threshold = detail::json_number(t, "threshold", 1e-3, tw);
    if (m.tension.threshold < 0) throw InvalidInput(tw + ": 'threshold' must be >= 0; found " + t["threshold"].dump());
    if (t.contains("propagation")) {
      const std::string p = detail::json_string(t, "propagation", tw);
      try {
        m.tension.propagation = parse_propagation(p);
      } catch (const InvalidInput& e) {
        throw InvalidInput(tw + ": " + e.what());
      }
    }
    if (t.contains("vertex_mask")) m.tension_vertex_mask = detail::json_string(t, "vertex_mask", tw);
    if (t.contains("calibration")) {
      if (!t["calibration"].is_object()) throw InvalidInput(tw + ": 'calibration' must be an object; found " + t["calibration"].dump());
      m.tension_calibration = t["calibration"].dump();
    }
  }
  if (j.contains("provenance")) {
    if (!j["provenance"].is_object()) {
      throw InvalidInput(where + ": 'provenance' must be an object; found " + j["provenance"].dump());
    }
    m.provenance = j["provenance"].dump();
  }
  return m;
}

Identity load_identity(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw IoError("identity directory " + dir.string() + " does not exist");
  const fs::path manifest = dir / "identity.json";
  if (fs::is_directory(manifest, ec)) throw IoError(manifest.string() + " is a directory, not the identity manifest");
  std::ifstream in(manifest, std::ios::binary);
  if (!in) throw IoError("cannot open " + manifest.string() + ": an identity directory needs an identity.json");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw IoError("cannot read " + manifest.string());
  const std::string where = manifest.string();
  const IdentityManifest m = parse_identity_manifest(text.str(), where);

  Identity id;
  id.name = m.name.empty() ? dir.filename().string() : m.name;
  id.neutral_origin = m.neutral_origin;
  id.wrinkle_origin = m.wrinkle_origin;
  id.uv_materials = m.uv_materials;

  const fs::path neutral_path = detail::resolve_path(dir, m.neutral_mesh);
  id.neutral = read_mesh(neutral_path);
  if (!m.uv_mesh.empty()) {
    const fs::path uv_path = detail::resolve_path(dir, m.uv_mesh);
    if (fs::weakly_canonical(uv_path, ec) != fs::weakly_canonical(neutral_path, ec)) {
      const Mesh uv = read_mesh(uv_path);
      if (uv.vertex_count() != id.neutral.vertex_count()) {
        throw InvalidInput(where + ": uv_mesh " + uv_path.string() + " has " + std::to_string(uv.vertex_count()) +
                           " vertices; the neutral mesh has " + std::to_string(id.neutral.vertex_count()));
      }
      require_same_faces(id.neutral, uv, "neutral_mesh", "uv_mesh");
      id.neutral.uvs = uv.uvs;
      id.neutral.face_uvs = uv.face_uvs;
      if (id.neutral.face_materials.empty()) {
        id.neutral.face_materials = uv.face_materials;
        id.neutral.material_names = uv.material_names;
      }
    }
  }
  if (!id.neutral.has_uvs()) {
    throw InvalidInput(where + ": the UV mesh (" + neutral_path.string() + ") has no texture coordinates");
  }

  const std::string aw = where + " albedo";
  const ColorSpace space = m.albedo_color_space;
  id.maps.albedo_neutral = read_map(dir, m.albedo_neutral, space, aw, "neutral", &id.albedo_format);
  id.has_wrinkle_maps = m.has_wrinkle_maps;
  id.provenance = m.provenance;
  id.has_tension = m.has_tension;
  id.tension = m.tension;
  id.tension_calibration = m.tension_calibration;
  if (!m.tension_vertex_mask.empty()) {
    const fs::path mask = detail::resolve_path(dir, m.tension_vertex_mask);
    if (!fs::exists(mask, ec)) throw IoError(where + " tension: vertex mask " + mask.string() + " does not exist");
    id.tension.vertex_mask = read_vertex_mask(mask);
    const Index nv = id.neutral.vertex_count();
    for (std::size_t k = 0; k < id.tension.vertex_mask.size(); ++k) {
      const Index v = id.tension.vertex_mask[k];
      if (v < 0 || v >= nv) {
        throw InvalidInput(where + " tension: vertex mask " + mask.string() + " entry " + std::to_string(k) + " is vertex " +
                           std::to_string(v) + "; the neutral mesh has " + std::to_string(nv) + " vertices");
      }
    }
  }
  if (m.has_wrinkle_maps) {
    id.maps.albedo_compressed = read_map(dir, m.albedo_compressed, space, aw, "compressed", nullptr);
    id.maps.albedo_expanded = read_map(dir, m.albedo_expanded, space, aw, "expanded", nullptr);
  }

  const std::string dw = where + " displacement";
  id.displacement_units = m.displacement_units;
  ImageF* maps[3] = {&id.maps.displacement_neutral, &id.maps.displacement_compressed, &id.maps.displacement_expanded};
  const std::string* files[3] = {&m.displacement_neutral, &m.displacement_compressed, &m.displacement_expanded};
  const char* names[3] = {"neutral", "compressed", "expanded"};
  for (int k = 0; k < (m.has_wrinkle_maps ? 3 : 1); ++k) {
    *maps[k] = read_map(dir, *files[k], ColorSpace::data, dw, names[k], k == 0 ? &id.displacement_format : nullptr);
    ImageF& img = *maps[k];
    if (img.channels > 1) {  // a displacement map is one height channel: keep the first
      ImageF first(img.height, img.width, 1, ColorSpace::data);
      for (std::size_t p = 0; p < first.pixels.size(); ++p) first.pixels[p] = img.pixels[p * img.channels];
      img = std::move(first);
    }
    for (float& v : img.pixels) {
      v = static_cast<float>((double(v) - m.displacement_mid_level) * m.displacement_scale);
    }
  }
  if (!m.has_wrinkle_maps) {
    id.maps.albedo_compressed = id.maps.albedo_expanded = id.maps.albedo_neutral;
    id.maps.displacement_compressed = id.maps.displacement_expanded = id.maps.displacement_neutral;
  }
  try {
    validate(id.maps);
  } catch (const InvalidInput& e) {
    throw InvalidInput(where + ": " + e.what());
  }
  return id;
}

void write_identity(const fs::path& dir, const Identity& id, const fs::path& neutral_mesh, const fs::path& uv_mesh,
                    Overwrite overwrite) {
  validate(id.maps);
  // JSON text is UTF-8: a path or name that is not cannot be stored (and would not read back).
  const auto require_utf8 = [](const std::string& s, const std::string& what) {
    try {
      (void)json(s).dump();
    } catch (const json::type_error&) {
      throw InvalidInput(what + " " + s + " is not valid UTF-8; identity.json stores it as UTF-8 text (rename it)");
    }
  };
  require_utf8(id.name, "the identity name");
  require_utf8(fs::absolute(neutral_mesh).lexically_normal().string(), "the neutral mesh path");
  require_utf8(fs::absolute(uv_mesh).lexically_normal().string(), "the UV mesh path");
  require_utf8(id.displacement_units, "the displacement units");
  for (const auto& m : id.uv_materials) require_utf8(m, "the UV material name");
  json calibration;
  if (id.has_tension && !id.tension_calibration.empty()) {
    try {
      calibration = json::parse(id.tension_calibration);
    } catch (const json::exception& e) {
      throw InvalidInput(std::string("identity tension calibration is not valid JSON (") + e.what() + ")");
    }
    require(calibration.is_object(), "identity tension calibration must be a JSON object");
  }
  if (id.has_tension) {
    const TensionOptions& t = id.tension;
    require(std::isfinite(t.strength) && std::isfinite(t.bias) && std::isfinite(t.threshold) && t.threshold >= 0,
            "identity tension: strength, bias and threshold must be finite (threshold >= 0)");
    require(std::abs(t.stretch_iterations) <= kMaxPropagationIterations &&
                std::abs(t.compress_iterations) <= kMaxPropagationIterations,
            "identity tension: propagation iterations must be within +-" + std::to_string(kMaxPropagationIterations));
    for (Index v : t.vertex_mask)
      require(v >= 0 && v < id.neutral.vertex_count(), [&] {
        return "identity tension: vertex mask entry " + std::to_string(v) + " is not a vertex of the neutral mesh";
      });
  }
  json provenance;
  if (!id.provenance.empty()) {
    try {
      provenance = json::parse(id.provenance);
    } catch (const json::exception& e) {
      throw InvalidInput(std::string("identity provenance is not valid JSON (") + e.what() + ")");
    }
    require(provenance.is_object(), "identity provenance must be a JSON object");
  }
  std::error_code ec;
  if (fs::exists(dir, ec) && overwrite == Overwrite::forbid) {
    throw IoError(dir.string() + " already exists; pass --force to overwrite it");
  }
  fs::create_directories(dir, ec);
  if (ec) throw IoError("cannot create " + dir.string() + ": " + ec.message());
  require(id.albedo_format == PixelFormat::uint8 || id.albedo_format == PixelFormat::uint16,
          "identity albedo is written as 8- or 16-bit PNG");
  const Overwrite ow = Overwrite::allow;
  write_image(dir / "albedo_neutral.png", id.maps.albedo_neutral, id.albedo_format, ow);
  write_image(dir / "displacement_neutral.exr", id.maps.displacement_neutral, PixelFormat::float32, ow);
  if (id.has_wrinkle_maps) {
    write_image(dir / "albedo_compressed.png", id.maps.albedo_compressed, id.albedo_format, ow);
    write_image(dir / "albedo_expanded.png", id.maps.albedo_expanded, id.albedo_format, ow);
    write_image(dir / "displacement_compressed.exr", id.maps.displacement_compressed, PixelFormat::float32, ow);
    write_image(dir / "displacement_expanded.exr", id.maps.displacement_expanded, PixelFormat::float32, ow);
  }
  json j;
  j["furrow_identity"] = 1;
  j["name"] = id.name;
  // A mesh inside the directory is named relative to it, so the directory can move (or be renamed
  // into place after being written under a temporary name); any other by its absolute path.
  const fs::path base = fs::absolute(dir).lexically_normal();
  const auto mesh_path = [&](const fs::path& mesh) {
    const fs::path a = fs::absolute(mesh).lexically_normal();
    const fs::path rel = a.lexically_relative(base);
    const bool inside = !rel.empty() && *rel.begin() != ".." && !rel.is_absolute();
    return inside ? rel.generic_string() : a.string();
  };
  j["neutral_mesh"] = mesh_path(neutral_mesh);
  j["uv_mesh"] = mesh_path(uv_mesh);
  if (!id.uv_materials.empty()) j["uv_materials"] = id.uv_materials;
  j["origin"] = {{"neutral", map_origin_name(id.neutral_origin)}};
  if (id.has_wrinkle_maps) j["origin"]["wrinkles"] = map_origin_name(id.wrinkle_origin);
  j["albedo"] = {{"color_space", id.maps.albedo_neutral.color_space == ColorSpace::linear ? "linear" : "srgb"},
                 {"neutral", "albedo_neutral.png"},
                 {"compressed", "albedo_compressed.png"},
                 {"expanded", "albedo_expanded.png"}};
  j["displacement"] = {{"mid_level", 0.0},
                       {"scale", 1.0},
                       {"neutral", "displacement_neutral.exr"},
                       {"compressed", "displacement_compressed.exr"},
                       {"expanded", "displacement_expanded.exr"}};
  if (!id.has_wrinkle_maps) {
    j["albedo"].erase("compressed");
    j["albedo"].erase("expanded");
    j["displacement"].erase("compressed");
    j["displacement"].erase("expanded");
  }
  if (!id.displacement_units.empty()) j["displacement"]["units"] = id.displacement_units;
  if (id.has_tension) {
    json t = json::parse(tension_settings_json(id.tension));
    t.erase("vertex_mask_size");
    if (!id.tension.vertex_mask.empty()) {
      write_file_atomically(dir / "tension_mask.json", ow, [&](std::ostream& o) {
        o << json({{"mask_vertex_indices", id.tension.vertex_mask}}).dump() << "\n";
      });
      t["vertex_mask"] = "tension_mask.json";
    }
    if (!calibration.is_null()) t["calibration"] = calibration;
    j["tension"] = t;
  }
  if (!id.provenance.empty()) j["provenance"] = provenance;
  // The manifest last: a directory without identity.json is visibly incomplete.
  write_file_atomically(dir / "identity.json", ow, [&](std::ostream& o) { o << j.dump(2) << "\n"; });
}

std::string tension_settings_json(const TensionOptions& t) {
  const json j = {{"strength", t.strength},
                  {"bias", t.bias},
                  {"stretch_iterations", t.stretch_iterations},
                  {"compress_iterations", t.compress_iterations},
                  {"threshold", t.threshold},
                  {"propagation", propagation_name(t.propagation)},
                  {"vertex_mask_size", t.vertex_mask.size()}};
  return j.dump();
}

std::string tension_record_json(const TensionOptions* recorded, const TensionOptions& used,
                                const std::vector<std::string>& overridden) {
  json j;
  j["settings"] = json::parse(tension_settings_json(used));
  j["source"] = recorded ? "identity" : "add-on defaults";
  j["overridden"] = overridden;
  if (recorded) j["identity_settings"] = json::parse(tension_settings_json(*recorded));
  return j.dump();
}

}  // namespace furrow
