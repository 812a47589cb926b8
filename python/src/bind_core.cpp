// Mesh, images, colour conversion, overwrite policy (include/furrow/core/*.h).
#include "numpy_support.h"

#include <furrow/core/atomic_file.h>
#include <furrow/core/color.h>
#include <furrow/core/image.h>
#include <furrow/core/mesh.h>

#include <pybind11/stl.h>

namespace furrow::python {
namespace {

template <typename T>
void bind_image(py::module_& m, const char* name, const char* doc) {
  using I = Image<T>;
  py::class_<I>(m, name, py::buffer_protocol(), doc)
      .def(py::init<>())
      .def(py::init([](py::handle pixels, ColorSpace color_space) {
             return image_from_array<T>(pixels, color_space, "pixels");
           }),
           py::arg("pixels"), py::arg("color_space") = ColorSpace::srgb,
           "An image copied from an (H, W, C) or (H, W) C-contiguous array of this type (images own their "
           "pixels; the dtype must match, nothing is converted).")
      .def(py::init<Index, Index, Index, ColorSpace, T>(), py::arg("h"), py::arg("w"), py::arg("c"),
           py::arg("space"), py::arg("fill") = T{}, "An H x W x C image filled with `fill`.")
      .def_readonly("height", &I::height)
      .def_readonly("width", &I::width)
      .def_readonly("channels", &I::channels)
      .def_readwrite("color_space", &I::color_space, "srgb, linear or data: how pixel values are to be read")
      .def_property_readonly(
          "pixels", [](py::object self) { return image_view(self.cast<I&>(), self, true); },
          "(H, W, C) writable view of the pixels (no copy; row 0 is the top row). numpy.asarray(image) "
          "gives the same view.")
      .def("empty", &I::empty)
      .def_buffer([](I& image) {
        return py::buffer_info(image.pixels.data(), static_cast<py::ssize_t>(sizeof(T)),
                               py::format_descriptor<T>::format(), 3,
                               {static_cast<py::ssize_t>(image.height), static_cast<py::ssize_t>(image.width),
                                static_cast<py::ssize_t>(image.channels)},
                               {static_cast<py::ssize_t>(sizeof(T)) * image.width * image.channels,
                                static_cast<py::ssize_t>(sizeof(T)) * image.channels,
                                static_cast<py::ssize_t>(sizeof(T))});
      })
      .def("__repr__", [name](const I& image) {
        static const char* spaces[] = {"srgb", "linear", "data"};
        return std::string(name) + "(" + std::to_string(image.height) + " x " + std::to_string(image.width) +
               " x " + std::to_string(image.channels) + ", " + spaces[static_cast<int>(image.color_space)] + ")";
      });
}

Mesh make_mesh(py::handle positions, py::handle face_offsets, py::handle face_vertices, py::handle uvs,
               py::handle face_uvs, py::handle face_materials, std::vector<std::string> material_names) {
  Mesh mesh;
  mesh.positions = positions_view(positions, "positions");
  mesh.face_offsets = index_vector(face_offsets, "face_offsets");
  mesh.face_vertices = index_vector(face_vertices, "face_vertices");
  if (!uvs.is_none()) mesh.uvs = uv_matrix(uvs, "uvs");
  if (!face_uvs.is_none()) mesh.face_uvs = index_vector(face_uvs, "face_uvs");
  if (!face_materials.is_none()) mesh.face_materials = index_vector(face_materials, "face_materials");
  mesh.material_names = std::move(material_names);
  validate(mesh, "mesh");
  return mesh;
}

}  // namespace

void bind_core(py::module_& m) {
  py::enum_<ColorSpace>(m, "ColorSpace",
                        "How pixel values are to be read. sRGB values are display-encoded; linear values are "
                        "scene-linear; data (displacement, weights, masks) is never colour-converted.")
      .value("srgb", ColorSpace::srgb)
      .value("linear", ColorSpace::linear)
      .value("data", ColorSpace::data);

  py::enum_<Overwrite>(m, "Overwrite", "What to do when the output already exists.")
      .value("forbid", Overwrite::forbid)
      .value("allow", Overwrite::allow);

  py::class_<Mesh>(m, "Mesh",
                   "A polygon mesh. Faces of any size share one buffer: face f has the corners "
                   "face_offsets[f] .. face_offsets[f+1]-1, and corner c uses vertex face_vertices[c].\n\n"
                   "Nothing is welded, split or triangulated: vertex order is identity across a rest mesh and "
                   "its expression meshes. Arrays are views of the C++ buffers (positions writable, in place; "
                   "the topology read-only: build a new Mesh to change it).")
      .def(py::init<>())
      .def(py::init(&make_mesh), py::arg("positions"), py::arg("face_offsets"), py::arg("face_vertices"),
           py::arg("uvs") = py::none(), py::arg("face_uvs") = py::none(), py::arg("face_materials") = py::none(),
           py::arg("material_names") = std::vector<std::string>{},
           "A mesh from arrays (copied): positions C-contiguous float32 (#V, 3); face_offsets (#F+1,) and "
           "face_vertices (#corners,) integers; optional uvs float32 (#UV, 2) with face_uvs (#corners,), "
           "face_materials (#F,) indices into material_names. Checked with validate().\n"
           "\\throws ValueError (furrow.InvalidInput) naming the first offending element.")
      .def_property(
          "positions",
          [](py::object self) {
            Mesh& mesh = self.cast<Mesh&>();
            return view(mesh.positions.data(), {mesh.positions.rows(), 3}, self, true);
          },
          [](Mesh& mesh, py::handle value) {
            // Same shape only: the buffer is never reallocated, so earlier views stay valid.
            mesh.positions = positions_view(value, "positions", mesh.vertex_count());
          },
          "#V x 3, float32 (as Blender and glTF store them): a writable view. Assigning copies into the "
          "same buffer and needs the same shape.")
      .def_property_readonly(
          "face_offsets",
          [](py::object self) {
            Mesh& mesh = self.cast<Mesh&>();
            return view(mesh.face_offsets.data(), {static_cast<py::ssize_t>(mesh.face_offsets.size())}, self, false);
          },
          "#F+1 int32, starts at 0, strictly increasing (read-only view)")
      .def_property_readonly(
          "face_vertices",
          [](py::object self) {
            Mesh& mesh = self.cast<Mesh&>();
            return view(mesh.face_vertices.data(), {static_cast<py::ssize_t>(mesh.face_vertices.size())}, self,
                        false);
          },
          "#corners int32, each in [0, #V) (read-only view)")
      .def_property_readonly(
          "uvs",
          [](py::object self) {
            Mesh& mesh = self.cast<Mesh&>();
            return view(mesh.uvs.data(), {mesh.uvs.rows(), 2}, self, false);
          },
          "Texture coordinates (#UV, 2) float32, OBJ convention (u right, v up, origin bottom-left); "
          "corner c has UV uvs[face_uvs[c]] (read-only view)")
      .def_property_readonly(
          "face_uvs",
          [](py::object self) {
            Mesh& mesh = self.cast<Mesh&>();
            return view(mesh.face_uvs.data(), {static_cast<py::ssize_t>(mesh.face_uvs.size())}, self, false);
          },
          "#corners int32 UV index per corner; empty when the mesh has no UVs (read-only view)")
      .def_property_readonly(
          "face_materials",
          [](py::object self) {
            Mesh& mesh = self.cast<Mesh&>();
            return view(mesh.face_materials.data(), {static_cast<py::ssize_t>(mesh.face_materials.size())}, self,
                        false);
          },
          "Optional material per face (index into material_names); empty when the source had none")
      .def_readonly("material_names", &Mesh::material_names)
      .def("vertex_count", &Mesh::vertex_count)
      .def("face_count", &Mesh::face_count)
      .def("corner_count", &Mesh::corner_count)
      .def("face_size", &Mesh::face_size, py::arg("f"))
      .def("has_uvs", &Mesh::has_uvs)
      .def("__repr__", [](const Mesh& mesh) {
        return "Mesh(" + std::to_string(mesh.vertex_count()) + " vertices, " + std::to_string(mesh.face_count()) +
               " faces" + (mesh.has_uvs() ? ", UVs" : "") + ")";
      });

  m.def("validate", py::overload_cast<const Mesh&, const std::string&>(&validate), py::arg("mesh"),
        py::arg("what") = "mesh",
        "Checks every invariant of `mesh`: at least one vertex and one face, offsets consistent, faces of at "
        "least 3 corners, vertex and UV indices in range, finite positions and UVs. `what` names the mesh in "
        "messages.\n\\throws ValueError (furrow.InvalidInput) naming the first offending element.");
  m.def(
      "validate_positions",
      [](py::handle positions, Index vertex_count, const std::string& what) {
        validate_positions(positions_view(positions, what), vertex_count, what);
      },
      py::arg("positions"), py::arg("vertex_count"), py::arg("what") = "positions",
      "Checks that `positions` is a #V x 3 array of finite values for a mesh of `vertex_count` vertices.\n"
      "\\throws ValueError naming the first non-finite vertex or the count mismatch.");
  m.def("same_faces", &same_faces, py::arg("a"), py::arg("b"),
        "True when both meshes have the same faces (same sizes, same vertex indices, in the same order).");
  m.def("require_same_faces", &require_same_faces, py::arg("a"), py::arg("b"), py::arg("a_name"),
        py::arg("b_name"),
        "Raises ValueError describing the first face where `b` differs from `a`, or returns when they are the same.");

  bind_image<float>(m, "ImageF",
                    "An H x W image of C interleaved float32 channels: (H, W, C), row-major, the layout of a "
                    "C-contiguous numpy array; row 0 is the top row. The colour space is a field.");
  bind_image<std::uint8_t>(m, "Image8", "An H x W image of C interleaved 8-bit channels (see ImageF).");

  m.def("srgb_to_linear", &srgb_to_linear, py::arg("s"),
        "sRGB-encoded value in [0, 1] -> linear. Values outside [0, 1] are clamped first.");
  m.def("linear_to_srgb", &linear_to_srgb, py::arg("l"),
        "Linear value -> sRGB-encoded in [0, 1]. Values outside [0, 1] are clamped first.");
  m.def("to_linear", &to_linear, py::arg("image"), py::call_guard<py::gil_scoped_release>(),
        "A copy with every channel converted to linear (alpha, the 4th channel, is left as it is). Linear images "
        "are returned unchanged.\n\\throws ValueError for a data image (never converted).");
  m.def("to_srgb", &to_srgb, py::arg("image"), py::call_guard<py::gil_scoped_release>(),
        "A copy with every channel converted to sRGB (alpha left as it is); sRGB images unchanged.\n"
        "\\throws ValueError for a data image.");

  m.def("_positions_data_pointer", &positions_data_pointer, py::arg("positions"),
        "Testing aid: the address of the float32 buffer that furrow's C++ code reads for `positions` (the same "
        "conversion every binding uses). Equal to positions.__array_interface__['data'][0]: no copy.");
}

}  // namespace furrow::python
