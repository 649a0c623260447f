#!/usr/bin/env bash
# Install the test packages, configure, build and run the test suite.
#   tools/test.sh              Release build in build/, then ctest
#   tools/test.sh --sanitize   ASan + UBSan build in build-sanitize/ of the modules a robot
#                              program links and the data path under them (core nn vision sim
#                              dataset train control; no CLI), then their ctest without the tests
#                              labelled "slow" (the Release run has everything)
#   tools/test.sh --tsan       ThreadSanitizer build in build-tsan/ of the tests labelled
#                              "threads" only (target threaded_tests), then ctest -L threads
# Extra arguments after -- go to ctest (e.g. tools/test.sh -- -R nn_).
# Installs tools/install_deps.sh ci (a few seconds when it is there) and builds every module and
# target (tests, benchmarks, examples). SEEGRASP_WERROR=ON in the environment (.ci/run sets it)
# makes a compiler warning in the Release build fail the run.
set -euo pipefail
cd "$(dirname "$0")/.."
build=build
cmake_args=(-DCMAKE_BUILD_TYPE=Release -DSEEGRASP_MODULES=all -DSEEGRASP_BUILD_TESTS=ON
            -DSEEGRASP_BUILD_BENCH=ON -DSEEGRASP_BUILD_EXAMPLES=ON)
# Only the Release build is held to no warnings: the same sources instrumented at -O1 draw GCC
# false positives (-Wmaybe-uninitialized and friends) that say nothing about the code.
werror=${SEEGRASP_WERROR:-OFF}
ctest_args=()
build_args=()
select_args=()
while [ $# -gt 0 ]; do
  case "$1" in
    # -O1 with line tables only: readable sanitizer stack traces, cheaper to compile than
    # RelWithDebInfo's -O2 -g (Eigen's templates make full debug info expensive). The modules
    # whose code handles buffers, files, threads and the robot; the orchestration above them
    # (expert, eval, report, dagger, the CLI) runs in the Release suite only, which keeps CI
    # within its budget (docs/development.md).
    --sanitize) build=build-sanitize werror=OFF
                cmake_args=(-DCMAKE_BUILD_TYPE=Sanitize -DSEEGRASP_SANITIZE=ON
                            "-DSEEGRASP_MODULES=core;nn;vision;sim;dataset;train;control"
                            -DSEEGRASP_BUILD_CLI=OFF -DSEEGRASP_BUILD_TESTS=ON
                            "-DCMAKE_CXX_FLAGS_SANITIZE=-O1 -g1 -DNDEBUG"
                            "-DCMAKE_C_FLAGS_SANITIZE=-O1 -g1 -DNDEBUG"
                            -DSEEGRASP_BUILD_BENCH=OFF -DSEEGRASP_BUILD_EXAMPLES=ON
                            -DSEEGRASP_BUILD_PYTHON=OFF)
                select_args=(-LE slow) ;;
    # Only what runs threads of ours: the modules those tests need, no CLI or benchmarks.
    --tsan) build=build-tsan werror=OFF
            cmake_args=(-DCMAKE_BUILD_TYPE=Tsan -DSEEGRASP_TSAN=ON
                        "-DCMAKE_CXX_FLAGS_TSAN=-O1 -g1 -DNDEBUG"
                        "-DCMAKE_C_FLAGS_TSAN=-O1 -g1 -DNDEBUG"
                        "-DSEEGRASP_MODULES=core;nn;vision;dataset;train;control"
                        -DSEEGRASP_BUILD_CLI=OFF -DSEEGRASP_BUILD_BENCH=OFF
                        -DSEEGRASP_BUILD_EXAMPLES=ON -DSEEGRASP_BUILD_PYTHON=OFF)
            build_args=(--target threaded_tests)
            select_args=(-L threads) ;;
    --) shift; ctest_args=("$@"); break ;;
    -h|--help) sed -n '2,13p' "$0"; exit 0 ;;
    *) echo "test.sh: unknown argument $1" >&2; exit 2 ;;
  esac
  shift
done
if [ "$build" = build-sanitize ]; then
  export LSAN_OPTIONS="suppressions=$PWD/tools/sanitizer/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
fi
if [ "$build" = build-tsan ]; then
  # A report fails the test (exit code 66) and stops it at the first race.
  export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 suppressions=$PWD/tools/sanitizer/tsan.supp${TSAN_OPTIONS:+ $TSAN_OPTIONS}"
fi
tools/install_deps.sh ci
cmake -S . -B "$build" "${cmake_args[@]}" -DSEEGRASP_WERROR="$werror"
cmake --build "$build" -j"$(nproc)" "${build_args[@]}"
ctest --test-dir "$build" --output-on-failure -j"$(nproc)" "${select_args[@]}" "${ctest_args[@]}"
