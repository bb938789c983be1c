#!/usr/bin/env bash
# The two tiers' throughput on this machine (server/README.md "Two tiers",
# issue 16 item 5): placerec-load, 4 robots closed loop with a window of 2 on
# strecha-768/tour, against
#   embedded        one placerec-server, in-process extraction, 2 workers;
#   2 extractors    an index server (--extractors, 4 calls in flight) and two
#                   `--role extractor` processes of 1 worker each;
#   1 extractor     the same with one extractor (2 calls in flight).
# For each: frames/s, latency, and the CPU seconds each process spent per
# frame (utime + stime from /proc over the run), which the capacity model
# takes its cores per frame/s from.
#
#   bash clients/load/tier_figures.sh [DURATION_S]      # default 60 s a run; BIN=build/bin
set -euo pipefail
cd "$(dirname "$0")/../.."
bin="${BIN:-build/bin}"
data="${PLACEREC_DATA:-$(cd .. && pwd)/shared/data}"
sequence="$data/strecha-768/tour/sequence.txt"
duration="${1:-60}"
work="$(mktemp -d)"
pids=()

stop_all() {
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
  pids=()
}
trap 'stop_all; rm -rf "$work"' EXIT

# start NAME ARGS...: a placerec-server on a port of its own; its address in $work/NAME.port.
start() {
  local name="$1"
  shift
  rm -f "$work/$name.port"
  "$bin/placerec-server" --listen 127.0.0.1:0 --port-file "$work/$name.port" --insecure --metrics-listen "" \
    --log-level error "$@" >>"$work/$name.log" 2>&1 &
  pids+=($!)
  for _ in $(seq 600); do
    if [ -s "$work/$name.port" ]; then return 0; fi
    sleep 0.1
  done
  echo "tier_figures: $name did not start:" >&2
  cat "$work/$name.log" >&2
  exit 1
}

cpu_s() { awk -v hz="$(getconf CLK_TCK)" '{ printf "%.2f", ($14 + $15) / hz }' "/proc/$1/stat"; }
json_number() {
  local n
  n=$(sed -n "s/.*\"$1\":\([-0-9.e+]*\).*/\1/p" <<<"$2")
  echo "${n:-0}"
}

# run LABEL EXTRACTORS INDEX_WORKERS: the load against a fresh index server
# with that many extractors (0: in-process extraction).
run() {
  local label="$1" extractors="$2" workers="$3" target="" i
  rm -f "$work"/load.db*
  for ((i = 0; i < extractors; i++)); do
    start "extractor$i" --role extractor --workers 1
    target+="${target:+,}$(cat "$work/extractor$i.port")"
  done
  if [ -n "$target" ]; then
    start index --db "$work/load.db" --workers "$workers" --extractors "ipv4:$target"
  else
    start index --db "$work/load.db" --workers "$workers"
  fi
  local before=() after=() out frames pid
  for pid in "${pids[@]}"; do before+=("$(cpu_s "$pid")"); done
  out=$("$bin/placerec-load" --server "$(cat "$work/index.port")" --sequence "$sequence" --robots 4 --window 2 \
    --duration "$duration" --json)
  for pid in "${pids[@]}"; do after+=("$(cpu_s "$pid")"); done
  frames=$(json_number accepted "$out")
  local per_frame="" n=${#pids[@]} extractors_ms=0 ms
  for ((i = 0; i < n; i++)); do
    ms=$(awk -v a="${before[$i]}" -v b="${after[$i]}" -v f="$frames" \
      'BEGIN { printf "%.0f", (f > 0 ? 1000 * (b - a) / f : 0) }')
    if ((i == n - 1)); then
      per_frame+=" index $ms ms"
    else
      per_frame+=" extractor$i $ms ms"
      extractors_ms=$((extractors_ms + ms))
    fi
  done
  ((n > 1)) && per_frame+=" (extractors together $extractors_ms ms)"
  printf '%-14s %8.2f %7.0f %7.0f %6d   CPU a frame:%s\n' "$label" "$(json_number accepted_per_s "$out")" \
    "$(json_number p50 "$out")" "$(json_number p95 "$out")" "$frames" "$per_frame"
  stop_all
}

echo "$(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg); ${duration} s a run"
printf '%-14s %8s %7s %7s %6s\n' run "frames/s" p50_ms p95_ms frames
run "embedded" 0 2
run "2 extractors" 2 4
run "1 extractor" 1 2
echo "load average at the end $(cut -d' ' -f1-3 /proc/loadavg)"
