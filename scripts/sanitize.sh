#!/usr/bin/env bash
# Builds tests with a sanitizer (gcc, PLACEREC_SANITIZE) and runs the ones
# it is for:
#   address: ASan + UBSan into build-asan/: the unit tests and the fuzz
#            corpus replays (ctest -L 'unit|fuzz'), building only those
#            (target placerec_unit_tests and fuzz_replay_*); what CI runs
#   all:     the same build with every test binary and what they start,
#            the whole default suite (ctest -LE 'soak|scale'); by hand
#   thread:  TSan into build-tsan/: the tests whose threads are all ours,
#            in one instrumented process: the storage tests (writer thread,
#            group commit, readers; -L storage), the place database's and
#            the frame processor's (workers, deciders, lanes, store and
#            index together; -R). Not the tests through gRPC: Debian's
#            libgrpc is not instrumented, and its callback API hands calls,
#            buffers and reactors between its threads through abseil
#            primitives TSan cannot see, so every call reads as races
#            inside grpcpp's headers (tests/README.md "Sanitizers").
#            tests/tsan.supp suppresses reports from inside Debian's
#            uninstrumented libraries
# Any sanitizer report fails the run (halt_on_error). Prints the build and
# test times.
#
#   bash scripts/sanitize.sh address
#   JOBS=1 bash scripts/sanitize.sh thread
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -ne 1 ] || ! [[ "$1" =~ ^(address|all|thread)$ ]]; then
  echo "usage: $0 address|all|thread" >&2
  exit 2
fi
mode="$1"
jobs="${JOBS:-$(nproc)}"
export PLACEREC_DATA="${PLACEREC_DATA:-$(cd .. && pwd)/shared/data}"
# Exported before the build too: test discovery runs the test binaries.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
# ignore_noninstrumented_modules: memcpy or operator new called from inside an
# uninstrumented Debian library (libgrpc's own buffers) is not reported;
# every access of our instrumented code still is, and locks taken anywhere
# still order accesses.
export TSAN_OPTIONS="${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1:ignore_noninstrumented_modules=1:suppressions=$(pwd)/tests/tsan.supp}"
# Under TSan, OpenCV's loops run on the calling thread (core/opencv_threads.h):
# TBB's worker threads are uninstrumented, so their joins would read as races.
if [ "$mode" = thread ]; then export PLACEREC_OPENCV_THREADS=0; fi

case "$mode" in
  address) sanitizer=address; build_dir=build-asan; targets='^(placerec_unit_tests|fuzz_replay_.*)$' ;;
  all) sanitizer=address; build_dir=build-asan; targets='(_test|^fuzz_replay_.*)$' ;;
  thread) sanitizer=thread; build_dir=build-tsan; targets='^(storage_test|place_database_test|frame_processor_test|placerec-store-crash-child)$' ;;
esac

start=$(date +%s)
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPLACEREC_SANITIZE="$sanitizer"
mapfile -t names < <(cmake --build "$build_dir" --target help | sed -n 's/^\.\.\. \([A-Za-z0-9_.-]*\).*/\1/p' |
                     grep -E "$targets")
cmake --build "$build_dir" -j "$jobs" --target "${names[@]}"
built=$(date +%s)
run_ctest() { ctest --test-dir "$build_dir" --output-on-failure -j "$jobs" "$@"; }
case "$mode" in
  address) run_ctest -L 'unit|fuzz' ;;
  all) run_ctest -LE 'soak|scale' ;;
  thread)
    run_ctest -L storage
    run_ctest -R '^(PlaceDatabase(Options)?Test|FrameProcessorTest)\.'
    ;;
esac
echo "sanitize: $mode: built in $(( built - start )) s, tests passed in $(( $(date +%s) - built )) s"
