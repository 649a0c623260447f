#!/usr/bin/env bash
# Set-up on a fresh Debian 12 machine: installs the Debian packages and builds Release into build/.
# Then `build/seegrasp demo` runs the end-to-end pipeline.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install_deps.sh full
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"
echo "setup: built build/seegrasp"
