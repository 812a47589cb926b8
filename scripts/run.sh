#!/usr/bin/env bash
# Sets up the machine, builds furrow and runs the main job on the default input: tension of
# ICT-FaceKit expressions from ../shared/data (or a built-in example when the data is absent),
# written to furrow-demo/. Extra arguments go to `furrow demo` (e.g. --data DIR, --expressions a,b).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh
exec "${FURROW_BUILD_DIR:-build}"/apps/furrow/furrow demo -o furrow-demo --force "$@"
