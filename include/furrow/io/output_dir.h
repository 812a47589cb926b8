#pragma once
/// \file
/// Output folders that replace only what furrow made (docs/robustness.md#outputs).
///
/// A command's output folder is built under a temporary sibling (`DIR.tmp-PID`) and renamed into place
/// when complete, so a failed run leaves nothing behind. Every folder furrow commits holds a marker,
/// `.furrow-output.json`, listing the files it wrote. Replacing a folder (Overwrite::allow, `--force`):
///   - is refused for the root, the home folder, the working folder and any folder above it;
///   - is refused for a folder without the marker (furrow did not make it), and for one holding files
///     the marker does not list (a user's files): the message names them, nothing is touched;
///   - renames the old folder aside (`DIR.old-PID`), renames the new one into place, and only then
///     deletes the old one's listed files; if the rename into place fails, the old folder is renamed
///     back and the new one removed, so the old output survives;
///   - never deletes a file the marker does not list: one that appeared in the old folder meanwhile
///     stays there, in the aside folder, and `leftover()` names it.

#include <furrow/core/atomic_file.h>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace furrow {

/// The marker's file name inside every folder furrow commits.
inline constexpr const char* kOutputMarker = ".furrow-output.json";

/// Checks that `dir` may be written: its parent exists; and if `dir` exists, `overwrite` allows it,
/// it is a folder, not the root, the home folder, the working folder or above it, furrow made it (the
/// marker) and it holds only the files the marker lists.
/// \throws IoError naming the folder and the reason (and up to 5 foreign files).
void check_output_dir(const std::filesystem::path& dir, Overwrite overwrite);

/// Writes `dir`'s marker listing every file under it now (for a folder furrow builds step by step and
/// resumes, so that `--force` can later remove exactly what it wrote). \throws IoError on write failure.
void write_output_marker(const std::filesystem::path& dir);

/// The files a furrow output folder's marker lists (relative, generic form); empty if it has none.
/// \throws IoError if the marker exists but cannot be read.
std::vector<std::string> output_dir_files(const std::filesystem::path& dir);

/// Deletes what furrow wrote in `dir` (the marker's files, then folders left empty, then `dir` if it
/// is empty). \returns true if `dir` is gone; false if files the marker does not list stay there.
/// \throws IoError as check_output_dir (a folder without the marker is never touched).
bool remove_output_dir(const std::filesystem::path& dir);

/// Up to five of `names`, comma-separated, then "and N more": how errors name foreign files.
std::string some_names(const std::vector<std::string>& names);

/// \throws IoError if `dir` is the root, the home folder, the working folder or a folder above it:
/// folders no furrow output may replace.
void check_replaceable(const std::filesystem::path& dir);

/// Deletes `files` (relative to `dir`), then the folders left empty (deepest first), then `dir` if it
/// is empty; nothing else. \returns true if `dir` is gone.
bool remove_files_and_empty_folders(const std::filesystem::path& dir, const std::vector<std::string>& files);

/// Renames the finished folder `staging` (furrow's, with its marker) to `dir`: an old `dir` is checked
/// again (check_output_dir), renamed aside and, once `staging` is in place, its listed files deleted.
/// \returns the aside folder if files its marker did not list stay there, else nothing.
/// \throws IoError if a rename fails: the old output is renamed back and `staging` removed.
std::optional<std::filesystem::path> swap_output_dir(const std::filesystem::path& staging,
                                                     const std::filesystem::path& dir, Overwrite overwrite);

/// An output folder built under a temporary sibling: commit() writes the marker and swaps it into
/// place; destruction without commit() removes the temporary folder.
class StagedOutputDir {
public:
  /// \throws IoError as check_output_dir, or if the temporary folder cannot be created.
  StagedOutputDir(std::filesystem::path dir, Overwrite overwrite);
  ~StagedOutputDir();
  StagedOutputDir(const StagedOutputDir&) = delete;
  StagedOutputDir& operator=(const StagedOutputDir&) = delete;

  /// The temporary folder to write into.
  const std::filesystem::path& path() const { return staging_; }
  /// The folder it becomes.
  const std::filesystem::path& target() const { return target_; }
  /// Writes the marker, moves an old output aside, renames this one into place, deletes the old one's
  /// files. \throws IoError if the swap fails (the old output is restored, this one removed).
  void commit();
  /// After commit(): the aside folder if files the old marker did not list were left in it.
  const std::optional<std::filesystem::path>& leftover() const { return leftover_; }

private:
  std::filesystem::path target_, staging_;
  Overwrite overwrite_;
  bool committed_ = false;
  std::optional<std::filesystem::path> leftover_;
};

}  // namespace furrow
