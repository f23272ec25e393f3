#!/bin/bash
# Issue 10 section 3: the shipped model on vehicles from a generator the project did not write.
# Generates the sessions (fixed seeds), replays them through avcd with models/default.avcm and
# --speed truth, and scores the events against our truth (tools/indep_gen/README.md).
#
#   tools/indep_gen/measure.sh [OUT_DIR]      (default build/indep_gen)
#   SEEDS="9111 9112" MODEL=M SETS=A tools/indep_gen/measure.sh OUT   other seeds / model / sets
#   (defaults: SEEDS="9101 9102", MODEL=models/default.avcm, SETS="A B")
#
# Sessions: A = our roadside as designed (near kerb at y = 0.75 m), seeds 9101 and 9102, 90
# vehicles each (10 per class): the figure.  B = the same vehicles and noise with the kerb at
# y = 0.5 m (outside avcd's lane crop), declared before any result was seen, to separate the
# roadside from the vehicles.
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${1:-build/indep_gen}
SEEDS=${SEEDS:-"9101 9102"}
MODEL=${MODEL:-models/default.avcm}
SETS=${SETS:-"A B"}
PY=/usr/bin/python3
G=tools/indep_gen
export CCACHE_BASEDIR=/work CCACHE_DIR=${CCACHE_DIR:-/work/.ccache}
if [ ! -x build/host-release/bin/avcd ]; then
  cmake --preset host-release -DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache
fi
cmake --build build/host-release --target avcd -j2
AVCD=build/host-release/bin/avcd
mkdir -p "$OUT"

run_set() {   # name kerb_y
  local name=$1 kerb=$2 args=()
  for seed in $SEEDS; do
    local s="$OUT/$name-$seed"
    rm -rf "$s" "$s.events.jsonl"   # avcd appends to an existing event log
    $PY $G/gen_session.py --out "$s" --seed "$seed" --per-class 10 --kerb-y "$kerb"
    $AVCD decode "$s/serial.avcrec" > "$s.decode.json"
    $AVCD replay "$s" --model "$MODEL" --speed truth --events "$s.events.jsonl" \
      --status-interval 0 --quiet 2> "$s.avcd.log" > /dev/null
    grep -o 'crc_errors=[0-9]* resyncs=[0-9]*' "$s.avcd.log" | tail -1 | sed "s|^|$s: |"
    grep -c 'discarded:' "$s.avcd.log" | sed "s|^|$s: objects discarded (logged): |" || true
    args+=("$s" "$s.events.jsonl")
  done
  echo "== set $name (kerb at y = $kerb m) =="
  $PY $G/score.py --json "$OUT/$name.score.json" "${args[@]}" | tee "$OUT/$name.score.txt"
}

for name in $SETS; do
  case $name in A) run_set A 0.75 ;; B) run_set B 0.5 ;; *) echo "measure.sh: unknown set $name" >&2; exit 2 ;; esac
done

# avc-eval (docs/training.md) on the same sessions, when it is built (it needs PCL:
#   cmake --build build/host-release --target avc-eval -j2)
if [ -x build/host-release/bin/avc-eval ]; then
  for name in $SETS; do
    echo "== avc-eval on set $name =="
    data=()
    for seed in $SEEDS; do data+=(--data "$OUT/$name-$seed"); done
    build/host-release/bin/avc-eval --model "$MODEL" "${data[@]}" --speed truth --out "$OUT/eval_$name" \
      --no-plots 2>&1 | grep -v '^\[' | tail -12
  done
fi
