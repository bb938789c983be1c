#!/usr/bin/env bash
# Runs one abuse client against a fresh placerec-server on 127.0.0.1 and
# reports the server's resident memory before, at its peak during, and after
# (5 s and 20 s after the client ends), and the wall time of another client's GetStats
# on its own connection, sampled every 0.2 s meanwhile (count, p50, p99, max,
# failures). Issue 17's goals: memory within +300 MB of before, GetStats p99
# under 1 s, the server answering afterwards.
#
#   bash tests/abuse/measure.sh rapid-reset [SERVER OPTIONS...]
#   STREAMS=200000 SECONDS_MAX=60 bash tests/abuse/measure.sh rapid-reset   # the issue's long variant
#   bash tests/abuse/measure.sh idle-connections    # 1,000 connections held 20 s
#   bash tests/abuse/measure.sh idle-streams        # 500 StreamFrames calls (5 connections x 100) held 20 s
#   bash tests/abuse/measure.sh slow-sender         # one StreamFrames message sent a byte per 100 ms for 20 s
#   VIA_NGINX=1 bash tests/abuse/measure.sh rapid-reset   # the same through nginx in front (below)
#
# With VIA_NGINX=1 the server is behind Debian's nginx configured by
# docker/nginx/front.conf.template, on a port of its own: the clients and
# the probe connect to nginx, the attacking client from 127.0.0.2 (another
# host, for nginx's per-address limits) and, for rapid-reset, reconnecting
# whenever nginx closes its connection. nginx's own resident memory (master
# and worker) is reported beside the server's.
#
# The GetStats probe is the placerec CLI, whose start-up is about 200 ms of
# each figure (0.20 s against an idle server).
set -euo pipefail
cd "$(dirname "$0")/../.."
kind="${1:?rapid-reset, idle-connections, idle-streams or slow-sender}"
shift
bin="${BUILD_DIR:-build}/bin"
dir="$(mktemp -d)"
nginx_pid=""
trap 'kill "$server" $nginx_pid 2>/dev/null || true; wait 2>/dev/null || true; rm -rf "$dir"' EXIT

web=()
if [ -n "${VIA_NGINX:-}" ]; then web=(--http-listen 127.0.0.1:0 --http-port-file "$dir/http_port"); fi
"$bin/placerec-server" --insecure --listen 127.0.0.1:0 --port-file "$dir/port" --metrics-listen "" \
  --db "$dir/a.db" --log-level warn "${web[@]}" "$@" 2> "$dir/server.log" &
server=$!
for _ in $(seq 100); do [ -s "$dir/port" ] && break; sleep 0.1; done
address="$(cat "$dir/port")"
rss() { awk '/VmRSS/ {print int($2 / 1024)}' "/proc/$server/status"; }
hwm() { awk '/VmHWM/ {print int($2 / 1024)}' "/proc/$server/status"; }
client_args=()
if [ -n "${VIA_NGINX:-}" ]; then
  front_port="$(/usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
  mkdir -p "$dir/nginx" && chmod 777 "$dir/nginx"
  for _ in $(seq 100); do [ -s "$dir/http_port" ] && break; sleep 0.1; done
  sed -e "s|@PREFIX@|$dir/nginx|g" -e "s|@LISTEN@|127.0.0.1:$front_port|g" -e "s|@UPSTREAM@|$address|g" \
    -e "s|@WEB@|$(cat "$dir/http_port")|g" docker/nginx/front.conf.template > "$dir/nginx/nginx.conf"
  /usr/sbin/nginx -p "$dir/nginx" -c "$dir/nginx/nginx.conf" -g 'daemon off;' 2> "$dir/nginx/stderr" &
  nginx_pid=$!
  for _ in $(seq 50); do (exec 3<>"/dev/tcp/127.0.0.1/$front_port") 2>/dev/null && break; sleep 0.1; done
  address="127.0.0.1:$front_port"
  client_args=(--source 127.0.0.2)
fi
# nginx's master and workers together (0 without nginx).
nginx_rss() {
  local total=0
  for p in $nginx_pid $(pgrep -P "${nginx_pid:-0}" 2>/dev/null); do
    total=$(( total + $(awk '/VmRSS/ {print int($2 / 1024)}' "/proc/$p/status" 2>/dev/null || echo 0) ))
  done
  echo "$total"
}
before="$(rss)"
nginx_before="$(nginx_rss)"
nginx_peak="$nginx_before"

case "$kind" in
  rapid-reset)
    /usr/bin/python3 tests/abuse/rapid_reset.py "$address" --streams "${STREAMS:-20000}" \
      --seconds "${SECONDS_MAX:-15}" ${VIA_NGINX:+--reconnect} "${client_args[@]}" > "$dir/client.json" &
    ;;
  idle-connections)
    /usr/bin/python3 tests/abuse/idle_clients.py "$address" --connections 1000 --seconds 20 "${client_args[@]}" \
      > "$dir/client.json" &
    ;;
  idle-streams)
    /usr/bin/python3 tests/abuse/idle_clients.py "$address" --connections 5 --streams 100 --seconds 20 "${client_args[@]}" \
      > "$dir/client.json" &
    ;;
  slow-sender)
    /usr/bin/python3 tests/abuse/idle_clients.py "$address" --connections 1 --streams 1 --trickle 0.1 "${client_args[@]}" \
      --seconds 20 > "$dir/client.json" &
    ;;
  *) echo "unknown kind $kind" >&2; exit 2 ;;
esac
client=$!

: > "$dir/probe"
while kill -0 "$client" 2>/dev/null; do
  start=$(date +%s%N)
  if "$bin/placerec" stats --server "$address" --timeout 10 > /dev/null 2>&1; then
    echo $(( ($(date +%s%N) - start) / 1000000 )) >> "$dir/probe"
  else
    echo fail >> "$dir/probe"
  fi
  now_nginx="$(nginx_rss)"
  [ "$now_nginx" -gt "$nginx_peak" ] && nginx_peak="$now_nginx"
  sleep 0.2
done
wait "$client" || true
peak="$(hwm)"
sleep 5
after5="$(rss)"
sleep 15
after20="$(rss)"
answering=no
"$bin/placerec" stats --server "$address" --timeout 10 > /dev/null 2>&1 && answering=yes

failures=$(grep -c fail "$dir/probe" || true)
grep -v fail "$dir/probe" | sort -n > "$dir/ms" || true
count=$(wc -l < "$dir/ms")
pick() { [ "$count" -gt 0 ] && sed -n "$(( ($1 * count + 99) / 100 ))p" "$dir/ms" || echo -; }
echo "client: $(cat "$dir/client.json")"
echo "server resident MB: before $before, peak $peak, 5 s after $after5, 20 s after $after20; answering after: $answering"
if [ -n "$nginx_pid" ]; then
  echo "nginx resident MB (master and worker): before $nginx_before, peak sampled $nginx_peak, after $(nginx_rss)"
fi
echo "GetStats during (ms): $count answered, p50 $(pick 50), p99 $(pick 99), max $(tail -1 "$dir/ms" 2>/dev/null || echo -), $failures failed"
