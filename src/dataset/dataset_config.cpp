#include <furrow/dataset/dataset_config.h>

#include <furrow/core/error.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

namespace furrow {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// One JSON object of the config: typed reads by key, and a check that nothing else is there.
class Section {
public:
  Section(const json& j, std::string path, const std::string& source) : j_(j), path_(std::move(path)), source_(source) {
    if (!j_.is_object()) fail(path_.empty() ? "the config" : path_, "expected an object");
  }
  std::string key(const std::string& k) const { return path_.empty() ? k : path_ + "." + k; }
  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw InvalidInput(source_ + ": " + key + ": " + what);
  }
  const json* get(const std::string& k, bool required = false) {
    seen_.insert(k);
    auto it = j_.find(k);
    if (it == j_.end()) {
      if (required) fail(key(k), "missing (required)");
      return nullptr;
    }
    return &*it;
  }
  double number(const std::string& k, double def, double lo, double hi, bool lo_open = false, bool required = false) {
    const json* v = get(k, required);
    if (!v) return def;
    return number_at(*v, key(k), lo, hi, lo_open);
  }
  double number_at(const json& v, const std::string& name, double lo, double hi, bool lo_open = false) const {
    if (!v.is_number()) fail(name, "expected a number, got " + std::string(v.type_name()));
    const double d = v.get<double>();
    if (!std::isfinite(d) || d < lo || d > hi || (lo_open && d == lo)) {
      std::ostringstream s;
      s << d << " is out of range: expected " << (lo_open ? "(" : "[") << lo << ", " << hi << "]";
      fail(name, s.str());
    }
    return d;
  }
  std::int64_t integer(const std::string& k, std::int64_t def, std::int64_t lo, std::int64_t hi, bool required = false) {
    const json* v = get(k, required);
    if (!v) return def;
    if (!v->is_number_integer()) fail(key(k), "expected an integer, got " + std::string(v->type_name()) + " " + v->dump());
    std::int64_t i = 0;
    if (v->is_number_unsigned()) {
      const std::uint64_t u = v->get<std::uint64_t>();
      if (u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) fail(key(k), "too large");
      i = static_cast<std::int64_t>(u);
    } else {
      i = v->get<std::int64_t>();
    }
    if (i < lo || i > hi)
      fail(key(k), std::to_string(i) + " is out of range: expected " + std::to_string(lo) + " to " + std::to_string(hi));
    return i;
  }
  bool flag(const std::string& k, bool def) {
    const json* v = get(k);
    if (!v) return def;
    if (!v->is_boolean()) fail(key(k), "expected true or false, got " + std::string(v->type_name()) + " " + v->dump());
    return v->get<bool>();
  }
  std::string string(const std::string& k, const std::string& def, bool required = false) {
    const json* v = get(k, required);
    if (!v) return def;
    if (!v->is_string()) fail(key(k), "expected a string, got " + std::string(v->type_name()));
    if (v->get<std::string>().empty()) fail(key(k), "must not be empty");
    return v->get<std::string>();
  }
  std::vector<std::string> strings(const std::string& k, std::vector<std::string> def, bool required = false,
                                   bool allow_empty = false) {
    const json* v = get(k, required);
    if (!v) return def;
    if (!v->is_array()) fail(key(k), "expected an array of strings, got " + std::string(v->type_name()));
    if (v->empty() && !allow_empty) fail(key(k), "must not be empty");
    std::vector<std::string> out;
    for (std::size_t i = 0; i < v->size(); ++i) {
      const std::string name = key(k) + "[" + std::to_string(i) + "]";
      if (!(*v)[i].is_string()) fail(name, "expected a string, got " + std::string((*v)[i].type_name()));
      if ((*v)[i].get<std::string>().empty()) fail(name, "must not be empty");
      out.push_back((*v)[i].get<std::string>());
    }
    return out;
  }
  UniformRange range(const std::string& k, UniformRange def, double lo, double hi, bool lo_open = false) {
    const json* v = get(k);
    if (!v) return def;
    if (v->is_number()) {
      const double d = number_at(*v, key(k), lo, hi, lo_open);
      return {d, d};
    }
    if (!v->is_array() || v->size() != 2) fail(key(k), "expected a number or [low, high]");
    UniformRange r{number_at((*v)[0], key(k) + "[0]", lo, hi, lo_open), number_at((*v)[1], key(k) + "[1]", lo, hi, lo_open)};
    if (r.low > r.high) fail(key(k), "low is above high");
    return r;
  }
  IntRange int_range(const std::string& k, std::int64_t lo, std::int64_t hi) {
    const json* v = get(k);
    auto one = [&](const json& x, const std::string& name) {
      if (!x.is_number_integer()) fail(name, "expected an integer, got " + x.dump());
      const std::int64_t i = x.is_number_unsigned() && x.get<std::uint64_t>() > static_cast<std::uint64_t>(hi)
                                 ? hi + 1
                                 : x.get<std::int64_t>();
      if (i < lo || i > hi) fail(name, x.dump() + " is out of range: expected " + std::to_string(lo) + " to " + std::to_string(hi));
      return i;
    };
    if (v->is_number()) {
      const std::int64_t i = one(*v, key(k));
      return {i, i};
    }
    if (!v->is_array() || v->size() != 2) fail(key(k), "expected an integer or [low, high]");
    IntRange r{one((*v)[0], key(k) + "[0]"), one((*v)[1], key(k) + "[1]")};
    if (r.low > r.high) fail(key(k), "low is above high");
    return r;
  }
  Section child(const std::string& k) {
    const json* v = get(k);
    static const json empty = json::object();
    return Section(v ? *v : empty, key(k), source_);
  }
  bool has(const std::string& k) const { return j_.contains(k); }
  /// \throws InvalidInput for a key that no read asked for.
  void finish() const {
    for (auto it = j_.begin(); it != j_.end(); ++it)
      if (!seen_.count(it.key())) fail(key(it.key()), "unknown key");
  }

private:
  const json& j_;
  std::string path_;
  const std::string& source_;
  std::set<std::string> seen_;
};

std::string resolve(const fs::path& base, const std::string& p) {
  const fs::path path(p);
  if (path.is_absolute() || base.empty()) return path.lexically_normal().string();
  return (base / path).lexically_normal().string();
}

// A Blender studio-light name stays a name; anything with a '/' or an extension is a path.
std::string resolve_environment_name(const fs::path& base, const std::string& e) {
  if (fs::path(e).has_extension() || e.find('/') != std::string::npos) return resolve(base, e);
  return e;
}

json range_json(const UniformRange& r) { return json::array({r.low, r.high}); }
json angle_json(const DatasetAngle& a) { return {{"sigma_deg", a.sigma_deg}, {"limit_deg", a.limit_deg}}; }

}  // namespace

const std::vector<std::string>& default_procedural_expressions() {
  static const std::vector<std::string> e = {
      "browInnerUp_L+browInnerUp_R+browOuterUp_L+browOuterUp_R", "browDown_L+browDown_R",
      "eyeSquint_L+eyeSquint_R+cheekSquint_L+cheekSquint_R", "noseSneer_L+noseSneer_R", "mouthSmile_L+mouthSmile_R",
      "eyeBlink_L+eyeBlink_R", "jawOpen"};
  return e;
}

DatasetConfig parse_dataset_config(std::string_view text, const std::string& source, const fs::path& base_dir) {
  json j;
  try {
    j = json::parse(text.begin(), text.end());
  } catch (const json::exception& e) {
    throw InvalidInput(source + ": not JSON (" + std::string(e.what()) + ")");
  }
  DatasetConfig c;
  Section root(j, "", source);
  const std::int64_t version = root.integer("furrow_dataset", 0, 1, 1000, true);
  if (version != 1) root.fail("furrow_dataset", "version " + std::to_string(version) + " is not supported (expected 1)");
  {
    const json* s = root.get("seed");
    if (s) {
      if (!s->is_number_unsigned() && !(s->is_number_integer() && s->get<std::int64_t>() >= 0))
        root.fail("seed", "expected an integer 0 to 2^64-1");
      c.seed = s->get<std::uint64_t>();
    }
  }
  c.count = root.integer("count", 0, 1, 1'000'000'000, true);
  c.samples_per_identity = root.integer("samples_per_identity", 1, 1, 1'000'000);
  c.identity_count = root.integer("identity_count", 0, 1, 1'000'000'000);
  for (const std::string& id : root.strings("identities", {}, true)) c.identities.push_back(resolve(base_dir, id));
  c.model = resolve(base_dir, root.string("model", "", true));
  if (root.has("landmarks")) c.landmarks = resolve(base_dir, root.string("landmarks", ""));
  if (root.has("shape")) {
    Section sh = root.child("shape");
    DatasetShape& s = c.shape;
    const std::string src = sh.string("source", "library");
    if (src == "model") {
      s.source = DatasetShape::Source::model;
      if (sh.has("identity_modes")) s.identity_modes = resolve(base_dir, sh.string("identity_modes", ""));
      s.modes = sh.integer("modes", -1, 1, 100'000);
      s.scale = sh.number("scale", 1.0, 0.0, 100.0);
      s.truncation = sh.number("truncation", 3.0, 0.0, 100.0, true);
    } else if (src == "library") {
      for (const char* k : {"identity_modes", "modes", "scale", "truncation"})
        if (sh.has(k)) sh.fail(sh.key(k), "only with \"source\": \"model\"");
    } else {
      sh.fail(sh.key("source"), "\"" + src + "\": expected \"library\" (each texture source's own shape) or \"model\" "
                                "(drawn from the model's identity prior)");
    }
    sh.finish();
  }
  if (root.has("skin_tone")) {
    Section st = root.child("skin_tone");
    if (!st.has("ita_deg")) st.fail(st.key("ita_deg"), "missing (required): the ITA range of the tones, degrees");
    c.skin_ita_deg = st.range("ita_deg", {}, -70.0, 80.0);
    st.finish();
  }
  if (root.has("eyes")) {
    Section e = root.child("eyes");
    c.iris_melanin = e.range("iris_melanin", c.iris_melanin, 0.0, 1.0);
    c.pupil = e.range("pupil", c.pupil, 0.1, 0.7);
    e.finish();
  }
  if (root.has("hair")) {
    Section h = root.child("hair");
    c.hair.enabled = h.flag("enabled", true);  // a "hair" section turns it on unless it says otherwise
    c.hair.length_mm = h.range("length_mm", c.hair.length_mm, 0.0, 120.0);
    c.hair.eumelanin = h.range("eumelanin", c.hair.eumelanin, 0.0, 20.0);
    c.hair.pheomelanin = h.range("pheomelanin", c.hair.pheomelanin, 0.0, 20.0);
    c.hair.strands = static_cast<int>(h.integer("strands", c.hair.strands, 0, 400000));
    c.hair.lashes = h.flag("lashes", c.hair.lashes);
    c.hair.brows = h.flag("brows", c.hair.brows);
    c.hair.beard_share = h.number("beard_share", c.hair.beard_share, 0.0, 1.0);
    c.hair.beard_length_mm = h.range("beard_length_mm", c.hair.beard_length_mm, 0.0, 60.0, true);
    h.finish();
  }
  if (root.has("meso")) {
    Section m = root.child("meso");
    c.meso.enabled = m.flag("enabled", true);  // a "meso" section turns it on unless it says otherwise
    c.meso.depth_mm = m.number("depth_mm", c.meso.depth_mm, 0.0, 10.0);
    c.meso.sigma_mm = m.number("sigma_mm", c.meso.sigma_mm, 0.0, 100.0, true);
    m.finish();
  }

  {
    Section e = root.child("expression");
    const std::string src = e.string("source", "prior");
    if (src == "prior") {
      c.expression_source = DatasetConfig::ExpressionSource::prior;
      c.shapes = e.strings("shapes", {});
      c.neutral_share = e.number("neutral_share", 0.0, 0.0, 1.0);
      if (e.has("captures")) e.fail(e.key("captures"), "only with \"source\": \"capture\"");
    } else if (src == "capture") {
      c.expression_source = DatasetConfig::ExpressionSource::capture;
      for (const std::string& cap : e.strings("captures", {}, true)) c.captures.push_back(resolve(base_dir, cap));
      if (e.has("shapes")) e.fail(e.key("shapes"), "only with \"source\": \"prior\"");
      if (e.has("neutral_share")) e.fail(e.key("neutral_share"), "only with \"source\": \"prior\"");
    } else {
      e.fail(e.key("source"), "\"" + src + "\": expected \"prior\" or \"capture\"");
    }
    e.finish();
  }
  {
    Section w = root.child("wrinkles");
    const std::string ab = w.string("ablation", "full");
    if (ab != "full" && ab != "none" && ab != "albedo" && ab != "displacement")
      w.fail(w.key("ablation"), "\"" + ab + "\": expected full, none, albedo or displacement");
    c.ablation = ab == "full" ? Ablation::full : ab == "none" ? Ablation::none : ab == "albedo" ? Ablation::albedo : Ablation::displacement;
    if (const json* s = w.get("subdivision")) {
      if (s->is_string() && s->get<std::string>() == "auto") {
        c.subdivision = -1;
      } else if (s->is_number_integer() && s->get<std::int64_t>() >= 0 && s->get<std::int64_t>() <= 4) {
        c.subdivision = static_cast<int>(s->get<std::int64_t>());
      } else {
        w.fail(w.key("subdivision"), s->dump() + ": expected \"auto\" or a level 0 to 4");
      }
    }
    c.max_level = static_cast<int>(w.integer("max_level", 2, 0, 4));
    c.bump = w.flag("bump", c.bump);
    c.pixels_per_edge = w.number("pixels_per_edge", c.pixels_per_edge, 0.0, 1e3);
    DatasetTension& t = c.tension;
    if (w.has("strength")) t.strength = w.range("strength", {}, -1e6, 1e6);
    if (w.has("strength_scale")) t.strength_scale = w.range("strength_scale", {}, 0.0, 1e6);
    if (t.strength && t.strength_scale)
      w.fail(w.key("strength_scale"), "give \"strength\" (replaces the identity's) or \"strength_scale\" (multiplies it), not both");
    if (w.has("bias")) t.bias = w.range("bias", {}, -1e6, 1e6);
    if (w.has("stretch_iterations")) t.stretch_iterations = w.int_range("stretch_iterations", -1000, 1000);
    if (w.has("compress_iterations")) t.compress_iterations = w.int_range("compress_iterations", -1000, 1000);
    if (w.has("threshold")) t.threshold = w.number("threshold", 0.0, 0.0, 1e6);
    if (w.has("propagation")) {
      const std::string p = w.string("propagation", "");
      if (p != "addon" && p != "morphology") w.fail(w.key("propagation"), "\"" + p + "\": expected \"addon\" or \"morphology\"");
      t.propagation = p == "addon" ? PropagationMode::addon : PropagationMode::morphology;
    }
    if (w.has("vertex_mask")) t.vertex_mask = resolve(base_dir, w.string("vertex_mask", ""));
    if (w.has("procedural")) {
      Section pr = w.child("procedural");
      DatasetProcedural& p = c.procedural;
      p.enabled = true;
      p.severity = pr.range("severity", p.severity, 0.0, 1.0);
      p.levels = static_cast<int>(pr.integer("levels", p.levels, 0, 1000));
      if (p.levels == 1) pr.fail(pr.key("levels"), "1 level cannot hold a range: give 0 (continuous) or 2 and more");
      p.expressions = pr.strings("expressions", {});
      pr.finish();
    }
    if (w.has("draw")) {
      const std::string d = w.string("draw", "");
      if (d != "identity" && d != "sample") w.fail(w.key("draw"), "\"" + d + "\": expected \"identity\" or \"sample\"");
      if (!t.any()) w.fail(w.key("draw"), "nothing to draw: give a tension key (strength, strength_scale, bias, ...)");
      t.draw = d == "identity" ? DatasetTension::Draw::identity : DatasetTension::Draw::sample;
    }
    w.finish();
  }
  {
    Section p = root.child("pose");
    auto angle = [&](const char* name, DatasetAngle def) {
      Section a = p.child(name);
      DatasetAngle out;
      out.sigma_deg = a.number("sigma_deg", def.sigma_deg, 0.0, 90.0);
      out.limit_deg = a.number("limit_deg", def.limit_deg, 0.0, 90.0, true);
      a.finish();
      return out;
    };
    c.yaw = angle("yaw", c.yaw);
    c.pitch = angle("pitch", c.pitch);
    c.roll = angle("roll", c.roll);
    p.finish();
  }
  {
    Section cam = root.child("camera");
    c.fov_deg = cam.range("fov_deg", c.fov_deg, 1.0, 120.0, true);
    if (c.fov_deg.high >= 120.0) cam.fail(cam.key("fov_deg"), "must be below 120 degrees");
    c.fill = cam.range("fill", c.fill, 0.05, 2.0, true);
    cam.finish();
  }
  {
    Section l = root.child("lighting");
    c.environments.clear();
    for (const std::string& e : l.strings("environments", {"studio"})) c.environments.push_back(resolve_environment_name(base_dir, e));
    c.env_rotation_deg = l.range("rotation_deg", c.env_rotation_deg, -3600.0, 3600.0);
    c.env_strength = l.range("strength", c.env_strength, 0.0, 1e6);
    l.finish();
  }
  {
    Section im = root.child("image");
    c.size = im.integer("size", 256, 16, 8192);
    c.spp = static_cast<int>(im.integer("spp", 64, 1, 1 << 20));
    c.min_spp = static_cast<int>(im.integer("min_spp", std::min(16, c.spp), 1, 1 << 20));
    if (c.min_spp > c.spp) im.fail(im.key("min_spp"), std::to_string(c.min_spp) + " is above image.spp " + std::to_string(c.spp));
    c.noise = im.number("noise", 0.02, 0.0, 1e3);
    c.bounces = static_cast<int>(im.integer("bounces", 4, 0, 64));
    im.finish();
  }
  root.finish();
  return c;
}

DatasetConfig read_dataset_config(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot read --config " + path.string());
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw IoError("cannot read --config " + path.string());
  return parse_dataset_config(s.str(), path.string(), fs::absolute(path).parent_path());
}

std::string canonical_json(const DatasetConfig& c) {
  json j;
  j["furrow_dataset"] = 1;
  j["seed"] = c.seed;
  j["count"] = c.count;
  j["samples_per_identity"] = c.samples_per_identity;
  if (c.identity_count > 0) j["identity_count"] = c.identity_count;
  j["identities"] = c.identities;
  j["model"] = c.model;
  if (!c.landmarks.empty()) j["landmarks"] = c.landmarks;
  if (c.skin_ita_deg) j["skin_tone"] = {{"ita_deg", range_json(*c.skin_ita_deg)}};
  // always: the eyes (a refracting cornea and drawn irises, 2026-12-21) render differently from
  // before, so a dataset made earlier is not resumed with them
  j["eyes"] = {{"iris_melanin", range_json(c.iris_melanin)}, {"pupil", range_json(c.pupil)}};
  // "hair" only when on: other configs keep their text
  if (c.hair.enabled)
    j["hair"] = {{"length_mm", range_json(c.hair.length_mm)}, {"eumelanin", range_json(c.hair.eumelanin)},
                 {"pheomelanin", range_json(c.hair.pheomelanin)}, {"strands", c.hair.strands},
                 {"lashes", c.hair.lashes}, {"brows", c.hair.brows}, {"beard_share", c.hair.beard_share},
                 {"beard_length_mm", range_json(c.hair.beard_length_mm)}};
  // "meso" only when it acts (on, with the bump): other configs keep their text
  if (c.bump && c.meso.enabled) j["meso"] = {{"depth_mm", c.meso.depth_mm}, {"sigma_mm", c.meso.sigma_mm}};
  // "shape" only when drawn from the model: a library config's text is what it was before the key.
  if (c.shape.source == DatasetShape::Source::model) {
    j["shape"] = {{"source", "model"}, {"scale", c.shape.scale}, {"truncation", c.shape.truncation}};
    if (!c.shape.identity_modes.empty()) j["shape"]["identity_modes"] = c.shape.identity_modes;
    if (c.shape.modes > 0) j["shape"]["modes"] = c.shape.modes;
  }
  if (c.expression_source == DatasetConfig::ExpressionSource::prior) {
    j["expression"] = {{"source", "prior"}, {"neutral_share", c.neutral_share}};
    if (!c.shapes.empty()) j["expression"]["shapes"] = c.shapes;
  } else {
    j["expression"] = {{"source", "capture"}, {"captures", c.captures}};
  }
  const char* ab = c.ablation == Ablation::full ? "full" : c.ablation == Ablation::none ? "none"
                  : c.ablation == Ablation::albedo ? "albedo" : "displacement";
  j["wrinkles"] = {{"ablation", ab}, {"max_level", c.max_level}};
  // "bump" only when on (a dataset made before the bump was the default has no key: resuming it with
  // the bump on is refused as a changed config, "bump": false resumes it), and then the image's level
  // limit with it (a dataset made with the bump before the limit existed: likewise)
  if (c.bump) {
    j["wrinkles"]["bump"] = true;
    j["wrinkles"]["pixels_per_edge"] = c.pixels_per_edge;
  }
  if (c.subdivision < 0) j["wrinkles"]["subdivision"] = "auto";
  else j["wrinkles"]["subdivision"] = c.subdivision;
  // The tension keys only when set: absent means "the identity's", not a default value.
  const DatasetTension& t = c.tension;
  json& w = j["wrinkles"];
  if (t.strength) w["strength"] = range_json(*t.strength);
  if (t.strength_scale) w["strength_scale"] = range_json(*t.strength_scale);
  if (t.bias) w["bias"] = range_json(*t.bias);
  if (t.stretch_iterations) w["stretch_iterations"] = json::array({t.stretch_iterations->low, t.stretch_iterations->high});
  if (t.compress_iterations) w["compress_iterations"] = json::array({t.compress_iterations->low, t.compress_iterations->high});
  if (t.threshold) w["threshold"] = *t.threshold;
  if (t.propagation) w["propagation"] = *t.propagation == PropagationMode::addon ? "addon" : "morphology";
  if (!t.vertex_mask.empty()) w["vertex_mask"] = t.vertex_mask;
  if (t.any()) w["draw"] = t.draw == DatasetTension::Draw::identity ? "identity" : "sample";
  if (c.procedural.enabled) {
    w["procedural"] = {{"severity", range_json(c.procedural.severity)}, {"levels", c.procedural.levels}};
    if (!c.procedural.expressions.empty()) w["procedural"]["expressions"] = c.procedural.expressions;
  }
  j["pose"] = {{"yaw", angle_json(c.yaw)}, {"pitch", angle_json(c.pitch)}, {"roll", angle_json(c.roll)}};
  j["camera"] = {{"fov_deg", range_json(c.fov_deg)}, {"fill", range_json(c.fill)}};
  j["lighting"] = {{"environments", c.environments}, {"rotation_deg", range_json(c.env_rotation_deg)},
                   {"strength", range_json(c.env_strength)}};
  j["image"] = {{"size", c.size}, {"spp", c.spp}, {"min_spp", c.min_spp}, {"noise", c.noise}, {"bounces", c.bounces}};
  return j.dump(2) + "\n";
}

}  // namespace furrow
