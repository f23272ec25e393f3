#!/usr/bin/env bash
# The "trained from a recorded session" figure of docs/results.md: what an operator gets by
# training on the lane's own recording plus the booth's labels, simulated end to end.
#
#   1. a training session (avc-sim session: LMS200 stream, camera frames, truth) and a later,
#      separate test session (another seed, drawn after the recipe was fixed);
#   2. labels.csv written from each session's truth.json (t_start_s,t_end_s,class: what a booth
#      log gives, on the recording clock);
#   3. avc-model build --data TRAIN --speed camera, and again with --speed truth (the clouds come
#      from avcd's own pipeline in capture mode, so camera speeds are avcd's);
#   4. avc-eval --data TEST --speed camera for both models and for the shipped default model
#      (the device's path: camera speed, front end, core descriptors, classifier).
#
# usage: tools/eval_session_training.sh [OUT_DIR]  (default build/data/session_training)
#   env: TRAIN_VEHICLES (180) TEST_VEHICLES (90) TRAIN_SEED (5101) TEST_SEED (5202) VOCAB (64)
#        BIN (build/host-release/bin) MODEL (models/default.avcm)
# Prints one summary table; every report is kept in OUT_DIR/eval_*/report.json.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-build/data/session_training}
bin=${BIN:-build/host-release/bin}
model=${MODEL:-models/default.avcm}
ntrain=${TRAIN_VEHICLES:-180}
ntest=${TEST_VEHICLES:-90}
vocab=${VOCAB:-64}
mkdir -p "$out"

labels() {  # $1 session dir: labels.csv from truth.json
  /usr/bin/python3 - "$1" <<'PY'
import json, sys
d = sys.argv[1]
vs = json.load(open(d + "/truth.json"))["vehicles"]
with open(d + "/labels.csv", "w") as f:
    f.write("t_start_s,t_end_s,class\n")
    for v in vs:
        f.write(f"{v['t_enter_s']:.3f},{v['t_exit_s']:.3f},{v['class']}\n")
PY
}

for s in train:${ntrain}:${TRAIN_SEED:-5101} test:${ntest}:${TEST_SEED:-5202}; do
  IFS=: read -r name n seed <<< "$s"
  dir=$out/$name
  if [ ! -f "$dir/truth.json" ]; then
    echo "== simulating $name session: $n vehicles, seed $seed"
    "$bin/avc-sim" session --vehicles "$n" --seed "$seed" --quiet --out "$dir"
  fi
  labels "$dir"
done

for speed in camera truth; do
  m=$out/session_$speed.avcm
  echo "== avc-model build --data $out/train --speed $speed"
  /usr/bin/time -f "   %e s, peak RSS %M KiB" "$bin/avc-model" build --data "$out/train" --speed "$speed" \
    --vocab "$vocab" --seed 1 --block-weights auto --id "session-$speed-k$vocab" -o "$m" 2>&1 |
    grep -E "session .*vehicles found|chose block|reject:|s, peak" || true
done

summary=$out/summary.txt
: > "$summary"
for m in "$out/session_camera.avcm" "$out/session_truth.avcm" "$model"; do
  tag=$(basename "$m" .avcm)
  "$bin/avc-eval" --model "$m" --data "$out/test" --speed camera --out "$out/eval_$tag" > "$out/eval_$tag.txt" 2>&1 ||
    { cat "$out/eval_$tag.txt"; exit 1; }
  /usr/bin/python3 - "$out/eval_$tag/report.json" "$tag" >> "$summary" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
h = r["heads"][r["model"]["default_head"]]
rj = h.get("reject", {})
print(f"{sys.argv[2]:<16} vehicles {r['vehicles']:>3}  macro {h['macro_accuracy']:.3f}  accuracy {h['accuracy']:.3f}"
      f"  | at min_confidence {r['model'].get('min_confidence', 0):.3f}: coverage {rj.get('coverage', 1):.3f}"
      f" precision {rj.get('precision', h['accuracy']):.3f}")
PY
done
echo "== test session $out/test (--speed camera), default head:"
cat "$summary"
