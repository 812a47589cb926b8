#include <furrow/core/error.h>
#include <furrow/io/gltf.h>
#include <furrow/io/identity.h>
#include <furrow/io/obj.h>

#include <nlohmann/json.hpp>

#include <fstream>
#include <set>

namespace furrow {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const json& key(const json& j, const std::string& k, const std::string& where) {
  const auto it = j.find(k);
  if (it == j.end()) throw InvalidInput(where + ": missing key '" + k + "'");
  return *it;
}

std::string string_key(const json& j, const std::string& k, const std::string& where) {
  const json& v = key(j, k, where);
  if (!v.is_string() || v.get<std::string>().empty()) {
    throw InvalidInput(where + ": '" + k + "' must be a non-empty string; found " + v.dump());
  }
  return v.get<std::string>();
}

double number_key(const json& j, const std::string& k, double fallback, const std::string& where) {
  const auto it = j.find(k);
  if (it == j.end()) return fallback;
  if (!it->is_number() || !std::isfinite(it->get<double>())) {
    throw InvalidInput(where + ": '" + k + "' must be a finite number; found " + it->dump());
  }
  return it->get<double>();
}

void only_keys(const json& j, const std::set<std::string>& allowed, const std::string& where) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (!allowed.count(it.key())) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw InvalidInput(where + ": unknown key '" + it.key() + "' (allowed: " + list + ")");
    }
  }
}

fs::path resolve(const fs::path& dir, const std::string& p) {
  const fs::path path(p);
  return path.is_absolute() ? path : dir / path;
}

Mesh read_any_mesh(const fs::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".obj") return read_obj(path);
  if (ext == ".glb" || ext == ".gltf") return read_gltf(path).mesh;
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError("cannot open " + path.string() + ": no such file");
  throw InvalidInput(path.string() + ": unknown mesh format '" + ext + "'; expected .obj, .gltf or .glb");
}

ImageF read_map(const fs::path& dir, const json& group, const std::string& which, ColorSpace space,
                const std::string& where, PixelFormat* format) {
  const fs::path p = resolve(dir, string_key(group, which, where));
  std::error_code ec;
  if (!fs::exists(p, ec)) throw IoError(where + " '" + which + "' map " + p.string() + " does not exist");
  return read_image(p, space, format);
}

}  // namespace

Identity load_identity(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw IoError("identity directory " + dir.string() + " does not exist");
  const fs::path manifest = dir / "identity.json";
  std::ifstream in(manifest);
  if (!in) throw IoError("cannot open " + manifest.string() + ": an identity directory needs an identity.json");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {  // parse errors, and numbers out of range
    throw InvalidInput(manifest.string() + ": not valid JSON (" + e.what() + ")");
  }
  const std::string where = manifest.string();
  if (!j.is_object()) throw InvalidInput(where + ": the manifest must be a JSON object");
  only_keys(j, {"furrow_identity", "name", "neutral_mesh", "uv_mesh", "uv_materials", "fixture", "albedo",
                "displacement", "provenance"},
            where);
  const json& version = key(j, "furrow_identity", where);
  if (!version.is_number_integer() || version.get<int>() != 1) {
    throw InvalidInput(where + ": 'furrow_identity' must be 1 (the format version); found " + version.dump());
  }

  Identity id;
  id.name = j.contains("name") ? string_key(j, "name", where) : dir.filename().string();
  if (j.contains("fixture")) {
    if (!j["fixture"].is_boolean()) throw InvalidInput(where + ": 'fixture' must be true or false");
    id.fixture = j["fixture"].get<bool>();
  }
  if (j.contains("uv_materials")) {
    const json& m = j["uv_materials"];
    if (!m.is_array()) throw InvalidInput(where + ": 'uv_materials' must be an array of material names");
    for (const auto& e : m) {
      if (!e.is_string()) throw InvalidInput(where + ": 'uv_materials' entries must be strings; found " + e.dump());
      id.uv_materials.push_back(e.get<std::string>());
    }
  }

  const fs::path neutral_path = resolve(dir, string_key(j, "neutral_mesh", where));
  id.neutral = read_any_mesh(neutral_path);
  if (j.contains("uv_mesh")) {
    const fs::path uv_path = resolve(dir, string_key(j, "uv_mesh", where));
    if (fs::weakly_canonical(uv_path, ec) != fs::weakly_canonical(neutral_path, ec)) {
      const Mesh uv = read_any_mesh(uv_path);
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

  const json& albedo = key(j, "albedo", where);
  const std::string aw = where + " albedo";
  if (!albedo.is_object()) throw InvalidInput(aw + " must be an object");
  only_keys(albedo, {"color_space", "neutral", "compressed", "expanded"}, aw);
  const std::string cs = albedo.contains("color_space") ? string_key(albedo, "color_space", aw) : "srgb";
  if (cs != "srgb" && cs != "linear") throw InvalidInput(aw + ": color_space must be \"srgb\" or \"linear\"; found \"" + cs + "\"");
  const ColorSpace space = cs == "srgb" ? ColorSpace::srgb : ColorSpace::linear;
  id.maps.albedo_neutral = read_map(dir, albedo, "neutral", space, aw, &id.albedo_format);
  id.maps.albedo_compressed = read_map(dir, albedo, "compressed", space, aw, nullptr);
  id.maps.albedo_expanded = read_map(dir, albedo, "expanded", space, aw, nullptr);

  const json& disp = key(j, "displacement", where);
  const std::string dw = where + " displacement";
  if (!disp.is_object()) throw InvalidInput(dw + " must be an object");
  only_keys(disp, {"mid_level", "scale", "units", "neutral", "compressed", "expanded"}, dw);
  const double mid = number_key(disp, "mid_level", 0.0, dw);
  const double scale = number_key(disp, "scale", 1.0, dw);
  if (scale == 0.0) throw InvalidInput(dw + ": 'scale' must not be 0");
  if (disp.contains("units")) id.displacement_units = string_key(disp, "units", dw);
  ImageF* maps[3] = {&id.maps.displacement_neutral, &id.maps.displacement_compressed, &id.maps.displacement_expanded};
  const char* names[3] = {"neutral", "compressed", "expanded"};
  for (int k = 0; k < 3; ++k) {
    *maps[k] = read_map(dir, disp, names[k], ColorSpace::data, dw, k == 0 ? &id.displacement_format : nullptr);
    ImageF& m = *maps[k];
    if (m.channels > 1) {  // a displacement map is one height channel: keep the first
      ImageF first(m.height, m.width, 1, ColorSpace::data);
      for (std::size_t p = 0; p < first.pixels.size(); ++p) first.pixels[p] = m.pixels[p * m.channels];
      m = std::move(first);
    }
    for (float& v : m.pixels) v = static_cast<float>((double(v) - mid) * scale);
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
  write_image(dir / "albedo_compressed.png", id.maps.albedo_compressed, id.albedo_format, ow);
  write_image(dir / "albedo_expanded.png", id.maps.albedo_expanded, id.albedo_format, ow);
  write_image(dir / "displacement_neutral.exr", id.maps.displacement_neutral, PixelFormat::float32, ow);
  write_image(dir / "displacement_compressed.exr", id.maps.displacement_compressed, PixelFormat::float32, ow);
  write_image(dir / "displacement_expanded.exr", id.maps.displacement_expanded, PixelFormat::float32, ow);
  json j;
  j["furrow_identity"] = 1;
  j["name"] = id.name;
  j["neutral_mesh"] = fs::absolute(neutral_mesh).lexically_normal().string();
  j["uv_mesh"] = fs::absolute(uv_mesh).lexically_normal().string();
  if (!id.uv_materials.empty()) j["uv_materials"] = id.uv_materials;
  j["fixture"] = id.fixture;
  j["albedo"] = {{"color_space", id.maps.albedo_neutral.color_space == ColorSpace::linear ? "linear" : "srgb"},
                 {"neutral", "albedo_neutral.png"},
                 {"compressed", "albedo_compressed.png"},
                 {"expanded", "albedo_expanded.png"}};
  j["displacement"] = {{"mid_level", 0.0},
                       {"scale", 1.0},
                       {"neutral", "displacement_neutral.exr"},
                       {"compressed", "displacement_compressed.exr"},
                       {"expanded", "displacement_expanded.exr"}};
  if (!id.displacement_units.empty()) j["displacement"]["units"] = id.displacement_units;
  // The manifest last: a directory without identity.json is visibly incomplete.
  write_file_atomically(dir / "identity.json", ow, [&](std::ostream& o) { o << j.dump(2) << "\n"; });
}

}  // namespace furrow
