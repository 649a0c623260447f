#!/usr/bin/env bash
# Builds one libFuzzer target and runs it for a while on a copy of its seed corpus.
#   tools/fuzz.sh TARGET SECONDS     TARGET: safetensors | dataset | urdf | controller | all
#   tools/fuzz.sh --help
# Configures build-fuzz/ with clang (-DSEEGRASP_FUZZ=ON -DSEEGRASP_SANITIZE=ON: ASan + UBSan,
# static coverage-instrumented libraries of the modules the targets need), builds fuzz_TARGET,
# copies its seeds to build-fuzz/corpus/TARGET/ (emptied first) and runs it for SECONDS seconds
# (each target in turn for `all`). Prints the executions, executions per second and crashes of
# each run; exits 1 if any run crashed, leaked, timed out or ran out of memory, inside Debian's
# libraries (libhdf5) as much as in our code: the dataset target opens files the way the library
# does, in a child process first, so a libhdf5 crash that gets past that is a failure of ours
# (docs/security.md). The input that did it is kept in build-fuzz/findings/TARGET/ (reproduce:
# build-fuzz/fuzz_TARGET FILE).
# Needs clang and libclang-rt-14-dev (tools/install_deps.sh ci).
set -euo pipefail
cd "$(dirname "$0")/.."

usage() { sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; }
if [ "${1:-}" = "-h" ] || [ "${1:-}" = "--help" ]; then usage; exit 0; fi
if [ $# -ne 2 ]; then usage >&2; exit 2; fi
target=$1
seconds=$2
case "$seconds" in '' | *[!0-9]*) echo "fuzz.sh: SECONDS must be a whole number, got '$seconds'" >&2; exit 2 ;; esac
all_targets=(safetensors dataset urdf controller)
case "$target" in
  all) targets=("${all_targets[@]}") ;;
  safetensors | dataset | urdf | controller) targets=("$target") ;;
  *) echo "fuzz.sh: unknown target '$target' (expected: ${all_targets[*]} or all)" >&2; exit 2 ;;
esac

build=build-fuzz
# A build tree configured with another compiler cannot be switched to clang in place.
if [ -f "$build/CMakeCache.txt" ] && ! grep -q '^CMAKE_CXX_COMPILER:.*clang' "$build/CMakeCache.txt"; then
  echo "fuzz.sh: $build/ was configured without clang; remove it first" >&2
  exit 2
fi
# Debug keeps assertions (Eigen's bounds checks among them) on; -O1 keeps the runs fast at a
# lower compile cost than -O2 (CI builds this tree from scratch) and line tables make the
# sanitizers' stack traces readable.
CC=clang CXX=clang++ cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Debug \
  -DCMAKE_C_FLAGS_DEBUG="-O1 -gline-tables-only" -DCMAKE_CXX_FLAGS_DEBUG="-O1 -gline-tables-only" \
  -DSEEGRASP_FUZZ=ON -DSEEGRASP_SANITIZE=ON "-DSEEGRASP_MODULES=core;nn;vision;sim;dataset;control" \
  -DSEEGRASP_BUILD_TESTS=ON -DSEEGRASP_BUILD_CLI=OFF -DSEEGRASP_BUILD_BENCH=OFF \
  -DSEEGRASP_BUILD_EXAMPLES=OFF -DSEEGRASP_BUILD_PYTHON=OFF >"$build.configure.log" 2>&1 ||
  { cat "$build.configure.log" >&2; exit 1; }
cmake --build "$build" -j"$(nproc)" --target "${targets[@]/#/fuzz_}"

# Per target: seed folders, libFuzzer flags, sanitizer options. -max_len bounds one input (the
# largest seeds fit), -rss_limit_mb the process, -timeout one input's run time (s).
run_one() {
  local name=$1 seeds=() flags=() asan="" lsan=""
  case "$name" in
    safetensors)
      seeds=(tests/nn/fuzz_corpus)
      flags=(-max_len=65536 -rss_limit_mb=2048 -timeout=10) ;;
    dataset)
      seeds=(tests/dataset/fuzz_corpus tests/dataset/fuzz_findings)
      flags=(-max_len=100000 -rss_limit_mb=3072 -malloc_limit_mb=2048 -timeout=10)
      # libhdf5 asks for huge blocks on corrupt sizes and copes with NULL; the suppressions cover
      # errors and leaks inside the uninstrumented libhdf5 only (docs/security.md).
      asan="allocator_may_return_null=1:max_allocation_size_mb=1024:suppressions=$PWD/tests/dataset/fuzz_dataset.asan.supp"
      lsan="suppressions=$PWD/tests/dataset/fuzz_dataset.lsan.supp" ;;
    urdf)
      seeds=(tests/sim/fuzz_corpus data/franka_panda.urdf)
      flags=(-max_len=65536 -rss_limit_mb=2048 -timeout=10 -dict=tests/sim/fuzz_urdf.dict)
      # urdfdom 3 leaks the links of a URDF whose joints form a cycle (shared_ptr cycles inside
      # its model, after it has refused the file); docs/security.md.
      lsan="suppressions=$PWD/tests/sim/fuzz_urdf.lsan.supp" ;;
    controller)
      seeds=(tests/control/fuzz_corpus)
      flags=(-max_len=4096 -rss_limit_mb=2048 -timeout=10) ;;
  esac
  local corpus="$build/corpus/$name" findings="$build/findings/$name" log="$build/fuzz-$name.log"
  rm -rf "$corpus"
  mkdir -p "$corpus" "$findings"
  for s in "${seeds[@]}"; do
    if [ -d "$s" ]; then cp "$s"/* "$corpus"/; else cp "$s" "$corpus"/; fi
  done
  # What libFuzzer writes when a run fails: crash-, leak-, timeout- or oom- followed by a hash.
  count() { find "$findings" -type f \( -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' \
                                        -o -name 'oom-*' \) | wc -l; }
  local before
  before=$(count)
  echo "fuzz.sh: running fuzz_$name for $seconds s on $(find "$corpus" -type f | wc -l) seeds (log: $log)"
  local rc=0
  ASAN_OPTIONS="${asan}" LSAN_OPTIONS="${lsan}" UBSAN_OPTIONS="print_stacktrace=1" \
    "$build/fuzz_$name" "${flags[@]}" -max_total_time="$seconds" -print_final_stats=1 \
    -artifact_prefix="$findings/" "$corpus" >"$log" 2>&1 || rc=$?
  local runs rate found
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  found=$(( $(count) - before ))
  if [ "$rc" -ne 0 ] && [ "$found" -eq 0 ]; then found=1; fi  # died without writing an input
  # Where a crash happened: the innermost frame of real code, for the message (a crash inside
  # libhdf5 fails the run like any other).
  local inside=""
  if [ "$found" -ne 0 ]; then
    inside=$(grep -E '^ +#[0-9]+ 0x[0-9a-f]+ in ' "$log" |
      grep -v -E '__interceptor_|__asan|__sanitizer|__ubsan|fuzzer::|sysdeps|libc\.so|/libc-' | head -1 |
      grep -o -E '\(?/[^ )]*\.so[.0-9]*' | tr -d '(' || true)
  fi
  local what="$found crashes"
  if [ -n "$inside" ]; then what="$found crashes (inside $(basename "$inside"))"; fi
  printf 'fuzz.sh: %-11s %10s executions in %s s, %s exec/s, %s\n' \
    "$name" "${runs:-?}" "$seconds" "${rate:-?}" "$what"
  summary+=("$(printf '%-11s %10s executions in %s s, %s exec/s, %s' \
    "$name" "${runs:-?}" "$seconds" "${rate:-?}" "$what")")
  if [ "$found" -ne 0 ]; then
    echo "fuzz.sh: fuzz_$name failed (exit $rc); the end of $log:" >&2
    tail -n 40 "$log" >&2
    failed=1
  fi
}

summary=()
failed=0
for t in "${targets[@]}"; do run_one "$t"; done
if [ ${#targets[@]} -gt 1 ]; then
  echo "fuzz.sh: summary"
  printf '  %s\n' "${summary[@]}"
fi
exit "$failed"
