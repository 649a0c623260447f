#!/usr/bin/env bash
# Builds one libFuzzer target and runs it for a while on a copy of its seed corpus.
#   tools/fuzz.sh TARGET SECONDS     TARGET: safetensors | dataset | urdf | controller | all,
#                                    or a comma list (safetensors,urdf)
#   tools/fuzz.sh --help
# Configures build-fuzz/ with clang (-DSEEGRASP_FUZZ=ON -DSEEGRASP_SANITIZE=ON: ASan + UBSan,
# static coverage-instrumented libraries of the modules the targets need), builds fuzz_TARGET,
# copies its seeds to build-fuzz/corpus/TARGET/ (emptied first) and runs it for SECONDS seconds
# (each target in turn). Prints the executions, executions per second and crashes of
# each run; exits 1 if any run crashed, leaked, timed out or ran out of memory in our code. The
# dataset target explores in-process (no checker process, hundreds of inputs a second) in
# libFuzzer's fork mode, which goes on after a crash; each crash is then replayed: one whose
# innermost frame is inside libhdf5 and that the library's checker process contains (the same
# input through ReaderOptions::isolate is refused with an error) is reported as contained, any
# other fails the run. The known libhdf5 crashers (tests/dataset/fuzz_findings/) are replayed
# through the checker first. The input that did it is kept in build-fuzz/findings/TARGET/
# (reproduce: build-fuzz/fuzz_TARGET FILE; SEEGRASP_FUZZ_CONTAINED=1 for the contained mode).
# Needs clang and libclang-rt-14-dev (tools/install_deps.sh ci).
set -euo pipefail
cd "$(dirname "$0")/.."

usage() { sed -n '2,17p' "$0" | sed 's/^# \{0,1\}//'; }
if [ "${1:-}" = "-h" ] || [ "${1:-}" = "--help" ]; then usage; exit 0; fi
if [ $# -ne 2 ]; then usage >&2; exit 2; fi
target=$1
seconds=$2
case "$seconds" in '' | *[!0-9]*) echo "fuzz.sh: SECONDS must be a whole number, got '$seconds'" >&2; exit 2 ;; esac
all_targets=(safetensors dataset urdf controller)
targets=()
IFS=, read -r -a requested <<<"$target"
for t in "${requested[@]}"; do
  case "$t" in
    all) targets+=("${all_targets[@]}") ;;
    safetensors | dataset | urdf | controller) targets+=("$t") ;;
    *) echo "fuzz.sh: unknown target '$t' (expected: ${all_targets[*]}, all, or a comma list)" >&2
       exit 2 ;;
  esac
done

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
      # The known libhdf5 crashers are replayed through the checker (replay_contained), not
      # explored in-process, where they would crash at once.
      seeds=(tests/dataset/fuzz_corpus)
      flags=(-max_len=100000 -rss_limit_mb=3072 -malloc_limit_mb=2048 -timeout=10
             "-fork=$(nproc)" -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1)
      # libhdf5 asks for huge blocks on corrupt sizes and copes with NULL; the suppressions cover
      # errors and leaks inside the uninstrumented libhdf5 only (docs/security.md).
      asan=$dataset_asan lsan=$dataset_lsan ;;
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
  local before before_list
  before=$(count)
  before_list=$(find "$findings" -type f | sort)
  echo "fuzz.sh: running fuzz_$name for $seconds s on $(find "$corpus" -type f | wc -l) seeds (log: $log)"
  local rc=0
  ASAN_OPTIONS="${asan}" LSAN_OPTIONS="${lsan}" UBSAN_OPTIONS="print_stacktrace=1" \
    "$build/fuzz_$name" "${flags[@]}" -max_total_time="$seconds" -print_final_stats=1 \
    -artifact_prefix="$findings/" "$corpus" >"$log" 2>&1 || rc=$?
  local runs rate found
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  if [ -z "$runs" ]; then  # fork mode: "#N: cov: ... exec/s: R ..." lines instead
    runs=$(sed -n 's/^#\([0-9]*\): cov:.*/\1/p' "$log" | tail -1)
    rate=$(sed -n 's/^#[0-9]*: cov:.* exec\/s:\{0,1\} \([0-9]*\).*/\1/p' "$log" | tail -1)
  fi
  local contained=0
  if [ "$name" = dataset ]; then
    triage_dataset "$findings" "$before_list" || true
    contained=$triaged_contained
    rc=$triaged_failed
  fi
  found=$(( $(count) - before ))
  if [ "$rc" -ne 0 ] && [ "$found" -eq 0 ]; then found=1; fi  # died without writing an input
  # Where a crash happened: the innermost frame of real code, for the message.
  local inside=""
  if [ "$found" -ne 0 ]; then inside=$(innermost_library "$log"); fi
  local what="$found crashes"
  if [ -n "$inside" ]; then what="$found crashes (inside $(basename "$inside"))"; fi
  if [ "$contained" -ne 0 ]; then what="$what, $contained inside libhdf5 contained by the checker"; fi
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

# The innermost frame of real code in a sanitizer or libFuzzer report: the library it is in. An
# out-of-memory report's stack is the allocation's: its malloc frame is skipped, and the frames
# of an uninstrumented library have no symbol ("#1 0x... (/lib/...so+0x...)"), so they count too.
innermost_library() {
  grep -E '^ +#[0-9]+ 0x[0-9a-f]+ ' "$1" |
    grep -v -E '__interceptor_|__asan|__sanitizer|__ubsan|fuzzer::|sysdeps|libc\.so|/libc-' |
    grep -v -E ' in (malloc|calloc|realloc|free|posix_memalign|aligned_alloc|operator new|operator delete)' | head -1 |
    grep -o -E '\(?/[^ )]*\.so[.0-9]*' | tr -d '(' || true
}

# Replays one input through the checker process: 0 if the library refuses it cleanly.
replay_contained() {
  SEEGRASP_FUZZ_CONTAINED=1 ASAN_OPTIONS="$dataset_asan" LSAN_OPTIONS="$dataset_lsan" \
    "$build/fuzz_dataset" -runs=1 "$@" >"$build/replay-contained.log" 2>&1
}

# The dataset target's new findings: contained (inside libhdf5, refused through the checker:
# renamed contained-*) or failures (left as they are). Sets triaged_contained, triaged_failed.
triage_dataset() {
  local findings=$1 before_list=$2 f log lib
  triaged_contained=0
  triaged_failed=0
  while IFS= read -r f; do
    [ -n "$f" ] || continue
    case "$(basename "$f")" in crash-* | timeout-* | oom-*) ;; *) continue ;; esac
    log="$build/replay-$(basename "$f").log"
    ASAN_OPTIONS="$dataset_asan" LSAN_OPTIONS="$dataset_lsan" \
      "$build/fuzz_dataset" -runs=1 -timeout=10 -rss_limit_mb=3072 -malloc_limit_mb=2048 \
      "$f" >"$log" 2>&1 || true
    lib=$(innermost_library "$log")
    if [[ "$(basename "${lib:-none}")" == libhdf5* ]] && replay_contained "$f"; then
      mv "$f" "$findings/contained-$(basename "$f")"
      triaged_contained=$((triaged_contained + 1))
      echo "fuzz.sh: $(basename "$f"): inside $(basename "$lib"), contained by the checker"
    else
      triaged_failed=1
      echo "fuzz.sh: $(basename "$f"): inside ${lib:-our code or unknown}, NOT contained (log: $log)" >&2
    fi
  done < <(comm -13 <(echo "$before_list") <(find "$findings" -type f | sort))
  return 0
}

dataset_asan="allocator_may_return_null=1:max_allocation_size_mb=1024:suppressions=$PWD/tests/dataset/fuzz_dataset.asan.supp"
dataset_lsan="suppressions=$PWD/tests/dataset/fuzz_dataset.lsan.supp"
# The fuzz build is static: its programs find the checker in the build tree through this.
export SEEGRASP_DATASET_CHECKER="$PWD/$build/libexec/seegrasp/seegrasp-dataset-check"

summary=()
failed=0
for t in "${targets[@]}"; do
  if [ "$t" = dataset ]; then
    # Every known libhdf5 crasher must be refused cleanly through the checker.
    if replay_contained tests/dataset/fuzz_findings/*; then
      echo "fuzz.sh: dataset: the $(ls tests/dataset/fuzz_findings | wc -l) known libhdf5 findings are refused through the checker"
    else
      echo "fuzz.sh: dataset: a known finding was not contained (log: $build/replay-contained.log)" >&2
      tail -n 40 "$build/replay-contained.log" >&2
      failed=1
    fi
  fi
done
for t in "${targets[@]}"; do run_one "$t"; done
if [ ${#targets[@]} -gt 1 ]; then
  echo "fuzz.sh: summary"
  printf '  %s\n' "${summary[@]}"
fi
exit "$failed"
