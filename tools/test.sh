#!/usr/bin/env bash
# Configure, build and run the test suite.
#   tools/test.sh              Release build in build/, then ctest
#   tools/test.sh --sanitize   ASan + UBSan build in build-sanitize/, then ctest
# Extra arguments after -- go to ctest (e.g. tools/test.sh -- -R nn_).
set -euo pipefail
cd "$(dirname "$0")/.."
build=build
cmake_args=(-DCMAKE_BUILD_TYPE=Release)
ctest_args=()
while [ $# -gt 0 ]; do
  case "$1" in
    --sanitize) build=build-sanitize
                cmake_args=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DSEEGRASP_SANITIZE=ON
                            -DSEEGRASP_BUILD_BENCH=OFF) ;;
    --) shift; ctest_args=("$@"); break ;;
    -h|--help) sed -n '2,6p' "$0"; exit 0 ;;
    *) echo "test.sh: unknown argument $1" >&2; exit 2 ;;
  esac
  shift
done
cmake -S . -B "$build" "${cmake_args[@]}"
cmake --build "$build" -j"$(nproc)"
ctest --test-dir "$build" --output-on-failure -j"$(nproc)" "${ctest_args[@]}"
