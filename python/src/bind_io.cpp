// File formats: OBJ, glTF with morph targets and animations, images, vertex masks, tension CSV,
// identity directories (include/furrow/io/*.h). Reads and writes release the GIL.
#include "numpy_support.h"

#include <furrow/io/gltf.h>
#include <furrow/io/identity.h>
#include <furrow/io/image_io.h>
#include <furrow/io/mesh_io.h>
#include <furrow/io/obj.h>
#include <furrow/io/tension_csv.h>
#include <furrow/io/vertex_mask.h>

#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <memory>

namespace furrow::python {
namespace {

py::array index_array(const std::vector<Index>& v) {
  py::array_t<Index> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

}  // namespace

void bind_io(py::module_& m) {
  using path = std::filesystem::path;
  using release = py::call_guard<py::gil_scoped_release>;

  // OBJ
  m.def("read_obj", &read_obj, py::arg("path"), release(),
        "Reads a Wavefront OBJ file, keeping vertex order, polygons of any size (no triangulation) and per-corner "
        "texture coordinates. Strict: a broken file is reported, not repaired.\n"
        "\\throws OSError (furrow.IoError) if it cannot be read; ValueError (furrow.InvalidInput) naming the file "
        "and line of the first malformed statement, or the first invalid element.");
  m.def("read_mesh", &read_mesh, py::arg("path"), py::arg("gltf_mesh") = "", release(),
        "Reads a mesh by its extension: .obj (read_obj) or .gltf/.glb (read_gltf's mesh named gltf_mesh, or the first "
        "with morph targets). \\throws OSError for a missing file; ValueError for another extension or a broken file.");
  m.def("parse_obj", &parse_obj, py::arg("text"), py::arg("name") = "<obj>", release(),
        "Parses OBJ text; `name` is used in messages. \\throws ValueError as read_obj.");
  m.def("write_obj", py::overload_cast<const path&, const Mesh&, Overwrite>(&write_obj), py::arg("path"),
        py::arg("mesh"), py::arg("overwrite") = Overwrite::forbid, release(),
        "Writes `mesh` as OBJ (shortest decimals that read back to the same float32, vt with UVs, usemtl where the "
        "material changes), to a temporary name then renamed.\n"
        "\\throws OSError if it cannot be written or exists and overwrite is Overwrite.forbid.");

  // glTF
  py::class_<MorphTarget>(m, "MorphTarget", "A morph target: per-vertex position offsets from the base mesh.")
      .def_readonly("name", &MorphTarget::name, "from the mesh's extras.targetNames, else 'target_<k>'")
      .def_property_readonly(
          "position_deltas",
          [](py::object self) {
            MorphTarget& t = self.cast<MorphTarget&>();
            return view(t.position_deltas.data(), {t.position_deltas.rows(), 3}, self, false);
          },
          "#V x 3 float32 (read-only view)");
  py::class_<MorphAnimation>(m, "MorphAnimation",
                             "A sampled morph-weight animation of the mesh (an animation channel with path 'weights').")
      .def_readonly("name", &MorphAnimation::name)
      .def_readonly("interpolation", &MorphAnimation::interpolation,
                    "LINEAR, STEP or CUBICSPLINE (the key values are kept, tangents dropped)")
      .def_property_readonly(
          "times",
          [](py::object self) {
            MorphAnimation& a = self.cast<MorphAnimation&>();
            return view(a.times.data(), {static_cast<py::ssize_t>(a.times.size())}, self, false);
          },
          "#keys float32, seconds (read-only view)")
      .def_property_readonly(
          "weights",
          [](py::object self) {
            MorphAnimation& a = self.cast<MorphAnimation&>();
            return view(a.weights.data(), {a.weights.rows(), a.weights.cols()}, self, false);
          },
          "#keys x #targets float32 (read-only view)");
  py::class_<GltfMesh>(m, "GltfMesh", "A glTF mesh with morph targets and animations.")
      .def_readonly("name", &GltfMesh::name)
      .def_readonly("mesh", &GltfMesh::mesh, "base (rest) mesh")
      .def_property_readonly(
          "targets",
          [](py::object self) {
            GltfMesh& g = self.cast<GltfMesh&>();
            py::list out;
            for (auto& t : g.targets) out.append(py::cast(&t, py::return_value_policy::reference_internal, self));
            return out;
          },
          "list of MorphTarget (the objects inside, no copy)")
      .def_property_readonly(
          "default_weights",
          [](py::object self) {
            GltfMesh& g = self.cast<GltfMesh&>();
            return view(g.default_weights.data(), {g.default_weights.size()}, self, false);
          },
          "#targets float32 (the mesh's `weights`, 0 if absent)")
      .def_property_readonly(
          "animations",
          [](py::object self) {
            GltfMesh& g = self.cast<GltfMesh&>();
            py::list out;
            for (auto& a : g.animations) out.append(py::cast(&a, py::return_value_policy::reference_internal, self));
            return out;
          },
          "list of MorphAnimation");
  py::class_<GltfReadOptions>(m, "GltfReadOptions", "Which mesh of the file to read.")
      .def(py::init([](std::string mesh_name) { return GltfReadOptions{std::move(mesh_name)}; }),
           py::arg("mesh_name") = "")
      .def_readwrite("mesh_name", &GltfReadOptions::mesh_name,
                     "Mesh name; empty picks the first mesh that has morph targets, else the first mesh.");
  m.def("read_gltf", &read_gltf, py::arg("path"), py::arg("options") = GltfReadOptions{}, release(),
        "Reads one mesh of a .gltf or .glb file: positions in the mesh's local frame, primitives concatenated, "
        "UVs converted to OBJ's convention (v = 1 - v_glTF), morph targets and weight animations.\n"
        "\\throws OSError if the file cannot be read; ValueError if it is not valid glTF, needs an extension "
        "furrow cannot decode, has no such mesh, or an accessor does not fit its buffer.");
  m.def("find_morph_target", &find_morph_target, py::arg("mesh"), py::arg("name"),
        "Index of the morph target called `name`. \\throws ValueError listing the available names.");
  m.def(
      "morph_positions",
      [](const GltfMesh& mesh, py::handle weights) {
        const auto w = float_rows_view(weights, "weights", static_cast<Index>(mesh.targets.size()));
        if (w.cols() != 1) throw InvalidInput("weights: expected a float32 array of shape (#targets,)");
        const VectorXf wv = Eigen::Map<const VectorXf>(w.data(), w.rows());
        MatrixX3fR p;
        {
          py::gil_scoped_release r;
          p = morph_positions(mesh, wv);
        }
        return owned_positions(std::move(p));
      },
      py::arg("mesh"), py::arg("weights"),
      "Positions for morph weights (float32 (#targets,)): base + sum_k weights[k] * delta_k, as a float32 "
      "(#V, 3) array that owns its C++ buffer.\n\\throws ValueError if `weights` does not have one entry per "
      "target or is not finite.");
  m.def(
      "animation_frame_positions",
      [](const GltfMesh& mesh, Index frame, Index animation) {
        MatrixX3fR p;
        {
          py::gil_scoped_release r;
          p = animation_frame_positions(mesh, frame, animation);
        }
        return owned_positions(std::move(p));
      },
      py::arg("mesh"), py::arg("frame"), py::arg("animation") = 0,
      "Positions at key `frame` of animation `animation`, float32 (#V, 3).\n"
      "\\throws ValueError if there is no such animation or key.");

  // Images
  py::enum_<PixelFormat>(m, "PixelFormat", "How pixel values are stored in a file.")
      .value("uint8", PixelFormat::uint8)
      .value("uint16", PixelFormat::uint16)
      .value("half", PixelFormat::half)
      .value("float32", PixelFormat::float32);
  m.def("parse_pixel_format", &parse_pixel_format, py::arg("name"),
        "Parses 'uint8', 'uint16', 'half', 'float' (also '8', '16', 'f16', 'f32'). \\throws ValueError.");
  m.def("write_image", py::overload_cast<const path&, const Image8&, Overwrite>(&write_image), py::arg("path"),
        py::arg("image"), py::arg("overwrite") = Overwrite::forbid, release(),
        "Writes an 8-bit image (format from the extension). Temporary file, then rename.\n"
        "\\throws ValueError for an empty or inconsistent image; OSError if it cannot be written.");
  m.def("write_image", py::overload_cast<const path&, const ImageF&, PixelFormat, Overwrite>(&write_image),
        py::arg("path"), py::arg("image"), py::arg("format"), py::arg("overwrite") = Overwrite::forbid, release(),
        "Writes a float image in `format`: PNG takes uint8/uint16, EXR half/float, TIFF uint8/uint16/float. Integer formats clamp "
        "to [0, 1] and round to nearest; values are never colour-converted (use to_srgb / to_linear first).\n"
        "\\throws ValueError for an empty image or a format the file type cannot hold; OSError on failure.");
  m.def("read_image8", &read_image8, py::arg("path"), release(),
        "Reads a PNG, JPEG, TIFF, EXR, Radiance HDR or binary PNM image as 8-bit channels. \\throws OSError if it cannot be read.");
  py::class_<ImageFileF>(m, "ImageFileF", "An image file's pixels as float32, and whether the file stores floats.")
      .def_readonly("image", &ImageFileF::image, "H x W x C as in the file")
      .def_readonly("floating_point", &ImageFileF::floating_point, "true for half/float/double files");
  m.def("read_image_float", &read_image_float, py::arg("path"), release(),
        "Reads any image as float32: integer formats scaled to [0, 1], floating-point formats as stored.\n"
        "\\throws OSError if it cannot be read.");
  m.def(
      "read_image",
      [](const path& p, ColorSpace color_space) {
        py::gil_scoped_release r;
        return read_image(p, color_space);
      },
      py::arg("path"), py::arg("color_space"),
      "Reads an image as float32 keeping its precision (8/16-bit scaled to [0, 1], half and float as stored). "
      "`color_space` is what the caller declares the values to be; it is not guessed.\n"
      "\\throws OSError if the file cannot be read.");

  // Vertex masks and the tension CSV
  m.def(
      "read_vertex_mask",
      [](const path& p, const std::string& key) { return index_array(read_vertex_mask(p, key)); }, py::arg("path"),
      py::arg("key") = "mask_vertex_indices",
      "Reads a vertex mask JSON (an array of 0-based vertex indices, or an object whose `key` holds one) as int32.\n"
      "\\throws OSError if the file cannot be read; ValueError if it is not such JSON.");
  m.def(
      "parse_vertex_mask",
      [](const std::string& text, const std::string& name, const std::string& key) {
        return index_array(parse_vertex_mask(text, name, key));
      },
      py::arg("text"), py::arg("name") = "<mask>", py::arg("key") = "mask_vertex_indices",
      "Parses a vertex mask from JSON text. \\throws ValueError.");
  m.def("write_tension_csv",
        py::overload_cast<const path&, const TensionResult&, double, Overwrite>(&write_tension_csv), py::arg("path"),
        py::arg("result"), py::arg("threshold") = 1e-3, py::arg("overwrite") = Overwrite::forbid, release(),
        "Writes the CSV of `furrow tension`: vertex_index,t_initial,t_stretch,t_compress,t_merged,w_stretch,"
        "w_compress.\n\\throws OSError if the file cannot be written or exists and overwrite is forbid.");

  // Identity directories
  py::class_<Identity>(m, "Identity", "An identity directory's contents (docs/texture.md#identity-directory).")
      .def(py::init<>())
      .def_readwrite("name", &Identity::name)
      .def_readwrite("neutral", &Identity::neutral, "rest positions and faces, with the layout's UVs")
      .def_readwrite("maps", &Identity::maps, "albedo in its colour space, displacement as heights")
      .def_readwrite("uv_materials", &Identity::uv_materials, "faces that own the UV tile (empty = all)")
      .def_property(
          "neutral_origin", [](const Identity& i) { return std::string(map_origin_name(i.neutral_origin)); },
          [](Identity& i, const std::string& o) { i.neutral_origin = parse_map_origin(o); },
          "where the neutral maps come from: \"scanned\", \"generated\" or \"fixture\"")
      .def_property(
          "wrinkle_origin", [](const Identity& i) { return std::string(map_origin_name(i.wrinkle_origin)); },
          [](Identity& i, const std::string& o) { i.wrinkle_origin = parse_map_origin(o); },
          "where the compressed and expanded maps come from: \"scanned\", \"generated\" or \"fixture\"")
      .def_readwrite("displacement_units", &Identity::displacement_units)
      .def_readwrite("albedo_format", &Identity::albedo_format, "as read; used when writing frames")
      .def_readwrite("displacement_format", &Identity::displacement_format)
      .def_readwrite("tension", &Identity::tension,
                     "TensionOptions the wrinkle maps were built with (the manifest's \"tension\"); add-on defaults without")
      .def_readwrite("has_tension", &Identity::has_tension, "the manifest records tension settings")
      .def_readwrite("tension_calibration", &Identity::tension_calibration, "how the strength was set (JSON text)")
      .def_readwrite("has_wrinkle_maps", &Identity::has_wrinkle_maps,
                     "false when the manifest names only neutral maps (compressed and expanded are then copies)")
      .def_readwrite("provenance", &Identity::provenance,
                     "the manifest's \"provenance\" object as JSON text; empty when absent");
  m.def("load_identity", &load_identity, py::arg("dir"), release(),
        "Loads and checks an identity directory: every file exists, the maps agree in size, the UV mesh has UVs "
        "and the neutral's topology.\n\\throws ValueError naming the key or file; OSError when a file cannot be "
        "read.");
  m.def("write_identity", &write_identity, py::arg("dir"), py::arg("identity"), py::arg("neutral_mesh"),
        py::arg("uv_mesh"), py::arg("overwrite") = Overwrite::forbid, release(),
        "Writes an identity directory: the manifest, albedo as PNG, displacement as float EXR with mid-level 0 and "
        "scale 1. Meshes are referenced by the given paths, not copied.");
}

}  // namespace furrow::python
