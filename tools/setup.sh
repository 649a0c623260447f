#!/usr/bin/env bash
# Set-up on a fresh Debian 12 machine: installs what the library and the CLI need
# (tools/install_deps.sh main) and builds build/seegrasp (Release). Then `build/seegrasp demo`
# runs the end-to-end pipeline. The tests and the benchmarks are tools/test.sh's: it installs
# their packages and builds them into the same build/.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install_deps.sh main
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DSEEGRASP_BUILD_TESTS=OFF \
  -DSEEGRASP_BUILD_BENCH=OFF -DSEEGRASP_BUILD_EXAMPLES=OFF
cmake --build build -j"$(nproc)" --target seegrasp
echo "setup: built build/seegrasp"
