// Per-frame wrinkle synthesis and the fixture maps (include/furrow/texture/wrinkle_synthesis.h, fixtures.h).
#include "numpy_support.h"

#include <furrow/texture/fixtures.h>
#include <furrow/texture/wrinkle_synthesis.h>

#include <pybind11/stl.h>

#include <memory>

namespace furrow::python {
namespace {

bool same_shape(const ImageF& a, const ImageF& b) {
  return a.width == b.width && a.height == b.height && a.channels == b.channels;
}

// `out` must be fresh or already shaped by this synthesizer: a reshape would free buffers that
// earlier views of `out` point to.
void check_reusable(const WrinkleFrame& out, const WrinkleSynthesizer& s) {
  if (out.albedo.empty() && out.displacement.empty() && out.w_compress.empty()) return;
  const ImageF& n = s.albedo_neutral_linear();
  const bool ok = same_shape(out.albedo, n) && out.w_compress.width == n.width && out.w_compress.height == n.height &&
                  out.displacement.width == s.displacement_texels().width() &&
                  out.displacement.height == s.displacement_texels().height() &&
                  out.tension.vertex_count() == s.tension().vertex_count();
  if (!ok) {
    throw InvalidInput("out: the frame was made by a synthesizer of other sizes (pass a fresh WrinkleFrame() "
                       "or one from the same synthesizer)");
  }
}

}  // namespace

void bind_wrinkle_synthesis(py::module_& m) {
  py::enum_<Ablation>(m, "Ablation", "Which maps the wrinkles change (the paper's ablations).")
      .value("none", Ablation::none)
      .value("albedo", Ablation::albedo)
      .value("displacement", Ablation::displacement)
      .value("full", Ablation::full);
  m.def("parse_ablation", &parse_ablation, py::arg("name"),
        "Parses 'none', 'albedo', 'displacement', 'full'. \\throws ValueError listing them.");
  m.def("ablation_name", &ablation_name, py::arg("a"));

  py::class_<WrinkleMaps>(m, "WrinkleMaps",
                          "An identity's six maps in its UV layout (ImageF each). Albedo maps: H x W x 3 (or 4), "
                          "sRGB or linear (converted to linear once, at construction of a WrinkleSynthesizer). "
                          "Displacement maps: H' x W' x 1 data, signed heights with mid-level 0. Reading a field "
                          "gives the ImageF inside (its pixels a view); assigning copies an ImageF in.")
      .def(py::init<>())
      .def(py::init([](ImageF an, ImageF ac, ImageF ae, ImageF dn, ImageF dc, ImageF de) {
             return WrinkleMaps{std::move(an), std::move(ac), std::move(ae), std::move(dn), std::move(dc), std::move(de)};
           }),
           py::arg("albedo_neutral"), py::arg("albedo_compressed"), py::arg("albedo_expanded"),
           py::arg("displacement_neutral"), py::arg("displacement_compressed"), py::arg("displacement_expanded"))
      .def_readwrite("albedo_neutral", &WrinkleMaps::albedo_neutral)
      .def_readwrite("albedo_compressed", &WrinkleMaps::albedo_compressed)
      .def_readwrite("albedo_expanded", &WrinkleMaps::albedo_expanded)
      .def_readwrite("displacement_neutral", &WrinkleMaps::displacement_neutral)
      .def_readwrite("displacement_compressed", &WrinkleMaps::displacement_compressed)
      .def_readwrite("displacement_expanded", &WrinkleMaps::displacement_expanded);
  m.def("validate", py::overload_cast<const WrinkleMaps&>(&validate), py::arg("maps"),
        "Checks sizes, channel counts, colour spaces and finiteness. \\throws ValueError naming the map.");

  py::class_<SynthesisOptions>(m, "SynthesisOptions")
      .def(py::init([](const TensionOptions& tension, const TexelMapOptions& texels) {
             return SynthesisOptions{tension, texels};
           }),
           py::arg("tension") = TensionOptions{}, py::arg("texels") = TexelMapOptions{})
      .def_readwrite("tension", &SynthesisOptions::tension,
                     "the same parameters as the maps were built with (SPEC section 4)")
      .def_readwrite("texels", &SynthesisOptions::texels, "gutter and the faces that own the UV tile");

  py::class_<WrinkleFrame>(m, "WrinkleFrame",
                           "One frame's textures, all in the identity's UV layout. The fields are the C++ objects "
                           "themselves (no copy; numpy.asarray(frame.albedo) is a view).")
      .def(py::init<>())
      .def_readonly("albedo", &WrinkleFrame::albedo, "H x W x C, linear")
      .def_readonly("displacement", &WrinkleFrame::displacement, "H' x W' x 1, data")
      .def_readonly("w_compress", &WrinkleFrame::w_compress, "H x W x 1, data, in [0, 1], at the albedo's resolution")
      .def_readonly("w_expand", &WrinkleFrame::w_expand, "H x W x 1, data, in [0, 1]; never both non-zero with w_compress")
      .def_readonly("tension", &WrinkleFrame::tension);

  py::class_<WrinkleSynthesizer>(
      m, "WrinkleSynthesizer",
      "Built once per identity and topology (texel maps, linear albedo, map differences); then each frame costs one "
      "tension evaluation and one pass over the texels. synthesize() releases the GIL.")
      .def(py::init<const Mesh&, WrinkleMaps, const SynthesisOptions&>(), py::arg("neutral"), py::arg("maps"),
           py::arg("options") = SynthesisOptions{}, py::call_guard<py::gil_scoped_release>(),
           "`neutral` is the identity's rest mesh with its UV layout; `maps` are copied.\n"
           "\\throws ValueError on invalid maps, a mesh without UVs, or bad options.")
      .def(
          "synthesize",
          [](const WrinkleSynthesizer& s, py::handle expression, Ablation ablation, py::object out) {
            const auto positions = positions_view(expression, "expression", s.tension().vertex_count());
            if (out.is_none()) {
              auto frame = std::make_unique<WrinkleFrame>();
              {
                py::gil_scoped_release release;
                s.synthesize(positions, ablation, *frame);
              }
              return py::cast(std::move(frame));
            }
            WrinkleFrame& f = out.cast<WrinkleFrame&>();
            check_reusable(f, s);
            {
              py::gil_scoped_release release;
              s.synthesize(positions, ablation, f);
            }
            return out;
          },
          py::arg("expression"), py::arg("ablation") = Ablation::full, py::arg("out") = py::none(),
          "The frame of `expression`, a C-contiguous float32 (#V, 3) array read in place. With `out` (a "
          "WrinkleFrame from an earlier call, or fresh) its buffers are reused and it is returned.\n"
          "\\throws ValueError on another dtype or shape, a vertex-count mismatch or NaN.")
      .def("albedo_texels", &WrinkleSynthesizer::albedo_texels, py::return_value_policy::reference_internal)
      .def("displacement_texels", &WrinkleSynthesizer::displacement_texels,
           py::return_value_policy::reference_internal)
      .def("tension", &WrinkleSynthesizer::tension, py::return_value_policy::reference_internal)
      .def("albedo_neutral_linear", &WrinkleSynthesizer::albedo_neutral_linear,
           py::return_value_policy::reference_internal,
           "The neutral albedo in linear colour (what a frame with no tension returns).")
      .def("albedo_input_color_space", &WrinkleSynthesizer::albedo_input_color_space);

  m.def("make_fixture_maps", &make_fixture_maps, py::arg("width"), py::arg("height"), py::arg("seed") = 1,
        py::call_guard<py::gil_scoped_release>(),
        "TEST FIXTURES, not skin: generated wrinkle maps whose compressed and expanded versions differ visibly from "
        "the neutral. Deterministic for a seed.\n\\throws ValueError for a size outside [1, 32768].");
}

}  // namespace furrow::python
