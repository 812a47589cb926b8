# core: mesh, image, errors (Eigen only)
add_library(furrow_core
  core/error.cpp
  core/color.cpp
  core/mesh.cpp
  core/strands.cpp
  core/atomic_file.cpp)
target_include_directories(furrow_core PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(furrow_core PUBLIC Eigen3::Eigen)
furrow_target_defaults(furrow_core)

# geometry: topology, tension, welding, primitives, subdivision, displacement
add_library(furrow_geometry
  geometry/topology.cpp
  geometry/normals.cpp
  geometry/tension.cpp
  geometry/tension_calibration.cpp
  geometry/face_regions.cpp
  geometry/eyelid_collision.cpp
  geometry/weld.cpp
  geometry/primitives.cpp
  geometry/strain.cpp
  geometry/subdivision.cpp
  geometry/displacement.cpp)
target_link_libraries(furrow_geometry PUBLIC furrow_core PRIVATE TBB::tbb)
# subdivision: Catmull-Clark with face-varying UVs (OpenSubdiv's Far layer, private to geometry)
target_link_libraries(furrow_geometry PRIVATE OpenSubdiv::osdCPU)
furrow_target_defaults(furrow_geometry)
# sqrt without errno, and comparisons that may not trap, let the compiler issue packed sqrtpd and
# branch-free blends; the results are the same IEEE values (furrow never reads FP exception flags).
set_source_files_properties(geometry/tension.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")

# texture: texel maps, baking, per-frame wrinkle synthesis
add_library(furrow_texture
  texture/texel_map.cpp
  texture/wrinkle_synthesis.cpp
  texture/wrinkle_map_builder.cpp
  texture/graft.cpp
  texture/fixtures.cpp
  texture/clean.cpp
  texture/furrows.cpp
  texture/procedural_maps.cpp
  texture/skin_tone.cpp
  texture/meso.cpp
  texture/eye_texture.cpp)
target_link_libraries(furrow_texture PUBLIC furrow_core furrow_geometry PRIVATE TBB::tbb)
# clean: Zivkovic's MOG2 background subtraction and morphology (OpenCV, private to the texture layer)
target_link_libraries(furrow_texture PRIVATE opencv_core opencv_imgproc opencv_video)
furrow_target_defaults(furrow_texture)
set_source_files_properties(texture/wrinkle_synthesis.cpp texture/wrinkle_map_builder.cpp texture/furrows.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")

# render: preview rasteriser for pictures of per-vertex fields; the Embree path tracer of training images
add_library(furrow_render
  render/preview.cpp
  render/contact_sheet.cpp
  render/camera.cpp
  render/environment.cpp
  render/path_tracer.cpp
  render/hair_bsdf.cpp
  render/face_scene.cpp
  render/groom.cpp
  render/face_render.cpp
  render/wrinkle_visibility.cpp)
target_link_libraries(furrow_render PUBLIC furrow_core furrow_geometry furrow_texture furrow_eval PRIVATE TBB::tbb embree)
furrow_target_defaults(furrow_render)

# model: blendshape face models, priors and sampling (core only; file loading is in io)
add_library(furrow_model
  model/face_model.cpp
  model/sampling.cpp)
target_link_libraries(furrow_model PUBLIC furrow_core PRIVATE TBB::tbb)
furrow_target_defaults(furrow_model)
# No FMA contraction: every ISA variant of the kernels rounds alike, so results are the same bytes.
set_source_files_properties(model/face_model.cpp model/sampling.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-fno-math-errno")

# io: the only layer that links file-format libraries
add_library(furrow_io
  io/obj.cpp
  io/mesh_io.cpp
  io/gltf.cpp
  io/ply.cpp
  io/image_io.cpp
  io/png_codec.cpp
  io/jpeg_codec.cpp
  io/tiff_codec.cpp
  io/exr_codec.cpp
  io/rgbe_pnm_codec.cpp
  io/vertex_mask.cpp
  io/tension_csv.cpp
  io/identity.cpp
  io/expression_set.cpp
  io/face_model_io.cpp
  io/npy.cpp
  io/output_dir.cpp)
target_link_libraries(furrow_io PUBLIC furrow_core furrow_geometry furrow_texture furrow_model
  PRIVATE TinyGLTF::TinyGLTF PNG::PNG JPEG::JPEG TIFF::TIFF OpenEXR::OpenEXR nlohmann_json::nlohmann_json TBB::tbb)
furrow_target_defaults(furrow_io)

# eval: landmark and surface-normal metrics, their file readers and the CED plot (core only)
add_library(furrow_eval
  eval/landmarks.cpp
  eval/metrics.cpp
  eval/evaluation.cpp
  eval/normals.cpp
  eval/ced_plot.cpp
  eval/wrinkle_visibility.cpp
  eval/detail/text.cpp)
target_link_libraries(furrow_eval PUBLIC furrow_core Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json)
furrow_target_defaults(furrow_eval)

# detect: dlib's face detector and 68-point shape predictor (the only target that links dlib)
add_library(furrow_detect
  detect/face_landmarks.cpp)
target_link_libraries(furrow_detect PUBLIC furrow_core PRIVATE dlib::dlib)
target_compile_definitions(furrow_detect PRIVATE
  FURROW_DLIB_SHAPE_PREDICTOR="${FURROW_DLIB_SHAPE_PREDICTOR}")
furrow_target_defaults(furrow_detect)

# fit: scan fitting into a model's topology (landmark similarity, identity fit, non-rigid ICP,
# texture transfer); Embree for closest points and ray casts, dlib (through detect) for landmarks
add_library(furrow_fit
  fit/surface_query.cpp
  fit/rigid_alignment.cpp
  fit/nonrigid_icp.cpp
  fit/texture_transfer.cpp
  fit/scan_landmarks.cpp
  fit/fit_scan.cpp
  fit/expression_fit.cpp
  fit/synthetic_scan.cpp)
target_link_libraries(furrow_fit PUBLIC furrow_core furrow_geometry furrow_texture furrow_model
  PRIVATE embree TBB::tbb furrow_detect nlohmann_json::nlohmann_json)
furrow_target_defaults(furrow_fit)

# dataset: configs, sample drawing, sharded resumable generation, checks (docs/dataset.md)
# (the config reader alone, core only, for the fuzzer)
add_library(furrow_dataset_config dataset/dataset_config.cpp)
target_link_libraries(furrow_dataset_config PUBLIC furrow_core PRIVATE nlohmann_json::nlohmann_json)
furrow_target_defaults(furrow_dataset_config)
add_library(furrow_dataset
  dataset/dataset.cpp
  dataset/check.cpp
  dataset/outputs.cpp)
target_link_libraries(furrow_dataset PUBLIC furrow_dataset_config furrow_core furrow_model furrow_texture
  PRIVATE furrow_render furrow_io furrow_geometry nlohmann_json::nlohmann_json TBB::tbb)
furrow_target_defaults(furrow_dataset)
