cmake_minimum_required(VERSION 3.25)
project(furrow VERSION 0.1.0 LANGUAGES CXX)

# Layers point one way (docs/architecture in README): core -> geometry -> render;
# io is the only layer that links file-format libraries; the CLI uses public headers only.

option(FURROW_BUILD_TESTS "Build the GoogleTest suite" ON)
option(FURROW_BUILD_BENCH "Build the Google Benchmark suite" ON)
option(FURROW_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(FURROW_FUZZ "Build the libFuzzer targets in fuzz/ (needs clang)" OFF)
# ThreadSanitizer (scripts/test.sh's third pass): only the test target thread_safety_tests is meant
# to be built in such a folder (cmake --build DIR --target thread_safety_tests); see tests/CMakeLists.txt.
option(FURROW_TSAN "Build with ThreadSanitizer (for thread_safety_tests)" OFF)
# Unity builds: each target compiles its sources in batches of 8 per translation unit. Most of furrow's
# compile time is the same inline code (CLI11, nlohmann-json, Eigen, GoogleTest) compiled again in
# every file; batching cuts a clean build by about a quarter here (docs/robustness.md#ci-time).
# Sources keep their own includes, and a build with this OFF checks that each file stands alone.
option(FURROW_UNITY_BUILD "Compile each target's sources in batches (faster clean builds)" ON)
if(FURROW_UNITY_BUILD AND NOT DEFINED CMAKE_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
  set(CMAKE_UNITY_BUILD_BATCH_SIZE 8)
endif()

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(FurrowDependencies)
include(FurrowPython)  # FURROW_BUILD_PYTHON: ON when Debian's pybind11-dev is found
# scripts/test.sh turns these on where scripts/setup.sh has installed pybind11 and Blender, so that
# the Python tests cannot vanish and a test needing Blender fails instead of skipping.
option(FURROW_REQUIRE_PYTHON "Stop at configure time when the Python module (and its tests) is not built" OFF)
option(FURROW_REQUIRE_BLENDER "Tests that need Blender fail, instead of skipping, when it is missing" OFF)
if(FURROW_REQUIRE_PYTHON AND NOT FURROW_BUILD_PYTHON)
  message(FATAL_ERROR "FURROW_REQUIRE_PYTHON is ON but the Python module is not built (FURROW_BUILD_PYTHON is OFF "
                      "or pybind11 was not found), so its tests would not run")
endif()

if(FURROW_FUZZ)
  # Instrument the library code too, so libFuzzer's coverage sees inside the readers.
  # UBSan findings abort (a crash libFuzzer saves) instead of printing and going on.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(FURROW_TSAN)
  if(FURROW_SANITIZE OR FURROW_FUZZ)
    message(FATAL_ERROR "FURROW_TSAN cannot be combined with FURROW_SANITIZE or FURROW_FUZZ (one sanitizer runtime per build)")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
if(FURROW_SANITIZE)
  # UndefinedBehaviorSanitizer without five checks that double the instrumented compile time of
  # Eigen-heavy code (src/fit's batch: 221 s -> 119 s; ASan alone 122 s) and that ASan or the CPU
  # already cover: null (a null dereference faults and ASan reports it), object-size (ASan checks
  # every access against its object), alignment (x86-64 loads unaligned data; Eigen's aligned
  # vector loads fault), pointer-overflow and vptr (furrow has almost no polymorphism).
  # docs/robustness.md#sanitizers.
  set(FURROW_UBSAN_OFF alignment,null,object-size,pointer-overflow,vptr)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize=${FURROW_UBSAN_OFF} -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined -fno-sanitize=${FURROW_UBSAN_OFF})
endif()

# Where the third-party data and the add-on's reference outputs live (never copied into the project).
set(FURROW_SHARED_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared" CACHE PATH
    "The shared/ folder with data/ and reference/ (read by tests, benchmarks and the demo)")

function(furrow_target_defaults target)
  target_compile_features(${target} PUBLIC cxx_std_20)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF POSITION_INDEPENDENT_CODE ON)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
endfunction()

add_subdirectory(src)
add_subdirectory(apps/furrow)
if(FURROW_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(FURROW_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FURROW_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(FURROW_FUZZ)
  add_subdirectory(fuzz)
endif()
