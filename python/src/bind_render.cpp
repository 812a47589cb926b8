// Rendering with ground truth (include/furrow/render/face_render.h, path_tracer.h, camera.h,
// environment.h): FaceRenderer per identity, frames rendered from numpy positions.
#include "numpy_support.h"

#include <furrow/render/camera.h>
#include <furrow/render/environment.h>
#include <furrow/render/face_render.h>
#include <furrow/render/path_tracer.h>

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <memory>

namespace furrow::python {
namespace {

py::array points_array(const MatrixX2dR& p) {
  py::array_t<double> a({static_cast<py::ssize_t>(p.rows()), static_cast<py::ssize_t>(2)});
  std::copy(p.data(), p.data() + p.size(), a.mutable_data());
  return a;
}

py::array visible_array(const std::vector<std::uint8_t>& v) {
  py::array_t<bool> a(static_cast<py::ssize_t>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) a.mutable_data()[i] = v[i] != 0;
  return a;
}

}  // namespace

void bind_render(py::module_& m) {
  py::class_<Camera>(m, "Camera",
                     "A pinhole camera, OpenCV conventions: camera x right, y down, z forward; pixel (i, j) covers "
                     "[i, i+1) x [j, j+1) (docs/render.md).")
      .def(py::init<>())
      .def_readwrite("width", &Camera::width)
      .def_readwrite("height", &Camera::height)
      .def_readwrite("fx", &Camera::fx)
      .def_readwrite("fy", &Camera::fy)
      .def_readwrite("cx", &Camera::cx)
      .def_readwrite("cy", &Camera::cy)
      .def_readwrite("rotation", &Camera::rotation, "R of world-to-camera (3, 3)")
      .def_readwrite("translation", &Camera::translation, "t of world-to-camera (3,)")
      .def("intrinsics", &Camera::intrinsics, "K (3, 3)")
      .def("world_to_camera", &Camera::world_to_camera, "[R t; 0 1] (4, 4)")
      .def("center", &Camera::center)
      .def("project", &Camera::project, py::arg("world"), "(u, v, z) of a world point");
  m.def("look_at_camera", &look_at_camera, py::arg("eye"), py::arg("target"), py::arg("up"), py::arg("width"),
        py::arg("height"), py::arg("fov_x_deg"),
        "A camera at `eye` looking at `target`, `up` up in the image, horizontal field of view in degrees.");

  py::class_<Environment>(m, "Environment",
                          "HDR equirectangular environment light, importance sampled (docs/render.md#light-transport).")
      .def(py::init<const ImageF&, float, double>(), py::arg("map"), py::arg("strength") = 1.0f,
           py::arg("rotation_deg") = 0.0, py::call_guard<py::gil_scoped_release>(),
           "`map`: an ImageF (H, W, 3|4), scene-linear RGB (read_image_float(...).image, colour space set to linear).")
      .def_static("constant", &Environment::constant, py::arg("radiance"), "The same radiance in every direction")
      .def("eval", &Environment::eval, py::arg("direction"))
      .def("pdf", &Environment::pdf, py::arg("direction"));

  py::class_<RenderOptions>(m, "RenderOptions")
      .def(py::init<>())
      .def_readwrite("min_samples", &RenderOptions::min_samples)
      .def_readwrite("max_samples", &RenderOptions::max_samples)
      .def_readwrite("noise_target", &RenderOptions::noise_target)
      .def_readwrite("max_bounces", &RenderOptions::max_bounces)
      .def_readwrite("seed", &RenderOptions::seed)
      .def_readwrite("transparent_background", &RenderOptions::transparent_background);

  py::class_<FaceView>(m, "FaceView", "One frame's view: head rotation, ablation, image size, field of view, fill.")
      .def(py::init<>())
      .def_readwrite("head_rotation", &FaceView::head_rotation)
      .def_readwrite("ablation", &FaceView::ablation)
      .def_readwrite("tension", &FaceView::tension,
                     "This frame's TensionOptions, or None for the renderer's (normally the identity's recorded ones)")
      .def_readwrite("width", &FaceView::width)
      .def_readwrite("height", &FaceView::height)
      .def_readwrite("fov_x_deg", &FaceView::fov_x_deg)
      .def_readwrite("fill", &FaceView::fill)
      .def_readwrite("eyes", &FaceView::eyes, "This frame's EyeTextureParameters, or None (the renderer's)");

  py::class_<EyeTextureParameters>(m, "EyeTextureParameters",
                                   "The irises' and scleras' procedural texture (texture/eye_texture.h, docs/render.md#eyes)")
      .def(py::init<>())
      .def_readwrite("iris_melanin", &EyeTextureParameters::iris_melanin, "0 (blue) to 1 (dark brown)")
      .def_readwrite("pupil", &EyeTextureParameters::pupil, "pupil radius over the iris radius, 0.1 to 0.7")
      .def_readwrite("iris_angle_deg", &EyeTextureParameters::iris_angle_deg)
      .def_readwrite("central_pigment", &EyeTextureParameters::central_pigment)
      .def_readwrite("limbal_ring", &EyeTextureParameters::limbal_ring)
      .def_readwrite("sclera_tint", &EyeTextureParameters::sclera_tint)
      .def_readwrite("vessels", &EyeTextureParameters::vessels)
      .def_readwrite("seed", &EyeTextureParameters::seed);

  py::class_<MesoOptions>(m, "MesoOptions", "Meso detail from the albedo, in the bump (texture/meso.h, docs/texture.md#meso)")
      .def(py::init<>())
      .def_readwrite("enabled", &MesoOptions::enabled)
      .def_readwrite("sigma_mm", &MesoOptions::sigma_mm)
      .def_readwrite("depth_mm", &MesoOptions::depth_mm)
      .def_readwrite("units_per_mm", &MesoOptions::units_per_mm);

  py::class_<StrandMaterial>(m, "StrandMaterial", "A hair fibre material: Chiang et al.'s BSDF with melanin (docs/hair.md)")
      .def(py::init<>())
      .def_readwrite("name", &StrandMaterial::name)
      .def_readwrite("eumelanin", &StrandMaterial::eumelanin, "0 white, about 0.3 blond, 1.3 brown, 8 black")
      .def_readwrite("pheomelanin", &StrandMaterial::pheomelanin)
      .def_readwrite("roughness", &StrandMaterial::roughness, "longitudinal roughness beta_m")
      .def_readwrite("radial_roughness", &StrandMaterial::radial_roughness, "azimuthal roughness beta_n")
      .def_readwrite("offset_deg", &StrandMaterial::offset_deg, "cuticle tilt")
      .def_readwrite("ior", &StrandMaterial::ior)
      .def_readwrite("ground_truth", &StrandMaterial::ground_truth,
                     "in the segmentation, normals, depth and landmark visibility (scalp hair)");

  py::class_<ScalpHairOptions>(m, "ScalpHairOptions", "Short scalp hair lying along the head (render/groom.h)")
      .def(py::init<>())
      .def_readwrite("enabled", &ScalpHairOptions::enabled)
      .def_readwrite("strands", &ScalpHairOptions::strands)
      .def_readwrite("length_mm", &ScalpHairOptions::length_mm)
      .def_readwrite("volume_mm", &ScalpHairOptions::volume_mm)
      .def_readwrite("gravity", &ScalpHairOptions::gravity)
      .def_readwrite("direction_jitter_deg", &ScalpHairOptions::direction_jitter_deg)
      .def_readwrite("wave", &ScalpHairOptions::wave)
      .def_readwrite("root_radius_mm", &ScalpHairOptions::root_radius_mm)
      .def_readwrite("tip_radius_mm", &ScalpHairOptions::tip_radius_mm)
      .def_readwrite("material", &ScalpHairOptions::material);

  py::class_<BeardOptions>(m, "BeardOptions", "A beard or stubble on the beard area (render/groom.h; off by default)")
      .def(py::init<>())
      .def_readwrite("enabled", &BeardOptions::enabled)
      .def_readwrite("density_per_mm2", &BeardOptions::density_per_mm2)
      .def_readwrite("length_mm", &BeardOptions::length_mm)
      .def_readwrite("elevation_deg", &BeardOptions::elevation_deg)
      .def_readwrite("root_radius_mm", &BeardOptions::root_radius_mm)
      .def_readwrite("tip_radius_mm", &BeardOptions::tip_radius_mm)
      .def_readwrite("material", &BeardOptions::material);

  py::class_<GroomOptions>(m, "GroomOptions",
                           "Generated scalp hair, eyelashes and eyebrows (render/groom.h, docs/hair.md); the lashes' and "
                           "brows' own settings are the C++ defaults, their melanin and switches are here")
      .def(py::init<>())
      .def_readwrite("scalp", &GroomOptions::scalp)
      .def_readwrite("beard", &GroomOptions::beard)
      .def_property(
          "lashes", [](const GroomOptions& o) { return o.lashes.enabled; },
          [](GroomOptions& o, bool on) { o.lashes.enabled = on; })
      .def_property(
          "brows", [](const GroomOptions& o) { return o.brows.enabled; }, [](GroomOptions& o, bool on) { o.brows.enabled = on; })
      .def_property(
          "lash_eumelanin", [](const GroomOptions& o) { return o.lashes.material.eumelanin; },
          [](GroomOptions& o, double e) { o.lashes.material.eumelanin = e; })
      .def_property(
          "brow_eumelanin", [](const GroomOptions& o) { return o.brows.material.eumelanin; },
          [](GroomOptions& o, double e) { o.brows.material.eumelanin = e; })
      .def_readwrite("length_jitter", &GroomOptions::length_jitter)
      .def_readwrite("melanin_variation", &GroomOptions::melanin_variation)
      .def_readwrite("segments", &GroomOptions::segments)
      .def_readwrite("seed", &GroomOptions::seed);

  py::class_<FaceRendererOptions>(m, "FaceRendererOptions")
      .def(py::init<>())
      .def_readwrite("subdivision_level", &FaceRendererOptions::subdivision_level, "-1 = from the displacement map")
      .def_readwrite("max_auto_level", &FaceRendererOptions::max_auto_level)
      .def_readwrite("bump", &FaceRendererOptions::bump,
                     "also shade the displacement by bump (on by default; furrow render --no-bump; docs/render.md#bump)")
      .def_readwrite("pixels_per_edge", &FaceRendererOptions::pixels_per_edge,
                     "with the bump and the automatic level: a subdivided edge spans at most this many pixels "
                     "(0 = the texel density alone; docs/render.md#levels)")
      .def_readwrite("meso", &FaceRendererOptions::meso, "MesoOptions (off by default; shading only, with the bump)")
      .def_readwrite("hair", &FaceRendererOptions::hair,
                     "generated scalp hair, lashes and brows as strands (off by default; needs landmark_vertices)")
      .def_readwrite("groom", &FaceRendererOptions::groom, "GroomOptions of the hair")
      .def_readwrite("uv_materials", &FaceRendererOptions::uv_materials)
      .def_property(
          "eyes", [](const FaceRendererOptions& o) { return o.materials.eyes; },
          [](FaceRendererOptions& o, const EyeTextureParameters& e) {
            validate(e);
            o.materials.eyes = e;
          },
          "EyeTextureParameters of every frame (FaceView.eyes overrides it)")
      .def_readwrite("landmark_vertices", &FaceRendererOptions::landmark_vertices, "the 68 iBUG vertices, or empty")
      .def_property(
          "tension", [](const FaceRendererOptions& o) { return o.synthesis.tension; },
          [](FaceRendererOptions& o, const TensionOptions& t) { o.synthesis.tension = t; },
          "TensionOptions the frames are blended with: pass the identity's recorded ones (Identity.tension), "
          "as furrow render does");

  py::class_<FaceRenderer>(m, "FaceRenderer",
                           "One identity's frames from expression positions to an image with ground truth; built once "
                           "per identity (docs/render.md).")
      .def(py::init<const Mesh&, WrinkleMaps, const FaceRendererOptions&>(), py::arg("neutral"), py::arg("maps"),
           py::arg("options") = FaceRendererOptions{}, py::call_guard<py::gil_scoped_release>())
      .def("subdivision_level", &FaceRenderer::subdivision_level)
      .def(
          "render",
          [](const FaceRenderer& r, py::handle positions, const Environment& env, const FaceView& view,
             const RenderOptions& options) {
            const auto p = positions_view(positions, "positions", r.neutral().vertex_count());
            auto face = std::make_unique<RenderedFace>();
            Camera camera;
            int level = 0;
            double edge_pixels = 0;
            {
              py::gil_scoped_release release;
              const PreparedFace prepared = r.prepare(p, view);
              camera = prepared.camera;
              level = prepared.subdivision_level;
              edge_pixels = prepared.edge_pixels;
              *face = r.render(prepared, env, options);
            }
            py::dict out;
            out["color"] = py::cast(std::move(face->image.color));
            out["normals"] = py::cast(std::move(face->image.normals));
            out["depth"] = py::cast(std::move(face->image.depth));
            out["segmentation"] = py::cast(std::move(face->image.segmentation));
            out["samples"] = py::cast(std::move(face->image.samples));
            out["landmarks"] = points_array(face->landmarks.pixels);
            out["landmarks_visible"] = visible_array(face->landmarks.visible);
            out["dense"] = points_array(face->dense.pixels);
            out["dense_visible"] = visible_array(face->dense.visible);
            out["camera"] = camera;
            out["subdivision_level"] = level;
            out["edge_pixels"] = edge_pixels;
            out["mean_samples"] = face->image.mean_samples;
            out["nonfinite_samples"] = face->image.nonfinite_samples;
            out["pixel_faces"] = py::array_t<Index>({static_cast<py::ssize_t>(face->image.color.height),
                                                     static_cast<py::ssize_t>(face->image.color.width)},
                                                    face->pixel_faces.data());
            return out;
          },
          py::arg("positions"), py::arg("environment"), py::arg("view") = FaceView{}, py::arg("options") = RenderOptions{},
          "Renders the frame with expression `positions` (C-contiguous float32 (#V, 3), read in place). Returns a "
          "dict: color (ImageF H x W x 4, linear RGBA), normals, depth, segmentation (Image8), samples, landmarks "
          "(N, 2) and landmarks_visible (68 iBUG then right and left pupil), dense and dense_visible (every vertex), "
          "camera, subdivision_level (this frame's; with the bump it follows the image), edge_pixels, mean_samples, nonfinite_samples, pixel_faces (H, W: the base face each pixel centre's ray hits, -1 none). "
          "Releases the GIL.");

  m.def("segment_class_name", [](int c) { return segment_class_name(static_cast<SegmentClass>(c)); }, py::arg("value"),
        "Name of a segmentation class value (Face Synthetics numbering)");
}

}  // namespace furrow::python
