// Fitting scans (include/furrow/fit/fit_scan.h, expression_fit.h): a neutral scan into the model's
// topology, and its identity's expression scans with the identity held.
#include "numpy_support.h"

#include <furrow/fit/expression_fit.h>
#include <furrow/fit/fit_scan.h>
#include <furrow/fit/scan_landmarks.h>

#include <pybind11/stl.h>

#include <algorithm>

namespace furrow::python {
namespace {

py::dict stats_dict(const DistanceStats& s) {
  py::dict d;
  d["mean"] = s.mean;
  d["p95"] = s.p95;
  d["max"] = s.max;
  d["count"] = s.count;
  return d;
}

py::array_t<float> float_vector(const VectorXf& v) {
  py::array_t<float> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.data(), v.data() + v.size(), a.mutable_data());
  return a;
}

py::array_t<double> double_rows(const MatrixX3dR& m) {
  py::array_t<double> a({static_cast<py::ssize_t>(m.rows()), py::ssize_t(3)});
  std::copy(m.data(), m.data() + m.size(), a.mutable_data());
  return a;
}

// {"scale": float, "rotation": float64 (3, 3), "translation": float64 (3,)}: model = scale R scan + t.
py::dict similarity_dict(const Similarity& s) {
  py::array_t<double> r({py::ssize_t(3), py::ssize_t(3)}), t(py::ssize_t(3));
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) r.mutable_at(i, k) = s.rotation(i, k);
    t.mutable_at(i) = s.translation[i];
  }
  py::dict d;
  d["scale"] = s.scale;
  d["rotation"] = r;
  d["translation"] = t;
  return d;
}

// An (N, 3) array of any float dtype as double rows.
MatrixX3dR landmark_rows(py::handle obj, const std::string& what) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() != 2 || a.shape(1) != 3) {
    throw InvalidInput(what + ": expected a float array of shape (N, 3), got " + describe(obj));
  }
  MatrixX3dR m(a.shape(0), 3);
  std::copy(a.data(), a.data() + a.size(), m.data());
  return m;
}

}  // namespace

void bind_fit(py::module_& m) {
  m.def(
      "parse_scan_landmarks",
      [](const std::string& text, const std::string& name) { return double_rows(parse_scan_landmarks(text, name)); },
      py::arg("text"), py::arg("name") = "landmarks",
      "A scan's 3D landmarks from menpo LJSON or a JSON list of [x, y, z] (iBUG order): float64 (L, 3).");

  py::class_<FitResult>(m, "FitResult", "A scan fitted into a face model's topology (docs/fitting.md). Arrays are copies.")
      .def_property_readonly("positions", [](const FitResult& r) { return owned_positions(r.positions); },
                             "float32 (#V, 3): the fitted template, model frame and units")
      .def_property_readonly("identity_positions", [](const FitResult& r) { return owned_positions(r.identity_positions); })
      .def_property_readonly("identity", [](const FitResult& r) { return float_vector(r.identity); })
      .def_property_readonly("scan_to_model", [](const FitResult& r) { return similarity_dict(r.scan_to_model); })
      .def_readonly("scan", &FitResult::scan, "the scan welded by position, in the model frame")
      .def_property_readonly("scan_landmarks", [](const FitResult& r) { return double_rows(r.scan_landmarks); })
      .def_property_readonly("distance_before", [](const FitResult& r) { return stats_dict(r.distance_before); })
      .def_property_readonly("distance_after", [](const FitResult& r) { return stats_dict(r.distance_after); })
      .def_property_readonly("landmarks_after", [](const FitResult& r) { return stats_dict(r.landmarks_after); });

  m.def(
      "fit_scan",
      [](const FaceModel& model, py::handle landmark_vertices, const Mesh& scan, py::handle scan_landmarks,
         std::vector<double> stiffness, int iterations_per_step, int identity_iterations, bool nonrigid) {
        const std::vector<Index> lv = index_vector(landmark_vertices, "landmark_vertices");
        const MatrixX3dR lm = landmark_rows(scan_landmarks, "scan_landmarks");
        FitOptions o;
        if (!stiffness.empty()) o.icp.stiffness = std::move(stiffness);
        o.icp.iterations_per_step = iterations_per_step;
        o.identity_iterations = identity_iterations;
        o.nonrigid = nonrigid;
        py::gil_scoped_release release;
        return fit_scan(model, lv, scan, lm, o);
      },
      py::arg("model"), py::arg("landmark_vertices"), py::arg("scan"), py::arg("scan_landmarks"),
      py::arg("stiffness") = std::vector<double>{}, py::arg("iterations_per_step") = NonrigidIcpOptions{}.iterations_per_step,
      py::arg("identity_iterations") = FitOptions{}.identity_iterations, py::arg("nonrigid") = true,
      "Fits a scan (any mesh; its landmarks (L, 3) in the scan's frame, one per model vertex in landmark_vertices) into the "
      "model's topology: landmark similarity, identity fit, non-rigid ICP (FitOptions' defaults; stiffness empty = "
      "50, 20, 10, 5, 2.5, 1.5). Returns a FitResult. \\throws ValueError naming the bad input.");

  py::class_<ExpressionFitOptions>(m, "ExpressionFitOptions",
                                   "Settings of fit_expression_scan (docs/fitting.md#expressions); the defaults are C++'s.")
      .def(py::init<>())
      .def_readwrite("fit_materials", &ExpressionFitOptions::fit_materials)
      .def_readwrite("rigid_materials", &ExpressionFitOptions::rigid_materials)
      .def_readwrite("expressions", &ExpressionFitOptions::expressions, "shapes fitted; empty = all but gaze (eyeLook*)")
      .def_readwrite("scale", &ExpressionFitOptions::scale, "scan-to-model scale of the neutral fit; 0 = estimate")
      .def_readwrite("iterations", &ExpressionFitOptions::iterations)
      .def_readwrite("landmark_iterations", &ExpressionFitOptions::landmark_iterations)
      .def_readwrite("landmark_weight", &ExpressionFitOptions::landmark_weight)
      .def_readwrite("contour_landmark_weight", &ExpressionFitOptions::contour_landmark_weight)
      .def_readwrite("regularization", &ExpressionFitOptions::regularization)
      .def_readwrite("max_distance", &ExpressionFitOptions::max_distance)
      .def_readwrite("max_normal_angle_deg", &ExpressionFitOptions::max_normal_angle_deg)
      .def_readwrite("robust_scale", &ExpressionFitOptions::robust_scale)
      .def_readwrite("residual", &ExpressionFitOptions::residual)
      .def_readwrite("residual_iterations", &ExpressionFitOptions::residual_iterations)
      .def_readwrite("residual_smoothness", &ExpressionFitOptions::residual_smoothness)
      .def_readwrite("neutral_smoothness", &ExpressionFitOptions::neutral_smoothness)
      .def_readwrite("max_residual", &ExpressionFitOptions::max_residual)
      .def_property(
          "neutral_offsets", [](const ExpressionFitOptions& o) { return float_vector(o.neutral_offsets); },
          [](ExpressionFitOptions& o, py::handle v) {
            const auto rows = float_rows_view(v, "neutral_offsets");
            if (rows.cols() != 1) throw InvalidInput("neutral_offsets: expected a float32 array of shape (#V,)");
            o.neutral_offsets = Eigen::Map<const VectorXf>(rows.data(), rows.rows());
          },
          "float32 (#V,): neutral_scan_offsets(); empty = none")
      .def_property(
          "neutral_scan_landmarks", [](const ExpressionFitOptions& o) { return double_rows(o.neutral_scan_landmarks); },
          [](ExpressionFitOptions& o, py::handle v) { o.neutral_scan_landmarks = landmark_rows(v, "neutral_scan_landmarks"); },
          "(L, 3): the neutral scan's landmarks in the model frame (FitResult.scan_landmarks); empty = none");

  py::class_<ExpressionFitResult>(m, "ExpressionFitResult", "An expression scan fitted with the identity held. Arrays are copies.")
      .def_property_readonly("positions", [](const ExpressionFitResult& r) { return owned_positions(r.positions); })
      .def_property_readonly("coefficient_positions", [](const ExpressionFitResult& r) { return owned_positions(r.coefficient_positions); })
      .def_property_readonly("expression", [](const ExpressionFitResult& r) { return float_vector(r.expression); },
                             "float32 (#expressions,): the fitted weights in [0, 1]")
      .def_property_readonly("scan_to_model", [](const ExpressionFitResult& r) { return similarity_dict(r.scan_to_model); })
      .def_readonly("scan", &ExpressionFitResult::scan)
      .def_property_readonly("scan_landmarks", [](const ExpressionFitResult& r) { return double_rows(r.scan_landmarks); })
      .def_property_readonly("distance_neutral", [](const ExpressionFitResult& r) { return stats_dict(r.distance_neutral); })
      .def_property_readonly("distance_coefficients", [](const ExpressionFitResult& r) { return stats_dict(r.distance_coefficients); })
      .def_property_readonly("distance_after", [](const ExpressionFitResult& r) { return stats_dict(r.distance_after); })
      .def_property_readonly("landmarks_after", [](const ExpressionFitResult& r) { return stats_dict(r.landmarks_after); })
      .def_property_readonly("residual", [](const ExpressionFitResult& r) { return stats_dict(r.residual); })
      .def_property_readonly("tension_sensitivity", [](const ExpressionFitResult& r) { return stats_dict(r.tension_sensitivity); })
      .def_readonly("correspondences", &ExpressionFitResult::correspondences);

  m.def(
      "fit_expression_scan",
      [](const FaceModel& model, py::handle neutral, py::handle landmark_vertices, const Mesh& scan, py::handle scan_landmarks,
         const ExpressionFitOptions& options) {
        const auto n = positions_view(neutral, "neutral", model.vertex_count());
        const std::vector<Index> lv = index_vector(landmark_vertices, "landmark_vertices");
        const MatrixX3dR lm = landmark_rows(scan_landmarks, "scan_landmarks");
        py::gil_scoped_release release;
        return fit_expression_scan(model, n, lv, scan, lm, options);
      },
      py::arg("model"), py::arg("neutral"), py::arg("landmark_vertices"), py::arg("scan"), py::arg("scan_landmarks"),
      py::arg("options") = ExpressionFitOptions{},
      "Fits an expression scan of the identity whose fitted neutral is `neutral` (float32 (#V, 3), the model's topology): "
      "expression weights and pose, then a residual along the normals (docs/fitting.md#expressions). Returns an "
      "ExpressionFitResult. \\throws ValueError naming the bad input.");
  m.def(
      "neutral_scan_offsets",
      [](const FaceModel& model, const FitResult& neutral_fit, const ExpressionFitOptions& options) {
        VectorXf offsets;
        {
          py::gil_scoped_release release;
          offsets = neutral_scan_offsets(model, neutral_fit, options);
        }
        return float_vector(offsets);
      },
      py::arg("model"), py::arg("neutral_fit"), py::arg("options") = ExpressionFitOptions{},
      "float32 (#V,): the neutral fit's own residual against its scan along the normals, for "
      "ExpressionFitOptions.neutral_offsets.");
}

}  // namespace furrow::python
