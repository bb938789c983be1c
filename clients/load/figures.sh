#!/usr/bin/env bash
# The load figures of clients/README.md ("Load figures") on this machine:
# the single-thread pipeline median (placerec-bench-pipeline), then
# placerec-load against a fresh placerec-server with 2 workers per run, on
# strecha-768/tour: 4 robots closed loop (window 1 and 2), open loop at 50% and
# 90% of the better closed-loop rate, and at twice it on 4 streams (without and
# with a client window) and on 16 robots' unary calls (more calls at once than
# the server admits, so the excess is refused). The server's VmRSS is read from /proc every second:
# before the run, 10 s into it, at its end, and its peak (VmHWM).
#
#   bash clients/load/figures.sh [DURATION_S]      # default 60 s a run; BIN=build/bin
#   RUNS_OUT=runs.jsonl ...                         # also keep placerec-load's JSON of each run
set -euo pipefail
cd "$(dirname "$0")/../.."
bin="${BIN:-build/bin}"
data="${PLACEREC_DATA:-$(cd .. && pwd)/shared/data}"
sequence="$data/strecha-768/tour/sequence.txt"
duration="${1:-60}"
work="$(mktemp -d)"
server_pid=""

stop_server() {
  if [ -n "$server_pid" ]; then
    kill "$server_pid" 2>/dev/null || true
    wait "$server_pid" 2>/dev/null || true
    server_pid=""
  fi
}
trap 'stop_server; rm -rf "$work"' EXIT

start_server() {
  rm -f "$work"/port "$work"/load.db*
  "$bin/placerec-server" --db "$work/load.db" --listen 127.0.0.1:0 --port-file "$work/port" --insecure \
    --metrics-listen "" --workers 2 --log-level error >>"$work/server.log" 2>&1 &
  server_pid=$!
  for _ in $(seq 600); do
    if [ -s "$work/port" ]; then return 0; fi
    sleep 0.1
  done
  echo "figures: the server did not start:" >&2
  cat "$work/server.log" >&2
  exit 1
}

# json_number KEY JSON: the number under the last KEY in placerec-load's
# one-line JSON (the greedy match: "window" is dropped.window), 0 if absent.
json_number() {
  local n
  n=$(sed -n "s/.*\"$1\":\([-0-9.e+]*\).*/\1/p" <<<"$2")
  echo "${n:-0}"
}
status_kb() { awk -v key="$2:" '$1 == key { print $2 }' "/proc/$1/status" 2>/dev/null; }

mb() { awk -v k="${1:-0}" 'BEGIN { printf "%.0f", k / 1024 }'; }
run() {
  local label="$1" robots="$2"
  shift 2
  start_server
  local rss_before out peak
  rss_before=$(status_kb "$server_pid" VmRSS)
  : >"$work/rss"
  (while kill -0 "$server_pid" 2>/dev/null; do status_kb "$server_pid" VmRSS >>"$work/rss" || true; sleep 1; done) &
  local sampler=$!
  out=$("$bin/placerec-load" --server "$(cat "$work/port")" --sequence "$sequence" --robots "$robots" \
    --duration "$duration" --json "$@")
  peak=$(status_kb "$server_pid" VmHWM)
  local rss_end
  rss_end=$(status_kb "$server_pid" VmRSS)
  stop_server
  wait "$sampler" 2>/dev/null || true
  local dropped
  dropped=$(($(json_number flow_control "$out") + $(json_number window "$out") + $(json_number busy "$out")))
  printf '%-34s %8.2f %7.0f %7.0f %7.0f %7.0f %8d %9s %8d %s, %s, %s, %s\n' "$label" \
    "$(json_number accepted_per_s "$out")" "$(json_number p50 "$out")" "$(json_number p95 "$out")" \
    "$(json_number p99 "$out")" "$(json_number max "$out")" "$dropped" \
    "$(json_number RESOURCE_EXHAUSTED "$out")" "$(json_number unanswered "$out")" \
    "$(mb "$rss_before")" "$(mb "$(sed -n 10p "$work/rss")")" "$(mb "$rss_end")" "$(mb "$peak")"
  echo "$label: $out" >>"$work/runs.jsonl"
  last="$out"
}

# PIPELINE_MS skips the benchmark (a median measured earlier in the same session).
pipeline_ms="${PIPELINE_MS:-$(PLACEREC_DATA="$data" "$bin/placerec-bench-pipeline" | awk '$1 == "total" { print $2; exit }')}"
echo "single-thread pipeline median: $pipeline_ms ms; 2 workers / pipeline = $(awk -v p="$pipeline_ms" \
  'BEGIN { printf "%.2f", 2000 / p }') frames/s; load average $(cut -d' ' -f1-3 /proc/loadavg)"

printf '%-34s %8s %7s %7s %7s %7s %8s %9s %8s %s\n' run "accept/s" p50_ms p95_ms p99_ms max_ms dropped \
  exhausted unanswer "server RSS MB: before, at 10 s, at end, peak"
run "closed loop, 4 streams, window 1" 4
closed=$(json_number accepted_per_s "$last")
run "closed loop, 4 streams, window 2" 4 --window 2
closed=$(awk -v a="$closed" -v b="$(json_number accepted_per_s "$last")" 'BEGIN { print (b > a ? b : a) }')
per_robot() { awk -v c="$closed" -v f="$1" -v n="$2" 'BEGIN { printf "%.4f", c * f / n }'; }
run "open loop 50%, 4 streams" 4 --rate "$(per_robot 0.5 4)"
run "open loop 90%, 4 streams" 4 --rate "$(per_robot 0.9 4)"
run "open loop 200%, 4 streams" 4 --rate "$(per_robot 2.0 4)"
run "open loop 200%, 4 streams, window 2" 4 --rate "$(per_robot 2.0 4)" --window 2
run "open loop 200%, 16 robots unary" 16 --rate "$(per_robot 2.0 16)" --unary
echo "closed-loop rate $closed frames/s = $(awk -v c="$closed" -v p="$pipeline_ms" \
  'BEGIN { printf "%.0f", 100 * c * p / 2000 }')% of 2 / pipeline; load average $(cut -d' ' -f1-3 /proc/loadavg)"
cp "$work/runs.jsonl" "${RUNS_OUT:-/dev/null}"
