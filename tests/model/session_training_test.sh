#!/usr/bin/env bash
# Training from a recorded session directory through avcd's own pipeline (docs/formats.md,
# "Session directory", "labels.csv", "vehicles.csv"), on a small simulated session (6 vehicles,
# no camera frames; labels written from its truth.json):
#   avc-model build --speed truth and with the default speed -> models that avc-model inspect and
#   avcd info accept; matched / unmatched counts printed (one extra label row, one vehicle left
#   unlabelled);
#   t_unix_s labels (header t0_unix_ns patched in) match the same vehicles as t_start_s labels;
#   the clouds training uses (--dump-clouds) are byte-identical to avcd replay --export-dir's;
#   --export-dir: one PCD and one vehicles.csv row per event, rows as in the event log; a write
#   error is logged and counted and costs no event; the filled-in vehicles.csv trains (empty
#   labels skipped and counted);
#   several --data (session + simulator dataset; session + exported clouds with --source pcd);
#   each bad-label case: exit 2, an error naming labels.csv:LINE, no output file;
#   avc-eval --data SESSION writes report.json.
#   tests/model/session_training_test.sh BIN_DIR
set -euo pipefail
bin=$1
tmp=$(mktemp -d "${TMPDIR:-/tmp}/avc_session_training.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
fail() { echo "session_training_test: FAIL: $*" >&2; exit 1; }
py=/usr/bin/python3
opts=(--vocab 8 --restarts 1 --folds 2 --c-grid 1 --seed 3 --features core)

s=$tmp/session
"$bin/avc-sim" session --vehicles 6 --seed 11 --no-frames --no-pedestrians --quiet --out "$s"
# Interval labels from truth.json: every vehicle but the last, plus a row in the empty lead-in.
$py - "$s" <<'PY'
import json, sys
d = sys.argv[1]
vs = json.load(open(d + "/truth.json"))["vehicles"]
with open(d + "/labels.csv", "w") as f:
    f.write("t_start_s,t_end_s,class\n")
    for v in vs[:-1]:
        f.write(f"{v['t_enter_s']:.3f},{v['t_exit_s']:.3f},{v['class']}\n")
    f.write("0.500,1.500,sedan\n")  # nobody passes then: an unmatched row
PY

# --- build with --speed truth, then with the default speed (config: no frames.avcf) ---------
"$bin/avc-model" build --data "$s" --speed truth "${opts[@]}" --dump-clouds "$tmp/dump_truth" -o "$tmp/truth.avcm" \
  > "$tmp/build_truth.out" 2>&1 || { cat "$tmp/build_truth.out"; fail "build --speed truth"; }
grep -E "session .*: [0-9]+ vehicles found" "$tmp/build_truth.out" || fail "no session summary"
grep -q "1 unmatched label rows, 1 unlabelled vehicles" "$tmp/build_truth.out" ||
  { cat "$tmp/build_truth.out"; fail "expected 1 unmatched label row and 1 unlabelled vehicle"; }
grep -q "labels.csv:7" "$tmp/build_truth.out" || fail "the unmatched row (labels.csv:7) is not listed"
"$bin/avc-model" build --data "$s" "${opts[@]}" -o "$tmp/default.avcm" > "$tmp/build_default.out" 2>&1 ||
  { cat "$tmp/build_default.out"; fail "build with the default speed"; }
grep -E "session .*matched" "$tmp/build_default.out"
for m in truth default; do
  "$bin/avc-model" inspect "$tmp/$m.avcm" > "$tmp/inspect_$m.txt" || fail "inspect $m.avcm"
  grep -Eq "vocabulary +K = 8 words" "$tmp/inspect_$m.txt" || fail "inspect $m.avcm: vocabulary"
  "$bin/avcd" info "$tmp/$m.avcm" > /dev/null || fail "avcd info refused $m.avcm"
done

# --- t_unix_s labels: the same vehicles as the t_start_s route --------------------------------
u=$tmp/session_unix
cp -r "$s" "$u"
$py - "$u" <<'PY'
import json, struct, sys
d = sys.argv[1]
t0_ns = 1_766_000_000_123_456_789
with open(d + "/serial.avcrec", "r+b") as f:  # header field t0_unix_ns: i64 at byte 16
    f.seek(16); f.write(struct.pack("<q", t0_ns))
vs = json.load(open(d + "/truth.json"))["vehicles"]
with open(d + "/labels.csv", "w") as f:
    f.write("t_unix_s,class\n")
    for v in vs[:-1]:
        f.write(f"{t0_ns * 1e-9 + 0.5 * (v['t_enter_s'] + v['t_exit_s']):.3f},{v['class']}\n")
    f.write(f"{t0_ns * 1e-9 + 1.0:.3f},sedan\n")
PY
"$bin/avc-model" build --data "$u" --speed truth "${opts[@]}" --dump-clouds "$tmp/dump_unix" -o "$tmp/unix.avcm" \
  > "$tmp/build_unix.out" 2>&1 || { cat "$tmp/build_unix.out"; fail "build with t_unix_s labels"; }
sed 's/session_unix/session/g' "$tmp/dump_unix/clouds.csv" | cmp - "$tmp/dump_truth/clouds.csv" ||
  fail "t_unix_s labels matched other vehicles (or classes) than t_start_s labels"
echo "session_training_test: t_unix_s and t_start_s labels: the same $(($(wc -l < "$tmp/dump_truth/clouds.csv") - 1)) vehicles"

# --- avcd replay --export-dir: the same clouds as training; rows as in the event log ----------
"$bin/avcd" replay "$s" --capture --speed truth --events "$tmp/events.jsonl" --export-dir "$tmp/export" --quiet \
  --status-interval 0 2> "$tmp/replay.err" || { cat "$tmp/replay.err"; fail "avcd replay --export-dir"; }
$py - "$tmp" <<'PY' || fail "export rows, event log and training clouds disagree"
import csv, json, os, sys
tmp = sys.argv[1]
events = [json.loads(l) for l in open(tmp + "/events.jsonl")]
rows = list(csv.DictReader(open(tmp + "/export/vehicles.csv")))
assert list(rows[0].keys()) == ["event_id", "t_start_s", "t_end_s", "class", "confidence", "pcd", "label"], rows[0].keys()
assert len(rows) == len(events) > 0, (len(rows), len(events))
pcds = sorted(f for f in os.listdir(tmp + "/export") if f.endswith(".pcd"))
assert len(pcds) == len(events), (pcds, len(events))
for r, e in zip(rows, events):
    assert int(r["event_id"]) == e["id"] and r["label"] == "" and r["class"] == e["class"], (r, e)
    assert abs(float(r["t_start_s"]) - e["t_start_s"]) < 1e-6 and abs(float(r["t_end_s"]) - e["t_end_s"]) < 1e-6, (r, e)
    assert r["pcd"] == "event_%06d.pcd" % e["id"]
# Every cloud training used (labelled vehicles) is byte-identical to avcd's export of that event.
same = 0
for d in csv.DictReader(open(tmp + "/dump_truth/clouds.csv")):
    event = d["name"].split("/")[-1] + ".pcd"
    a = open(tmp + "/dump_truth/" + d["pcd"], "rb").read()
    b = open(tmp + "/export/" + event, "rb").read()
    assert a == b, f"{d['name']}: training cloud ({d['points']} points) differs from avcd's {event}"
    same += 1
assert same > 0
print(f"session_training_test: {len(events)} events, {len(rows)} rows, {len(pcds)} PCDs; "
      f"{same} training clouds byte-identical to avcd replay's export")
PY

# An export write error (event 2's PCD path is a directory) is logged and counted; avcd goes on.
mkdir -p "$tmp/export_err/event_000002.pcd"
"$bin/avcd" replay "$s" --capture --speed truth --events "$tmp/events_err.jsonl" --export-dir "$tmp/export_err" \
  --quiet --status-interval 0 2> "$tmp/replay_err.err" || { cat "$tmp/replay_err.err"; fail "avcd stopped on an export error"; }
grep -q "export of event 2 to .* failed" "$tmp/replay_err.err" || { cat "$tmp/replay_err.err"; fail "export error not logged"; }
grep -q "(1 failed)" "$tmp/replay_err.err" || fail "export error not counted"
[ "$(wc -l < "$tmp/events_err.jsonl")" -eq "$(wc -l < "$tmp/events.jsonl")" ] || fail "an export error cost an event"
[ "$(($(wc -l < "$tmp/export_err/vehicles.csv") - 1))" -eq "$(($(wc -l < "$tmp/events.jsonl") - 1))" ] ||
  fail "vehicles.csv: expected a row per exported event (all but the failed one)"

# --- training on the exported clouds once labelled (the last row left empty) ------------------
$py - "$tmp/export/vehicles.csv" "$s/truth.json" <<'PY'
import csv, json, sys
path, truth = sys.argv[1], json.load(open(sys.argv[2]))["vehicles"]
rows = list(csv.DictReader(open(path)))
for r in rows[:-1]:
    t0, t1 = float(r["t_start_s"]), float(r["t_end_s"])
    best = max(truth, key=lambda v: min(t1, v["t_exit_s"]) - max(t0, v["t_enter_s"]))
    r["label"] = best["class"]
with open(path, "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=list(rows[0].keys()), lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
PY
"$bin/avc-model" build --data "$tmp/export" "${opts[@]}" -o "$tmp/export.avcm" > "$tmp/build_export.out" 2>&1 ||
  { cat "$tmp/build_export.out"; fail "build on the labelled export directory"; }
grep -q "rows used, 1 rows without a label skipped" "$tmp/build_export.out" ||
  { cat "$tmp/build_export.out"; fail "the empty label was not skipped and counted"; }

# --- several --data: a recorded session with a simulator dataset (front-end clouds), and with
# the exported clouds (PCD clouds: only with --source pcd) -------------------------------------
"$bin/avc-sim" dataset --per-class 1 --seed 5 --classes bike,sedan --out "$tmp/dataset" --quiet
"$bin/avc-model" build --data "$s" --data "$tmp/dataset" --speed truth "${opts[@]}" -o "$tmp/mixed.avcm" \
  > "$tmp/build_mixed.out" 2>&1 || { cat "$tmp/build_mixed.out"; fail "build on a session + a simulator dataset"; }
grep -q "7 training vehicles" "$tmp/build_mixed.out" || { cat "$tmp/build_mixed.out"; fail "session + dataset: expected 5 + 2 vehicles"; }
set +e
"$bin/avc-model" build --data "$s" --data "$tmp/export" "${opts[@]}" -o "$tmp/refused.avcm" > "$tmp/build_refused.out" 2>&1
rc=$?
set -e
[ "$rc" -eq 2 ] && grep -q "use --source pcd" "$tmp/build_refused.out" && [ ! -e "$tmp/refused.avcm" ] ||
  { cat "$tmp/build_refused.out"; fail "front-end session + PCD clouds without --source pcd: expected exit 2"; }
"$bin/avc-model" build --data "$s" --data "$tmp/export" --source pcd --speed truth "${opts[@]}" -o "$tmp/pcd.avcm" \
  > "$tmp/build_pcd.out" 2>&1 || { cat "$tmp/build_pcd.out"; fail "build --source pcd on a session + exported clouds"; }
grep -q "10 training vehicles" "$tmp/build_pcd.out" || { cat "$tmp/build_pcd.out"; fail "session + export: expected 5 + 5 vehicles"; }

# --- bad labels: exit 2, file:line and the cause, no output file -------------------------------
bad() {  # bad NAME EXPECTED_REGEX  (labels.csv from stdin)
  local d=$tmp/bad_$1
  rm -rf "$d"; mkdir -p "$d"
  cp "$s/serial.avcrec" "$s/scene.json" "$s/truth.json" "$d/"
  cat > "$d/labels.csv"
  set +e
  "$bin/avc-model" build --data "$d" --speed truth "${opts[@]}" -o "$d/out.avcm" > "$d/out.txt" 2>&1
  local rc=$?
  set -e
  [ "$rc" -eq 2 ] || { cat "$d/out.txt"; fail "$1: exit $rc, expected 2"; }
  grep -Eq "$2" "$d/out.txt" || { cat "$d/out.txt"; fail "$1: no error matching '$2'"; }
  [ ! -e "$d/out.avcm" ] || fail "$1: an output file was written"
  echo "session_training_test: $1: $(grep -E "$2" "$d/out.txt" | head -1)"
}
printf 't_start_s,t_end_s,class\n6.0,12.0,bus\n19.0,21.0,lorry\n' | bad unknown_class 'labels.csv:3: unknown class .lorry.'
printf 't_start_s,t_end_s,class\n6.0,twelve,bus\n' | bad malformed 'labels.csv:2: t_end_s .twelve. is not a number'
printf 't_start_s,t_end_s,class\n6.0,12.0\n' | bad fields 'labels.csv:2: expected 3 fields, found 2'
printf 't_start_s,t_end_s,class\n6.0,12.0,bus\n11.0,13.0,van\n' | bad overlapping 'labels.csv:3: overlaps the row at line 2'
printf 't_start_s,t_end_s,class\n6.0,12.0,bus\n900.0,901.0,van\n' | bad outside 'labels.csv:3: .* outside the recording'
printf 'start,end,class\n6.0,12.0,bus\n' | bad header 'labels.csv:1: expected the header'
printf 't_unix_s,class\n1766000009.0,bus\n' | bad no_wall_clock 'labels.csv:2: t_unix_s rows need .*t0_unix_ns'

# --- avc-eval on the session --------------------------------------------------------------------
"$bin/avc-eval" --model "$tmp/truth.avcm" --data "$s" --speed truth --out "$tmp/report" --no-plots \
  > "$tmp/eval.txt" 2>&1 || { cat "$tmp/eval.txt"; fail "avc-eval --data SESSION"; }
$py -c "import json,sys; r=json.load(open(sys.argv[1])); assert r['vehicles'] > 0 and 'svm' in r['heads']" \
  "$tmp/report/report.json" || fail "report.json"
echo "session_training_test: ok"
