#include "numpy_support.h"

#include <limits>
#include <memory>
#include <sstream>

namespace furrow::python {
namespace {

std::string dtype_name(const py::array& a) { return py::str(a.dtype()).cast<std::string>(); }

std::string shape_of(const py::array& a) {
  std::ostringstream s;
  s << "(";
  for (py::ssize_t k = 0; k < a.ndim(); ++k) s << (k ? ", " : "") << a.shape(k);
  if (a.ndim() == 1) s << ",";
  s << ")";
  return s.str();
}

bool c_contiguous(const py::array& a) {
  return (a.flags() & py::detail::npy_api::NPY_ARRAY_C_CONTIGUOUS_) != 0;
}

const char* kConvertHint = "; convert with numpy.ascontiguousarray(a, dtype=numpy.float32)";

// The float32 array `obj`, checked for dtype and contiguity (shape is the caller's business).
py::array float32_array(py::handle obj, const std::string& what, const std::string& expected) {
  if (!py::isinstance<py::array>(obj)) {
    throw InvalidInput(what + ": expected a C-contiguous float32 numpy array of shape " + expected + ", got " +
                       describe(obj) + kConvertHint);
  }
  auto a = py::reinterpret_borrow<py::array>(obj);
  if (!a.dtype().is(py::dtype::of<float>())) {
    throw InvalidInput(what + ": expected a C-contiguous float32 array of shape " + expected + ", got " +
                       describe(obj) + " (furrow does not convert silently)" + kConvertHint);
  }
  if (!c_contiguous(a)) {
    throw InvalidInput(what + ": expected a C-contiguous float32 array of shape " + expected +
                       ", got a strided (non-contiguous) " + describe(obj) + kConvertHint);
  }
  return a;
}

}  // namespace

std::string describe(py::handle obj) {
  if (py::isinstance<py::array>(obj)) {
    auto a = py::reinterpret_borrow<py::array>(obj);
    return dtype_name(a) + " array of shape " + shape_of(a);
  }
  return py::str(py::type::handle_of(obj).attr("__name__")).cast<std::string>();
}

std::string shape_text(Index rows, Index cols) {
  const std::string r = rows < 0 ? "#V" : std::to_string(rows);
  return "(" + r + ", " + std::to_string(cols) + ")";
}

Eigen::Map<const MatrixX3fR> positions_view(py::handle obj, const std::string& what, Index rows) {
  const std::string expected = shape_text(rows, 3);
  py::array a = float32_array(obj, what, expected);
  if (a.ndim() != 2 || a.shape(1) != 3 || (rows >= 0 && a.shape(0) != rows)) {
    throw InvalidInput(what + ": expected a C-contiguous float32 array of shape " + expected + ", got " +
                       describe(obj));
  }
  if (a.shape(0) > std::numeric_limits<Index>::max()) throw InvalidInput(what + ": too many rows");
  return {static_cast<const float*>(a.data()), static_cast<Eigen::Index>(a.shape(0)), 3};
}

Eigen::Map<const MatrixXfR> float_rows_view(py::handle obj, const std::string& what, Index rows) {
  const std::string r = rows < 0 ? "#V" : std::to_string(rows);
  const std::string expected = "(" + r + ",) or (" + r + ", C)";
  py::array a = float32_array(obj, what, expected);
  if ((a.ndim() != 1 && a.ndim() != 2) || (rows >= 0 && a.shape(0) != rows) || (a.ndim() == 2 && a.shape(1) < 1)) {
    throw InvalidInput(what + ": expected a C-contiguous float32 array of shape " + expected + ", got " +
                       describe(obj));
  }
  const Eigen::Index cols = a.ndim() == 2 ? a.shape(1) : 1;
  return {static_cast<const float*>(a.data()), static_cast<Eigen::Index>(a.shape(0)), cols};
}

Eigen::Map<const MatrixXfR> frames_view(py::handle obj, const std::string& what, Index vertex_count) {
  const std::string expected = "(#frames, " + std::to_string(vertex_count) + ", 3)";
  py::array a = float32_array(obj, what, expected);
  if (a.ndim() != 3 || a.shape(1) != vertex_count || a.shape(2) != 3) {
    throw InvalidInput(what + ": expected a C-contiguous float32 array of shape " + expected + ", got " +
                       describe(obj));
  }
  return {static_cast<const float*>(a.data()), static_cast<Eigen::Index>(a.shape(0)),
          static_cast<Eigen::Index>(3) * vertex_count};
}

std::vector<Index> index_vector(py::handle obj, const std::string& what) {
  py::array a;
  if (py::isinstance<py::array>(obj)) {
    a = py::reinterpret_borrow<py::array>(obj);
  } else {
    a = py::module_::import("numpy").attr("asarray")(obj);
  }
  const char kind = a.dtype().kind();
  if (a.size() > 0 && kind != 'i' && kind != 'u') {
    throw InvalidInput(what + ": expected a 1-D integer array (any integer dtype), got " + describe(a));
  }
  if (a.ndim() != 1) {
    throw InvalidInput(what + ": expected a 1-D integer array of shape (N,), got " + describe(a));
  }
  auto as64 = py::array_t<long long, py::array::c_style | py::array::forcecast>::ensure(a);
  if (!as64) throw InvalidInput(what + ": cannot read " + describe(a) + " as integers");
  std::vector<Index> out(static_cast<std::size_t>(as64.size()));
  const long long* p = as64.data();
  for (std::size_t k = 0; k < out.size(); ++k) {
    if (p[k] < std::numeric_limits<Index>::min() || p[k] > std::numeric_limits<Index>::max()) {
      throw InvalidInput(what + ": entry " + std::to_string(k) + " = " + std::to_string(p[k]) +
                         " does not fit a 32-bit index");
    }
    out[k] = static_cast<Index>(p[k]);
  }
  return out;
}

MatrixX2fR uv_matrix(py::handle obj, const std::string& what) {
  py::array a = float32_array(obj, what, "(#UV, 2)");
  if (a.ndim() != 2 || a.shape(1) != 2) {
    throw InvalidInput(what + ": expected a C-contiguous float32 array of shape (#UV, 2), got " + describe(obj));
  }
  return Eigen::Map<const MatrixX2fR>(static_cast<const float*>(a.data()), a.shape(0), 2);
}

template <typename T>
Image<T> image_from_array(py::handle obj, ColorSpace space, const std::string& what) {
  const std::string dt = py::str(py::dtype::of<T>()).cast<std::string>();
  const std::string expected = "a C-contiguous " + dt + " array of shape (H, W, C) or (H, W)";
  if (!py::isinstance<py::array>(obj)) throw InvalidInput(what + ": expected " + expected + ", got " + describe(obj));
  auto a = py::reinterpret_borrow<py::array>(obj);
  if (!a.dtype().is(py::dtype::of<T>()) || !c_contiguous(a) || (a.ndim() != 2 && a.ndim() != 3)) {
    throw InvalidInput(what + ": expected " + expected + ", got " + describe(obj) +
                       (c_contiguous(a) ? "" : " (strided)") + " (furrow does not convert silently)");
  }
  const py::ssize_t h = a.shape(0), w = a.shape(1), c = a.ndim() == 3 ? a.shape(2) : 1;
  if (h < 1 || w < 1 || c < 1 || h > 32768 || w > 32768 || c > 4) {
    throw InvalidInput(what + ": expected 1..32768 rows and columns and 1..4 channels, got " + describe(obj));
  }
  Image<T> image(static_cast<Index>(h), static_cast<Index>(w), static_cast<Index>(c), space);
  std::copy_n(static_cast<const T*>(a.data()), image.pixels.size(), image.pixels.data());
  return image;
}

template Image<float> image_from_array<float>(py::handle, ColorSpace, const std::string&);
template Image<std::uint8_t> image_from_array<std::uint8_t>(py::handle, ColorSpace, const std::string&);
template Image<std::uint16_t> image_from_array<std::uint16_t>(py::handle, ColorSpace, const std::string&);

std::uintptr_t positions_data_pointer(py::handle obj) {
  const Eigen::Map<const MatrixX3fR> map = positions_view(obj, "positions");
  const PositionsRef ref(map);  // what every binding hands to the library
  return reinterpret_cast<std::uintptr_t>(ref.data());
}

py::array owned_positions(MatrixX3fR positions) {
  auto owned = std::make_unique<MatrixX3fR>(std::move(positions));
  float* data = owned->data();
  const py::ssize_t rows = owned->rows();
  py::capsule owner(owned.release(), [](void* p) { delete static_cast<MatrixX3fR*>(p); });
  return view(data, {rows, 3}, owner, true);
}

}  // namespace furrow::python
