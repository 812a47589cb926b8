#pragma once
// A small CSV reader for tests: a header row, then rows of numbers or empty cells.

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace furrow::test {

struct CsvTable {
  std::vector<std::string> header;
  std::map<std::string, std::vector<std::optional<double>>> columns;  ///< empty cell = nullopt
  std::size_t rows = 0;

  const std::vector<std::optional<double>>& column(const std::string& name) const;
};

/// \throws std::runtime_error on a missing file, ragged rows or a cell that is not a number.
CsvTable read_csv(const std::filesystem::path& path);
CsvTable parse_csv(const std::string& text);

}  // namespace furrow::test
