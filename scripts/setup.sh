#!/usr/bin/env bash
# Installs every Debian package furrow needs to build, test and benchmark.
# Usage: scripts/setup.sh            (as root, or with sudo available)
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config
  # libraries (see ../shared/DEPENDENCIES.md)
  libeigen3-dev libopencv-dev libpng-dev libjpeg-dev libtiff-dev libopenexr-dev libtinyobjloader-dev
  libtinygltf-dev libtbb-dev libcli11-dev nlohmann-json3-dev libosd-dev libembree-dev
  pybind11-dev python3-dev python3-numpy python3-pytest
  # oiiotool, for scripts/figure1.sh's crops (a tool: furrow does not link OpenImageIO)
  openimageio-tools
  libdlib-dev libdlib-data
  libgtest-dev libgmock-dev libbenchmark-dev
  # the Blender add-on's headless test (blender/tests/addon_test.py): Debian's Blender 3.4 on the
  # system Python; about 55 MB to download, 265 MB installed, 40 s here
  blender
  # the Slurm integration test (tests/cluster/slurm_test.sh): a single-node Slurm on this machine
  slurmctld slurmd slurm-client munge
)

if [[ ${FURROW_SKIP_APT:-0} == 1 ]]; then
  echo "setup: FURROW_SKIP_APT=1, not installing packages"
  exit 0
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [[ ${#missing[@]} -eq 0 ]]; then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

sudo=""
[[ $(id -u) -ne 0 ]] && sudo="sudo"
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -q
$sudo apt-get install -y -q --no-install-recommends "${packages[@]}"
