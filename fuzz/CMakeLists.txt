# libFuzzer targets, one per reader (docs/robustness.md). Configure with clang:
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DFURROW_FUZZ=ON -DFURROW_BUILD_TESTS=OFF \
#       -DFURROW_BUILD_BENCH=OFF && ninja -C build-fuzz obj_fuzz gltf_fuzz mask_fuzz landmarks_fuzz identity_fuzz expressions_fuzz face_model_fuzz \
#       dataset_config_fuzz
#   build-fuzz/fuzz/obj_fuzz -max_total_time=300 fuzz/corpus/obj
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "FURROW_FUZZ needs clang (libFuzzer): CC=clang CXX=clang++ (Debian packages clang, libclang-rt-14-dev)")
endif()

function(furrow_add_fuzzer name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  furrow_target_defaults(${name})
endfunction()

furrow_add_fuzzer(obj_fuzz obj_fuzz.cpp furrow_io)
furrow_add_fuzzer(gltf_fuzz gltf_fuzz.cpp furrow_io)
furrow_add_fuzzer(mask_fuzz mask_fuzz.cpp furrow_io)
furrow_add_fuzzer(landmarks_fuzz landmarks_fuzz.cpp furrow_eval)
furrow_add_fuzzer(identity_fuzz identity_fuzz.cpp furrow_io)
furrow_add_fuzzer(expressions_fuzz expressions_fuzz.cpp furrow_io)
furrow_add_fuzzer(face_model_fuzz face_model_fuzz.cpp furrow_io)
furrow_add_fuzzer(dataset_config_fuzz dataset_config_fuzz.cpp furrow_dataset_config)
