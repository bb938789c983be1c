#!/usr/bin/env bash
# Configures and builds placerec into build/ (Release unless BUILD_TYPE says
# otherwise); binaries land in build/bin/. Extra arguments go to cmake.
set -euo pipefail
cd "$(dirname "$0")/.."
build_type="${BUILD_TYPE:-Release}"
build_dir="${BUILD_DIR:-build}"
jobs="${JOBS:-$(nproc)}"
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE="$build_type" "$@"
cmake --build "$build_dir" -j "$jobs"
echo "build: binaries in $build_dir/bin/"
