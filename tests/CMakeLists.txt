find_package(GTest REQUIRED)
include(GoogleTest)

# Shared test support: fixtures built in code and the one helper that finds ../shared.
add_library(furrow_test_support STATIC support/test_data.cpp support/csv.cpp)
target_include_directories(furrow_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(furrow_test_support PUBLIC furrow_core GTest::gtest)
target_compile_definitions(furrow_test_support PUBLIC FURROW_TEST_SHARED_DIR="${FURROW_SHARED_DIR}"
                           PRIVATE FURROW_CLI_PATH="$<TARGET_FILE:furrow>")
furrow_target_defaults(furrow_test_support)

function(furrow_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE furrow_test_support furrow_core furrow_geometry furrow_io furrow_render
                        GTest::gtest_main nlohmann_json::nlohmann_json TBB::tbb)
  furrow_target_defaults(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

furrow_add_test(core_tests core/mesh_test.cpp core/atomic_file_test.cpp core/color_test.cpp)
furrow_add_test(geometry_tests geometry/topology_test.cpp geometry/tension_test.cpp geometry/weld_test.cpp
                geometry/primitives_test.cpp geometry/strain_test.cpp)
furrow_add_test(io_tests io/obj_test.cpp io/gltf_test.cpp io/ply_test.cpp io/vertex_mask_test.cpp
                io/tension_csv_test.cpp io/image_io_test.cpp io/identity_test.cpp)
furrow_add_test(render_tests render/preview_test.cpp)
furrow_add_test(texture_tests texture/texel_map_test.cpp texture/wrinkle_synthesis_test.cpp texture/ict_synthesis_test.cpp
                texture/wrinkle_map_builder_test.cpp texture/graft_test.cpp texture/clean_test.cpp
                texture/furrows_test.cpp texture/ict_furrows_test.cpp)
target_link_libraries(texture_tests PRIVATE furrow_texture)
furrow_add_test(cli_tests apps/cli_tension_test.cpp apps/cli_bad_input_test.cpp apps/cli_viz_test.cpp
                apps/cli_texture_test.cpp)
add_dependencies(cli_tests furrow)
furrow_add_test(cli_maps_tests apps/cli_maps_test.cpp apps/cli_procedural_test.cpp)
add_dependencies(cli_maps_tests furrow)
furrow_add_test(cli_clean_tests apps/cli_clean_test.cpp)
add_dependencies(cli_clean_tests furrow)
furrow_add_test(eval_tests eval/landmarks_test.cpp eval/metrics_test.cpp eval/evaluation_test.cpp
                eval/normals_test.cpp eval/ced_plot_test.cpp)
target_link_libraries(eval_tests PRIVATE furrow_eval)
furrow_add_test(detect_tests detect/face_landmarks_test.cpp)
target_link_libraries(detect_tests PRIVATE furrow_detect furrow_eval)
furrow_add_test(cli_eval_tests apps/cli_eval_test.cpp)
target_link_libraries(cli_eval_tests PRIVATE furrow_eval)
add_dependencies(cli_eval_tests furrow)
furrow_add_test(model_tests model/face_model_test.cpp model/sampling_test.cpp)
target_link_libraries(model_tests PRIVATE furrow_model)
# The bad-input corpus (tests/bad_inputs/): every CLI command against broken files, full disks and
# read-only folders.
furrow_add_test(cli_bad_inputs_tests apps/cli_bad_inputs_test.cpp)
target_link_libraries(cli_bad_inputs_tests PRIVATE furrow_texture)
target_compile_definitions(cli_bad_inputs_tests PRIVATE FURROW_BAD_INPUTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs")
add_dependencies(cli_bad_inputs_tests furrow)
furrow_add_test(cli_model_tests apps/cli_model_test.cpp)
target_link_libraries(cli_model_tests PRIVATE furrow_model)
add_dependencies(cli_model_tests furrow)
