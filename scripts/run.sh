#!/usr/bin/env bash
# Installs the packages, builds, and runs the main job. Until the gRPC server
# lands (issue 5) that is the `placerec segment` demo on a shared photo: it
# prints the counts and per-stage times and writes segment-overlay.png.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
data="${PLACEREC_DATA:-$(cd .. && pwd)/shared/data}"
photo="${1:-$data/strecha-768/castle-P30/images/0005.jpg}"
build/bin/placerec segment "$photo" --overlay segment-overlay.png
echo "run: overlay written to $(pwd)/segment-overlay.png"
