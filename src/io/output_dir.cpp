#include <furrow/core/atomic_file.h>
#include <furrow/core/error.h>
#include <furrow/io/output_dir.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>
#include <unistd.h>

namespace furrow {
namespace fs = std::filesystem;

namespace {

// `p` made absolute and normal, following the links that exist (so `.`, `..` and links compare).
fs::path resolved(const fs::path& p) {
  std::error_code ec;
  fs::path r = fs::weakly_canonical(fs::absolute(p, ec), ec);
  if (ec) r = fs::absolute(p).lexically_normal();
  while (r.has_filename() == false && r != r.root_path()) r = r.parent_path();  // drop a trailing slash
  return r;
}

// True if `a` is `b` or a folder above it.
bool contains(const fs::path& a, const fs::path& b) {
  auto ia = a.begin(), ib = b.begin();
  for (; ia != a.end(); ++ia, ++ib) {
    if (ib == b.end() || *ia != *ib) return false;
  }
  return true;
}

// Folders that are never replaced, whoever made them.
void refuse_protected(const fs::path& dir) {
  const fs::path r = resolved(dir);
  if (r == r.root_path()) throw IoError("refusing to replace " + dir.string() + ": it is the file system's root");
  if (const char* home = std::getenv("HOME"); home && *home && r == resolved(home))
    throw IoError("refusing to replace " + dir.string() + ": it is the home folder");
  std::error_code ec;
  const fs::path cwd = fs::current_path(ec);
  if (!ec && contains(r, resolved(cwd)))
    throw IoError("refusing to replace " + dir.string() + ": it is the working folder or a folder above it");
}

std::vector<std::string> files_under(const fs::path& dir) {
  std::vector<std::string> files;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    if (fs::is_directory(it->symlink_status(ec))) continue;
    const std::string rel = it->path().lexically_relative(dir).generic_string();
    if (rel != kOutputMarker) files.push_back(rel);
  }
  if (ec) throw IoError("cannot list " + dir.string() + ": " + ec.message());
  std::sort(files.begin(), files.end());
  return files;
}

// The files in `dir` that its marker does not list.
std::vector<std::string> foreign_files(const fs::path& dir) {
  const std::vector<std::string> listed = output_dir_files(dir);
  const std::set<std::string> known(listed.begin(), listed.end());
  std::vector<std::string> foreign;
  for (const std::string& f : files_under(dir))
    if (!known.count(f)) foreign.push_back(f);
  return foreign;
}

void write_marker(const fs::path& dir) {
  nlohmann::json j;
  j["furrow_output"] = 1;
  j["files"] = files_under(dir);
  write_file_atomically(dir / kOutputMarker, Overwrite::allow, [&](std::ostream& o) { o << j.dump(1) << "\n"; });
}

// Removes the listed files of `dir` and its marker, then its folders left empty, then `dir` if empty.
bool remove_listed(const fs::path& dir) {
  std::vector<std::string> files = output_dir_files(dir);
  files.push_back(kOutputMarker);
  return remove_files_and_empty_folders(dir, files);
}

}  // namespace

std::string some_names(const std::vector<std::string>& names) {
  std::ostringstream s;
  for (std::size_t k = 0; k < names.size() && k < 5; ++k) s << (k ? ", " : "") << names[k];
  if (names.size() > 5) s << " and " << names.size() - 5 << " more";
  return s.str();
}

void check_replaceable(const fs::path& dir) { refuse_protected(dir); }

void write_output_marker(const fs::path& dir) { write_marker(dir); }

bool remove_files_and_empty_folders(const fs::path& dir, const std::vector<std::string>& files) {
  std::error_code ec;
  for (const std::string& f : files) {
    const fs::path p = fs::path(f).lexically_normal();
    if (p.is_absolute() || p.empty() || *p.begin() == "..") continue;  // never outside `dir`
    if (!fs::is_directory(fs::symlink_status(dir / p, ec))) fs::remove(dir / p, ec);
  }
  std::vector<fs::path> folders;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec))
    if (it->is_directory(ec) && !it->is_symlink(ec)) folders.push_back(it->path());
  std::sort(folders.begin(), folders.end(), [](const fs::path& a, const fs::path& b) {
    return std::distance(a.begin(), a.end()) > std::distance(b.begin(), b.end());
  });
  for (const fs::path& f : folders)
    if (fs::is_empty(f, ec)) fs::remove(f, ec);
  if (fs::is_empty(dir, ec)) fs::remove(dir, ec);
  return !fs::exists(fs::symlink_status(dir, ec));
}

std::vector<std::string> output_dir_files(const fs::path& dir) {
  const fs::path marker = dir / kOutputMarker;
  std::error_code ec;
  if (!fs::is_regular_file(marker, ec)) return {};
  std::ifstream in(marker, std::ios::binary);
  nlohmann::json j;
  try {
    in >> j;
  } catch (const std::exception& e) {
    throw IoError(marker.string() + " cannot be read as furrow's output marker: " + e.what());
  }
  if (!j.is_object() || !j.contains("files") || !j["files"].is_array())
    throw IoError(marker.string() + " is not furrow's output marker (no \"files\" list)");
  std::vector<std::string> files;
  for (const auto& f : j["files"]) {
    if (!f.is_string()) throw IoError(marker.string() + ": an entry of \"files\" is not a string");
    const fs::path p = fs::path(f.get<std::string>()).lexically_normal();
    // a listed file must lie inside the folder: a marker never points furrow outside it
    if (p.is_absolute() || p.empty() || *p.begin() == "..")
      throw IoError(marker.string() + ": \"" + f.get<std::string>() + "\" is not a path inside the folder");
    files.push_back(p.generic_string());
  }
  return files;
}

void check_output_dir(const fs::path& dir, Overwrite overwrite) {
  std::error_code ec;
  const fs::path parent = resolved(dir).parent_path();
  if (!fs::is_directory(parent, ec)) throw IoError("output folder " + parent.string() + " does not exist");
  if (!fs::exists(fs::symlink_status(dir, ec))) return;
  if (overwrite == Overwrite::forbid) throw IoError(dir.string() + " already exists; pass --force to overwrite it");
  if (!fs::is_directory(dir, ec) || fs::is_symlink(dir, ec))
    throw IoError(dir.string() + " exists and is not a folder furrow made; --force replaces only furrow's output folders");
  refuse_protected(dir);
  if (!fs::is_regular_file(dir / kOutputMarker, ec))
    throw IoError(dir.string() + " was not made by furrow (it has no " + kOutputMarker +
                  "); --force replaces only furrow's output folders: remove it yourself or choose another");
  const std::vector<std::string> foreign = foreign_files(dir);
  if (!foreign.empty())
    throw IoError(dir.string() + " holds " + std::to_string(foreign.size()) + " file" + (foreign.size() == 1 ? "" : "s") +
                  " furrow did not write (" + some_names(foreign) + "); move " +
                  (foreign.size() == 1 ? "it" : "them") + " out before replacing the folder with --force");
}

bool remove_output_dir(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(dir, ec))) return true;
  refuse_protected(dir);
  if (!fs::is_directory(dir, ec) || fs::is_symlink(dir, ec) || !fs::is_regular_file(dir / kOutputMarker, ec))
    throw IoError(dir.string() + " was not made by furrow (it has no " + kOutputMarker + "); it is left as it is");
  return remove_listed(dir);
}

StagedOutputDir::StagedOutputDir(fs::path dir, Overwrite overwrite)
    : target_(std::move(dir)), overwrite_(overwrite) {
  check_output_dir(target_, overwrite_);
  staging_ = target_;
  staging_ += ".tmp-" + std::to_string(::getpid());
  std::error_code ec;
  if (fs::exists(fs::symlink_status(staging_, ec)))
    throw IoError(staging_.string() + " exists (another furrow run with this process id, or one that was killed); "
                  "remove it and run again");
  fs::create_directory(staging_, ec);
  if (ec) throw IoError("cannot create " + staging_.string() + ": " + ec.message());
}

StagedOutputDir::~StagedOutputDir() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);  // furrow's own temporary folder
}

std::optional<fs::path> swap_output_dir(const fs::path& staging, const fs::path& dir, Overwrite overwrite) {
  std::error_code ec;
  std::optional<fs::path> aside;
  if (fs::exists(fs::symlink_status(dir, ec))) {
    check_output_dir(dir, overwrite);  // again: it may have changed while the command ran
    aside = dir;
    *aside += ".old-" + std::to_string(::getpid());
    fs::rename(dir, *aside, ec);
    if (ec) throw IoError("cannot move the old " + dir.string() + " aside: " + ec.message() + "; it is unchanged");
  }
  fs::rename(staging, dir, ec);
  if (ec) {
    const std::string why = ec.message();
    std::string restored = "there was no old output";
    if (aside) {
      std::error_code back;
      fs::rename(*aside, dir, back);
      restored = back ? "the old output is in " + aside->string() : "the old output is unchanged";
    }
    fs::remove_all(staging, ec);  // furrow's own temporary folder
    throw IoError("cannot move " + staging.string() + " to " + dir.string() + ": " + why + "; " + restored);
  }
  sync_directory(dir.has_parent_path() ? dir.parent_path() : fs::path("."));  // the rename, durable
  if (aside && !remove_listed(*aside)) return aside;
  return std::nullopt;
}

void StagedOutputDir::commit() {
  require(!committed_, "output folder " + target_.string() + " was already committed");
  write_marker(staging_);
  leftover_ = swap_output_dir(staging_, target_, overwrite_);
  committed_ = true;
}

}  // namespace furrow
