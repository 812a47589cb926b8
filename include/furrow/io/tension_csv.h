#pragma once
/// \file
/// The tension CSV of `furrow tension` (the CLI contract in docs/tension.md):
///
///     vertex_index,t_initial,t_stretch,t_compress,t_merged,w_stretch,w_compress
///
/// t_initial is the add-on's initial value (the raw tension where |t| > threshold, else 0);
/// t_stretch / t_compress are empty where the vertex is absent from that map; t_merged is before
/// strength and bias; the weights are after them and empty for vertices outside the vertex mask.
/// Doubles are written with 17 significant digits, weights with 9 (exact float32).

#include <furrow/core/atomic_file.h>
#include <furrow/geometry/tension.h>

#include <filesystem>
#include <ostream>

namespace furrow {

void write_tension_csv(std::ostream& out, const TensionResult& result, double threshold = 1e-3);
/// \throws IoError if the file cannot be written or exists and overwrite is forbid.
void write_tension_csv(const std::filesystem::path& path, const TensionResult& result, double threshold = 1e-3,
                       Overwrite overwrite = Overwrite::forbid);

}  // namespace furrow
