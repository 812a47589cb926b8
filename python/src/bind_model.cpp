// Face models, their priors and sampling (include/furrow/model/face_model.h, sampling.h,
// include/furrow/io/face_model_io.h).
#include "numpy_support.h"

#include <furrow/io/face_model_io.h>
#include <furrow/model/face_model.h>
#include <furrow/model/sampling.h>

#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <memory>
#include <optional>

namespace furrow::python {
namespace {

using release = py::call_guard<py::gil_scoped_release>;

// Coefficients are small: any 1-D float sequence is copied into float32 (the model's type).
VectorXf coefficients(py::handle obj, const char* what, Index expected) {
  py::array_t<float, py::array::c_style | py::array::forcecast> a;
  try {
    a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(obj);
  } catch (const py::error_already_set&) {
  }
  if (!a || a.ndim() != 1) {
    throw InvalidInput(std::string(what) + ": expected a 1-D array of " + std::to_string(expected) +
                       " floats; found " + describe(obj));
  }
  VectorXf v(a.shape(0));
  std::copy(a.data(), a.data() + a.shape(0), v.data());
  return v;
}

py::array owned_vector(VectorXf v) {
  auto owned = std::make_unique<VectorXf>(std::move(v));
  float* data = owned->data();
  const py::ssize_t n = owned->size();
  py::capsule owner(owned.release(), [](void* p) { delete static_cast<VectorXf*>(p); });
  return view(data, {n}, owner, false);
}

}  // namespace

void bind_model(py::module_& m) {
  py::class_<FaceModel>(m, "FaceModel",
                        "A linear blendshape face model: V = mean + sum_i identity[i] * I_i + sum_j expression[j] * X_j "
                        "(docs/model.md). Read with read_face_model.")
      .def_property_readonly("mean", &FaceModel::mean, py::return_value_policy::reference_internal,
                             "The mean (neutral) mesh: topology, UVs and materials of every evaluated mesh")
      .def("vertex_count", &FaceModel::vertex_count)
      .def("identity_count", &FaceModel::identity_count)
      .def("expression_count", &FaceModel::expression_count)
      .def_property_readonly("identity_names", &FaceModel::identity_names)
      .def_property_readonly("expression_names", &FaceModel::expression_names)
      .def("find_expression", &FaceModel::find_expression, py::arg("name"),
           "Index of the expression called `name`; raises ValueError listing the model's names")
      .def(
          "evaluate",
          [](const FaceModel& model, py::handle identity, py::handle expression) {
            const VectorXf id = coefficients(identity, "identity", model.identity_count());
            const VectorXf ex = coefficients(expression, "expression", model.expression_count());
            MatrixX3fR out;
            {
              py::gil_scoped_release unlocked;
              out = model.evaluate(id, ex);
            }
            return owned_positions(std::move(out));
          },
          py::arg("identity"), py::arg("expression"),
          "Positions (#V, 3) float32 for identity coefficients (#identity modes) and expression weights "
          "(#expressions); any float sequence, copied. Raises ValueError on a count mismatch.")
      .def_readonly("source", &FaceModel::source)
      .def_readonly("unit", &FaceModel::unit);

  m.def(
      "read_face_model",
      [](const std::filesystem::path& path, const std::optional<std::filesystem::path>& identity_modes) {
        IctModelOptions o;
        if (identity_modes) o.identity_modes_file = *identity_modes;
        return read_face_model(path, o);
      },
      py::arg("path"), py::arg("identity_modes") = py::none(), release(),
      "An ICT-FaceKit folder, a Surrey Face Model (.bin or its folder), or a glTF with morph targets. "
      "identity_modes: for an ICT-FaceKit folder, a float32 .npy (modes, vertices, 3) of the identity modes' "
      "positions read instead of identityNNN.obj (ict-facekit/derived/identity_modes_100.npy holds all 100).");

  py::class_<HeadPose>(m, "HeadPose", "Head pose in degrees: R = Ry(yaw) Rx(pitch) Rz(roll), ICT axes")
      .def(py::init<>())
      .def_readwrite("yaw_deg", &HeadPose::yaw_deg)
      .def_readwrite("pitch_deg", &HeadPose::pitch_deg)
      .def_readwrite("roll_deg", &HeadPose::roll_deg);
  m.def("rotation_matrix", [](const HeadPose& p) {
    const Eigen::Matrix3d r = rotation_matrix(p);
    py::array_t<double> a({3, 3});
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) a.mutable_at(i, j) = r(i, j);
    }
    return a;
  }, py::arg("pose"), "The pose's 3 x 3 rotation (row-major)");

  py::class_<SamplingOptions>(m, "SamplingOptions", "The documented priors (docs/model.md); defaults as furrow sample")
      .def(py::init<>())
      .def_readwrite("sample_identity", &SamplingOptions::sample_identity)
      .def_readwrite("sample_expression", &SamplingOptions::sample_expression)
      .def_readwrite("sample_pose", &SamplingOptions::sample_pose);

  py::class_<FaceSample>(m, "FaceSample", "One drawn face: coefficients and pose")
      .def_readonly("seed", &FaceSample::seed)
      .def_readonly("index", &FaceSample::index)
      .def_property_readonly("identity", [](const FaceSample& s) { return owned_vector(s.identity); })
      .def_property_readonly("expression", [](const FaceSample& s) { return owned_vector(s.expression); })
      .def_readonly("pose", &FaceSample::pose);

  py::class_<FaceSampler>(m, "FaceSampler", "Draws faces for one model from its priors; sample i of a seed is the "
                                            "same on every run and machine")
      .def(py::init<const FaceModel&, const SamplingOptions&>(), py::arg("model"),
           py::arg("options") = SamplingOptions{})
      .def("sample", &FaceSampler::sample, py::arg("seed"), py::arg("index"), release());

  py::class_<WeightAnimation>(m, "WeightAnimation", "A captured sequence of blendshape weights")
      .def_readonly("source", &WeightAnimation::source)
      .def_readonly("names", &WeightAnimation::names)
      .def_readonly("times", &WeightAnimation::times)
      .def_property_readonly("weights", [](py::object self) {
        WeightAnimation& a = self.cast<WeightAnimation&>();
        return view(a.weights.data(), {a.weights.rows(), a.weights.cols()}, self, false);
      }, "(#frames, #targets) float32 view");
  m.def("read_weight_animation", &read_weight_animation, py::arg("path"), release(),
        "facecap-style JSON or a glTF's morph weight animation");
}

}  // namespace furrow::python
