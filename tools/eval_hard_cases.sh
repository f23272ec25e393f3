#!/usr/bin/env bash
# The lane's hard cases (issue 12 §3 and the rain figure of §4; docs/results.md, "The lane's
# hard cases"): simulates each case with avc-sim session (laser only, fixed seeds), replays it
# through avcd with the shipped model and truth speeds (avcd replay --speed truth: the laser
# path alone, no camera), and joins the events with the truth (tools/demo_report.py).
#   - 30 minutes of rain (25 and 50 mm/h) and of snow (1 mm/h) on an empty lane: events (0 is
#     the target: every event there is a phantom vehicle);
#   - the same traffic dry, in rain and in snow: detections and class accuracy;
#   - a front screen blocked over 20..35 deg (from 30 s on) and dirty there (60 % dropouts);
#   - vehicles stopped 3 minutes in the plane, reversing out, pedestrians beside, lane changes
#     (8 deg yaw), straddling the far lane edge.
# Prints one line per case and writes DIR/summary.json. Options (environment):
# AVC_HARD_DIR (default build/hard_cases), AVC_HARD_MINUTES (empty-lane minutes, default 30),
# AVC_HARD_VEHICLES (traffic vehicles, default 60), AVC_HARD_CONFIG (an avcd config for the
# replays, e.g. one that turns a rule off: [weather] repair = false, [standing] reversal = false),
# AVC_HARD_SEED_OFFSET (added to every seed below, default 0: seeds 1231-1245; 20 gives the
# held-out seeds 1251-1265 of session 7).
# Needs build/host-release (avc-sim, avcd).
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=build/host-release/bin
MODEL=models/default.avcm
DIR=${AVC_HARD_DIR:-build/hard_cases}
MIN=${AVC_HARD_MINUTES:-30}
N=${AVC_HARD_VEHICLES:-60}
CONF=()
[ -n "${AVC_HARD_CONFIG:-}" ] && CONF=(--config "$AVC_HARD_CONFIG")
PY=/usr/bin/python3
OFF=${AVC_HARD_SEED_OFFSET:-0}
for b in avc-sim avcd; do
  [ -x "$BIN/$b" ] || { echo "eval_hard_cases.sh: $BIN/$b is missing (cmake --build --preset host-release --target avc-sim avcd)" >&2; exit 1; }
done
rm -rf "$DIR"; mkdir -p "$DIR"
LEAD=$((MIN * 60))

run_case() {  # name, avc-sim options...
  local name=$1; shift
  "$BIN/avc-sim" session --no-frames --quiet --out "$DIR/$name" "$@"
  "$BIN/avcd" replay "$DIR/$name" --model "$MODEL" --speed truth --events "$DIR/$name.jsonl" --quiet \
    --status-interval 0 "${CONF[@]}" 2> "$DIR/$name.log"
  touch "$DIR/$name.jsonl"
  $PY tools/demo_report.py "$DIR/$name/truth.json" "$DIR/$name.jsonl" --json "$DIR/$name.report.json" \
    > "$DIR/$name.report.txt"
  echo "$name $*" >> "$DIR/cases.txt"
  rm -f "$DIR/$name/serial.avcrec"
}

echo "== empty lane, $MIN min each"
run_case empty_rain25 --vehicles 0 --lead-in-s "$LEAD" --no-pedestrians --rain 25 --seed $((1231 + OFF))
run_case empty_rain50 --vehicles 0 --lead-in-s "$LEAD" --no-pedestrians --rain 50 --seed $((1232 + OFF))
run_case empty_snow1 --vehicles 0 --lead-in-s "$LEAD" --no-pedestrians --snow 1 --seed $((1233 + OFF))
echo "== traffic, $N vehicles, dry / rain / snow (same seed)"
run_case traffic_dry --vehicles "$N" --seed $((1240 + OFF))
run_case traffic_rain25 --vehicles "$N" --seed $((1240 + OFF)) --rain 25
run_case traffic_snow1 --vehicles "$N" --seed $((1240 + OFF)) --snow 1
echo "== front screen"
run_case screen_blocked --vehicles "$N" --seed $((1240 + OFF)) --window-block 20,35 --window-block-from-s 30
run_case screen_dirty --vehicles "$N" --seed $((1240 + OFF)) --window-block 20,35 --window-block-p 0.6
echo "== vehicles"
run_case stop_3min --vehicles 4 --seed $((1241 + OFF)) --no-pedestrians --classes sedan,van,truck,bus --motion stop_and_go \
  --dwell-s 180,180 --stop-at-m 2 --min-speed-kmh 15 --max-speed-kmh 30
run_case reversing --vehicles 10 --seed $((1242 + OFF)) --no-pedestrians --reverse-every 2
run_case pedestrian_beside --vehicles 20 --seed $((1243 + OFF)) --no-pedestrians --pedestrian-beside
run_case lane_change_8deg --vehicles 20 --seed $((1244 + OFF)) --no-pedestrians --yaw-deg 8
run_case straddling_1.3m --vehicles 20 --seed $((1245 + OFF)) --no-pedestrians --lane-offset-m 1.3

$PY - "$DIR" <<'PY'
import json, sys, os
d = sys.argv[1]
rows = []
print(f"{'case':<18} {'vehicles':>8} {'events':>6} {'detected':>8} {'correct':>7} {'accuracy':>8} {'reversed':>8}  options")
for line in open(os.path.join(d, "cases.txt")):
    name, _, opts = line.strip().partition(" ")
    r = json.load(open(os.path.join(d, name + ".report.json")))
    truth = json.load(open(os.path.join(d, name, "truth.json")))["session"]
    acc = f"{100.0 * r['correct'] / r['detected']:.1f} %" if r["detected"] else "-"
    # events flagged "reversed" (backed out of the plane) / vehicles that did so in the truth
    flagged = sum(1 for l in open(os.path.join(d, name + ".jsonl")) if '"reversed":true' in l)
    backing = sum(1 for v in json.load(open(os.path.join(d, name, "truth.json")))["vehicles"] if "reversing_depth_m" in v)
    rev = f"{flagged}/{backing}"
    print(f"{name:<18} {r['vehicles']:>8} {r['events']:>6} {r['detected']:>8} {r['correct']:>7} {acc:>8} {rev:>8}  {opts}")
    rows.append({"case": name, "options": opts, "duration_s": truth["duration_s"], "reversed_flagged": flagged,
                 "reversing": backing, **{k: r[k] for k in ("vehicles", "events", "detected", "correct")}})
json.dump(rows, open(os.path.join(d, "summary.json"), "w"), indent=1)
PY
echo "(per-case reports: $DIR/*.report.txt; summary: $DIR/summary.json)"
