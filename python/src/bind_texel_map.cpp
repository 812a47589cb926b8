// Texture space: texel maps, baking, bilinear sampling (include/furrow/texture/texel_map.h).
#include "numpy_support.h"

#include <furrow/texture/texel_map.h>

#include <pybind11/stl.h>

namespace furrow::python {

void bind_texel_map(py::module_& m) {
  py::class_<TexelMapOptions>(m, "TexelMapOptions")
      .def(py::init([](Index gutter, std::vector<std::string> materials) {
             return TexelMapOptions{gutter, std::move(materials)};
           }),
           py::arg("gutter") = 4, py::arg("materials") = std::vector<std::string>{})
      .def_readwrite("gutter", &TexelMapOptions::gutter, "texels of gutter around the islands (0 = none)")
      .def_readwrite("materials", &TexelMapOptions::materials,
                     "Only faces with these material names take part (e.g. ['M_Face'] for ICT-FaceKit's face, "
                     "whose eyeballs reuse the same UV tile); empty = every face.");

  py::class_<TexelMap> tm(m, "TexelMap",
                          "Per texel: the triangle that covers it and its barycentric coordinates. Built once per "
                          "topology and UV layout, reused every frame.\n\n"
                          "Conventions: UVs are OBJ's (u right, v up); texture row 0 is the top (v = 1); texel "
                          "(x, y) of a W x H texture has its centre at u = (x + 0.5) / W, v = 1 - (y + 0.5) / H; "
                          "polygons are fans of triangles from their first corner; texels outside every island "
                          "within `gutter` texels copy the surface point of the nearest covered texel.");
  py::enum_<TexelMap::Coverage>(tm, "Coverage", "What a texel is")
      .value("empty", TexelMap::empty)
      .value("inside", TexelMap::inside)
      .value("gutter", TexelMap::gutter);
  tm.def(py::init<const Mesh&, Index, Index, const TexelMapOptions&>(), py::arg("mesh"), py::arg("width"),
         py::arg("height"), py::arg("options") = TexelMapOptions{}, py::call_guard<py::gil_scoped_release>(),
         "\\throws ValueError if the mesh has no UVs, is invalid, the size is not in [1, 32768], a material is "
         "not in the mesh, or the gutter is negative.")
      .def("width", &TexelMap::width)
      .def("height", &TexelMap::height)
      .def("vertex_count", &TexelMap::vertex_count)
      .def("covered_texel_count", &TexelMap::covered_texel_count)
      .def("triangle_count", &TexelMap::triangle_count)
      .def("memory_bytes", &TexelMap::memory_bytes)
      .def_property_readonly(
          "coverage",
          [](py::object self) {
            const TexelMap& t = self.cast<const TexelMap&>();
            return view(const_cast<std::uint8_t*>(t.coverage().data()), {t.height(), t.width()}, self, false);
          },
          "(H, W) uint8 read-only view: 0 = empty, 1 = inside an island, 2 = gutter")
      .def("triangle", &TexelMap::triangle, py::arg("texel"),
           "The triangle of texel i (row-major index), -1 when empty.")
      .def("triangle_vertices", &TexelMap::triangle_vertices, py::arg("t"), "The triangle's three vertex indices.")
      .def("b1", &TexelMap::b1, py::arg("texel"), "Barycentric weight of the triangle's corner 1 at texel i.")
      .def("b2", &TexelMap::b2, py::arg("texel"), "Barycentric weight of the triangle's corner 2 at texel i.")
      .def(
          "bake",
          [](const TexelMap& t, py::handle values, float fill) {
            const Eigen::Map<const MatrixXfR> v = float_rows_view(values, "values", t.vertex_count());
            py::gil_scoped_release release;
            return t.bake(Eigen::Ref<const MatrixXfR>(v), fill);
          },
          py::arg("values"), py::arg("fill") = 0.0f,
          "Interpolates per-vertex values, a C-contiguous float32 (#V,) or (#V, C) array read in place, into a "
          "W x H x C data image (ImageF); empty texels get `fill`. Parallel over rows.\n"
          "\\throws ValueError on another dtype or a vertex-count mismatch.");

  m.def(
      "sample_bilinear",
      [](const ImageF& image, py::object u, py::object v) -> py::object {
        if (image.empty()) throw InvalidInput("image: empty");
        const bool scalar = !py::isinstance<py::array>(u) && !py::isinstance<py::array>(v) &&
                            !py::isinstance<py::sequence>(u) && !py::isinstance<py::sequence>(v);
        if (scalar) {
          py::array_t<float> out(image.channels);
          sample_bilinear(image, u.cast<float>(), v.cast<float>(), out.mutable_data());
          return out;
        }
        auto uu = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(u);
        auto vv = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(v);
        if (!uu || !vv || uu.ndim() != 1 || vv.ndim() != 1 || uu.size() != vv.size()) {
          throw InvalidInput("u, v: expected two numbers or two 1-D arrays of the same length (N,), got " +
                             describe(u) + " and " + describe(v));
        }
        const py::ssize_t n = uu.size();
        py::array_t<float> out({n, static_cast<py::ssize_t>(image.channels)});
        const float* pu = uu.data();
        const float* pv = vv.data();
        float* po = out.mutable_data();
        {
          py::gil_scoped_release release;
          for (py::ssize_t k = 0; k < n; ++k) sample_bilinear(image, pu[k], pv[k], po + k * image.channels);
        }
        return out;
      },
      py::arg("image"), py::arg("u"), py::arg("v"),
      "Samples `image` at (u, v) with bilinear filtering between texel centres (TexelMap conventions), clamping "
      "at the borders. u, v: numbers (returns (C,)) or 1-D arrays of N coordinates (returns (N, C), float32; "
      "coordinates are converted to float32, the only conversion furrow does, since they are not a mesh buffer).");
}

}  // namespace furrow::python
