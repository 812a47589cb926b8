#pragma once
/// \file
/// Writing an output so that a failed run leaves no half-written file: data goes to a temporary
/// file next to the target, which is renamed over the target only when complete.

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

namespace furrow {

/// What to do when the output already exists.
enum class Overwrite { forbid, allow };

/// Throws IoError when `path` exists and `overwrite` is forbid, or when its folder does not exist.
void check_output_path(const std::filesystem::path& path, Overwrite overwrite);

/// Calls `write(stream)` on a binary stream to `path`'s temporary sibling, flushes and closes it, then
/// renames it to `path`. If `write` throws or the stream fails, the temporary file is removed and the
/// exception (or an IoError) propagates; `path` is untouched.
/// \throws IoError if the file cannot be created, written or renamed, or exists and overwrite is forbid.
void write_file_atomically(const std::filesystem::path& path, Overwrite overwrite,
                           const std::function<void(std::ostream&)>& write);

/// A temporary sibling name for `path` (same folder, unique per process and call), for writers that
/// need a file name rather than a stream (image libraries). Pair with commit_temporary().
std::filesystem::path temporary_sibling(const std::filesystem::path& path);

/// Renames `temporary` to `path`; removes `temporary` and throws IoError on failure.
void commit_temporary(const std::filesystem::path& temporary, const std::filesystem::path& path);

}  // namespace furrow
