#include "test_data.h"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

extern char** environ;

namespace furrow::test {
namespace fs = std::filesystem;

fs::path shared_dir() {
  if (const char* env = std::getenv("FURROW_SHARED"); env && *env) return env;
  return FURROW_TEST_SHARED_DIR;
}

namespace {
fs::path require_path(const fs::path& p, const char* kind) {
  std::error_code ec;
  if (!fs::exists(p, ec)) {
    throw std::runtime_error(std::string("missing ") + kind + " " + p.string() +
                             ": the tests read furrow's shared folder (../shared beside the checkout); "
                             "set FURROW_SHARED=/path/to/shared or reconfigure with -DFURROW_SHARED_DIR=...");
  }
  return p;
}
}  // namespace

fs::path data_path(const std::string& relative) { return require_path(shared_dir() / "data" / relative, "test data"); }

fs::path reference_path(const std::string& relative) {
  return require_path(shared_dir() / "reference" / relative, "reference output");
}

TempDir::TempDir() {
  static std::atomic<int> counter{0};
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "furrow";
  for (char& c : name) {
    if (c == '/') c = '_';
  }
  path_ = fs::temp_directory_path() / ("furrow-test-" + std::to_string(::getpid()) + "-" +
                                       std::to_string(counter++) + "-" + name);
  fs::remove_all(path_);
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::permissions(path_, fs::perms::owner_all, fs::perm_options::add, ec);
  fs::remove_all(path_, ec);
}

std::vector<std::string> TempDir::entries_of(const fs::path& folder) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(folder)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

RunResult run_furrow(const std::vector<std::string>& args) {
  static std::atomic<int> counter{0};
  const fs::path base = fs::temp_directory_path() / ("furrow-run-" + std::to_string(::getpid()) + "-" +
                                                     std::to_string(counter++));
  const std::string out_path = base.string() + ".out", err_path = base.string() + ".err";
  std::vector<std::string> argv_s = {FURROW_CLI_PATH};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = 0;
  RunResult r;
  if (posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ) != 0) {
    posix_spawn_file_actions_destroy(&actions);
    throw std::runtime_error(std::string("cannot start ") + FURROW_CLI_PATH);
  }
  posix_spawn_file_actions_destroy(&actions);
  int status = 0;
  waitpid(pid, &status, 0);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = read_text(out_path);
  r.err = read_text(err_path);
  fs::remove(out_path);
  fs::remove(err_path);
  return r;
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace furrow::test
