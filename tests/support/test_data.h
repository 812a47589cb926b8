#pragma once
#include <fcntl.h>
#include <sys/types.h>
// The one place tests find ../shared (data and the add-on's reference outputs), plus helpers for
// temporary folders and running the CLI. A missing shared folder fails the test with a message that
// says where it was looked for and how to point the tests at it.

#include <filesystem>
#include <string>
#include <vector>

namespace furrow::test {

/// The shared/ folder: $FURROW_SHARED if set, else the path configured at build time.
std::filesystem::path shared_dir();

/// shared/data/<relative>. \throws std::runtime_error (a test failure) if it does not exist.
std::filesystem::path data_path(const std::string& relative);

/// shared/data/ict-facekit/FaceXModel/<name>: ICT-FaceKit's model folder (or a file in it).
std::filesystem::path ict_path(const std::string& name);

/// shared/reference/<relative>. \throws std::runtime_error if it does not exist.
std::filesystem::path reference_path(const std::string& relative);

/// A fresh empty folder for this test, removed when the object dies.
class TempDir {
public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }
  /// Names of the entries in the folder, sorted; furrow's output marker (.furrow-output.json, whose
  /// rules tests/io/output_dir_test.cpp checks) is left out.
  std::vector<std::string> entries() const { return entries_of(path_); }
  static std::vector<std::string> entries_of(const std::filesystem::path& folder);

private:
  std::filesystem::path path_;
};

/// Result of running a program.
struct RunResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

/// Runs the furrow CLI with `args` (no shell), capturing stdout and stderr.
RunResult run_furrow(const std::vector<std::string>& args);

/// Limits for a CLI run that simulates a hostile machine (tests/bad_inputs/).
struct RunLimits {
  /// RLIMIT_FSIZE in bytes (0 = none): a write past it fails with EFBIG, as on a full disk; SIGXFSZ
  /// is ignored so the write returns an error instead of killing the program.
  unsigned long long file_size_limit = 0;
  /// Drop CAP_DAC_OVERRIDE (and CAP_DAC_READ_SEARCH) from the child's capability bounding set, so
  /// that a read-only folder is read-only even when the tests run as root.
  bool drop_dac_override = false;
  /// The child's working folder (empty: the test's own).
  std::string working_dir;
};

/// run_furrow under `limits`. exit_code 125 means the limits could not be applied in the child.
RunResult run_furrow(const std::vector<std::string>& args, const RunLimits& limits);

/// Starts the furrow CLI with `args` without waiting: stdout to /dev/null, stderr to `stderr_path`
/// (opened with `stderr_flags`, e.g. O_WRONLY | O_CREAT | O_TRUNC). \returns its pid, or -1 if it
/// could not be started. For tests that kill a run and resume it.
pid_t spawn_furrow(const std::vector<std::string>& args, const std::string& stderr_path = "/dev/null", int stderr_flags = O_WRONLY);

/// Checks that a CLI run exited 0; if it did not, records a failure with its stderr and stdout and
/// ends the calling test (by throwing: GoogleTest reports it and goes on with the next test).
void expect_ok(const RunResult& r);

/// Runs `furrow COMMAND ARGS... -o OUT` and checks the bad-input contract: exit code `code`, exactly one
/// line on stderr containing `message`, and no `out`.
void expect_rejected(const std::string& command, const std::vector<std::string>& args,
                     const std::filesystem::path& out, int code, const std::string& message);

/// Writes `text` to `path` (test fixtures).
void write_text(const std::filesystem::path& path, const std::string& text);
std::string read_text(const std::filesystem::path& path);

}  // namespace furrow::test
