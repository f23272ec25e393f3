#!/usr/bin/env bash
# The main job (README quick start), on a fresh machine:
#   1. builds what is needed (tools/setup.sh, the host-release preset) if it is not built yet;
#   2. simulates a traffic session: the LMS200 byte stream, the camera frames and the truth
#      (avc-sim session, a few dozen vehicles of all nine classes, fixed seed);
#   3. replays it through avcd with the shipped model, models/default.avcm: the same threads,
#      front end, camera speed estimator, descriptors and classifier as on the board;
#   4. prints one line per vehicle (true class, predicted class, speed, length) and a summary
#      (accuracy, confusion, speed error) by joining avcd's events with the truth.
# Options (environment): AVC_DEMO_VEHICLES (default 30), AVC_DEMO_SEED (default 7),
# AVC_DEMO_DIR (default build/demo; the session's frames are deleted at the end, the events,
# truth and report are kept).
set -euo pipefail
cd "$(dirname "$0")/.."
VEHICLES=${AVC_DEMO_VEHICLES:-30}
SEED=${AVC_DEMO_SEED:-7}
DIR=${AVC_DEMO_DIR:-build/demo}
BIN=build/host-release/bin
MODEL=models/default.avcm
if [ ! -x "$BIN/avcd" ] || [ ! -x "$BIN/avc-sim" ]; then
  echo "== building (first run: tools/setup.sh, cmake --preset host-release; about 10 minutes)"
  tools/setup.sh >/dev/null
  cmake --preset host-release >/dev/null
  cmake --build --preset host-release --target avcd avc-sim >/dev/null
fi
[ -f "$MODEL" ] || { echo "demo.sh: $MODEL is missing (see models/README.md)" >&2; exit 1; }

rm -rf "$DIR"; mkdir -p "$DIR"
echo "== 1. simulating $VEHICLES vehicles (avc-sim session --seed $SEED)"
"$BIN/avc-sim" session --vehicles "$VEHICLES" --seed "$SEED" --out "$DIR/session" --quiet
echo "== 2. avcd replay with $MODEL ($("$BIN/avcd" info "$MODEL" | grep -m1 '^model_id' | tr -s ' '))"
t0=$(date +%s.%N)
"$BIN/avcd" replay "$DIR/session" --model "$MODEL" --events "$DIR/events.jsonl" --quiet --status-interval 0 \
  2> "$DIR/avcd.log"
t1=$(date +%s.%N)
grep -v '^avcd status' "$DIR/avcd.log" || true
tail -1 "$DIR/avcd.log"
/usr/bin/python3 - "$DIR/session/truth.json" "$t0" "$t1" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))["session"]
dur = s.get("duration_s") or s.get("t_end_s") or 0
wall = float(sys.argv[3]) - float(sys.argv[2])
if dur:
    print(f"replayed {dur:.0f} s of traffic in {wall:.1f} s ({dur / wall:.1f}x real time, camera frames included)")
PY
echo "== 3. avcd's events against the simulator's truth"
/usr/bin/python3 tools/demo_report.py "$DIR/session/truth.json" "$DIR/events.jsonl" --json "$DIR/report.json"
cp "$DIR/session/truth.json" "$DIR/truth.json"
rm -f "$DIR/session/frames.avcf"
echo "(events: $DIR/events.jsonl, report: $DIR/report.json; simulated data, see docs/results.md)"
