// Mesh tension and welding (include/furrow/geometry/tension.h, weld.h).
#include "numpy_support.h"

#include <furrow/geometry/tension.h>
#include <furrow/geometry/weld.h>

#include <pybind11/stl.h>

#include <memory>

namespace furrow::python {
namespace {

template <typename T>
py::array result_view(py::object self, Eigen::Matrix<T, Eigen::Dynamic, 1> TensionResult::*member) {
  TensionResult& r = self.cast<TensionResult&>();
  auto& v = r.*member;
  return view(v.data(), {static_cast<py::ssize_t>(v.size())}, self, false);
}

// The 0/1 flags as a read-only bool view of the same bytes.
py::array flag_view(py::object self, FlagVector TensionResult::*member) {
  TensionResult& r = self.cast<TensionResult&>();
  auto& v = r.*member;
  py::array a(py::dtype("bool"), {static_cast<py::ssize_t>(v.size())}, {static_cast<py::ssize_t>(1)}, v.data(), self);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

// `out` must be fresh or already sized for this evaluator: a resize would free the buffers that
// earlier views of `out` point to.
void check_reusable(const TensionResult& out, Index vertex_count) {
  if (out.vertex_count() != 0 && out.vertex_count() != vertex_count) {
    throw InvalidInput("out: the result has " + std::to_string(out.vertex_count()) +
                       " vertices; this evaluator has " + std::to_string(vertex_count) +
                       " (pass a fresh TensionResult() or one from the same evaluator)");
  }
}

TensionOptions make_options(double strength, double bias, int stretch_iterations, int compress_iterations,
                            double threshold, PropagationMode propagation, py::handle vertex_mask) {
  TensionOptions o;
  o.strength = strength;
  o.bias = bias;
  o.stretch_iterations = stretch_iterations;
  o.compress_iterations = compress_iterations;
  o.threshold = threshold;
  o.propagation = propagation;
  if (!vertex_mask.is_none()) o.vertex_mask = index_vector(vertex_mask, "vertex_mask");
  return o;
}

}  // namespace

void bind_tension(py::module_& m) {
  py::enum_<PropagationMode>(m, "PropagationMode", "How the stretch and compression maps are propagated.")
      .value("addon", PropagationMode::addon,
             "The add-on's rule (default): each iteration inserts the absent masked neighbours of the map's "
             "vertices with value 0, and only vertices present at the iteration's start push their values.")
      .value("morphology", PropagationMode::morphology,
             "Textbook morphology on the map as a field that is 0 where absent. Differs from the add-on.");

  py::class_<TensionOptions>(m, "TensionOptions", "Tension parameters. The defaults are the add-on's.")
      .def(py::init(&make_options), py::arg("strength") = 1.0, py::arg("bias") = 0.0,
           py::arg("stretch_iterations") = 0, py::arg("compress_iterations") = 0, py::arg("threshold") = 1e-3,
           py::arg("propagation") = PropagationMode::addon, py::arg("vertex_mask") = py::none())
      .def_readwrite("strength", &TensionOptions::strength, "s: scales the merged tension before the bias")
      .def_readwrite("bias", &TensionOptions::bias,
                     "b, paper's sign: w_compress = clamp(s*m + b). The Blender add-on's bias β is b = -β")
      .def_readwrite("stretch_iterations", &TensionOptions::stretch_iterations,
                     "> 0 dilates the stretch map, < 0 erodes it, 0 leaves it")
      .def_readwrite("compress_iterations", &TensionOptions::compress_iterations,
                     "> 0 dilates the compression map, < 0 erodes it, 0 leaves it")
      .def_readwrite("threshold", &TensionOptions::threshold,
                     "a vertex enters a map only where |t| > threshold (strict)")
      .def_readwrite("propagation", &TensionOptions::propagation)
      .def_property(
          "vertex_mask",
          [](const TensionOptions& o) {
            py::array_t<Index> a(static_cast<py::ssize_t>(o.vertex_mask.size()));
            std::copy(o.vertex_mask.begin(), o.vertex_mask.end(), a.mutable_data());
            return a;
          },
          [](TensionOptions& o, py::handle v) { o.vertex_mask = index_vector(v, "vertex_mask"); },
          "Vertices that take part (the add-on's \"Vertex Mask\"), int32 (a copy); empty means every vertex. "
          "Vertices outside get no tension, are never propagated into, and have weights 0 with in_mask 0.")
      .def("__repr__", [](const TensionOptions& o) {
        return "TensionOptions(strength=" + py::repr(py::float_(o.strength)).cast<std::string>() +
               ", bias=" + py::repr(py::float_(o.bias)).cast<std::string>() +
               ", stretch_iterations=" + std::to_string(o.stretch_iterations) +
               ", compress_iterations=" + std::to_string(o.compress_iterations) +
               ", threshold=" + py::repr(py::float_(o.threshold)).cast<std::string>() +
               ", vertex_mask=" + std::to_string(o.vertex_mask.size()) + " vertices)";
      });

  py::class_<TensionResult>(m, "TensionResult",
                            "Per-vertex tension of one deformed frame. Every array has #V entries and is a "
                            "read-only view of this object's C++ buffers (no copy; the object stays alive while "
                            "a view does). Evaluating into it again (evaluate(..., out=result)) overwrites them "
                            "in place.")
      .def(py::init<>())
      .def_property_readonly(
          "tension", [](py::object s) { return result_view(s, &TensionResult::tension); },
          "float64: raw tension t_i before the threshold; 0 for a vertex with no edge of non-zero rest length "
          "and outside the mask")
      .def_property_readonly(
          "stretch", [](py::object s) { return result_view(s, &TensionResult::stretch); },
          "float64: value in the stretch map after propagation (<= 0); 0 where absent from the map")
      .def_property_readonly(
          "compress", [](py::object s) { return result_view(s, &TensionResult::compress); },
          "float64: value in the compression map after propagation; 0 where absent")
      .def_property_readonly(
          "merged", [](py::object s) { return result_view(s, &TensionResult::merged); },
          "float64: stretch + compress (an absent entry counts as 0), before strength and bias")
      .def_property_readonly(
          "w_stretch", [](py::object s) { return result_view(s, &TensionResult::w_stretch); },
          "float32: clamp(-(s*merged + b), 0, 1); 0 outside the mask (vertex group tension_stretch)")
      .def_property_readonly(
          "w_compress", [](py::object s) { return result_view(s, &TensionResult::w_compress); },
          "float32: clamp(s*merged + b, 0, 1); 0 outside the mask (vertex group tension_compress)")
      .def_property_readonly(
          "in_stretch", [](py::object s) { return flag_view(s, &TensionResult::in_stretch); },
          "bool: the vertex is in the stretch map after propagation (absent and 'present with value 0' differ)")
      .def_property_readonly(
          "in_compress", [](py::object s) { return flag_view(s, &TensionResult::in_compress); },
          "bool: the vertex is in the compression map after propagation")
      .def_property_readonly(
          "in_mask", [](py::object s) { return flag_view(s, &TensionResult::in_mask); },
          "bool: the vertex is in the vertex mask")
      .def("vertex_count", &TensionResult::vertex_count)
      .def("initial", &TensionResult::initial, py::arg("v"), py::arg("threshold") = 1e-3,
           "The add-on's initial value: the raw tension where |t| > threshold entered a map, else 0.");

  py::class_<TensionEvaluator>(
      m, "TensionEvaluator",
      "Precomputes a rest mesh's topology (unique edges, CSR adjacency, inverse rest lengths, degrees) once, then "
      "evaluates tension for any number of deformed frames of the same topology.\n\n"
      "Degenerate input, by design: a zero-length rest edge is left out of both endpoints' means (counted in "
      "degenerate_edge_count()); a vertex with no edge has tension 0 and is in no map; a non-finite coordinate "
      "raises ValueError naming the vertex. evaluate() releases the GIL, so threads can share one evaluator.")
      .def(py::init<const Mesh&, const TensionOptions&>(), py::arg("rest"), py::arg("options") = TensionOptions{},
           py::call_guard<py::gil_scoped_release>(),
           "\\throws ValueError if the mesh is invalid or the options are (mask index out of range, non-finite "
           "strength, bias or threshold, negative threshold).")
      .def("set_options", &TensionEvaluator::set_options, py::arg("options"),
           "Replaces the options (mask included). \\throws ValueError as the constructor.")
      .def("options", &TensionEvaluator::options, "A copy of the options.")
      .def(
          "evaluate",
          [](const TensionEvaluator& e, py::handle deformed, py::object out) {
            const Eigen::Map<const MatrixX3fR> positions = positions_view(deformed, "deformed", e.vertex_count());
            if (out.is_none()) {
              auto result = std::make_unique<TensionResult>();
              {
                py::gil_scoped_release release;
                e.evaluate(positions, *result);
              }
              return py::cast(std::move(result));
            }
            TensionResult& r = out.cast<TensionResult&>();
            check_reusable(r, e.vertex_count());
            {
              py::gil_scoped_release release;
              e.evaluate(positions, r);
            }
            return out;
          },
          py::arg("deformed"), py::arg("out") = py::none(),
          "Tension of `deformed`, a C-contiguous float32 (#V, 3) array read in place (no copy), against the rest "
          "positions. With `out` (a TensionResult from an earlier call, or fresh), its buffers are reused and it "
          "is returned: no allocation once sized.\n"
          "\\throws ValueError for another dtype, shape or layout, or a non-finite coordinate.")
      .def(
          "evaluate_batch",
          [](const TensionEvaluator& e, py::handle frames) {
            const Eigen::Map<const MatrixXfR> view = frames_view(frames, "frames", e.vertex_count());
            std::vector<TensionResult> results;
            {
              py::gil_scoped_release release;
              results = e.evaluate_batch(Eigen::Ref<const MatrixXfR>(view));
            }
            py::list out;
            for (auto& r : results) out.append(py::cast(std::make_unique<TensionResult>(std::move(r))));
            return out;
          },
          py::arg("frames"),
          "Evaluates many frames in parallel: `frames` is a C-contiguous float32 (#frames, #V, 3) array, read in "
          "place. Returns a list of TensionResult.\n\\throws ValueError naming the first bad frame.")
      .def("vertex_count", &TensionEvaluator::vertex_count)
      .def("edge_count", &TensionEvaluator::edge_count)
      .def("degenerate_edge_count", &TensionEvaluator::degenerate_edge_count,
           "Number of rest edges of zero length (left out of the means).")
      .def_property_readonly(
          "rest_positions",
          [](py::object self) {
            const TensionEvaluator& e = self.cast<const TensionEvaluator&>();
            const MatrixX3fR& p = e.rest_positions();
            return view(const_cast<float*>(p.data()), {p.rows(), 3}, self, false);
          },
          "The rest positions (#V, 3) float32, a read-only view");

  m.def("compute_tension", &compute_tension, py::arg("rest"), py::arg("deformed"),
        py::arg("options") = TensionOptions{}, py::call_guard<py::gil_scoped_release>(),
        "One-shot tension of `deformed` against `rest` (two Mesh objects).\n"
        "\\throws ValueError if the meshes differ in vertex count or faces, or as TensionEvaluator.");

  py::class_<WeldResult>(m, "WeldResult", "A welded mesh and the maps between it and the original.")
      .def_readonly("mesh", &WeldResult::mesh,
                    "Faces re-indexed onto the welded vertices; UVs (per corner) and materials unchanged")
      .def_property_readonly(
          "to_welded",
          [](py::object self) {
            WeldResult& w = self.cast<WeldResult&>();
            return view(w.to_welded.data(), {static_cast<py::ssize_t>(w.to_welded.size())}, self, false);
          },
          "#V_original int32: welded index of each original vertex")
      .def_property_readonly(
          "representative",
          [](py::object self) {
            WeldResult& w = self.cast<WeldResult&>();
            return view(w.representative.data(), {static_cast<py::ssize_t>(w.representative.size())}, self,
                        false);
          },
          "#V_welded int32: the lowest original index welded into it")
      .def("original_vertex_count", &WeldResult::original_vertex_count);

  m.def("weld_by_position", &weld_by_position, py::arg("mesh"), py::arg("tolerance") = 0.0f,
        py::call_guard<py::gil_scoped_release>(),
        "Welds vertices whose positions coincide (meshes split along UV seams). tolerance = 0 merges exactly "
        "equal float positions.\n\\throws ValueError if the mesh is invalid or the tolerance is negative or not "
        "finite.");
  m.def(
      "weld_positions",
      [](const WeldResult& weld, py::handle original_positions) {
        auto p = positions_view(original_positions, "original_positions", weld.original_vertex_count());
        auto result = std::make_unique<MatrixX3fR>(weld_positions(weld, p));
        const float* data = result->data();
        const py::ssize_t rows = result->rows();
        py::capsule owner(result.release(), [](void* q) { delete static_cast<MatrixX3fR*>(q); });
        return view(const_cast<float*>(data), {rows, 3}, owner, true);
      },
      py::arg("weld"), py::arg("original_positions"),
      "Positions of a frame of the original (split) mesh on the welded vertices, as a float32 (#V_welded, 3) "
      "array.\n\\throws ValueError on a vertex-count mismatch.");
  m.def(
      "unweld_tension",
      [](const WeldResult& weld, const TensionResult& welded) {
        return std::make_unique<TensionResult>(unweld_tension(weld, welded));
      },
      py::arg("weld"), py::arg("welded"),
      "A tension result of the welded mesh carried back to the original vertices (every array).");
  m.def(
      "weld_vertex_mask",
      [](const WeldResult& weld, py::handle mask) {
        const std::vector<Index> w = weld_vertex_mask(weld, index_vector(mask, "original_mask"));
        py::array_t<Index> a(static_cast<py::ssize_t>(w.size()));
        std::copy(w.begin(), w.end(), a.mutable_data());
        return a;
      },
      py::arg("weld"), py::arg("original_mask"),
      "A vertex mask of the original mesh expressed on the welded vertices.");
}

}  // namespace furrow::python
