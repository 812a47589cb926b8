#!/usr/bin/env bash
# Sets up the machine, builds furrow and runs every test (unit, property, reference and CLI tests).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh
ctest --test-dir "${FURROW_BUILD_DIR:-build}" --output-on-failure --parallel "$(nproc)"
