#pragma once
// Where the benchmarks find furrow's shared folder (../shared/data, ../shared/reference):
// $FURROW_SHARED, else the folder the build was configured with (FURROW_SHARED_DIR).
#include <cstdlib>
#include <filesystem>

namespace furrow::bench {

inline std::filesystem::path shared_dir() {
  if (const char* env = std::getenv("FURROW_SHARED"); env && *env) return env;
  return FURROW_BENCH_SHARED_DIR;
}

}  // namespace furrow::bench
