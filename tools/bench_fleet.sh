#!/usr/bin/env bash
# Fleet benchmark (docs/fleet.md, "Benchmark"): a real mosquitto broker on 127.0.0.1, avc-collect
# into SQLite (synchronous=FULL, one COMMIT per batch of messages read), and the uplink driven by
# tests/fleet/uplink_feeder (synthetic events through the real event log with group commit: the
# events due at that moment, at most GROUP, written then one fdatasync; and the real uplink).
#   [SYNC=full|normal] [GROUP=64] [RATE=0] tools/bench_fleet.sh [BUILD_DIR] [BACKLOG]
#   (defaults: full, 64, 0, build/host-release, 100000)
# GROUP=1 is the old one-fdatasync-per-event log; RATE is the offered load of the sustained run
# in events/s (0: as fast as the log syncs).
# SYNC is the collector's --sync: full fsyncs each row (survives a power loss of the central host),
# normal does not (WAL: a row survives a crash of the collector or the broker, not a power loss).
# BENCH_DIR (default /tmp) holds the event log, the broker's persistence and the database:
# BENCH_DIR=/dev/shm takes the disk's fsync cost out and leaves the fleet path's own.
# Prints:
#  1. sustained end to end: 20,000 events offered at RATE (0: as fast as the log syncs), until
#     the last row is in SQLite (events/s);
#  2. catch-up: BACKLOG events logged while the broker is down, then the broker started: time
#     until the uplink has every PUBACK and until the collector has every row;
#  3. the uplink process's RSS every RSS_EVERY_S (10) s while the broker is down (must stay flat);
#     then, if the build has avcd and avc-sim, the real avcd: `avcd replay --realtime` of a
#     simulated session (AVCD_VEHICLES cars, default 12) on that lane, the broker still down and
#     the backlog behind it, its RSS sampled every 2 s (must stay flat too).
set -euo pipefail
build=${1:-build/host-release}
backlog=${2:-100000}
sync=${SYNC:-full}
group=${GROUP:-64}
rate=${RATE:-0}
bin=$build/bin
for b in uplink_feeder avc-collect; do
  [ -x "$bin/$b" ] || { echo "bench_fleet: $bin/$b missing (cmake --build $build --target uplink_feeder avc-collect)" >&2; exit 1; }
done
command -v sqlite3 >/dev/null || { echo "bench_fleet: needs the sqlite3 command" >&2; exit 1; }
tmp=$(mktemp -d "${BENCH_DIR:-/tmp}/bench_fleet.XXXXXX")
broker_pid="" collector_pid="" avcd_pid=""
cleanup() {
  [ -n "$avcd_pid" ] && kill "$avcd_pid" 2>/dev/null || true
  [ -n "$collector_pid" ] && kill "$collector_pid" 2>/dev/null || true
  [ -n "$broker_pid" ] && kill "$broker_pid" 2>/dev/null || true
  wait 2>/dev/null || true
  rm -rf "$tmp"
}
trap cleanup EXIT
port=$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
url="mqtt://127.0.0.1:$port"
db=$tmp/fleet.db
mkdir -p "$tmp/persist"
cat >"$tmp/mosquitto.conf" <<CONF
user $(id -un)
allow_anonymous true
persistence true
persistence_location $tmp/persist/
max_queued_messages 0
log_dest file $tmp/mosquitto.log
listener $port 127.0.0.1
CONF
now() { date +%s.%N; }
broker_start() {
  /usr/sbin/mosquitto -c "$tmp/mosquitto.conf" 2>>"$tmp/mosquitto.stderr" & broker_pid=$!
  for _ in $(seq 100); do (exec 3<>/dev/tcp/127.0.0.1/"$port") 2>/dev/null && return 0; sleep 0.1; done
  echo "bench_fleet: mosquitto did not start" >&2; exit 1
}
broker_stop() { kill -TERM "$broker_pid"; wait "$broker_pid" 2>/dev/null || true; broker_pid=""; }
rows() { sqlite3 "$db" "PRAGMA busy_timeout=5000; SELECT COUNT(*) FROM events WHERE lane = '$1';" 2>/dev/null | tail -1 || echo 0; }
wait_rows() {  # lane n: waits until the lane has n rows
  while [ "$(rows "$1")" -lt "$2" ]; do sleep 0.2; done
}
conf() {  # lane -> config file
  cat >"$tmp/$1.conf" <<CONF
[events]
path = $tmp/$1/events.jsonl
rotate_bytes = 16M
keep = 20
echo_stdout = false
[uplink]
enabled = true
url = $url
site = bench
lane = $1
offset_file = $tmp/$1/uplink.offset
CONF
  mkdir -p "$tmp/$1"
  echo "$tmp/$1.conf"
}

broker_start
"$bin/avc-collect" run --url "$url" --db "$db" --client-id bench-collector --sync "$sync" --stats-interval 0 2>"$tmp/collect.err" &
collector_pid=$!
sleep 1
echo "bench_fleet: build $build, files in $(df --output=fstype "$tmp" | tail -1) ${BENCH_DIR:-/tmp}, collector --sync $sync, broker mosquitto $(/usr/sbin/mosquitto -h 2>/dev/null | head -1 | awk '{print $3}'), $(nproc) cores"

# 1. Sustained end to end.
n=20000
c=$(conf steady)
t0=$(now)
"$bin/uplink_feeder" --config "$c" --count $n --rate "$rate" --group "$group" --drain 300 2>"$tmp/steady.err"
t1=$(now)
wait_rows steady $n
t2=$(now)
log_s=$(grep -o 'in [0-9.]* s (' "$tmp/steady.err" | awk '{print $2}')
per_sync=$(grep -o '[0-9.]* events per fdatasync' "$tmp/steady.err" | awk '{print $1}')
awk -v n=$n -v a="$t0" -v b="$t1" -v c="$t2" -v l="$log_s" -v g="$per_sync" -v r="$rate" -v m="$group" 'BEGIN {
  printf "sustained: %d events offered at %s/s (0: unpaced), groups of <= %d: logged in %.2f s = %.0f/s (%.1f events per fdatasync); all acknowledged in %.2f s; all in SQLite in %.2f s = %.0f events/s end to end\n", n, r, m, l, n / l, g, b - a, c - a, n / (c - a) }'

# 2. + 3. Backlog with the broker down, RSS sampled, then catch-up.
broker_stop
c=$(conf backlog)
"$bin/uplink_feeder" --config "$c" --count "$backlog" --rate 0 --group "$group" --drain 0 --rss-every "${RSS_EVERY_S:-10}" 2>"$tmp/backlog.err"
{ grep -o 't=[0-9.]* s logged=[0-9]* acked=[0-9]* rss_kib=[0-9]*' "$tmp/backlog.err" || true; } | sed 's/^/broker down: /'
{ grep -o 'done: .*' "$tmp/backlog.err" || true; } | sed 's/^/broker down: /'
if [ -x "$bin/avcd" ] && [ -x "$bin/avc-sim" ]; then
  "$bin/avc-sim" session --vehicles "${AVCD_VEHICLES:-12}" --out "$tmp/session" --no-frames --no-pedestrians --seed 13 \
    --lead-in-s 1 --motion constant --min-speed-kmh 40 --max-speed-kmh 60 --classes sedan,hatchback,van,suv --quiet
  printf '\n[gpio]\nbackend = none\n' >>"$c"
  "$bin/avcd" replay "$tmp/session" --model "$(dirname "$0")/../models/default.avcm" --speed truth --config "$c" \
    --events "$tmp/backlog/events.jsonl" --realtime --quiet 2>"$tmp/avcd.err" & avcd_pid=$!
  t0=$(now)
  while kill -0 "$avcd_pid" 2>/dev/null; do
    rss=$(awk '/^VmRSS:/ {print $2}' "/proc/$avcd_pid/status" 2>/dev/null || true)
    last=$(tail -c 4096 "$tmp/backlog/events.jsonl" | grep -o '"seq":[0-9]*' | tail -1 | cut -d: -f2)
    [ -n "$rss" ] && echo "avcd, broker down: t=$(awk -v a="$t0" -v b="$(now)" 'BEGIN {printf "%.0f", b - a}') s last logged seq=${last:-0} rss_kib=$rss"
    sleep 2
  done
  wait "$avcd_pid" || echo "avcd replay failed: $(tail -3 "$tmp/avcd.err")"
  { grep -o 'uplink: connecting.*' "$tmp/avcd.err" | head -1 || true; } | sed 's/^/avcd: /'
  { grep -o 'events=.*(final)' "$tmp/avcd.err" | tail -1 || true; } | sed 's/^/avcd: /'
fi
backlog=$(cat "$tmp"/backlog/events.jsonl* | wc -l)  # the feeder's and avcd's events
broker_start
t0=$(now)
"$bin/uplink_feeder" --config "$c" --count 0 --drain 3600 2>"$tmp/catchup.err"
t1=$(now)
wait_rows backlog "$backlog"
t2=$(now)
awk -v n="$backlog" -v a="$t0" -v b="$t1" -v c="$t2" 'BEGIN {
  printf "catch-up: %d backlogged events: all acknowledged by the broker in %.2f s (%.0f/s); all in SQLite in %.2f s (%.0f/s)\n", n, b - a, n / (b - a), c - a, n / (c - a) }'
{ grep -o 'done: .*' "$tmp/catchup.err" || true; } | sed 's/^/catch-up: /'
dups=$(sqlite3 "$db" "SELECT COUNT(*) - COUNT(DISTINCT lane || '/' || seq) FROM events;")
echo "collector: $(sqlite3 "$db" 'SELECT COUNT(*) FROM events;') rows, $dups duplicate (site, lane, seq)"
kill -TERM "$collector_pid"; wait "$collector_pid" 2>/dev/null || true; collector_pid=""
{ grep -o 'stopped: .*' "$tmp/collect.err" || true; } | sed 's/^/collector: /'
