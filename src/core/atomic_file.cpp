#include <furrow/core/atomic_file.h>
#include <furrow/core/error.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <unistd.h>

namespace furrow {
namespace fs = std::filesystem;

namespace {
fs::path parent_of(const fs::path& path) { return path.has_parent_path() ? path.parent_path() : fs::path("."); }
}  // namespace

void check_output_path(const fs::path& path, Overwrite overwrite) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw IoError(path.string() + " is a directory; expected a file path");
  if (overwrite == Overwrite::forbid && fs::exists(path, ec)) {
    throw IoError(path.string() + " already exists; pass --force to overwrite it");
  }
  const fs::path parent = parent_of(path);
  if (!fs::is_directory(parent, ec)) throw IoError("output folder " + parent.string() + " does not exist");
}

fs::path temporary_sibling(const fs::path& path) {
  static std::atomic<unsigned> counter{0};
  fs::path tmp = path;
  tmp += ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  // Keep the extension last so libraries that pick a format from the name still see it.
  tmp += path.extension();
  return tmp;
}

namespace {
// fsync of a file's data or a folder's entries. A file system that cannot sync a folder (EINVAL) or
// is read-only (EROFS: nothing to flush) is not an error.
void sync_path(const fs::path& p, bool directory) {
  const int fd = ::open(p.c_str(), O_RDONLY | O_CLOEXEC | (directory ? O_DIRECTORY : 0));
  if (fd < 0) throw IoError("cannot open " + p.string() + " to flush it to disk: " + std::strerror(errno));
  int rc;
  do {
    rc = ::fsync(fd);
  } while (rc != 0 && errno == EINTR);
  const int err = errno;
  ::close(fd);
  if (rc != 0 && err != EINVAL && err != EROFS)
    throw IoError("cannot flush " + p.string() + " to disk: " + std::strerror(err));
}

// Syncs a temporary file before it is committed; removes it if that fails.
void sync_or_remove(const fs::path& temporary) {
  try {
    sync_file(temporary);
  } catch (...) {
    std::error_code ec;
    fs::remove(temporary, ec);
    throw;
  }
}
}  // namespace

void sync_file(const fs::path& path) { sync_path(path, false); }
void sync_directory(const fs::path& dir) { sync_path(dir, true); }

void commit_temporary(const fs::path& temporary, const fs::path& path) {
  sync_or_remove(temporary);
  std::error_code ec;
  fs::rename(temporary, path, ec);
  if (ec) {
    fs::remove(temporary, ec);
    throw IoError("cannot rename " + temporary.string() + " to " + path.string() + ": " + ec.message());
  }
  sync_directory(parent_of(path));
}

namespace {
// Without overwrite, hard-link the temporary to the target (fails if the target appeared meanwhile).
void commit_no_replace(const fs::path& temporary, const fs::path& path) {
  sync_or_remove(temporary);
  if (::link(temporary.c_str(), path.c_str()) != 0) {
    const int err = errno;
    std::error_code ec;
    fs::remove(temporary, ec);
    if (err == EEXIST) throw IoError(path.string() + " already exists; pass --force to overwrite it");
    throw IoError("cannot create " + path.string() + ": " + std::strerror(err));
  }
  std::error_code ec;
  fs::remove(temporary, ec);
  sync_directory(parent_of(path));
}
}  // namespace

void write_file_atomically(const fs::path& path, Overwrite overwrite,
                           const std::function<void(std::ostream&)>& write) {
  check_output_path(path, overwrite);
  const fs::path tmp = temporary_sibling(path);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError("cannot create " + tmp.string() + ": " + std::strerror(errno));
    try {
      write(out);
      out.flush();
      if (!out) throw IoError("cannot write " + path.string() + " (disk full or I/O error)");
      out.close();
      if (out.fail()) throw IoError("cannot write " + path.string() + " (disk full or I/O error)");
    } catch (...) {
      out.close();
      std::error_code ec;
      fs::remove(tmp, ec);
      throw;
    }
  }
  if (overwrite == Overwrite::forbid) {
    commit_no_replace(tmp, path);
  } else {
    commit_temporary(tmp, path);
  }
}

}  // namespace furrow
