#!/usr/bin/env bash
# Builds the tests with a sanitizer (gcc, PLACEREC_SANITIZE) and runs the
# ones it is for:
#   address: ASan + UBSan into build-asan/; the unit tests and the fuzz
#            corpus replays (ctest -L 'unit|fuzz')
#   thread:  TSan into build-tsan/; the tests that run threads: place
#            database, storage, server (ctest -R on their suite names), with
#            the suppressions of tests/tsan.supp for Debian's uninstrumented
#            libraries
# Only the test binaries (targets named *_test, fuzz_replay_*) and the
# server they start are built, not the CLI or the benchmarks. Any sanitizer
# report fails the run (halt_on_error). Extra arguments go to ctest.
#
#   bash scripts/sanitize.sh address
#   JOBS=1 bash scripts/sanitize.sh thread
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -lt 1 ] || { [ "$1" != address ] && [ "$1" != thread ]; }; then
  echo "usage: $0 address|thread [ctest arguments...]" >&2
  exit 2
fi
mode="$1"
shift
jobs="${JOBS:-$(nproc)}"
export PLACEREC_DATA="${PLACEREC_DATA:-$(cd .. && pwd)/shared/data}"

if [ "$mode" = address ]; then
  build_dir=build-asan
  select=(-L 'unit|fuzz')
  # Exported before the build too: test discovery runs the test binaries.
  export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}"
  export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
else
  build_dir=build-tsan
  # GoogleTest suites of tests/core/place_database_test, tests/storage and
  # tests/server (whose placerec-server children run instrumented too).
  select=(-R '^(PlaceDatabase|Schema|SqliteStore|Service|Restart|BadInput|Overload|Security)')
  export TSAN_OPTIONS="${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1:suppressions=$(pwd)/tests/tsan.supp}"
fi

start=$(date +%s)
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPLACEREC_SANITIZE="$mode"
mapfile -t targets < <(cmake --build "$build_dir" --target help | sed -n 's/^\.\.\. \([A-Za-z0-9_.-]*\).*/\1/p' |
                       grep -E '(_test|^fuzz_replay_.*)$')
cmake --build "$build_dir" -j "$jobs" --target "${targets[@]}"
built=$(date +%s)
ctest --test-dir "$build_dir" --output-on-failure -j "$jobs" -LE 'soak|scale' "${select[@]}" "$@"
echo "sanitize: $mode: built in $(( built - start )) s, tests passed in $(( $(date +%s) - built )) s"
