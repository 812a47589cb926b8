#pragma once
// Checked access to the keys of furrow's JSON formats (identity.json, the build-maps expression list):
// every failure is an InvalidInput naming where (file and entry), the key, and what was found.
// Internal to furrow_io.

#include <furrow/core/error.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <set>
#include <string>

namespace furrow::detail {

/// A file named in a JSON file: absolute as written, otherwise relative to `base` (the JSON file's
/// folder; an empty base leaves it relative to the working directory).
inline std::filesystem::path resolve_path(const std::filesystem::path& base, const std::string& p) {
  const std::filesystem::path path(p);
  return path.is_absolute() ? path : base / path;
}

/// The value of `k`. \throws InvalidInput if it is missing.
inline const nlohmann::json& json_key(const nlohmann::json& j, const std::string& k, const std::string& where) {
  const auto it = j.find(k);
  if (it == j.end()) throw InvalidInput(where + ": missing key '" + k + "'");
  return *it;
}

/// The non-empty string under `k`. \throws InvalidInput if it is missing, not a string, or empty.
inline std::string json_string(const nlohmann::json& j, const std::string& k, const std::string& where) {
  const nlohmann::json& v = json_key(j, k, where);
  if (!v.is_string() || v.get<std::string>().empty()) {
    throw InvalidInput(where + ": '" + k + "' must be a non-empty string; found " + v.dump());
  }
  return v.get<std::string>();
}

/// The finite number under `k`, or `fallback` when the key is absent.
inline double json_number(const nlohmann::json& j, const std::string& k, double fallback, const std::string& where) {
  const auto it = j.find(k);
  if (it == j.end()) return fallback;
  if (!it->is_number() || !std::isfinite(it->get<double>())) {
    throw InvalidInput(where + ": '" + k + "' must be a finite number; found " + it->dump());
  }
  return it->get<double>();
}

/// \throws InvalidInput naming the first key of the object `j` that is not in `allowed`.
inline void json_only_keys(const nlohmann::json& j, const std::set<std::string>& allowed, const std::string& where) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (!allowed.count(it.key())) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw InvalidInput(where + ": unknown key '" + it.key() + "' (allowed: " + list + ")");
    }
  }
}

}  // namespace furrow::detail
