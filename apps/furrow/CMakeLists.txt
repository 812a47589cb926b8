add_executable(furrow
  main.cpp
  common.cpp
  tension_command.cpp
  viz_command.cpp
  demo_command.cpp
  texture_commands.cpp
  eval_command.cpp
  detect_command.cpp
  model_command.cpp
  clean_command.cpp
  maps_commands.cpp
  procedural_command.cpp
  subdivide_command.cpp
  render_command.cpp
  fit_command.cpp
  build_identity_command.cpp
  dataset_command.cpp
  visibility_command.cpp)
target_link_libraries(furrow PRIVATE furrow_core furrow_geometry furrow_io furrow_render furrow_texture furrow_eval furrow_detect furrow_model furrow_fit furrow_dataset CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(furrow PRIVATE FURROW_DEFAULT_SHARED_DIR="${FURROW_SHARED_DIR}" FURROW_VERSION="${PROJECT_VERSION}")
furrow_target_defaults(furrow)
# The Blender scene script `furrow export-blender` writes, embedded as a string.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/blender_scene.py FURROW_BLENDER_SCENE_PY)
configure_file(blender_scene.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/blender_scene.h @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS blender_scene.py)
target_include_directories(furrow PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
