#!/usr/bin/env bash
# Installs the packages, builds, and runs the whole test suite with ctest.
# The README's test command; .ci/run calls exactly this.
# Long soak, scale and container runs carry the ctest labels "soak", "scale"
# or "containers" and are left out here (run them with: ctest --test-dir
# build -L soak).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
export PLACEREC_DATA="${PLACEREC_DATA:-$(cd .. && pwd)/shared/data}"
if [ ! -d "$PLACEREC_DATA" ]; then
  echo "test: $PLACEREC_DATA not found: tests that need the shared photos will skip"
fi
ctest --test-dir build --output-on-failure -j "$(nproc)" -LE 'soak|scale|containers'
