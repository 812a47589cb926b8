#include <furrow/core/atomic_file.h>
#include <furrow/core/error.h>
#include <furrow/io/expression_set.h>

#include "detail/json_keys.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

namespace furrow {
namespace fs = std::filesystem;
using nlohmann::json;

ExpressionSet parse_expression_set(std::string_view text, const fs::path& base, const std::string& source) {
  json j;
  try {
    j = json::parse(text.begin(), text.end());
  } catch (const json::exception& e) {
    throw InvalidInput(source + ": not valid JSON (" + e.what() + ")");
  }
  if (!j.is_object()) throw InvalidInput(source + ": the expression list must be a JSON object");
  detail::json_only_keys(j, {"furrow_expressions", "generated", "albedo_color_space", "displacement", "expressions"}, source);
  const auto v = j.find("furrow_expressions");
  if (v == j.end()) throw InvalidInput(source + ": missing key 'furrow_expressions' (the format version, 1)");
  if (!v->is_number_integer() || *v != json(1)) {
    throw InvalidInput(source + ": 'furrow_expressions' must be 1 (the format version); found " + v->dump());
  }
  ExpressionSet set;
  if (j.contains("generated")) {
    if (!j["generated"].is_boolean()) throw InvalidInput(source + ": 'generated' must be true or false");
    set.generated = j["generated"].get<bool>();
  }
  if (j.contains("albedo_color_space")) {
    const std::string cs = detail::json_string(j, "albedo_color_space", source);
    if (cs != "srgb" && cs != "linear") {
      throw InvalidInput(source + ": 'albedo_color_space' must be \"srgb\" or \"linear\"; found \"" + cs + "\"");
    }
    set.albedo_linear = cs == "linear";
  }
  if (j.contains("displacement")) {
    const json& d = j["displacement"];
    const std::string dw = source + " displacement";
    if (!d.is_object()) throw InvalidInput(dw + " must be an object");
    detail::json_only_keys(d, {"mid_level", "scale"}, dw);
    set.displacement_mid_level = detail::json_number(d, "mid_level", 0.0, dw);
    set.displacement_scale = detail::json_number(d, "scale", 1.0, dw);
    if (set.displacement_scale == 0.0) throw InvalidInput(dw + ": 'scale' must not be 0");
  }
  const auto list = j.find("expressions");
  if (list == j.end()) throw InvalidInput(source + ": missing key 'expressions'");
  if (!list->is_array()) throw InvalidInput(source + ": 'expressions' must be an array of objects");
  if (list->empty()) throw InvalidInput(source + ": the expression list is empty; wrinkle maps need at least one expression");
  std::set<std::string> names;
  for (std::size_t k = 0; k < list->size(); ++k) {
    const json& e = (*list)[k];
    const std::string where = source + " expression " + std::to_string(k);
    if (!e.is_object()) throw InvalidInput(where + " must be an object; found " + e.dump());
    detail::json_only_keys(e, {"name", "mesh", "target", "albedo", "displacement"}, where);
    ExpressionScan s;
    s.name = detail::json_string(e, "name", where);
    if (!names.insert(s.name).second) throw InvalidInput(where + ": the name '" + s.name + "' is listed twice");
    const std::string named = where + " (" + s.name + ")";
    s.mesh = detail::resolve_path(base, detail::json_string(e, "mesh", named));
    if (e.contains("target")) s.target = detail::json_string(e, "target", named);
    if (e.contains("albedo")) s.albedo = detail::resolve_path(base, detail::json_string(e, "albedo", named));
    if (e.contains("displacement")) s.displacement = detail::resolve_path(base, detail::json_string(e, "displacement", named));
    set.expressions.push_back(std::move(s));
  }
  return set;
}

ExpressionSet load_expression_set(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw IoError(path.string() + " is a directory; expected an expression list (.json)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot open expression list " + path.string() + ": no such file or not readable");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw IoError("cannot read " + path.string());
  return parse_expression_set(text.str(), path.parent_path(), path.string());
}

void write_expression_set(const fs::path& path, const ExpressionSet& set, bool overwrite) {
  require(!set.expressions.empty(), "an expression list needs at least one expression");
  json j;
  j["furrow_expressions"] = 1;
  j["generated"] = set.generated;
  j["albedo_color_space"] = set.albedo_linear ? "linear" : "srgb";
  j["displacement"] = {{"mid_level", set.displacement_mid_level}, {"scale", set.displacement_scale}};
  json list = json::array();
  for (const ExpressionScan& s : set.expressions) {
    json e = {{"name", s.name}, {"mesh", s.mesh.string()}};
    if (!s.target.empty()) e["target"] = s.target;
    if (!s.albedo.empty()) e["albedo"] = s.albedo.string();
    if (!s.displacement.empty()) e["displacement"] = s.displacement.string();
    list.push_back(std::move(e));
  }
  j["expressions"] = std::move(list);
  std::string text;
  try {
    text = j.dump(2);
  } catch (const json::type_error& e) {
    throw InvalidInput(std::string("the expression list holds a name or path that is not UTF-8 (") + e.what() + ")");
  }
  write_file_atomically(path, overwrite ? Overwrite::allow : Overwrite::forbid,
                        [&](std::ostream& o) { o << text << "\n"; });
}

}  // namespace furrow
