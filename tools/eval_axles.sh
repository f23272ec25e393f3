#!/usr/bin/env bash
# Axles, trailers and toll classes on held-out simulated sessions (issue 12 §4; docs/results.md
# "Axles, trailers and toll classes"):
#   A. seed 9401: default traffic (all nine classes), no trailers;
#   B. seed 9402: --trailers 0.25 --multi-axle 0.6 --raised-axles 0.5 (trailers, 3-6 axles,
#      lifted axles);
#   C. seed 9403: as B, 30 vehicles with camera frames;
#   D. seed 9404: 40 trucks, --multi-axle 1 --trailers 0.3 --raised-axles 0.5 (about half of them
#      tractor + semitrailers: the semitrailer rate).
# AVC_EVAL_SEEDS="A B C D" replaces the four seeds (held-out sets: docs/results.md says which).
# A and B are replayed with --speed truth (registration = integrate-samples without a model, and
# the default accumulated-mean with the shipped model), C with the camera (the shipped model,
# default config). Every replay runs
# twice, with toll.table = TLS 8+1 and = INVIAS, so both schemes are in the events; prints
# tools/axle_report.py's figures per replay (axle count exact per class, position error, raised
# axles, trailers, tailgating merges, body class and toll class accuracy).
# Environment: AVC_EVAL_DIR (default build/eval_axles), AVC_EVAL_VEHICLES (default 150),
# AVC_EVAL_SEEDS (default "9401 9402 9403 9404").
set -euo pipefail
cd "$(dirname "$0")/.."
DIR=${AVC_EVAL_DIR:-build/eval_axles}
N=${AVC_EVAL_VEHICLES:-150}
BIN=build/host-release/bin
[ -x "$BIN/avcd" ] || BIN=build/host/bin
MODEL=models/default.avcm
TOLL=$PWD/tools/avcd/dist/toll
COMBOS="--trailers 0.25 --multi-axle 0.6 --raised-axles 0.5"
TRUCKS="--classes truck --multi-axle 1 --trailers 0.3 --raised-axles 0.5"
read -r SA SB SC SD <<< "${AVC_EVAL_SEEDS:-9401 9402 9403 9404}"
mkdir -p "$DIR"
sim() {  # seed vehicles out [options...]
  local seed=$1 n=$2 out=$3; shift 3
  [ -f "$out/truth.json" ] || "$BIN/avc-sim" session --vehicles "$n" --seed "$seed" --out "$out" --quiet "$@"
}
replay() {  # session speed registration scheme out
  local s=$1 speed=$2 reg=$3 scheme=$4 out=$5
  printf '[front_end]\nregistration = %s\n[toll]\ntable = %s/%s.csv\n' "$reg" "$TOLL" "$scheme" > "$out.conf"
  rm -f "$out"
  # The model records the front end's registration mode: integrate-samples runs without it
  # (--capture: axles, trailers and toll classes of unknown bodies; no body class).
  local model=(--model "$MODEL")
  [ "$reg" = accumulated-mean ] || model=(--capture)
  "$BIN/avcd" replay "$s" "${model[@]}" --speed "$speed" --config "$out.conf" --events "$out" \
    --quiet --status-interval 0 2> "$out.log"
}
report() {  # title truth events-tls events-invias
  echo "== $1"
  /usr/bin/python3 tools/axle_report.py "$2" "$3" --toll tls8+1="$TOLL/tls8+1.csv" --json "$3.report.json" \
    | grep -v '^toll class accuracy'
  /usr/bin/python3 - "$3" "$4" "$2" <<'PY'
import json, sys
sys.path.insert(0, "tools")
import toll_table
from axle_report import truth_toll
from demo_report import load, match
for path, scheme in ((sys.argv[1], "tls8+1"), (sys.argv[2], "invias")):
    truth, events = load(sys.argv[3], path)
    table = toll_table.load(f"tools/avcd/dist/toll/{scheme}.csv")
    t_of, _ = match(truth, events)
    ok = sum(1 for ti, ei in t_of.items() if events[ei].get("toll_class") == truth_toll(table, truth[ti]))
    print(f"toll class accuracy ({scheme}, avcd's toll_class vs the table on the truth): "
          f"{100.0 * ok / max(1, len(t_of)):.1f} % ({ok}/{len(t_of)})")
PY
}
sim "$SA" "$N" "$DIR/a" --no-frames
sim "$SB" "$N" "$DIR/b" --no-frames $COMBOS
sim "$SD" 40 "$DIR/d" --no-frames $TRUCKS
rm -rf "$DIR/c"  # its frames are deleted at the end: simulate it again
sim "$SC" 30 "$DIR/c" $COMBOS
for s in a b d; do
  for reg in integrate-samples accumulated-mean; do
    for scheme in tls8+1 invias; do replay "$DIR/$s" truth "$reg" "$scheme" "$DIR/$s.$reg.$scheme.jsonl"; done
    case $s in
      a) what="seed $SA, default traffic, $N vehicles" ;;
      b) what="seed $SB, $COMBOS, $N vehicles" ;;
      d) what="seed $SD, $TRUCKS, 40 vehicles" ;;
    esac
    report "session $s ($what), speed truth, registration $reg" \
      "$DIR/$s/truth.json" "$DIR/$s.$reg.tls8+1.jsonl" "$DIR/$s.$reg.invias.jsonl"
  done
done
for scheme in tls8+1 invias; do replay "$DIR/c" camera accumulated-mean "$scheme" "$DIR/c.camera.$scheme.jsonl"; done
report "session c (seed $SC, $COMBOS, 30 vehicles), speed camera, default registration" \
  "$DIR/c/truth.json" "$DIR/c.camera.tls8+1.jsonl" "$DIR/c.camera.invias.jsonl"
rm -f "$DIR/c/frames.avcf"
