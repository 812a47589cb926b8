find_package(GTest REQUIRED)
include(FurrowTestGroups)

# Shared test support: fixtures built in code and the one helper that finds ../shared.
add_library(furrow_test_support STATIC support/test_data.cpp support/csv.cpp)
target_include_directories(furrow_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(furrow_test_support PUBLIC furrow_core GTest::gtest)
target_compile_definitions(furrow_test_support PUBLIC FURROW_TEST_SHARED_DIR="${FURROW_SHARED_DIR}"
                           PRIVATE FURROW_CLI_PATH="$<TARGET_FILE:furrow>")
furrow_target_defaults(furrow_test_support)

# The ThreadSanitizer build (FURROW_TSAN) runs the evaluators' thread-safety tests alone: the
# libraries they need (core, geometry), not the suite (docs/robustness.md#sanitizers).
if(FURROW_TSAN)
  add_executable(thread_safety_tests geometry/thread_safety_test.cpp)
  target_link_libraries(thread_safety_tests PRIVATE furrow_core furrow_geometry GTest::gtest_main TBB::tbb)
  target_include_directories(thread_safety_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(thread_safety_tests PRIVATE FURROW_TSAN)
  furrow_target_defaults(thread_safety_tests)
  furrow_add_test_groups(thread_safety_tests)
  return()
endif()

# The sanitizer build (FURROW_SANITIZE) runs the library's tests, the CLI's bad-input tests
# (cli_tests, cli_bad_inputs_tests) and its dataset runs (cli_dataset_tests: generate_dataset is
# reached only through them); the CLI's other end-to-end suites, blocks under if(NOT FURROW_SANITIZE)
# below, run in the Release pass only: their library code runs instrumented in the unit tests
# (docs/robustness.md#ci-time).
function(furrow_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE furrow_test_support furrow_core furrow_geometry furrow_io furrow_render
                        GTest::gtest_main nlohmann_json::nlohmann_json TBB::tbb)
  furrow_target_defaults(${name})
  if(FURROW_SANITIZE)
    furrow_add_test_groups(${name} EXCLUDE_FILE ${CMAKE_CURRENT_SOURCE_DIR}/sanitizer_skip.txt)
  else()
    furrow_add_test_groups(${name})
  endif()
endfunction()

furrow_add_test(core_tests core/mesh_test.cpp core/atomic_file_test.cpp core/color_test.cpp)
furrow_add_test(geometry_tests geometry/topology_test.cpp geometry/tension_test.cpp geometry/tension_calibration_test.cpp geometry/face_regions_test.cpp geometry/eyelid_collision_test.cpp geometry/weld_test.cpp
                geometry/primitives_test.cpp geometry/strain_test.cpp
                geometry/subdivision_test.cpp geometry/displacement_test.cpp geometry/thread_safety_test.cpp)
furrow_add_test(io_tests io/obj_test.cpp io/mesh_io_test.cpp io/gltf_test.cpp io/ply_test.cpp io/vertex_mask_test.cpp
                io/tension_csv_test.cpp io/image_io_test.cpp io/identity_test.cpp io/output_dir_test.cpp
                io/npy_test.cpp)
furrow_add_test(render_tests render/preview_test.cpp render/camera_test.cpp render/environment_test.cpp
                render/path_tracer_test.cpp render/face_scene_test.cpp render/face_render_test.cpp
                render/hair_bsdf_test.cpp)
furrow_add_test(texture_tests texture/texel_map_test.cpp texture/wrinkle_synthesis_test.cpp texture/ict_synthesis_test.cpp
                texture/wrinkle_map_builder_test.cpp texture/graft_test.cpp texture/clean_test.cpp
                texture/furrows_test.cpp texture/ict_furrows_test.cpp texture/skin_tone_test.cpp texture/meso_test.cpp
                texture/eye_texture_test.cpp)
target_link_libraries(texture_tests PRIVATE furrow_texture)
furrow_add_test(cli_tests apps/cli_tension_test.cpp apps/cli_bad_input_test.cpp apps/cli_viz_test.cpp
                apps/cli_texture_test.cpp)
add_dependencies(cli_tests furrow)
if(NOT FURROW_SANITIZE)
furrow_add_test(cli_maps_tests apps/cli_maps_test.cpp apps/cli_procedural_test.cpp)
add_dependencies(cli_maps_tests furrow)
furrow_add_test(cli_clean_tests apps/cli_clean_test.cpp)
add_dependencies(cli_clean_tests furrow)
endif()
furrow_add_test(eval_tests eval/landmarks_test.cpp eval/metrics_test.cpp eval/evaluation_test.cpp
                eval/normals_test.cpp eval/ced_plot_test.cpp eval/wrinkle_visibility_test.cpp)
target_link_libraries(eval_tests PRIVATE furrow_eval)
furrow_add_test(detect_tests detect/face_landmarks_test.cpp)
target_link_libraries(detect_tests PRIVATE furrow_detect furrow_eval)
if(NOT FURROW_SANITIZE)
furrow_add_test(cli_eval_tests apps/cli_eval_test.cpp)
target_link_libraries(cli_eval_tests PRIVATE furrow_eval)
add_dependencies(cli_eval_tests furrow)
endif()
furrow_add_test(model_tests model/face_model_test.cpp model/sampling_test.cpp)
target_link_libraries(model_tests PRIVATE furrow_model)
# The bad-input corpus (tests/bad_inputs/): every CLI command against broken files, full disks and
# read-only folders.
furrow_add_test(cli_bad_inputs_tests apps/cli_bad_inputs_test.cpp)
target_link_libraries(cli_bad_inputs_tests PRIVATE furrow_texture)
target_compile_definitions(cli_bad_inputs_tests PRIVATE FURROW_BAD_INPUTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs")
add_dependencies(cli_bad_inputs_tests furrow)
if(NOT FURROW_SANITIZE)
furrow_add_test(cli_model_tests apps/cli_model_test.cpp)
target_link_libraries(cli_model_tests PRIVATE furrow_model)
add_dependencies(cli_model_tests furrow)
# subdivision and displacement through `furrow subdivide`
furrow_add_test(cli_subdivide_tests apps/cli_subdivide_test.cpp)
add_dependencies(cli_subdivide_tests furrow)
endif()
# fit: scan fitting (similarity, non-rigid ICP, texture transfer, scan landmarks) and `furrow fit`
furrow_add_test(fit_tests fit/rigid_alignment_test.cpp fit/surface_query_test.cpp fit/nonrigid_icp_test.cpp
                fit/texture_transfer_test.cpp fit/scan_landmarks_test.cpp fit/fit_scan_test.cpp
                fit/expression_fit_test.cpp)
target_link_libraries(fit_tests PRIVATE furrow_fit furrow_model furrow_texture)
if(NOT FURROW_SANITIZE)
furrow_add_test(cli_fit_tests apps/cli_fit_test.cpp)
target_link_libraries(cli_fit_tests PRIVATE furrow_fit furrow_model furrow_texture)
add_dependencies(cli_fit_tests furrow)
# `furrow build-identity` and `make-synthetic-scans`: the chain, killed and resumed
furrow_add_test(cli_build_identity_tests apps/cli_build_identity_test.cpp)
target_link_libraries(cli_build_identity_tests PRIVATE furrow_io)
target_compile_definitions(cli_build_identity_tests PRIVATE FURROW_CLI="$<TARGET_FILE:furrow>")
add_dependencies(cli_build_identity_tests furrow)
furrow_add_test(cli_render_tests apps/cli_render_test.cpp)
add_dependencies(cli_render_tests furrow)
target_compile_definitions(cli_render_tests PRIVATE
                           FURROW_BLENDER_NORMALS_CHECK="${CMAKE_CURRENT_SOURCE_DIR}/apps/blender_normals_check.py"
                           FURROW_REQUIRE_BLENDER=$<BOOL:${FURROW_REQUIRE_BLENDER}>)
endif()
# dataset: configs, sample drawing, shards; `furrow dataset`, `check`, `viz dataset` (docs/dataset.md)
furrow_add_test(dataset_tests dataset/dataset_config_test.cpp)
target_link_libraries(dataset_tests PRIVATE furrow_dataset)
furrow_add_test(cli_dataset_tests apps/cli_dataset_test.cpp)
target_link_libraries(cli_dataset_tests PRIVATE furrow_eval)
target_compile_definitions(cli_dataset_tests PRIVATE FURROW_CLI="$<TARGET_FILE:furrow>")
add_dependencies(cli_dataset_tests furrow)
# Slurm: a single-node Slurm on this machine runs a 4-task array of `furrow dataset` (docs/cluster.md);
# skipped (exit 77, with its reason) only when the Slurm packages are missing and cannot be installed
# (the Slurm integration is a scheduler around the same `furrow dataset`: not repeated under sanitizers)
if(NOT FURROW_SANITIZE)
  add_test(NAME slurm_dataset_array
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cluster/slurm_test.sh $<TARGET_FILE:furrow> ${PROJECT_SOURCE_DIR}
                   ${FURROW_SHARED_DIR}/data)
  set_tests_properties(slurm_dataset_array PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 RUN_SERIAL TRUE)
endif()
