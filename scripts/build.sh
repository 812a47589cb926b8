#!/usr/bin/env bash
# Configures and builds furrow in build/ (Release). Extra arguments go to CMake's configure step,
# e.g. scripts/build.sh -DFURROW_SANITIZE=ON.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${FURROW_BUILD_DIR:-build}
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE="${FURROW_BUILD_TYPE:-Release}" "$@"
cmake --build "$build_dir" --parallel "$(nproc)"
