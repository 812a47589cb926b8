#pragma once
// Where the benchmarks find furrow's shared folder (../shared/data, ../shared/reference):
// $FURROW_SHARED, else the folder the build was configured with (FURROW_SHARED_DIR); and what a
// benchmark does when its data is missing: it fails, naming what is missing, rather than measure
// another workload under the same name.
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>

namespace furrow::bench {

inline std::filesystem::path shared_dir() {
  if (const char* env = std::getenv("FURROW_SHARED"); env && *env) return env;
  return FURROW_BENCH_SHARED_DIR;
}

/// Ends the benchmark process with exit status 2 and one line naming the missing data.
[[noreturn]] inline void missing_data(const std::string& what) {
  std::cerr << "error: benchmark data missing: " << what << " (set FURROW_SHARED to the shared/ folder)\n";
  std::exit(2);
}

/// `path`, or missing_data() if it does not exist.
inline std::filesystem::path require_path(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) missing_data(path.string());
  return path;
}

}  // namespace furrow::bench
