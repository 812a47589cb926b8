#pragma once
/// \file
/// Writing an output so that a failed run leaves no half-written file: data goes to a temporary
/// file next to the target, which is renamed over the target only when complete. Durable: the
/// temporary file is flushed to the device (fsync) before the rename and its folder after it, so a
/// file these functions have returned from survives a power cut, not only the process's death
/// (docs/robustness.md#durable-writes).

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

namespace furrow {

/// What to do when the output already exists.
enum class Overwrite { forbid, allow };

/// Throws IoError when `path` exists and `overwrite` is forbid, or when its folder does not exist.
void check_output_path(const std::filesystem::path& path, Overwrite overwrite);

/// Calls `write(stream)` on a binary stream to `path`'s temporary sibling, flushes, syncs and closes
/// it, then renames it to `path` and syncs the folder. If `write` throws or the stream fails, the temporary file is removed and the
/// exception (or an IoError) propagates; `path` is untouched.
/// \throws IoError if the file cannot be created, written or renamed, or exists and overwrite is forbid.
void write_file_atomically(const std::filesystem::path& path, Overwrite overwrite,
                           const std::function<void(std::ostream&)>& write);

/// A temporary sibling name for `path` (same folder, unique per process and call), for writers that
/// need a file name rather than a stream (image libraries). Pair with commit_temporary().
std::filesystem::path temporary_sibling(const std::filesystem::path& path);

/// Syncs `temporary` to the device, renames it to `path` and syncs `path`'s folder; removes
/// `temporary` and throws IoError on failure.
void commit_temporary(const std::filesystem::path& temporary, const std::filesystem::path& path);

/// fsync of a file's data, or of a folder's entries (after a rename into it). A file system that
/// cannot sync a folder, or a read-only one, is not an error. \throws IoError if the path cannot be
/// opened or the device reports a write error.
void sync_file(const std::filesystem::path& path);
void sync_directory(const std::filesystem::path& dir);

}  // namespace furrow
