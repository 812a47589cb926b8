// Face regions and parts (include/furrow/geometry/face_regions.h).
#include "numpy_support.h"

#include <furrow/geometry/face_regions.h>

#include <pybind11/stl.h>

namespace furrow::python {
namespace {

// {name: float32 (V,) weights} in the regions' order (a dict keeps insertion order).
py::dict weights_dict(const FaceRegions& r) {
  py::dict d;
  for (const FaceRegion& region : r.regions) {
    py::array_t<float> w(static_cast<py::ssize_t>(region.weight.size()));
    std::copy(region.weight.begin(), region.weight.end(), w.mutable_data());
    d[py::str(region.name)] = w;
  }
  return d;
}

}  // namespace

void bind_regions(py::module_& m) {
  m.def(
      "face_regions",
      [](const Mesh& neutral, py::handle ibug68, std::vector<std::string> materials) {
        FaceRegionOptions o;
        o.materials = std::move(materials);
        return weights_dict(face_regions(neutral, index_vector(ibug68, "ibug68"), o));
      },
      py::arg("neutral"), py::arg("ibug68"), py::arg("materials") = std::vector<std::string>{},
      "The wrinkle regions of a face mesh (docs/regions.md): {name: float32 (V,) weight in [0, 1]}, from its 68 "
      "iBUG landmark vertices; `materials`: the skin (ICT-FaceKit: ['M_Face']), empty = all.");
  m.def(
      "face_parts",
      [](const Mesh& neutral, py::handle ibug68, std::vector<std::string> face_materials,
         std::vector<std::string> other_skin_materials) {
        FacePartOptions o;
        o.face_materials = std::move(face_materials);
        o.other_skin_materials = std::move(other_skin_materials);
        const FaceRegions parts = face_parts(neutral, index_vector(ibug68, "ibug68"), o);
        const std::vector<int> l = face_part_labels(parts);
        py::array_t<int> labels(static_cast<py::ssize_t>(l.size()));
        std::copy(l.begin(), l.end(), labels.mutable_data());
        return py::make_tuple(weights_dict(parts), labels);
      },
      py::arg("neutral"), py::arg("ibug68"), py::arg("face_materials") = std::vector<std::string>{},
      py::arg("other_skin_materials") = std::vector<std::string>{},
      "The face's parts for segmentation (docs/regions.md#parts): ({name: float32 (V,) weight}, int32 (V,) label), "
      "the label an index into the names in order (face_part_names()) or -1. ICT-FaceKit: face_materials=['M_Face'], "
      "other_skin_materials=['M_BackHead'].");
  m.def(
      "expression_area",
      [](const Mesh& neutral, py::handle ibug68, std::vector<std::string> face_materials,
         std::vector<std::string> other_skin_materials) {
        FacePartOptions o;
        o.face_materials = std::move(face_materials);
        o.other_skin_materials = std::move(other_skin_materials);
        const std::vector<float> w = expression_area(neutral, index_vector(ibug68, "ibug68"), o);
        py::array_t<float> a(static_cast<py::ssize_t>(w.size()));
        std::copy(w.begin(), w.end(), a.mutable_data());
        return a;
      },
      py::arg("neutral"), py::arg("ibug68"), py::arg("face_materials") = std::vector<std::string>{},
      py::arg("other_skin_materials") = std::vector<std::string>{},
      "furrow's coarse mask (docs/regions.md#expression-area): float32 (V,) weight of the face's hockey mask and the "
      "neck, where expression wrinkles occur. ICT-FaceKit: face_materials=['M_Face'], other_skin_materials=['M_BackHead'].");
  m.def("face_part_names", &face_part_names, "The face parts' names, in order.");
}

}  // namespace furrow::python
