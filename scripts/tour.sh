#!/usr/bin/env bash
# Runs the five-minute tour of README.md as it is written: every line of the
# README between "<!-- tour -->" and "<!-- /tour -->" that starts with
# "placerec ", in order, against a real placerec-server (the one
# `bash scripts/run.sh` starts in the README, here on a free 127.0.0.1 port
# and a temporary database, so that it cannot collide with a server already
# on 50051; the commands find it through PLACEREC_SERVER). The tour's
# `placerec loops --follow` runs in the background until the last command
# and must have printed every loop `placerec loops` lists; its `show-loop A B`
# must name a loop the run found. Any failing command fails the tour.
# ctest runs it as tour_test (label clients); exit 77 (skipped) without the
# shared photos.
#
#   bash scripts/tour.sh                       # BIN=build/bin, PLACEREC_DATA=../shared/data
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=$(cd "${BIN:-$root/build/bin}" && pwd)
data="${PLACEREC_DATA:-${PLACEREC_DATA_DEFAULT:-$root/../shared/data}}"
if [ ! -d "$data/strecha-768" ]; then
  echo "tour: skipped: the shared photos are not at $data (set PLACEREC_DATA)"
  exit 77
fi
data=$(cd "$data" && pwd)

mapfile -t tour < <(sed -n '/^<!-- tour -->$/,/^<!-- \/tour -->$/p' "$root/README.md" |
                    sed -n 's/^ *\(placerec .*\)$/\1/p')
if [ "${#tour[@]}" -eq 0 ]; then
  echo "tour: no placerec commands between <!-- tour --> and <!-- /tour --> in README.md" >&2
  exit 1
fi

work=$(mktemp -d)
server_pid=""
follow_pid=""
finish() {
  for pid in $follow_pid $server_pid; do kill -KILL "$pid" 2>/dev/null || true; done
  rm -rf "$work"
}
trap finish EXIT
fail() {
  echo "tour: $*" >&2
  for log in "$work"/*.err "$work/server.log"; do
    if [ -s "$log" ]; then echo "--- $(basename "$log")"; tail -n 20 "$log"; fi >&2
  done
  exit 1
}

"$bin/placerec-server" --db "$work/placerec.db" --listen 127.0.0.1:0 --port-file "$work/port" \
  --metrics-listen 127.0.0.1:0 --insecure >"$work/server.log" 2>&1 &
server_pid=$!
for _ in $(seq 600); do
  [ -s "$work/port" ] && break
  kill -0 "$server_pid" 2>/dev/null || fail "placerec-server exited at start-up"
  sleep 0.1
done
[ -s "$work/port" ] || fail "placerec-server did not start within 60 s"
export PLACEREC_SERVER
PLACEREC_SERVER=$(head -n 1 "$work/port")
export PLACEREC_DATA="$data"
export PATH="$bin:$PATH"
cd "$work"
echo "tour: placerec-server on $PLACEREC_SERVER, PLACEREC_DATA=$PLACEREC_DATA"

step=0
for command in "${tour[@]}"; do
  step=$((step + 1))
  echo "+ $command"
  if [[ "$command" == *" --follow"* ]]; then
    eval "exec $command" >"$work/follow.out" 2>"$work/follow.err" &
    follow_pid=$!
    for _ in $(seq 100); do
      grep -q 'following new loops' "$work/follow.err" 2>/dev/null && break
      kill -0 "$follow_pid" 2>/dev/null || fail "'$command' ended at once"
      sleep 0.1
    done
    sleep 1  # the watch call itself starts just after that line
    continue
  fi
  eval "$command" >"$work/$step.out" 2>"$work/$step.err" || fail "'$command' failed (exit $?)"
  cat "$work/$step.out"
  case "$command" in
    "placerec loops"*) cp "$work/$step.out" "$work/loops.out" ;;
    "placerec show-loop "*)
      read -r -a words <<<"$command"
      [ -f "$work/loops.out" ] || fail "the tour draws a loop before listing the loops"
      grep -Eq "scene ${words[2]} \(.* -> scene ${words[3]} \(|scene ${words[3]} \(.* -> scene ${words[2]} \(" \
        "$work/loops.out" ||
        fail "scenes ${words[2]} and ${words[3]} are no loop of this run: update the tour in README.md"
      ;;
  esac
done

loops=$(grep -c '^loop ' "$work/loops.out" || true)
[ "$loops" -gt 0 ] || fail "the tour found no loop"
if [ -n "$follow_pid" ]; then
  for _ in $(seq 100); do  # a watcher hears of a loop just after its frame is answered
    [ "$(grep -c '^loop ' "$work/follow.out" || true)" -ge "$loops" ] && break
    sleep 0.1
  done
  kill -TERM "$follow_pid"
  wait "$follow_pid" || fail "placerec loops --follow did not stop cleanly on SIGTERM (exit $?)"
  follow_pid=""
  diff <(grep '^loop ' "$work/follow.out") <(grep '^loop ' "$work/loops.out") >&2 ||
    fail "placerec loops --follow printed other loops than placerec loops"
fi
kill -TERM "$server_pid"
wait "$server_pid" || fail "placerec-server did not stop cleanly on SIGTERM (exit $?)"
server_pid=""
echo "tour: the ${#tour[@]} placerec commands of README.md ran as written; $loops loops, all seen by the follower"
