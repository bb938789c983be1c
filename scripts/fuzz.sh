#!/usr/bin/env bash
# Fuzzes with libFuzzer: configures a clang-14 build with PLACEREC_FUZZ=ON in
# build-fuzz/, builds the fuzz targets of tests/fuzz and runs each for
# SECONDS (-max_total_time), starting from its checked-in seeds
# (tests/fuzz/corpus/TARGET) and what earlier runs found
# (build-fuzz/corpus/TARGET, where new inputs go, so the checked-in corpus
# stays small). Prints each target's executions and crashes; a crashing
# input is left in build-fuzz/crashes/TARGET/ (replay it with
# build-fuzz/bin/fuzz_TARGET FILE). Exit 1 when any target crashed.
#
#   bash scripts/fuzz.sh all 60
#   bash scripts/fuzz.sh token_file 300
set -euo pipefail
cd "$(dirname "$0")/.."

all_targets=(image_decode pipeline request_validation sequence token_file)
if [ $# -ne 2 ] || ! [[ "$2" =~ ^[0-9]+$ ]]; then
  echo "usage: $0 TARGET|all SECONDS   (targets: ${all_targets[*]})" >&2
  exit 2
fi
if [ "$1" = all ]; then
  targets=("${all_targets[@]}")
elif [[ " ${all_targets[*]} " == *" $1 "* ]]; then
  targets=("$1")
else
  echo "fuzz: unknown target '$1' (targets: ${all_targets[*]})" >&2
  exit 2
fi
seconds="$2"
jobs="${JOBS:-$(nproc)}"

cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++-14 -DPLACEREC_FUZZ=ON
cmake --build build-fuzz --target placerec_fuzzers -j "$jobs"

# A broken property or sanitizer finding aborts; leaks in Debian's
# uninstrumented libraries are not ours to fix, so leak checking stays on
# but only our allocations matter when reading a report.
export ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"

crashed=0
for target in "${targets[@]}"; do
  mkdir -p "build-fuzz/corpus/$target" "build-fuzz/crashes/$target"
  log="build-fuzz/fuzz-$target.log"
  before=$(find "build-fuzz/crashes/$target" -type f | wc -l)
  set +e
  "build-fuzz/bin/fuzz_$target" -max_total_time="$seconds" -timeout=30 -print_final_stats=1 \
    -artifact_prefix="build-fuzz/crashes/$target/" \
    "build-fuzz/corpus/$target" "tests/fuzz/corpus/$target" >"$log" 2>&1
  status=$?
  set -e
  executions=$(awk '/stat::number_of_executed_units/ {print $2}' "$log")
  crashes=$(( $(find "build-fuzz/crashes/$target" -type f | wc -l) - before ))
  echo "fuzz: $target: ${executions:-?} executions in ${seconds} s, $crashes crashes (exit $status, log $log)"
  if [ "$status" -ne 0 ] || [ "$crashes" -ne 0 ]; then
    crashed=1
    grep -m 5 -E 'ERROR: |fuzz property broken|runtime error|Test unit written' "$log" | sed 's/^/  /' || true
  fi
done
exit "$crashed"
