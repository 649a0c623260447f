#!/usr/bin/env bash
# Installs seegrasp's Debian 12 packages. Usage: tools/install_deps.sh [main|build|ci|full]
#   main   what the library and the CLI need (tools/setup.sh: the demo runs on this), with the
#          ONNX library's protobuf classes for `seegrasp export`
#   build  main + GoogleTest, Google Benchmark, pybind11 and Python's headers (building the
#          tests, the benchmarks and the Python package)
#   ci     build + what the test suite's extra checks need (h5py, clang fuzzers, ffmpeg,
#          opencv-doc's sample photos: real images for the detector and servo tests; pytest,
#          python3-onnx's checker and OpenCV for Python: the Python package's tests):
#          tools/test.sh and .ci/run install this
#   full   ci + PyTorch and OpenBLAS (golden files, the LibTorch peer benchmark)
# Packages already installed are skipped, so a second run costs a few seconds.
set -euo pipefail
level=${1:-full}

# openmpi-bin and libopenmpi-dev: `mpirun -np N seegrasp train|generate` (docs/scaling.md). The
# build works without them (SEEGRASP_WITH_MPI follows whether CMake finds MPI), but then the CLI
# runs one process only, so the default set has them.
main=(build-essential cmake pkg-config git libeigen3-dev libopencv-dev libbullet-dev
      liburdfdom-dev libhdf5-dev libcli11-dev nlohmann-json3-dev zlib1g-dev openmpi-bin
      libopenmpi-dev libonnx-dev libprotobuf-dev protobuf-compiler)
build=(libgtest-dev libgmock-dev libbenchmark-dev pybind11-dev python3-dev python3-numpy)
ci=(python3 python3-numpy python3-h5py clang libclang-rt-14-dev ffmpeg opencv-doc python3-pytest
    python3-onnx python3-opencv)
# libopenblas0-pthread: without it Debian's torch runs its matrix products on the reference BLAS,
# 3-4x slower, no fair peer for tools/bench_peer.py (which refuses then).
full=(python3-torch libopenblas0-pthread)

case "$level" in
  main) packages=("${main[@]}") ;;
  build) packages=("${main[@]}" "${build[@]}") ;;
  ci) packages=("${main[@]}" "${build[@]}" "${ci[@]}") ;;
  full) packages=("${main[@]}" "${build[@]}" "${ci[@]}" "${full[@]}") ;;
  *) echo "usage: $0 [main|build|ci|full]" >&2; exit 2 ;;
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
