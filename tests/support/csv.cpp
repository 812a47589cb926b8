#include "csv.h"
#include "test_data.h"

#include <charconv>
#include <sstream>
#include <stdexcept>

namespace furrow::test {

const std::vector<std::optional<double>>& CsvTable::column(const std::string& name) const {
  const auto it = columns.find(name);
  if (it == columns.end()) throw std::runtime_error("CSV has no column '" + name + "'");
  return it->second;
}

CsvTable parse_csv(const std::string& text) {
  CsvTable t;
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error("empty CSV");
  {
    std::stringstream hs(line);
    std::string cell;
    while (std::getline(hs, cell, ',')) t.header.push_back(cell);
  }
  for (const auto& h : t.header) t.columns[h];
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::size_t col = 0, start = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      const std::string cell = line.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
      if (col >= t.header.size()) throw std::runtime_error("CSV row " + std::to_string(t.rows) + " has too many cells");
      if (cell.empty()) {
        t.columns[t.header[col]].push_back(std::nullopt);
      } else {
        double v = 0;
        const auto [p, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), v);
        if (ec != std::errc() || p != cell.data() + cell.size()) {
          throw std::runtime_error("CSV cell '" + cell + "' is not a number");
        }
        t.columns[t.header[col]].push_back(v);
      }
      ++col;
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    if (col != t.header.size()) throw std::runtime_error("CSV row " + std::to_string(t.rows) + " has too few cells");
    ++t.rows;
  }
  return t;
}

CsvTable read_csv(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw std::runtime_error("missing CSV " + path.string());
  return parse_csv(read_text(path));
}

}  // namespace furrow::test
