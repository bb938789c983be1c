#!/usr/bin/env bash
# The compose deployment for real (issue 16 item 4), with Debian's podman
# and podman-compose instead of a Docker engine (../shared/design/containers.md):
# builds the images (placerec: the project compiled again, 15-25 min on 2
# cores; placerec-nginx: Debian's nginx), starts docker/compose.yaml with its
# 2 extractors (deploy.replicas: podman-compose 1.0.3 ignores --scale), streams castle-P30 through nginx into map a with the host's
# placerec CLI, and checks that map a holds the walk and its loops, map b
# nothing, a map no server serves is refused by nginx itself, and both
# extractors did work. Everything it starts is removed at the end (volumes
# too). By hand or ctest -L containers (compose_test), never in the default run.
#
#   bash scripts/setup.sh --containers    # podman, podman-compose, runc, mmdebstrap
#   bash scripts/compose_test.sh          # BIN=build/bin, PLACEREC_DATA=../shared/data
#   REUSE_IMAGES=1 bash scripts/compose_test.sh   # the images of an earlier run (only docker/*.yaml changed)
#
# Exit 77 (skipped) without the shared photos or without podman.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=$(cd "${BIN:-$root/build/bin}" && pwd)
data="${PLACEREC_DATA:-${PLACEREC_DATA_DEFAULT:-$root/../shared/data}}"
sequence="$data/strecha-768/castle-P30/sequence.txt"
if [ ! -f "$sequence" ]; then
  echo "compose_test: skipped: the shared photos are not at $data (set PLACEREC_DATA)"
  exit 77
fi
for tool in podman podman-compose runc mmdebstrap; do
  if ! command -v "$tool" > /dev/null; then
    echo "compose_test: skipped: $tool is missing (bash scripts/setup.sh --containers installs it)"
    exit 77
  fi
done
proxy=127.0.0.1:50050   # compose.yaml publishes nginx there
if (exec 3<> /dev/tcp/127.0.0.1/50050) 2> /dev/null; then
  echo "compose_test: something already listens on $proxy" >&2
  exit 1
fi

work=$(mktemp -d)
project="placerec-compose-test-$$"
# runc, not crun (hybrid cgroups), and limits the process may set (containers.md).
cat > "$work/containers.conf" <<CONF
[engine]
runtime = "runc"
[containers]
default_ulimits = ["nofile=$(ulimit -Hn):$(ulimit -Hn)", "nproc=32768:32768"]
CONF
export CONTAINERS_CONF="$work/containers.conf"
compose=(podman-compose -p "$project" -f "$root/docker/compose.yaml")
finish() {
  "${compose[@]}" down -v > "$work/down.log" 2>&1 || cat "$work/down.log" >&2
  # What podman-compose 1.0.3 leaves behind: its network, and anything of a failed `up`.
  podman ps -aq --filter "label=io.podman.compose.project=$project" | xargs -r podman rm -f > /dev/null
  podman volume ls -q --filter "label=io.podman.compose.project=$project" | xargs -r podman volume rm -f > /dev/null
  podman network rm -f "${project}_default" > /dev/null 2>&1 || true
  rm -rf "$work"
}
trap finish EXIT
fail() {
  echo "compose_test: FAIL: $*" >&2
  "${compose[@]}" logs > "$work/logs" 2>&1 || true
  tail -n 60 "$work/logs" >&2
  exit 1
}
elapsed() { echo "$(( $(date +%s) - start ))s"; }
start=$(date +%s)

if ! podman image exists docker.io/library/debian:bookworm; then
  echo "compose_test: making the debian:bookworm base image from the host's apt sources ($(elapsed))"
  mmdebstrap --variant=minbase --aptopt='Acquire::Check-Valid-Until "false"' \
    bookworm "$work/rootfs.tar" /etc/apt/sources.list.d/debian.sources > "$work/mmdebstrap.log" 2>&1 ||
    { tail -n 20 "$work/mmdebstrap.log" >&2; exit 1; }
  podman import --change 'CMD ["bash"]' "$work/rootfs.tar" docker.io/library/debian:bookworm > /dev/null
  rm -f "$work/rootfs.tar"
fi
if [ "${REUSE_IMAGES:-0}" = 1 ] && podman image exists placerec:latest && podman image exists placerec-nginx:latest; then
  echo "compose_test: REUSE_IMAGES=1: the images already built"
else
  echo "compose_test: building placerec and placerec-nginx ($(elapsed))"
  # --ignorefile: podman 4.3 does not read docker/Dockerfile.dockerignore by itself.
  podman build --pull=never --ignorefile "$root/docker/Dockerfile.dockerignore" -t placerec:latest \
    -f "$root/docker/Dockerfile" "$root" > "$work/build.log" 2>&1 ||
    { tail -n 40 "$work/build.log" >&2; exit 1; }
  podman build --pull=never -t placerec-nginx:latest "$root/docker/nginx" > "$work/build-nginx.log" 2>&1 ||
    { tail -n 40 "$work/build-nginx.log" >&2; exit 1; }
fi

echo "compose_test: starting nginx, index-a, index-b and 2 extractors ($(elapsed))"
"${compose[@]}" up -d > "$work/up.log" 2>&1 || { cat "$work/up.log" >&2; fail "compose up"; }
extractors=$(podman ps --filter "label=io.podman.compose.project=$project" --format '{{.Names}}' | grep -c extractor || true)
[ "$extractors" -eq 2 ] || fail "$extractors extractor containers running, not 2"

export PATH="$bin:$PATH"
for map in a b; do
  for _ in $(seq 120); do
    placerec health --server "$proxy" --map "$map" --timeout 2 > /dev/null 2>&1 && break
    sleep 1
  done
  placerec health --server "$proxy" --map "$map" --timeout 5 > /dev/null || fail "map $map not SERVING through nginx"
done

echo "compose_test: streaming castle-P30 into map a through nginx ($(elapsed))"
placerec submit --server "$proxy" --map a --robot r1 --sequence "$sequence" --timeout 120 > "$work/submit.txt" ||
  fail "placerec submit through nginx"
stats_a=$(placerec stats --server "$proxy" --map a --json)
stats_b=$(placerec stats --server "$proxy" --map b --json)
field() { python3 -c "import json, sys; print(json.loads(sys.argv[1])['$2'])" "$1"; }
scenes_a=$(field "$stats_a" scenes)
loops_a=$(field "$stats_a" loops)
[ "$scenes_a" -gt 0 ] && [ "$loops_a" -gt 0 ] || fail "map a holds $scenes_a scenes, $loops_a loops"
[ "$(field "$stats_b" scenes)" -eq 0 ] && [ "$(field "$stats_b" loops)" -eq 0 ] || fail "map b holds frames of a: $stats_b"
[ -z "$(placerec loops --server "$proxy" --map b --json)" ] || fail "map b lists loops of a"
refused=$(placerec stats --server "$proxy" --map c 2>&1) && fail "map c was served"
case "$refused" in
  *NOT_FOUND*"no index server behind this proxy serves map c"*) ;;
  *) fail "map c refused unclearly: $refused" ;;
esac

# Both extractors described frames: each server process (pid 1 of its
# container) spent CPU time beyond its start-up.
for name in $(podman ps --filter "label=io.podman.compose.project=$project" --format '{{.Names}}' | grep extractor); do
  ticks=$(podman exec "$name" cat /proc/1/stat | awk '{print $14 + $15}')
  [ "$ticks" -gt 100 ] || fail "extractor $name used $ticks CPU ticks: it described no frames"
  echo "compose_test: $name: $((ticks / $(getconf CLK_TCK))) s of CPU"
done
echo "compose_test: map a: $scenes_a scenes, $loops_a loops; map b: none; map c: refused by nginx ($(elapsed))"
echo "compose_test: OK"
