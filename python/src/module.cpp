// The one PYBIND11_MODULE: the `furrow` Python module (docs/python.md).
#include <furrow/core/error.h>

#include <pybind11/pybind11.h>

namespace py = pybind11;

namespace furrow::python {
void bind_core(py::module_& m);
void bind_tension(py::module_& m);
void bind_texel_map(py::module_& m);
void bind_wrinkle_synthesis(py::module_& m);
void bind_io(py::module_& m);
void bind_model(py::module_& m);
void bind_render(py::module_& m);
void bind_regions(py::module_& m);
void bind_fit(py::module_& m);
void bind_dataset(py::module_& m);
}  // namespace furrow::python

PYBIND11_MODULE(furrow, m) {
  m.doc() =
      "furrow: expression-driven skin wrinkles from mesh tension (Raman et al., WACV 2023).\n\n"
      "Python names equal the C++ names (namespace furrow). numpy arrays cross without copies where the\n"
      "layouts allow: positions are C-contiguous float32 (#V, 3) arrays viewed in place (float64 or strided\n"
      "arrays raise ValueError, nothing is converted silently); results are views of C++-owned buffers kept\n"
      "alive by the object that owns them. furrow.InvalidInput is a ValueError, furrow.IoError an OSError,\n"
      "both with the C++ message. Long calls release the GIL. See docs/python.md.";
  // C++ errors keep their messages: InvalidInput -> ValueError, IoError -> OSError (subclasses named
  // after the C++ types, so either name catches them).
  py::register_exception<furrow::InvalidInput>(m, "InvalidInput", PyExc_ValueError);
  py::register_exception<furrow::IoError>(m, "IoError", PyExc_OSError);
  m.attr("__version__") = FURROW_VERSION;

  furrow::python::bind_core(m);
  furrow::python::bind_tension(m);
  furrow::python::bind_texel_map(m);
  furrow::python::bind_wrinkle_synthesis(m);
  furrow::python::bind_io(m);
  furrow::python::bind_model(m);
  furrow::python::bind_render(m);
  furrow::python::bind_regions(m);
  furrow::python::bind_fit(m);
  furrow::python::bind_dataset(m);
}
