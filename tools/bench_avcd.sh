#!/usr/bin/env bash
# avcd benchmark (issue 6): prints figures, asserts nothing. On simulated sessions (avc-sim):
#   1. replay as fast as possible with the camera: replay speed as a multiple of real time,
#      peak RSS, per-vehicle compute time and latency (as fast as possible the latency also
#      holds the camera thread catching up with the scans);
#   2. the same session with --speed truth (no camera thread): the per-vehicle path alone;
#   3. a shorter session replayed --realtime with the camera: the latency an integrator sees,
#      from the arrival of the scan that closed the vehicle to its event (it includes waiting
#      for the camera to process the frames of the pass window);
#   4. peak RSS of the memory budget (docs/avcd.md, "Memory budget"): avcd that exits right
#      after start-up (a session without vehicles), and the worst case the buffers are sized
#      from, buses and trucks at walking pace (3-3.6 km/h, about 500 scans each), --speed truth
#      (tools/bench_memory.sh: the whole memory budget, the camera's peak and its split);
#   5. aarch64 (if build/aarch64/bin/avcd exists): guest instructions of avcd replay --speed
#      truth under qemu-aarch64 with the counting plugin (tools/qemu_insn_plugin.c) on sessions
#      of two sizes; the difference per vehicle is the per-vehicle path (front end of its scans,
#      normals, FPFH, VFH, bag of words, SVM, event), independent of machine load.
#   5. aarch64, the whole daemon per second of traffic: avcd replay WITH the camera (frames at
#      25 fps, scans at about 37.5 Hz, classification) of a 3- and a 6-vehicle session under the
#      same plugin; the difference over the difference in duration is the daemon's instructions
#      per second of traffic without its start-up, and the share of one Cortex-A53 core it takes
#      at an assumed 0.8 instructions per cycle at 1.2 GHz (0.96 G instructions/s; issue 11's
#      target: under half a core). tools/bench_camera_arm.sh splits the camera part by stage.
#
#   tools/bench_avcd.sh [--vehicles N] [--realtime-vehicles M] [--seed S] [--arm BUILD_DIR] [--arm-camera-only]
# --arm-camera-only: only the last part of 5 (the whole daemon with the camera on aarch64).
# Needs the host-release build (avcd, avc-sim) and /usr/bin/time.
set -euo pipefail
cd "$(dirname "$0")/.."
N=30; M=6; SEED=7; ARM=build/aarch64; CAMONLY=0
while [ $# -gt 0 ]; do
  case "$1" in
    --vehicles) N=$2; shift 2 ;;
    --realtime-vehicles) M=$2; shift 2 ;;
    --seed) SEED=$2; shift 2 ;;
    --arm) ARM=$2; shift 2 ;;
    --arm-camera-only) CAMONLY=1; shift ;;
    *) echo "bench_avcd.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
BIN=build/host-release/bin
MODEL=models/default.avcm
for b in avcd avc-sim; do
  [ -x "$BIN/$b" ] || { echo "bench_avcd.sh: $BIN/$b not built (cmake --build --preset host-release)" >&2; exit 1; }
done
tmp=$(mktemp -d "${TMPDIR:-/tmp}/bench_avcd.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

stats() {  # $1 events.jsonl, $2 time -v output, $3 session truth.json, $4 label, $5 $6 start/end (s)
  /usr/bin/python3 - "$@" <<'PY'
import json, re, statistics, sys
ev_path, time_path, truth_path, label, t0, t1 = sys.argv[1:7]
ev = [json.loads(l) for l in open(ev_path) if l.strip()]
dur = json.load(open(truth_path))["session"]["duration_s"]
rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", open(time_path).read())
wall = float(t1) - float(t0)
def q(xs, p):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(p * (len(xs) - 1) + 0.5))] if xs else float("nan")
lat = [e["latency_ms"] for e in ev]
comp = [e["compute_ms"] for e in ev]
print(f"{label}:")
print(f"  {len(ev)} events from {dur:.0f} s of traffic in {wall:.1f} s wall: {dur / wall:.1f}x real time;"
      f" peak RSS {int(rss.group(1)) / 1024:.1f} MiB" if rss else "")
print(f"  compute_ms (front end close -> descriptors -> classifier -> event): median {statistics.median(comp):.1f},"
      f" p90 {q(comp, 0.9):.1f}, max {max(comp):.1f}")
print(f"  latency_ms (closing scan -> event):                               median {statistics.median(lat):.1f},"
      f" p90 {q(lat, 0.9):.1f}, max {max(lat):.1f}")
PY
}

replay() {  # $1 session, $2 label, rest: avcd replay options
  local s=$1 label=$2; shift 2
  rm -f "$tmp/ev.jsonl"
  local t0 t1
  t0=$(date +%s.%N)
  /usr/bin/time -v "$BIN/avcd" replay "$s" --model "$MODEL" --events "$tmp/ev.jsonl" --quiet --status-interval 0 "$@" \
    2> "$tmp/time.txt" >/dev/null
  t1=$(date +%s.%N)
  stats "$tmp/ev.jsonl" "$tmp/time.txt" "$s/truth.json" "$label" "$t0" "$t1"
}

if [ "$CAMONLY" = 0 ]; then
echo "avcd benchmark: $(nproc) cores, $(uname -m), model $MODEL, sessions avc-sim --seed $SEED"
"$BIN/avc-sim" session --vehicles "$N" --seed "$SEED" --out "$tmp/s" --quiet
replay "$tmp/s" "1. replay, camera, as fast as possible ($N vehicles)"
replay "$tmp/s" "2. replay, --speed truth (no camera thread), as fast as possible" --speed truth
rm -f "$tmp/s/frames.avcf"
"$BIN/avc-sim" session --vehicles "$M" --seed "$((SEED + 1))" --out "$tmp/r" --quiet
replay "$tmp/r" "3. replay --realtime, camera ($M vehicles)" --realtime
rm -rf "$tmp/r"

peak_rss() {  # $1 session, $2 label, rest: avcd replay options -> one line with the peak RSS
  local s=$1 label=$2; shift 2
  rm -f "$tmp/ev.jsonl"
  /usr/bin/time -v "$BIN/avcd" replay "$s" --model "$MODEL" --events "$tmp/ev.jsonl" --quiet --status-interval 0 "$@" \
    2> "$tmp/time.txt" >/dev/null
  /usr/bin/python3 - "$tmp/ev.jsonl" "$tmp/time.txt" "$label" <<'PY'
import json, re, sys
ev = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
kb = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", open(sys.argv[2]).read()).group(1))
pts = max((e["points"] for e in ev), default=0)
print(f"  {sys.argv[3]}: peak RSS {kb / 1024:.1f} MiB ({len(ev)} events, largest cloud {pts} points,"
      f" {sum(e['truncated'] for e in ev)} truncated)")
PY
}
echo "4. memory budget, avcd replay --speed truth (peak RSS from /usr/bin/time -v):"
"$BIN/avc-sim" session --vehicles 0 --seed "$SEED" --out "$tmp/e" --quiet --no-frames --no-pedestrians --lead-in-s 1
peak_rss "$tmp/e" "start-up only (no vehicle)" --speed truth
"$BIN/avc-sim" session --vehicles 10 --seed 3 --classes bus,truck --min-speed-kmh 3 --max-speed-kmh 3.6 --no-stops \
  --no-frames --out "$tmp/w" --quiet
peak_rss "$tmp/w" "worst case: 10 buses and trucks at 3-3.6 km/h" --speed truth
rm -rf "$tmp/e" "$tmp/w"
fi

if [ -x "$ARM/bin/avcd" ] && command -v qemu-aarch64 >/dev/null; then
  cc -O2 -shared -fPIC -o "$tmp/libinsn.so" tools/qemu_insn_plugin.c
  count() {  # $1 session -> guest instructions
    qemu-aarch64 -L / -plugin "$tmp/libinsn.so" -d plugin "$ARM/bin/avcd" replay "$1" --model "$MODEL" \
      --speed truth --quiet --status-interval 0 2>&1 >/dev/null | sed -n 's/^insns: //p'
  }
  "$BIN/avc-sim" session --vehicles 4 --seed 11 --out "$tmp/a" --quiet --no-frames --lead-in-s 4
  "$BIN/avc-sim" session --vehicles 12 --seed 11 --out "$tmp/b" --quiet --no-frames --lead-in-s 4
  if [ "$CAMONLY" = 0 ]; then
  ia=$(count "$tmp/a"); ib=$(count "$tmp/b")
  /usr/bin/python3 - "$ia" "$ib" "$tmp/a/truth.json" "$tmp/b/truth.json" <<'PY'
import json, sys
ia, ib = int(sys.argv[1]), int(sys.argv[2])
sa, sb = (json.load(open(p))["session"] for p in sys.argv[3:5])
print("5. aarch64, qemu-aarch64 + counting plugin, avcd replay --speed truth (one run each):")
print(f"  4 vehicles, {sa['scans_measured']} scans: {ia / 1e6:.0f} M instructions;"
      f" 12 vehicles, {sb['scans_measured']} scans: {ib / 1e6:.0f} M")
print(f"  per additional vehicle (with its scans and the gaps between them): {(ib - ia) / 8 / 1e6:.1f} M instructions")
PY
  fi
  countcam() {  # $1 session -> guest instructions of the whole daemon, camera on
    qemu-aarch64 -L / -plugin "$tmp/libinsn.so" -d plugin "$ARM/bin/avcd" replay "$1" --model "$MODEL" \
      --quiet --status-interval 0 2>&1 >/dev/null | sed -n 's/^insns: //p'
  }
  rm -rf "$tmp/a" "$tmp/b"
  "$BIN/avc-sim" session --vehicles 3 --seed "$SEED" --out "$tmp/c" --quiet
  "$BIN/avc-sim" session --vehicles 6 --seed "$SEED" --out "$tmp/d" --quiet
  ic=$(countcam "$tmp/c"); id=$(countcam "$tmp/d")
  /usr/bin/python3 - "$ic" "$id" "$tmp/c/truth.json" "$tmp/d/truth.json" <<'PY'
import json, sys
ic, id_ = int(sys.argv[1]), int(sys.argv[2])
sc, sd = (json.load(open(p))["session"] for p in sys.argv[3:5])
dc, dd = sc["duration_s"], sd["duration_s"]
per_s = (id_ - ic) / (dd - dc)
core = 0.8 * 1.2e9
print("5. aarch64, the whole daemon with the camera, avcd replay (one run each):")
print(f"  3 vehicles, {dc:.1f} s ({sc['frames']} frames, {sc['scans_measured']} scans): {ic / 1e6:.0f} M instructions;"
      f" 6 vehicles, {dd:.1f} s ({sd['frames']} frames, {sd['scans_measured']} scans): {id_ / 1e6:.0f} M")
print(f"  per second of traffic (camera {sd['frames'] / dd:.1f} fps, scans {sd['scans_measured'] / dd:.1f} Hz,"
      f" classification): {per_s / 1e6:.0f} M instructions/s = {100 * per_s / core:.0f} % of one Cortex-A53 core"
      f" at 0.8 instructions/cycle, 1.2 GHz (target: under 50 %)")
PY
else
  echo "5. aarch64: $ARM/bin/avcd or qemu-aarch64 not found (cmake --preset aarch64 && cmake --build --preset aarch64)"
fi
