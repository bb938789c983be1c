#!/usr/bin/env bash
# Installs the packages, builds, and starts the main job: placerec-server on
# its embedded SQLite database (placerec.db in the working folder), listening
# on 127.0.0.1:50051 in plaintext (loopback only; server/README.md "Who may
# do what" for TLS), metrics on 127.0.0.1:9464. Ready for the CLI (README.md,
# "Five-minute tour"):
#   build/bin/placerec submit --robot r1 --sequence ../shared/data/strecha-768/castle-P30/sequence.txt
# Stop it with Ctrl-C or SIGTERM: it drains, flushes and exits 0. Extra
# arguments go to placerec-server (see build/bin/placerec-server --help).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
exec build/bin/placerec-server --db placerec.db --listen 127.0.0.1:50051 --insecure "$@"
