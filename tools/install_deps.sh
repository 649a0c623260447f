#!/usr/bin/env bash
# Installs seegrasp's Debian 12 packages. Usage: tools/install_deps.sh [build|ci|full]
#   build  what compiling the library, the CLI (with MPI) and the tests needs
#   ci     build + what the test suite's extra checks need (h5py, clang fuzzers, ffmpeg, and
#          opencv-doc's sample photos: real images for the detector and servo tests)
#   full   ci + PyTorch and OpenCV for Python (golden files, the LibTorch peer benchmark)
# Packages already installed are skipped, so a second run costs a few seconds.
set -euo pipefail
level=${1:-full}

# openmpi-bin and libopenmpi-dev: `mpirun -np N seegrasp train|generate` (docs/scaling.md). The
# build works without them (SEEGRASP_WITH_MPI follows whether CMake finds MPI), but then the CLI
# runs one process only, so the default set has them.
build=(build-essential cmake pkg-config git libeigen3-dev libopencv-dev libbullet-dev
       liburdfdom-dev libhdf5-dev libcli11-dev nlohmann-json3-dev libgtest-dev libgmock-dev
       libbenchmark-dev zlib1g-dev openmpi-bin libopenmpi-dev)
ci=(python3 python3-numpy python3-h5py clang libclang-rt-14-dev ffmpeg opencv-doc)
full=(python3-torch python3-opencv)

case "$level" in
  build) packages=("${build[@]}") ;;
  ci) packages=("${build[@]}" "${ci[@]}") ;;
  full) packages=("${build[@]}" "${ci[@]}" "${full[@]}") ;;
  *) echo "usage: $0 [build|ci|full]" >&2; exit 2 ;;
esac

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#packages[@]} packages present"
  exit 0
fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
echo "install_deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
