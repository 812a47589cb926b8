#pragma once
// Line-oriented text parsing shared by eval's readers: lines with their numbers, trimming, fields, and
// strict numbers (the whole token, finite).

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace furrow::detail {

struct TextLine {
  int number = 0;         // 1-based
  std::string_view text;  // without the line end (\n or \r\n) and surrounding blanks
};

/// The lines of `text`, each trimmed of spaces, tabs and a trailing '\r'.
std::vector<TextLine> split_lines(std::string_view text);

std::string_view trim(std::string_view s);

/// Splits on runs of spaces / tabs.
std::vector<std::string_view> split_blanks(std::string_view s);

/// Splits on `sep`, trimming each field.
std::vector<std::string_view> split_fields(std::string_view s, char sep);

/// The whole token as a double, or nothing if it is not a number. NaN and infinity parse (callers report
/// them as non-finite).
std::optional<double> parse_double(std::string_view token);

/// The whole token as a non-negative int, or nothing.
std::optional<long long> parse_integer(std::string_view token);

/// Reads a whole file. \throws IoError naming the file when it is missing, a folder, or unreadable.
std::string read_text_file(const std::filesystem::path& path);

/// Lower-case copy.
std::string lower(std::string_view s);

}  // namespace furrow::detail
