#pragma once
/// \file
/// NumPy `.npy` arrays of float32: little-endian `<f4`, C order. Read: format versions 1.0, 2.0 and
/// 3.0 (the header dict's `descr`, `fortran_order` and `shape`), any number of dimensions; written:
/// version 1.0, 2-D. furrow writes the dense landmarks of a render or dataset sample as one and reads
/// ICT-FaceKit's derived `identity_modes_100.npy` (100 x 26719 x 3) as one.

#include <furrow/core/atomic_file.h>

#include <cstddef>
#include <filesystem>
#include <vector>

namespace furrow {

struct NpyArray {
  std::vector<std::size_t> shape;  ///< the array's dimensions (empty for a scalar)
  std::vector<float> data;         ///< row-major (C order), the product of `shape` values
};

/// Reads a float32 `.npy` file whole.
/// \throws IoError if it cannot be read; InvalidInput naming the file and what was expected and
/// found if it is not an `.npy` (magic, version, header), holds another dtype than `<f4`, is in
/// Fortran order, or its data is shorter or longer than its shape says.
NpyArray read_npy(const std::filesystem::path& path);

/// A float32 C-order rows x cols `.npy` (version 1.0), written through a temporary file.
/// \throws IoError; InvalidInput if data.size() != rows * cols.
void write_npy(const std::filesystem::path& path, const std::vector<float>& data, std::size_t rows, std::size_t cols,
               Overwrite overwrite = Overwrite::forbid);

}  // namespace furrow
