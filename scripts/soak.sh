#!/usr/bin/env bash
# Soak: open-loop load at 70% of the measured capacity with several robots
# against a real server for a given time (default 600 s), sampling about
# once a second the server's resident memory, the index's own memory and
# SQLite's (GetStats index_memory_bytes and sqlite_memory_bytes, through the
# placerec CLI), file descriptors, threads and -wal size. Every frame is a
# new scene kept in memory, so resident memory must grow by what the index
# holds, and SQLite's page caches fill towards their bound; what is measured
# for leaks is the rest, resident memory minus the index and SQLite. Fails
# when, after the first fifth (warm-up), that rest grows by 5% or more
# (median of the last third of the samples against the first third), the
# descriptor or thread count changes, the -wal file exceeds its bound, or
# any answer other than OK / RESOURCE_EXHAUSTED comes back.
# With MAX_SCENES=N the server runs with --max-scenes N (below what the run
# stores, so retention evicts all along): then the index is bounded too, and
# the whole resident memory and the database files (the database and its
# -descriptors file) must stay flat after warm-up (< 5% growth, the same
# trend measure, warm-up the first half), not only the memory beside the index.
#   bash scripts/soak.sh [SECONDS] [ROBOTS]          (CI runs 90 s, and 240 s with MAX_SCENES=40)
#   MAX_SCENES=N ...       the bounded mode above
#   SAMPLES_OUT=FILE ...   also keep the samples (time, RSS kB, fds, threads, -wal bytes, index kB, database kB,
#                          SQLite kB)
# Needs a build (scripts/build.sh) and the shared data ($PLACEREC_DATA).
set -euo pipefail
cd "$(dirname "$0")/.."
duration="${1:-600}"
robots="${2:-4}"
max_scenes="${MAX_SCENES:-0}"
bin=build/bin
data="${PLACEREC_DATA:-$(cd .. && pwd)/shared/data}"
sequence="$data/strecha-768/tour/sequence.txt"
if [ ! -f "$sequence" ]; then echo "soak: $sequence not found (set PLACEREC_DATA)"; exit 1; fi
work="$(mktemp -d)"
trap 'kill "$server_pid" 2>/dev/null || true; rm -rf "$work"' EXIT

"$bin/placerec-server" --db "$work/soak.db" --listen 127.0.0.1:0 --port-file "$work/port" --insecure \
  --metrics-listen "" --log-level warn --max-scenes "$max_scenes" 2>"$work/server.log" &
server_pid=$!
for _ in $(seq 1 600); do [ -s "$work/port" ] && break; sleep 0.1; done
address="$(cat "$work/port")"

# Capacity: closed loop (as fast as answered) for 45 s, long enough for the
# database to hold every place of the sequence several times, so that each
# frame's decision compares as many candidates as it will later.
"$bin/placerec-load" --server "$address" --sequence "$sequence" --robots "$robots" --duration 45 --json \
  >"$work/capacity.json"
capacity=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['accepted_per_s'])" "$work/capacity.json")
rate=$(python3 -c "import sys; print(round(0.7 * float(sys.argv[1]) / int(sys.argv[2]), 3))" "$capacity" "$robots")
echo "soak: capacity ${capacity} frames/s; ${duration} s at 70% (${rate} frames/s per robot, ${robots} robots)"

sample() {
  local memory rss fds threads wal index sqlite files
  memory=$("$bin/placerec" stats --server "$address" --json |
           python3 -c "import json,sys; s = json.load(sys.stdin); print(s['index_memory_bytes'] // 1024, s['sqlite_memory_bytes'] // 1024)")
  read -r index sqlite <<<"$memory"
  rss=$(awk '/VmRSS/ {print $2}' "/proc/$server_pid/status")
  threads=$(awk '/Threads/ {print $2}' "/proc/$server_pid/status")
  fds=$(ls "/proc/$server_pid/fd" | wc -l)
  wal=$(stat -c %s "$work/soak.db-wal" 2>/dev/null || echo 0)
  files=$(( ($(stat -c %s "$work/soak.db") + $(stat -c %s "$work/soak.db-descriptors")) / 1024 ))
  echo "$(date +%s) $rss $fds $threads $wal $index $files $sqlite"
}
"$bin/placerec-load" --server "$address" --sequence "$sequence" --robots "$robots" --rate "$rate" \
  --duration "$duration" --json >"$work/soak.json" &
load_pid=$!
while kill -0 "$load_pid" 2>/dev/null; do sample >>"$work/samples.txt"; sleep 0.5; done
wait "$load_pid"
sample >>"$work/samples.txt"

if [ -n "${SAMPLES_OUT:-}" ]; then cp "$work/samples.txt" "$SAMPLES_OUT"; fi
python3 - "$work/samples.txt" "$work/soak.json" "$max_scenes" <<'PY'
import json, statistics, sys
rows = [list(map(int, l.split())) for l in open(sys.argv[1]) if l.strip()]
load = json.load(open(sys.argv[2]))
bounded = int(sys.argv[3]) > 0
# Warm-up: the first fifth; with the index bounded, the first half (the
# descriptor file's free extents settle over the first few hundred evictions).
warm = rows[len(rows) // 2:] if bounded else rows[len(rows) // 5:]
rss0, rss1 = warm[0][1], warm[-1][1]
rest = [r[1] - r[5] - r[7] for r in warm]  # resident kB held by neither the index nor SQLite
# Growth as a trend: the median of the last third of the samples after
# warm-up against the median of the first third. The frames in flight at
# one sample move resident memory by tens of MB either way (a frame's
# buffers, given back to the system or not); over thirds of a minute's
# samples that noise stays under 3% (tests/README.md "Soak").
third = max(1, len(rest) // 3)
def trend(values):
    early, late = statistics.median(values[:third]), statistics.median(values[-third:])
    return early, late, (late - early) / early * 100
rest_early, rest_late, growth = trend(rest)
rss_early, rss_late, rss_growth = trend([r[1] for r in warm])
files_early, files_late, files_growth = trend([r[6] for r in warm])
fds = {r[2] for r in warm}
threads = {r[3] for r in warm}
wal_max = max(r[4] for r in rows)
codes = dict(load.get("answers", {}))
for c, n in load.get("stream_errors", {}).items(): codes["stream " + c] = n
bad = {c: n for c, n in codes.items() if c not in ("OK", "RESOURCE_EXHAUSTED")}
print(f"soak: {load.get('accepted', '?')} frames accepted, {load.get('accepted_per_s', '?')} frames/s, "
      f"p99 {load.get('latency_ms', {}).get('p99', '?')} ms")
print(f"soak: resident memory after warm-up {rss0} kB -> {rss1} kB ({(rss1 - rss0) / rss0 * 100:+.1f}%), "
      f"of which the index {warm[0][5]} kB -> {warm[-1][5]} kB")
print(f"soak: SQLite's memory {warm[0][7]} kB -> {warm[-1][7]} kB")
print(f"soak: resident memory minus the index and SQLite {rest_early:.0f} kB -> {rest_late:.0f} kB ({growth:+.2f}%; "
      f"range {min(rest)}-{max(rest)} kB)")
print(f"soak: file descriptors {sorted(fds)}, threads {sorted(threads)}, -wal max {wal_max / 1e6:.1f} MB")
if bounded:
    print(f"soak: --max-scenes {sys.argv[3]}: resident memory {rss_early:.0f} kB -> {rss_late:.0f} kB "
          f"({rss_growth:+.2f}%), database files {files_early:.0f} kB -> {files_late:.0f} kB ({files_growth:+.2f}%)")
print(f"soak: answers by status {codes}")
failed = []
if growth >= 5: failed.append("resident memory beside the index and SQLite grew by 5% or more")
if max(fds) - min(fds) > 2: failed.append("file descriptors not flat")
if max(threads) - min(threads) > 2: failed.append("threads not flat")
if wal_max > 80 << 20: failed.append("-wal file over 80 MB")
if bad: failed.append(f"unexpected answers {bad}")
if bounded and rss_growth >= 5: failed.append("resident memory grew by 5% or more with the index bounded")
if bounded and files_growth >= 5: failed.append("database files grew by 5% or more with the index bounded")
if failed:
    print("soak: FAILED: " + "; ".join(failed)); sys.exit(1)
print("soak: passed")
PY
kill -TERM "$server_pid"; wait "$server_pid"
