#!/usr/bin/env bash
# Training from a recorded session directory through avcd's own pipeline (docs/formats.md,
# "Session directory", "labels.csv", "vehicles.csv"), on a small simulated session (6 vehicles,
# no camera frames; labels written from its truth.json):
#   avc-model build --speed truth and with the default speed -> models that avc-model inspect and
#   avcd info accept; matched / unmatched counts printed (one extra label row, one vehicle left
#   unlabelled);
#   t_unix_s labels (header t0_unix_ns patched in) match the same vehicles as t_start_s labels;
#   the clouds training uses (--dump-clouds) are byte-identical to avcd replay --export-dir's;
#   --export-dir: one PCD and one vehicles.csv row per event, rows (measurements included) as in
#   the event log; a write error is logged and counted and costs no event; the filled-in
#   vehicles.csv trains (empty labels skipped and counted) a model byte-identical to the one
#   trained on the session itself with the same labels and speed;
#   several --data (session + simulator dataset; export + simulator dataset; session + exported
#   clouds with --source pcd; an export without measurement columns refused without it);
#   each bad-label case and each broken measurement field: exit 2, an error naming
#   labels.csv:LINE or vehicles.csv:LINE, no output file;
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
assert list(rows[0].keys()) == ["event_id", "t_start_s", "t_end_s", "class", "confidence", "speed_mps", "speed_source",
                                "n_scans", "length_m", "width_m", "height_m", "height_profile_m", "pcd", "label"], rows[0].keys()
assert len(rows) == len(events) > 0, (len(rows), len(events))
pcds = sorted(f for f in os.listdir(tmp + "/export") if f.endswith(".pcd"))
assert len(pcds) == len(events), (pcds, len(events))
for r, e in zip(rows, events):
    assert int(r["event_id"]) == e["id"] and r["label"] == "" and r["class"] == e["class"], (r, e)
    assert abs(float(r["t_start_s"]) - e["t_start_s"]) < 1e-6 and abs(float(r["t_end_s"]) - e["t_end_s"]) < 1e-6, (r, e)
    assert r["pcd"] == "event_%06d.pcd" % e["id"]
    assert r["speed_source"] == e["speed_source"] and int(r["n_scans"]) == e["scans"], (r, e)
    for k in ("speed_mps", "length_m", "width_m", "height_m"):
        assert abs(float(r[k]) - e[k]) < 1e-3, (k, r, e)
    assert len(r["height_profile_m"].split(" ")) == 16, r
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
# The same vehicles, clouds, measurements (read back bit-identical), labels and front end
# (avcd.conf) as the session's own build: the same samples, hence the same blob.
cmp "$tmp/export.avcm" "$tmp/truth.avcm" ||
  { cat "$tmp/build_export.out"; fail "the model trained on the labelled export differs from the session's"; }
echo "session_training_test: model from the labelled export byte-identical to the session's ($(stat -c %s "$tmp/export.avcm") bytes)"

# --- several --data: a recorded session or an export with a simulator dataset (front-end
# clouds), a session with exported clouds as PCD clouds (--source pcd), and an export without
# measurement columns (PCD clouds: refused with front-end clouds unless --source pcd) ----------
"$bin/avc-sim" dataset --per-class 1 --seed 5 --classes bike,sedan --out "$tmp/dataset" --quiet
"$bin/avc-model" build --data "$s" --data "$tmp/dataset" --speed truth "${opts[@]}" -o "$tmp/mixed.avcm" \
  > "$tmp/build_mixed.out" 2>&1 || { cat "$tmp/build_mixed.out"; fail "build on a session + a simulator dataset"; }
grep -q "7 training vehicles" "$tmp/build_mixed.out" || { cat "$tmp/build_mixed.out"; fail "session + dataset: expected 5 + 2 vehicles"; }
"$bin/avc-model" build --data "$tmp/export" --data "$tmp/dataset" "${opts[@]}" -o "$tmp/mixed_export.avcm" \
  > "$tmp/build_mixed_export.out" 2>&1 || { cat "$tmp/build_mixed_export.out"; fail "build on an export + a simulator dataset"; }
grep -q "7 training vehicles" "$tmp/build_mixed_export.out" ||
  { cat "$tmp/build_mixed_export.out"; fail "export + dataset: expected 5 + 2 vehicles"; }
cmp "$tmp/mixed_export.avcm" "$tmp/mixed.avcm" || fail "export + dataset: not the model of session + dataset"
# The front end a model trained on an export binds is its avcd.conf's (here a wider lane margin).
lane=$tmp/export_lane
cp -r "$tmp/export" "$lane"
sed -i 's/^margin_m = 0.3$/margin_m = 0.35/' "$lane/avcd.conf"
grep -q '^margin_m = 0.35$' "$lane/avcd.conf" || fail "avcd.conf: no [lane] margin_m = 0.3 to edit"
"$bin/avc-model" build --data "$lane" "${opts[@]}" -o "$tmp/lane.avcm" > "$tmp/build_lane.out" 2>&1 ||
  { cat "$tmp/build_lane.out"; fail "build on an export with its own avcd.conf"; }
"$bin/avc-model" inspect "$tmp/lane.avcm" | grep -q "fe.lane_margin_m=0.349999994" || fail "lane.avcm: not bound to avcd.conf's lane"
set +e
"$bin/avc-model" build --data "$lane" --data "$tmp/dataset" "${opts[@]}" -o "$tmp/lane_mixed.avcm" > "$tmp/build_lane_mixed.out" 2>&1
rc=$?
set -e
[ "$rc" -eq 2 ] && grep -q "different scanner, layout or lane" "$tmp/build_lane_mixed.out" && [ ! -e "$tmp/lane_mixed.avcm" ] ||
  { cat "$tmp/build_lane_mixed.out"; fail "an export of another front end + a dataset: expected exit 2"; }
old=$tmp/export_old  # as an avcd before the measurement columns wrote it
mkdir "$old"
cp "$tmp/export"/*.pcd "$old/"
$py -c "import csv,sys; w=csv.writer(open(sys.argv[2],'w',newline=''),lineterminator='\n')
for r in csv.reader(open(sys.argv[1])): w.writerow(r[:5] + r[-2:])" "$tmp/export/vehicles.csv" "$old/vehicles.csv"
"$bin/avc-model" build --data "$old" "${opts[@]}" -o "$tmp/old.avcm" > "$tmp/build_old.out" 2>&1 ||
  { cat "$tmp/build_old.out"; fail "build on an export without measurement columns"; }
grep -q "no measurement columns: PCD clouds" "$tmp/build_old.out" || { cat "$tmp/build_old.out"; fail "old export: not PCD clouds"; }
set +e
"$bin/avc-model" build --data "$s" --data "$old" "${opts[@]}" -o "$tmp/refused.avcm" > "$tmp/build_refused.out" 2>&1
rc=$?
set -e
[ "$rc" -eq 2 ] && grep -q "use --source pcd" "$tmp/build_refused.out" && [ ! -e "$tmp/refused.avcm" ] ||
  { cat "$tmp/build_refused.out"; fail "front-end session + an old export without --source pcd: expected exit 2"; }
"$bin/avc-model" build --data "$s" --data "$tmp/export" --source pcd --speed truth "${opts[@]}" -o "$tmp/pcd.avcm" \
  > "$tmp/build_pcd.out" 2>&1 || { cat "$tmp/build_pcd.out"; fail "build --source pcd on a session + exported clouds"; }
grep -q "10 training vehicles" "$tmp/build_pcd.out" || { cat "$tmp/build_pcd.out"; fail "session + export: expected 5 + 5 vehicles"; }

# --- bad labels: exit 2, file:line and the cause, no output file -------------------------------
refused() {  # refused NAME EXPECTED_REGEX DIR: avc-model build --data DIR exits 2, names the cause, writes nothing
  local d=$3 rc
  set +e
  "$bin/avc-model" build --data "$d" --speed truth "${opts[@]}" -o "$d/out.avcm" > "$d/out.txt" 2>&1
  rc=$?
  set -e
  [ "$rc" -eq 2 ] || { cat "$d/out.txt"; fail "$1: exit $rc, expected 2"; }
  grep -Eq "$2" "$d/out.txt" || { cat "$d/out.txt"; fail "$1: no error matching '$2'"; }
  [ ! -e "$d/out.avcm" ] || fail "$1: an output file was written"
  echo "session_training_test: $1: $(grep -E "$2" "$d/out.txt" | head -1)"
}
bad() {  # bad NAME EXPECTED_REGEX  (labels.csv from stdin)
  local d=$tmp/bad_$1
  rm -rf "$d"; mkdir -p "$d"
  cp "$s/serial.avcrec" "$s/scene.json" "$s/truth.json" "$d/"
  cat > "$d/labels.csv"
  refused "$1" "$2" "$d"
}
printf 't_start_s,t_end_s,class\n6.0,12.0,bus\n19.0,21.0,lorry\n' | bad unknown_class 'labels.csv:3: unknown class .lorry.'
printf 't_start_s,t_end_s,class\n6.0,twelve,bus\n' | bad malformed 'labels.csv:2: t_end_s .twelve. is not a number'
printf 't_start_s,t_end_s,class\n6.0,12.0\n' | bad fields 'labels.csv:2: expected 3 fields, found 2'
printf 't_start_s,t_end_s,class\n6.0,12.0,bus\n11.0,13.0,van\n' | bad overlapping 'labels.csv:3: overlaps the row at line 2'
printf 't_start_s,t_end_s,class\n6.0,12.0,bus\n900.0,901.0,van\n' | bad outside 'labels.csv:3: .* outside the recording'
printf 'start,end,class\n6.0,12.0,bus\n' | bad header 'labels.csv:1: expected the header'
printf 't_unix_s,class\n1766000009.0,bus\n' | bad no_wall_clock 'labels.csv:2: t_unix_s rows need .*t0_unix_ns'

# --- broken measurement fields in vehicles.csv: exit 2, vehicles.csv:LINE and the cause ----------
bad_export() {  # bad_export NAME EXPECTED_REGEX PYTHON_EDIT_OF_ROW_r  (row 1 = vehicles.csv line 2)
  local d=$tmp/badx_$1
  rm -rf "$d"; cp -r "$tmp/export" "$d"
  $py -c "import csv,sys
rows = list(csv.reader(open(sys.argv[1])))
r = rows[2]
$3
csv.writer(open(sys.argv[1], 'w', newline=''), lineterminator='\n').writerows(rows)" "$d/vehicles.csv"
  refused "$1" "$2" "$d"
}
bad_export length 'vehicles.csv:3: length_m .4\.1x. is not a number' 'r[8] = "4.1x"'
bad_export profile 'vehicles.csv:3: height_profile_m: expected 16 values, found 15' 'r[11] = " ".join(r[11].split(" ")[:15])'
bad_export profile_nan 'vehicles.csv:3: height_profile_m .nan. is not a number' 'r[11] = " ".join(["nan"] + r[11].split(" ")[1:])'
bad_export n_scans "vehicles.csv:3: n_scans .-2. is not a count" 'r[7] = "-2"'
bad_export fields 'vehicles.csv:3: expected 14 fields, found 13' 'del r[6]'
bad_export no_conf 'avcd.conf.*cannot open the config file' 'import os; os.remove(sys.argv[1].replace("vehicles.csv", "avcd.conf"))'

# --- avc-eval on the session --------------------------------------------------------------------
"$bin/avc-eval" --model "$tmp/truth.avcm" --data "$s" --speed truth --out "$tmp/report" --no-plots \
  > "$tmp/eval.txt" 2>&1 || { cat "$tmp/eval.txt"; fail "avc-eval --data SESSION"; }
$py -c "import json,sys; r=json.load(open(sys.argv[1])); assert r['vehicles'] > 0 and 'svm' in r['heads']" \
  "$tmp/report/report.json" || fail "report.json"
# ... and on the labelled export (replayed without --events: its avcd.conf must still load):
# the same decisions, vehicle by vehicle; avc-model verify accepts the export too.
"$bin/avcd" replay "$s" --capture --speed truth --export-dir "$tmp/export_noev" --quiet --status-interval 0 2> /dev/null ||
  fail "avcd replay --export-dir without --events"
cp "$tmp/export/vehicles.csv" "$tmp/export_noev/vehicles.csv"
"$bin/avc-eval" --model "$tmp/truth.avcm" --data "$tmp/export_noev" --out "$tmp/report_export" --no-plots \
  > "$tmp/eval_export.txt" 2>&1 || { cat "$tmp/eval_export.txt"; fail "avc-eval --data EXPORT"; }
$py - "$tmp/report/report.json" "$tmp/report_export/report.json" <<'PY' || fail "avc-eval: export and session disagree"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:])
assert b["source"] == a["source"] == "frontend", (a["source"], b["source"])
assert a["heads"] == b["heads"], "per-head figures differ"
pa = [{k: v for k, v in p.items() if k != "name"} for p in a["predictions"]]
pb = [{k: v for k, v in p.items() if k != "name"} for p in b["predictions"]]
assert pa == pb and len(pa) == 5, (len(pa), len(pb))
print(f"session_training_test: avc-eval on the export: the same {len(pb)} decisions as on the session")
PY
"$bin/avc-model" verify --model "$tmp/truth.avcm" --data "$tmp/export_noev" --limit 2 > "$tmp/verify_export.txt" 2>&1 ||
  { cat "$tmp/verify_export.txt"; fail "avc-model verify --data EXPORT"; }
echo "session_training_test: ok"
