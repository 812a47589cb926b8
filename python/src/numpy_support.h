#pragma once
// numpy <-> C++ without copies where the layouts allow (python/ internals, not a public header).
//
// In: float arrays must already be C-contiguous float32 of the documented shape; they are viewed in
// place (an Eigen::Map on the numpy buffer), never converted. A float64 array, a wrong shape or a
// strided view raises ValueError (furrow.InvalidInput) naming the expected shape and dtype. Index
// arrays are copied into the C++ value types, so any integer dtype is accepted and range-checked.
// Out: arrays that wrap C++-owned memory, with the owning Python object as their base (keep-alive).

#include <furrow/core/error.h>
#include <furrow/core/image.h>
#include <furrow/core/types.h>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>
#include <vector>

namespace furrow::python {

namespace py = pybind11;

/// "float64 array of shape (3, 4)", "list", ... for messages.
std::string describe(py::handle obj);

/// "(7682, 3)" or "(#V, 3)" when rows < 0.
std::string shape_text(Index rows, Index cols);

/// A read-only view of a C-contiguous float32 (rows, 3) array. `rows` < 0 accepts any row count.
/// \throws InvalidInput naming `what`, the expected shape and dtype, and what was given.
Eigen::Map<const MatrixX3fR> positions_view(py::handle obj, const std::string& what, Index rows = -1);

/// A read-only view of a C-contiguous float32 array of shape (rows,) or (rows, C), as rows x C.
Eigen::Map<const MatrixXfR> float_rows_view(py::handle obj, const std::string& what, Index rows = -1);

/// Frames as a C-contiguous float32 (F, V, 3) array, viewed as F x 3V rows.
Eigen::Map<const MatrixXfR> frames_view(py::handle obj, const std::string& what, Index vertex_count);

/// A copy of a 1-D integer array (any integer dtype, or a sequence of ints) as furrow indices.
/// \throws InvalidInput for a float array, another dimension, or a value outside int32.
std::vector<Index> index_vector(py::handle obj, const std::string& what);

/// A (rows, cols) float32 copy (any float dtype is NOT accepted: float32 only, as views).
MatrixX2fR uv_matrix(py::handle obj, const std::string& what);

/// An array viewing `data` with `shape` (C order), kept alive by `owner`.
template <typename T>
py::array view(T* data, std::vector<py::ssize_t> shape, py::handle owner, bool writable) {
  std::vector<py::ssize_t> strides(shape.size());
  py::ssize_t stride = sizeof(T);
  for (std::size_t k = shape.size(); k-- > 0;) {
    strides[k] = stride;
    stride *= shape[k];
  }
  py::array a(py::dtype::of<T>(), std::move(shape), std::move(strides), data, owner);
  if (!writable) py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

/// An image's pixels as an (H, W, C) view kept alive by `owner`.
template <typename T>
py::array image_view(Image<T>& image, py::handle owner, bool writable) {
  return view(image.pixels.data(), {image.height, image.width, image.channels}, owner, writable);
}

/// An image from an (H, W, C) or (H, W) array of T, copied (images own their pixels).
/// \throws InvalidInput naming `what` for another dtype or shape.
template <typename T>
Image<T> image_from_array(py::handle obj, ColorSpace space, const std::string& what);

/// The data pointer the C++ side sees for positions passed to furrow (testing the zero-copy path).
std::uintptr_t positions_data_pointer(py::handle obj);

/// A writable (rows, 3) float32 array that owns `positions` (moved to the heap, freed with the array).
py::array owned_positions(MatrixX3fR positions);

}  // namespace furrow::python
