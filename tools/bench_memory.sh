#!/usr/bin/env bash
# avcd memory benchmark (issue 11 §3; docs/avcd.md "Memory budget"): prints figures, asserts
# nothing. Peak RSS (/usr/bin/time -v, the kernel's high-water mark) of
#   avcd replay SESSION --model models/default.avcm --events E --quiet --status-interval 0 [--speed truth]
# on simulated sessions (avc-sim): the libraries alone (avcd --help), start-up only (no vehicle),
# the demo's traffic (tools/demo.sh: 30 vehicles, seed 7) without and with the camera, and the
# worst cases the buffers are sized from (buses and trucks at walking pace; the simulator's
# longest bus, 13.35 m, at walking pace and at its slowest, 2 km/h, 905 of the 1024 rows).
# With the camera it also samples /proc/PID/smaps_rollup every 0.2 s and splits the largest
# sample into file pages (libraries, the model) and anonymous memory (heap, buffers, stacks).
#
#   tools/bench_memory.sh [--vehicles N] [--seed S] [--no-camera]
# Needs the host-release build (avcd, avc-sim) and /usr/bin/time. The camera session of 30
# vehicles is about 1.5 GB of frames (in $TMPDIR, deleted at the end).
set -euo pipefail
cd "$(dirname "$0")/.."
N=30; SEED=7; CAMERA=1
while [ $# -gt 0 ]; do
  case "$1" in
    --vehicles) N=$2; shift 2 ;;
    --seed) SEED=$2; shift 2 ;;
    --no-camera) CAMERA=0; shift ;;
    *) echo "bench_memory.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
BIN=build/host-release/bin MODEL=models/default.avcm
[ -x "$BIN/avcd" ] && [ -x "$BIN/avc-sim" ] ||
  { echo "bench_memory.sh: needs $BIN/avcd and $BIN/avc-sim (cmake --build --preset host-release)" >&2; exit 1; }
tmp=$(mktemp -d "${TMPDIR:-/tmp}/bench_memory.XXXXXX") && trap 'rm -rf "$tmp"' EXIT

peak() {  # $1 label, rest: the command -> one line: peak RSS, and the events' largest cloud
  local label=$1; shift
  rm -f "$tmp/ev.jsonl"
  /usr/bin/time -v "$@" 2> "$tmp/time.txt" >/dev/null || true
  /usr/bin/python3 - "$tmp/ev.jsonl" "$tmp/time.txt" "$label" <<'PY'
import json, os, re, sys
ev = [json.loads(l) for l in open(sys.argv[1]) if l.strip()] if os.path.exists(sys.argv[1]) else []
kb = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", open(sys.argv[2]).read()).group(1))
extra = ""
if ev:
    big = max(ev, key=lambda e: e["points"])
    extra = (f" ({len(ev)} events; largest cloud {big['points']} points, {big['scans']} scans, length"
             f" {big['length_m']:.2f} m; {sum(e['truncated'] for e in ev)} truncated)")
print(f"  {sys.argv[3]:<62} peak RSS {kb / 1024:5.1f} MiB{extra}")
PY
}
replay() {  # $1 label, $2 session, rest: options
  local label=$1 s=$2; shift 2
  peak "$label" "$BIN/avcd" replay "$s" --model "$MODEL" --events "$tmp/ev.jsonl" --quiet --status-interval 0 "$@"
}

echo "avcd memory benchmark: $(uname -m), model $MODEL ($(stat -c %s "$MODEL") bytes), peak RSS from /usr/bin/time -v"
peak "libraries and static start-up (avcd --help)" "$BIN/avcd" --help
"$BIN/avc-sim" session --vehicles 0 --seed "$SEED" --out "$tmp/e" --quiet --no-frames --no-pedestrians --lead-in-s 1
replay "start-up only (no vehicle), --speed truth" "$tmp/e" --speed truth
rm -rf "$tmp/e"
sim_args=(--vehicles "$N" --seed "$SEED" --out "$tmp/s" --quiet)
[ "$CAMERA" = 1 ] || sim_args+=(--no-frames)
"$BIN/avc-sim" session "${sim_args[@]}"
replay "$N vehicles (avc-sim session --seed $SEED), --speed truth" "$tmp/s" --speed truth
if [ "$CAMERA" = 1 ]; then
  replay "$N vehicles, with the camera (the target: <= 40 MiB)" "$tmp/s"
  # Where the peak is: file pages (libraries, the mapped model) vs anonymous memory.
  rm -f "$tmp/ev.jsonl"
  "$BIN/avcd" replay "$tmp/s" --model "$MODEL" --events "$tmp/ev.jsonl" --quiet --status-interval 0 >/dev/null 2>&1 &
  pid=$!
  /usr/bin/python3 - "$pid" <<'PY'
import sys, time
pid, best = sys.argv[1], None
while True:
    try:
        f = {l.split(':')[0]: int(l.split()[1]) for l in open(f"/proc/{pid}/smaps_rollup") if l.endswith("kB\n")}
    except (OSError, ValueError, IndexError):
        break
    if best is None or f.get("Rss", 0) > best.get("Rss", 0):
        best = f
    time.sleep(0.2)
if best:
    rss, anon = best["Rss"], best.get("Anonymous", 0)
    print(f"  largest sample (smaps_rollup, every 0.2 s): {rss / 1024:.1f} MiB = file pages {(rss - anon) / 1024:.1f} MiB"
          f" (libraries, the model) + anonymous {anon / 1024:.1f} MiB (heap, buffers, stacks)")
PY
  wait "$pid" || true
fi
rm -rf "$tmp/s"
"$BIN/avc-sim" session --vehicles 10 --seed 3 --classes bus,truck --min-speed-kmh 3 --max-speed-kmh 3.6 --no-stops \
  --no-frames --out "$tmp/w" --quiet
replay "worst case: 10 buses and trucks at 3-3.6 km/h, --speed truth" "$tmp/w" --speed truth
rm -rf "$tmp/w"
for kmh in "3 3.6" "2 2"; do
  set -- $kmh
  "$BIN/avc-sim" session --vehicles 1 --seed 16 --classes bus --min-speed-kmh "$1" --max-speed-kmh "$2" --no-stops \
    --no-frames --no-pedestrians --lead-in-s 1 --out "$tmp/b" --quiet
  replay "the 13.35 m bus at $1-$2 km/h, --speed truth" "$tmp/b" --speed truth
  rm -rf "$tmp/b"
done
