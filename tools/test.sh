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
    # -O1 with line tables only: readable sanitizer stack traces, cheaper to compile than
    # RelWithDebInfo's -O2 -g (Eigen's templates make full debug info expensive).
    --sanitize) build=build-sanitize
                cmake_args=(-DCMAKE_BUILD_TYPE=Sanitize -DSEEGRASP_SANITIZE=ON
                            "-DCMAKE_CXX_FLAGS_SANITIZE=-O1 -g1 -DNDEBUG"
                            "-DCMAKE_C_FLAGS_SANITIZE=-O1 -g1 -DNDEBUG"
                            -DSEEGRASP_BUILD_BENCH=OFF -DSEEGRASP_BUILD_EXAMPLES=ON) ;;
    --) shift; ctest_args=("$@"); break ;;
    -h|--help) sed -n '2,6p' "$0"; exit 0 ;;
    *) echo "test.sh: unknown argument $1" >&2; exit 2 ;;
  esac
  shift
done
if [ "$build" = build-sanitize ]; then
  export LSAN_OPTIONS="suppressions=$PWD/tools/sanitizer/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
fi
cmake -S . -B "$build" "${cmake_args[@]}"
cmake --build "$build" -j"$(nproc)"
ctest --test-dir "$build" --output-on-failure -j"$(nproc)" "${ctest_args[@]}"
