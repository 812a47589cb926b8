#!/usr/bin/env bash
# Sets up the machine, builds furrow and runs every test (unit, property, reference and CLI tests),
# then builds again with AddressSanitizer + UndefinedBehaviorSanitizer and runs the suite under them
# (docs/robustness.md#sanitizers), less the heavy reruns listed in tests/sanitizer_skip.txt.
# FURROW_SANITIZER_TESTS=0 skips the second pass; FURROW_ASAN_BUILD_DIR picks its build folder
# (default build-asan). A third pass runs the thread-safety tests under ThreadSanitizer
# (FURROW_TSAN_TESTS=0 skips it; FURROW_TSAN_BUILD_DIR, default build-tsan). CTest runs GoogleTest
# cases in groups (cmake/FurrowTestGroups.cmake); the cases a group skipped are listed at the end of
# each pass.
set -euo pipefail
cd "$(dirname "$0")/.."

# Lists the GoogleTest cases that reported SKIPPED in the last CTest run of build folder $1.
list_skipped() {
  local log="$1/Testing/Temporary/LastTest.log"
  [ -f "$log" ] || return 0
  local skipped
  skipped=$(grep -E '^\[  SKIPPED \] [A-Za-z_]' "$log" | sed -E 's/ \([0-9]+ ms\)$//' | sort -u || true)
  if [ -n "$skipped" ]; then
    echo "Skipped test cases in $1 (the reason is in $log):"
    echo "$skipped"
  fi
}

# Whether Debian package $1 is installed.
installed() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q "install ok installed"; }

scripts/setup.sh
# Where setup.sh has installed pybind11 and Blender, the Python tests must be built and a test that
# needs Blender fails instead of skipping (a skip would pass CI having checked nothing).
require=()
if installed pybind11-dev; then require+=(-DFURROW_REQUIRE_PYTHON=ON); else require+=(-DFURROW_REQUIRE_PYTHON=OFF); fi
if installed blender; then require+=(-DFURROW_REQUIRE_BLENDER=ON); else require+=(-DFURROW_REQUIRE_BLENDER=OFF); fi
scripts/build.sh "${require[@]}"
build_dir=${FURROW_BUILD_DIR:-build}
ctest --test-dir "$build_dir" --output-on-failure --parallel "$(nproc)"
list_skipped "$build_dir"

if [ "${FURROW_SANITIZER_TESTS:-1}" != 0 ]; then
  asan_dir=${FURROW_ASAN_BUILD_DIR:-build-asan}
  # RelWithDebInfo as -O1 -g1: line numbers in reports, and less than half the compile time of
  # -O2 -g (37 s -> 14 s for tests/texture/clean_test.cpp here).
  # No benchmarks (not tests), no Python module (an ASan extension cannot load into Debian's
  # uninstrumented python3; the Python tests run in the build above).
  FURROW_BUILD_DIR="$asan_dir" FURROW_BUILD_TYPE=RelWithDebInfo scripts/build.sh \
    -DFURROW_SANITIZE=ON -DFURROW_BUILD_BENCH=OFF -DFURROW_BUILD_PYTHON=OFF \
    "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG"
  # Any finding fails its test: UBSan is built with -fno-sanitize-recover, ASan stops at the first
  # error and checks for leaks at exit.
  # scripts/lsan.supp: third-party leaks to ignore, each with its reason (none at present).
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:halt_on_error=1:detect_stack_use_after_return=0 \
  LSAN_OPTIONS="suppressions=$PWD/scripts/lsan.supp:print_suppressions=0" \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir "$asan_dir" --output-on-failure --parallel "$(nproc)"
  list_skipped "$asan_dir"
fi

if [ "${FURROW_TSAN_TESTS:-1}" != 0 ]; then
  # ThreadSanitizer on the evaluators' thread-safety tests alone (tests/geometry/thread_safety_test.cpp):
  # a build of core, geometry and that one test file, not of the suite (docs/robustness.md#sanitizers).
  tsan_dir=${FURROW_TSAN_BUILD_DIR:-build-tsan}
  cmake -S . -B "$tsan_dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFURROW_TSAN=ON \
    -DFURROW_BUILD_BENCH=OFF -DFURROW_BUILD_PYTHON=OFF "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG"
  cmake --build "$tsan_dir" --parallel "$(nproc)" --target thread_safety_tests
  TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1 \
    ctest --test-dir "$tsan_dir" --output-on-failure --parallel "$(nproc)"
  list_skipped "$tsan_dir"
fi
