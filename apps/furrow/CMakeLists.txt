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
  procedural_command.cpp)
target_link_libraries(furrow PRIVATE furrow_core furrow_geometry furrow_io furrow_render furrow_texture furrow_eval furrow_detect furrow_model CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(furrow PRIVATE FURROW_DEFAULT_SHARED_DIR="${FURROW_SHARED_DIR}" FURROW_VERSION="${PROJECT_VERSION}")
furrow_target_defaults(furrow)
