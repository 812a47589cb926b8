#include "test_data.h"

#include <furrow/io/output_dir.h>

#include <gtest/gtest.h>

#include <algorithm>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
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

fs::path ict_path(const std::string& name) { return data_path("ict-facekit/FaceXModel/" + name); }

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
  for (const auto& e : fs::directory_iterator(folder))
    if (e.path().filename() != kOutputMarker) names.push_back(e.path().filename().string());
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

RunResult run_furrow(const std::vector<std::string>& args, const RunLimits& limits) {
  std::vector<std::string> argv_s = {FURROW_CLI_PATH};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  // stdout and stderr go through pipes, not files: the child's file size limit applies to every
  // regular file it writes, and a capture file would cut the error message the test checks.
  int out_pipe[2], err_pipe[2];
  if (::pipe2(out_pipe, O_CLOEXEC) != 0 || ::pipe2(err_pipe, O_CLOEXEC) != 0) {
    throw std::runtime_error("cannot create pipes to run " + std::string(FURROW_CLI_PATH));
  }
  const char* working_dir = limits.working_dir.empty() ? nullptr : limits.working_dir.c_str();
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("cannot fork to run " + std::string(FURROW_CLI_PATH));
  if (pid == 0) {  // child: async-signal-safe calls only, then exec
    if (working_dir && ::chdir(working_dir) != 0) ::_exit(125);
    const int in_fd = ::open("/dev/null", O_RDONLY);
    if (in_fd < 0 || ::dup2(in_fd, 0) < 0 || ::dup2(out_pipe[1], 1) < 0 || ::dup2(err_pipe[1], 2) < 0) ::_exit(125);
    if (limits.drop_dac_override && ::geteuid() == 0) {
      if (::prctl(PR_CAPBSET_DROP, 1 /* CAP_DAC_OVERRIDE */, 0, 0, 0) != 0) ::_exit(125);
      if (::prctl(PR_CAPBSET_DROP, 2 /* CAP_DAC_READ_SEARCH */, 0, 0, 0) != 0) ::_exit(125);
    }
    if (limits.file_size_limit > 0) {
      ::signal(SIGXFSZ, SIG_IGN);  // inherited across exec: writes fail with EFBIG instead
      const rlimit rl{static_cast<rlim_t>(limits.file_size_limit), static_cast<rlim_t>(limits.file_size_limit)};
      if (::setrlimit(RLIMIT_FSIZE, &rl) != 0) ::_exit(125);
    }
    ::execve(argv[0], argv.data(), environ);
    ::_exit(125);
  }
  ::close(out_pipe[1]);
  ::close(err_pipe[1]);
  RunResult r;
  // Drain both pipes together so that neither fills up and blocks the child.
  pollfd fds[2] = {{out_pipe[0], POLLIN, 0}, {err_pipe[0], POLLIN, 0}};
  std::string* sinks[2] = {&r.out, &r.err};
  int open_count = 2;
  while (open_count > 0) {
    if (::poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (int i = 0; i < 2; ++i) {
      if (fds[i].fd < 0 || fds[i].revents == 0) continue;
      char buf[4096];
      const ssize_t n = ::read(fds[i].fd, buf, sizeof buf);
      if (n > 0) {
        sinks[i]->append(buf, static_cast<std::size_t>(n));
      } else if (n == 0 || errno != EINTR) {
        ::close(fds[i].fd);
        fds[i].fd = -1;
        --open_count;
      }
    }
  }
  for (const pollfd& f : fds) {
    if (f.fd >= 0) ::close(f.fd);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

pid_t spawn_furrow(const std::vector<std::string>& args, const std::string& stderr_path, int stderr_flags) {
  std::vector<std::string> all = {FURROW_CLI_PATH};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, stderr_path.c_str(), stderr_flags, 0644);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 ? pid : -1;
}

void expect_ok(const RunResult& r) {
  if (r.exit_code == 0) return;
  ADD_FAILURE() << "furrow exited with " << r.exit_code << "\n" << r.err << r.out;
  // An ASSERT here would return from this helper only and the test would go on with a missing
  // output; GoogleTest reports an exception thrown in a test body and ends that test.
  throw std::runtime_error("a furrow command failed; the test stops here");
}

void expect_rejected(const std::string& command, const std::vector<std::string>& args, const fs::path& out, int code,
                     const std::string& message) {
  std::vector<std::string> all = {command};
  all.insert(all.end(), args.begin(), args.end());
  all.push_back("-o");
  all.push_back(out.string());
  const RunResult r = run_furrow(all);
  EXPECT_EQ(r.exit_code, code) << r.err;
  EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(out)) << message;
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace furrow::test
