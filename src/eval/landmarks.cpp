#include <furrow/core/error.h>
#include <furrow/eval/landmarks.h>

#include <nlohmann/json.hpp>

#include "detail/text.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <optional>
#include <ostream>

namespace furrow {
namespace fs = std::filesystem;
using detail::TextLine;

namespace {

std::string at_line(const std::string& name, int line) { return name + ":" + std::to_string(line) + ": "; }

// Two coordinates "x y" on one line, as point `point` (0-based) of `name`.
Eigen::Vector2d parse_xy(const TextLine& line, const std::string& name, Index point) {
  const auto tokens = detail::split_blanks(line.text);
  if (tokens.size() != 2) {
    throw InvalidInput(at_line(name, line.number) + "point " + std::to_string(point) + " needs 2 numbers 'x y'; found " +
                       std::to_string(tokens.size()) + " fields in '" + std::string(line.text) + "'");
  }
  Eigen::Vector2d p;
  for (int k = 0; k < 2; ++k) {
    const auto v = detail::parse_double(tokens[k]);
    if (!v) {
      throw InvalidInput(at_line(name, line.number) + "'" + std::string(tokens[k]) + "' is not a number (point " +
                         std::to_string(point) + ")");
    }
    if (!std::isfinite(*v)) {
      throw InvalidInput(at_line(name, line.number) + "point " + std::to_string(point) + " has a non-finite coordinate '" +
                         std::string(tokens[k]) + "'");
    }
    p[k] = *v;
  }
  return p;
}

Landmarks from_points(const std::vector<Eigen::Vector2d>& points) {
  Landmarks l(static_cast<Eigen::Index>(points.size()), 2);
  for (std::size_t i = 0; i < points.size(); ++i) l.row(static_cast<Eigen::Index>(i)) = points[i].transpose();
  return l;
}

std::string shortest(double x) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

void check_finite(const Landmarks& l, const std::string& what) {
  for (Eigen::Index i = 0; i < l.rows(); ++i) {
    if (!std::isfinite(l(i, 0)) || !std::isfinite(l(i, 1))) {
      throw InvalidInput(what + ": point " + std::to_string(i) + " has a non-finite coordinate");
    }
  }
}

bool ends_with(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

enum class FileKind { pts, ldmks, json, csv, other };

FileKind file_kind(const fs::path& path) {
  const std::string name = detail::lower(path.filename().string());
  if (ends_with(name, "_ldmks.txt")) return FileKind::ldmks;
  if (ends_with(name, ".pts")) return FileKind::pts;
  if (ends_with(name, ".json")) return FileKind::json;
  if (ends_with(name, ".csv")) return FileKind::csv;
  return FileKind::other;
}

}  // namespace

// ---- .pts -------------------------------------------------------------------------------------------

Landmarks parse_pts(std::string_view text, const std::string& name) {
  std::vector<TextLine> lines;
  for (const TextLine& l : detail::split_lines(text)) {
    if (!l.text.empty()) lines.push_back(l);
  }
  std::size_t i = 0;
  if (i < lines.size() && lines[i].text.starts_with("version:")) ++i;
  if (i >= lines.size() || !lines[i].text.starts_with("n_points:")) {
    throw InvalidInput(name + (i < lines.size() ? ":" + std::to_string(lines[i].number) : std::string()) +
                       ": expected the .pts header 'n_points: N'" +
                       (i < lines.size() ? "; found '" + std::string(lines[i].text) + "'" : std::string(" but the file ended")));
  }
  const auto count = detail::parse_integer(detail::trim(lines[i].text.substr(9)));
  if (!count || *count < 1 || *count > 1000000) {
    throw InvalidInput(at_line(name, lines[i].number) + "n_points must be a positive integer; found '" +
                       std::string(detail::trim(lines[i].text.substr(9))) + "'");
  }
  ++i;
  if (i >= lines.size() || lines[i].text != "{") {
    throw InvalidInput(name + (i < lines.size() ? ":" + std::to_string(lines[i].number) : std::string()) +
                       ": expected '{' after n_points" +
                       (i < lines.size() ? "; found '" + std::string(lines[i].text) + "'" : std::string(" but the file ended")));
  }
  ++i;
  std::vector<Eigen::Vector2d> points;
  while (i < lines.size() && lines[i].text != "}") {
    if (static_cast<long long>(points.size()) == *count) {
      throw InvalidInput(at_line(name, lines[i].number) + "more points than n_points = " + std::to_string(*count) +
                         " (expected '}')");
    }
    points.push_back(parse_xy(lines[i], name, static_cast<Index>(points.size())));
    ++i;
  }
  if (i >= lines.size()) throw InvalidInput(name + ": missing the closing '}'");
  if (static_cast<long long>(points.size()) != *count) {
    throw InvalidInput(at_line(name, lines[i].number) + "n_points is " + std::to_string(*count) + " but the file lists " +
                       std::to_string(points.size()) + " points");
  }
  ++i;
  if (i < lines.size()) {
    throw InvalidInput(at_line(name, lines[i].number) + "unexpected text after the closing '}': '" +
                       std::string(lines[i].text) + "'");
  }
  return from_points(points);
}

Landmarks read_pts(const fs::path& path) { return parse_pts(detail::read_text_file(path), path.string()); }

std::string format_pts(const Landmarks& landmarks) {
  require(landmarks.rows() > 0, "cannot write a .pts file without points");
  check_finite(landmarks, "landmarks for a .pts file");
  std::string s = "version: 1\nn_points: " + std::to_string(landmarks.rows()) + "\n{\n";
  for (Eigen::Index i = 0; i < landmarks.rows(); ++i) {
    s += shortest(landmarks(i, 0)) + " " + shortest(landmarks(i, 1)) + "\n";
  }
  s += "}\n";
  return s;
}

void write_pts(const fs::path& path, const Landmarks& landmarks, Overwrite overwrite) {
  const std::string text = format_pts(landmarks);
  write_file_atomically(path, overwrite, [&](std::ostream& out) { out << text; });
}

// ---- _ldmks.txt -------------------------------------------------------------------------------------

Landmarks parse_ldmks_txt(std::string_view text, const std::string& name) {
  std::vector<Eigen::Vector2d> points;
  for (const TextLine& l : detail::split_lines(text)) {
    if (l.text.empty()) continue;
    points.push_back(parse_xy(l, name, static_cast<Index>(points.size())));
  }
  if (points.empty()) throw InvalidInput(name + ": the file has no landmarks (expected one 'x y' line per point)");
  return from_points(points);
}

Landmarks read_ldmks_txt(const fs::path& path) { return parse_ldmks_txt(detail::read_text_file(path), path.string()); }

// ---- JSON / CSV tables ------------------------------------------------------------------------------

namespace {

// "name:line:column: " of a byte offset, for nlohmann's parse errors.
std::string json_location(std::string_view text, std::size_t byte, const std::string& name) {
  int line = 1, column = 1;
  for (std::size_t i = 0; i < byte && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return name + ":" + std::to_string(line) + ":" + std::to_string(column) + ": ";
}

}  // namespace

LandmarkTable parse_landmark_json(std::string_view text, const std::string& name) {
  using nlohmann::ordered_json;  // member order is kept, so "appears twice" names the later entry
  ordered_json root;
  try {
    root = ordered_json::parse(text.begin(), text.end());
  } catch (const ordered_json::parse_error& e) {
    const std::string what = e.what();
    const std::size_t at = e.byte > 0 ? e.byte - 1 : 0;
    if (what.find("expected end of input") != std::string::npos) {
      throw InvalidInput(json_location(text, at, name) + "unexpected text after the JSON value");
    }
    throw InvalidInput(json_location(text, at, name) + "not valid JSON (" + what + ")");
  } catch (const ordered_json::out_of_range& e) {
    throw InvalidInput(name + ": a number is out of the range of a double (" + std::string(e.what()) + ")");
  }
  if (!root.is_object()) {
    throw InvalidInput(name + ": expected an object {\"image\": [[x, y], ...], ...}; found " + std::string(root.type_name()));
  }
  LandmarkTable table;
  for (auto it = root.begin(); it != root.end(); ++it) {
    const std::string raw_key = it.key();
    const ordered_json& value = it.value();
    const std::string key = landmark_key(raw_key);
    if (key.empty()) throw InvalidInput(name + ": an empty image name");
    if (!value.is_array()) {
      throw InvalidInput(name + ": image '" + raw_key + "' must be an array of [x, y] points; found " +
                         std::string(value.type_name()));
    }
    if (value.empty()) throw InvalidInput(name + ": image '" + raw_key + "' has no points");
    Landmarks l(static_cast<Eigen::Index>(value.size()), 2);
    for (std::size_t i = 0; i < value.size(); ++i) {
      const ordered_json& p = value[i];
      if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number()) {
        throw InvalidInput(name + ": image '" + raw_key + "' point " + std::to_string(i) +
                           " must be an array of 2 numbers [x, y]; found " + p.dump());
      }
      l(static_cast<Eigen::Index>(i), 0) = p[0].get<double>();
      l(static_cast<Eigen::Index>(i), 1) = p[1].get<double>();
    }
    if (!table.emplace(key, std::move(l)).second) {
      throw InvalidInput(name + ": image '" + key + "' appears twice");
    }
  }
  if (table.empty()) throw InvalidInput(name + ": the table has no images");
  return table;
}

LandmarkTable parse_landmark_csv(std::string_view text, const std::string& name) {
  const auto lines = detail::split_lines(text);
  std::size_t i = 0;
  while (i < lines.size() && lines[i].text.empty()) ++i;
  if (i >= lines.size()) throw InvalidInput(name + ": empty file (expected a header 'image,point,x,y')");
  {
    const auto header = detail::split_fields(lines[i].text, ',');
    if (header.size() != 4 || header[0] != "image" || header[1] != "point" || header[2] != "x" || header[3] != "y") {
      throw InvalidInput(at_line(name, lines[i].number) + "expected the header 'image,point,x,y'; found '" +
                         std::string(lines[i].text) + "'");
    }
  }
  std::map<std::string, std::map<long long, Eigen::Vector2d>> rows;
  std::map<std::string, std::map<long long, int>> first_line;
  for (++i; i < lines.size(); ++i) {
    const TextLine& l = lines[i];
    if (l.text.empty()) continue;
    const auto f = detail::split_fields(l.text, ',');
    if (f.size() != 4) {
      throw InvalidInput(at_line(name, l.number) + "expected 4 fields 'image,point,x,y'; found " + std::to_string(f.size()));
    }
    const std::string key = landmark_key(f[0]);
    if (key.empty()) throw InvalidInput(at_line(name, l.number) + "an empty image name");
    const auto point = detail::parse_integer(f[1]);
    if (!point || *point > 1000000) {
      throw InvalidInput(at_line(name, l.number) + "point '" + std::string(f[1]) + "' is not a 0-based point index");
    }
    Eigen::Vector2d p;
    for (int k = 0; k < 2; ++k) {
      const auto v = detail::parse_double(f[2 + k]);
      if (!v) throw InvalidInput(at_line(name, l.number) + "'" + std::string(f[2 + k]) + "' is not a number");
      if (!std::isfinite(*v)) {
        throw InvalidInput(at_line(name, l.number) + "image '" + key + "' point " + std::to_string(*point) +
                           " has a non-finite coordinate '" + std::string(f[2 + k]) + "'");
      }
      p[k] = *v;
    }
    if (!rows[key].emplace(*point, p).second) {
      throw InvalidInput(at_line(name, l.number) + "image '" + key + "' point " + std::to_string(*point) +
                         " appears twice (first on line " + std::to_string(first_line[key][*point]) + ")");
    }
    first_line[key][*point] = l.number;
  }
  if (rows.empty()) throw InvalidInput(name + ": the table has no rows");
  LandmarkTable table;
  for (const auto& [key, points] : rows) {
    Landmarks l(static_cast<Eigen::Index>(points.size()), 2);
    long long expected = 0;
    for (const auto& [index, p] : points) {
      if (index != expected) {
        throw InvalidInput(name + ": image '" + key + "' has no point " + std::to_string(expected) + " (its points must be 0.." +
                           std::to_string(points.size() - 1) + ")");
      }
      l.row(static_cast<Eigen::Index>(index)) = p.transpose();
      ++expected;
    }
    table.emplace(key, std::move(l));
  }
  return table;
}

// ---- files and folders ------------------------------------------------------------------------------

std::string landmark_key(std::string_view name) {
  const std::size_t slash = name.find_last_of("/\\");
  std::string base(slash == std::string_view::npos ? name : name.substr(slash + 1));
  const std::string low = detail::lower(base);
  if (ends_with(low, "_ldmks.txt")) return base.substr(0, base.size() - 10);
  static const char* const kExtensions[] = {".pts", ".txt",  ".json", ".csv", ".png", ".jpg", ".jpeg",
                                            ".ppm", ".pgm",  ".bmp",  ".tif", ".tiff", ".exr"};
  for (const char* ext : kExtensions) {
    if (ends_with(low, ext) && low.size() > std::char_traits<char>::length(ext)) {
      return base.substr(0, base.size() - std::char_traits<char>::length(ext));
    }
  }
  return base;
}

LandmarkTable read_landmarks(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError("cannot open " + path.string() + ": no such file or folder");
  if (fs::is_directory(path, ec)) {
    LandmarkTable table;
    std::map<std::string, fs::path> source;
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(path, ec)) {
      if (entry.is_regular_file(ec)) files.push_back(entry.path());
    }
    if (ec) throw IoError("cannot list " + path.string() + ": " + ec.message());
    std::sort(files.begin(), files.end());
    for (const fs::path& file : files) {
      const FileKind kind = file_kind(file);
      if (kind != FileKind::pts && kind != FileKind::ldmks) continue;
      const std::string key = landmark_key(file.filename().string());
      if (source.count(key)) {
        throw InvalidInput("two files in " + path.string() + " give landmarks for '" + key + "': " +
                           source[key].filename().string() + " and " + file.filename().string());
      }
      source[key] = file;
      table.emplace(key, kind == FileKind::pts ? read_pts(file) : read_ldmks_txt(file));
    }
    if (table.empty()) throw InvalidInput("folder " + path.string() + " has no .pts or _ldmks.txt files");
    return table;
  }
  switch (file_kind(path)) {
    case FileKind::pts: return {{landmark_key(path.filename().string()), read_pts(path)}};
    case FileKind::ldmks: return {{landmark_key(path.filename().string()), read_ldmks_txt(path)}};
    case FileKind::json: return parse_landmark_json(detail::read_text_file(path), path.string());
    case FileKind::csv: return parse_landmark_csv(detail::read_text_file(path), path.string());
    case FileKind::other: break;
  }
  throw InvalidInput(path.string() + ": unknown landmark file; expected a folder, a .pts, an _ldmks.txt, a .json or a .csv");
}

// ---- markups ----------------------------------------------------------------------------------------

Landmarks ibug68_points(const Landmarks& landmarks, const std::string& what) {
  if (landmarks.rows() == kIbug68 || landmarks.rows() == kIbug70) return landmarks.topRows(kIbug68);
  std::string msg = what + " has " + std::to_string(landmarks.rows()) + " points; expected 68 or 70 (iBUG order)";
  if (landmarks.rows() == kWflw98) msg += "; a 98-point WFLW set must be mapped first (wflw98_to_ibug70, --wflw98)";
  throw InvalidInput(msg);
}

const std::array<Index, 68>& wflw98_to_ibug68_indices() {
  static const std::array<Index, 68> map = [] {
    std::array<Index, 68> m{};
    for (Index i = 0; i < 17; ++i) m[i] = 2 * i;        // jaw: every other contour point
    for (Index i = 0; i < 5; ++i) m[17 + i] = 33 + i;   // right brow, upper edge
    for (Index i = 0; i < 5; ++i) m[22 + i] = 42 + i;   // left brow, upper edge
    for (Index i = 0; i < 9; ++i) m[27 + i] = 51 + i;   // nose
    const Index eyes[12] = {60, 61, 63, 64, 65, 67, 68, 69, 71, 72, 73, 75};
    for (Index i = 0; i < 12; ++i) m[36 + i] = eyes[i];
    for (Index i = 0; i < 20; ++i) m[48 + i] = 76 + i;  // mouth
    return m;
  }();
  return map;
}

Landmarks wflw98_to_ibug70(const Landmarks& wflw, const std::string& what) {
  require(wflw.rows() == kWflw98,
          what + " has " + std::to_string(wflw.rows()) + " points; a WFLW set has 98");
  Landmarks out(kIbug70, 2);
  const auto& map = wflw98_to_ibug68_indices();
  for (Index i = 0; i < kIbug68; ++i) out.row(i) = wflw.row(map[i]);
  out.row(68) = wflw.row(96);
  out.row(69) = wflw.row(97);
  return out;
}

// ---- labels and subsets -----------------------------------------------------------------------------

std::string_view to_string(EyeLabel label) {
  switch (label) {
    case EyeLabel::open: return "open";
    case EyeLabel::closed: return "closed";
    case EyeLabel::wink_left: return "wink_left";
    case EyeLabel::wink_right: return "wink_right";
  }
  return "?";
}

EyeLabels parse_eye_labels(std::string_view text, const std::string& name) {
  EyeLabels labels;
  std::map<std::string, int> first;
  bool first_row = true;
  for (const TextLine& l : detail::split_lines(text)) {
    if (l.text.empty()) continue;
    const auto f = detail::split_fields(l.text, ',');
    if (first_row && f.size() == 2 && f[0] == "image" && f[1] == "label") {
      first_row = false;
      continue;
    }
    first_row = false;
    if (f.size() != 2) {
      throw InvalidInput(at_line(name, l.number) + "expected 2 fields 'image,label'; found " + std::to_string(f.size()));
    }
    const std::string key = landmark_key(f[0]);
    if (key.empty()) throw InvalidInput(at_line(name, l.number) + "an empty image name");
    const std::string value = detail::lower(f[1]);
    EyeLabel label;
    if (value == "open") {
      label = EyeLabel::open;
    } else if (value == "closed") {
      label = EyeLabel::closed;
    } else if (value == "wink_left") {
      label = EyeLabel::wink_left;
    } else if (value == "wink_right") {
      label = EyeLabel::wink_right;
    } else {
      throw InvalidInput(at_line(name, l.number) + "unknown eye label '" + std::string(f[1]) +
                         "'; expected open, closed, wink_left or wink_right");
    }
    if (!labels.emplace(key, label).second) {
      throw InvalidInput(at_line(name, l.number) + "image '" + key + "' is labelled twice (first on line " +
                         std::to_string(first[key]) + ")");
    }
    first[key] = l.number;
  }
  if (labels.empty()) throw InvalidInput(name + ": no labels (expected rows 'image,label')");
  return labels;
}

EyeLabels read_eye_labels(const fs::path& path) { return parse_eye_labels(detail::read_text_file(path), path.string()); }

Subset parse_subset(std::string_view text, const std::string& subset_name, const std::string& name) {
  Subset subset{subset_name, {}};
  require(!subset_name.empty(), name + ": a subset needs a name");
  for (const TextLine& l : detail::split_lines(text)) {
    if (l.text.empty() || l.text.front() == '#') continue;
    const std::string key = landmark_key(l.text);
    if (!subset.images.insert(key).second) {
      throw InvalidInput(at_line(name, l.number) + "image '" + key + "' is listed twice");
    }
  }
  if (subset.images.empty()) throw InvalidInput(name + ": the subset lists no images");
  return subset;
}

Subset read_subset(const fs::path& path) {
  return parse_subset(detail::read_text_file(path), path.stem().string(), path.string());
}

}  // namespace furrow
