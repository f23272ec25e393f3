#!/usr/bin/env bash
# avc-model labels: a booth log split into the labels.csv of each recorded session it covers
# (docs/training.md). Two small simulated sessions stand for avcd's record.dir; their recording
# headers get wall-clock zeros (the simulator writes 0), and the booth log is written from their
# truth.json (the mid-pass time of each vehicle), plus a row while nothing was recorded.
#   - the directory of sessions is split: each session's labels.csv holds its own vehicles;
#     the row in no session is counted and listed by its line;
#   - --offset-s: a booth clock 7 s behind, corrected, gives the same files;
#   - the labels train: every vehicle of both sessions matched (avc-model build, --speed truth);
#   - refusals (exit 2, nothing written): existing labels.csv without --force, an unknown class
#     (LOG:LINE), a recording without a wall-clock zero.
#   tests/model/booth_labels_test.sh BIN_DIR
set -euo pipefail
bin=$1
tmp=$(mktemp -d "${TMPDIR:-/tmp}/avc_booth_labels.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
fail() { echo "booth_labels_test: FAIL: $*" >&2; exit 1; }
py=/usr/bin/python3

rec=$tmp/record
"$bin/avc-sim" session --vehicles 3 --seed 21 --no-frames --no-pedestrians --quiet --out "$rec/2026-12-01T08-00-00.000Z"
"$bin/avc-sim" session --vehicles 2 --seed 22 --no-frames --no-pedestrians --quiet --out "$rec/2026-12-01T09-00-00.000Z"
$py - "$rec" "$tmp/booth.csv" <<'PY'
import json, os, struct, sys
rec, booth = sys.argv[1], sys.argv[2]
rows = []
for k, name in enumerate(sorted(os.listdir(rec))):
    d = os.path.join(rec, name)
    t0_ns = 1_764_576_000_000_000_000 + k * 3_600_000_000_000  # 08:00 and 09:00 UTC
    with open(d + "/serial.avcrec", "r+b") as f:  # header field t0_unix_ns: i64 at byte 16
        f.seek(16); f.write(struct.pack("<q", t0_ns))
    for v in json.load(open(d + "/truth.json"))["vehicles"]:
        rows.append((t0_ns * 1e-9 + 0.5 * (v["t_enter_s"] + v["t_exit_s"]), v["class"]))
rows.append((1_764_576_000 + 1800.0, "bus"))  # 08:30: between the sessions
with open(booth, "w") as f:
    f.write("# booth 3, lane 2\nt_unix_s,class\n")
    for t, c in sorted(rows):
        f.write(f"{t:.3f},{c}\n")
with open(booth.replace(".csv", "_late.csv"), "w") as f:  # the same log from a clock 7 s behind
    f.write("t_unix_s,class\n")
    for t, c in sorted(rows):
        f.write(f"{t - 7.0:.3f},{c}\n")
PY

"$bin/avc-model" labels --booth "$tmp/booth.csv" "$rec" > "$tmp/labels.out" 2>&1 || { cat "$tmp/labels.out"; fail "labels"; }
cat "$tmp/labels.out"
grep -q "6 booth rows, 2 sessions, 2 labels.csv written, 1 rows in no recorded session" "$tmp/labels.out" ||
  fail "expected 6 rows split into 2 sessions with 1 outside"
grep -q "booth.csv:6 " "$tmp/labels.out" || fail "the row in no session (booth.csv:6) is not listed"
a="$rec/2026-12-01T08-00-00.000Z/labels.csv"
b="$rec/2026-12-01T09-00-00.000Z/labels.csv"
[ "$(wc -l < "$a")" -eq 4 ] && [ "$(wc -l < "$b")" -eq 3 ] || fail "rows per session: $(wc -l < "$a") / $(wc -l < "$b")"
cp "$a" "$tmp/a.csv"; cp "$b" "$tmp/b.csv"

# A booth clock 7 s behind, corrected with --offset-s: the same files.
"$bin/avc-model" labels --booth "$tmp/booth_late.csv" --offset-s 7 --force "$rec" > /dev/null || fail "labels --offset-s"
cmp "$a" "$tmp/a.csv" && cmp "$b" "$tmp/b.csv" || fail "--offset-s 7 does not undo a clock 7 s behind"

# The split labels train: every vehicle of both sessions matched to its row.
"$bin/avc-model" build --data "$rec/2026-12-01T08-00-00.000Z" --data "$rec/2026-12-01T09-00-00.000Z" --speed truth \
  --vocab 8 --restarts 1 --folds 2 --c-grid 1 --seed 3 --features core -o "$tmp/m.avcm" > "$tmp/build.out" 2>&1 ||
  { cat "$tmp/build.out"; fail "build on the split labels"; }
grep -E "session .*vehicles found" "$tmp/build.out"
[ "$(grep -c "0 unmatched label rows, 0 unlabelled vehicles" "$tmp/build.out")" -eq 2 ] ||
  { cat "$tmp/build.out"; fail "not every vehicle matched its booth row"; }

# Refusals: exit 2, the cause named, nothing written.
expect_refusal() {  # $1 what, $2 pattern, rest: the command
  local what=$1 pat=$2; shift 2
  set +e; "$@" > "$tmp/r.out" 2>&1; local rc=$?; set -e
  [ "$rc" -eq 2 ] || { cat "$tmp/r.out"; fail "$what: exit $rc, expected 2"; }
  grep -q -- "$pat" "$tmp/r.out" || { cat "$tmp/r.out"; fail "$what: no '$pat' in the message"; }
}
expect_refusal "existing labels.csv" "exists (--force replaces it); nothing written" \
  "$bin/avc-model" labels --booth "$tmp/booth.csv" "$rec"
rm "$a" "$b"
sed 's/,bus$/,tram/' "$tmp/booth.csv" > "$tmp/bad.csv"
line=$(grep -n ",tram$" "$tmp/bad.csv" | head -1 | cut -d: -f1)
expect_refusal "unknown class" "bad.csv:$line: unknown class 'tram'" "$bin/avc-model" labels --booth "$tmp/bad.csv" "$rec"
[ ! -e "$a" ] && [ ! -e "$b" ] || fail "a refused log wrote labels.csv"
"$bin/avc-sim" session --vehicles 1 --seed 23 --no-frames --no-pedestrians --quiet --out "$tmp/noclock"
expect_refusal "no wall-clock zero" "no wall-clock zero (header t0_unix_ns is 0)" \
  "$bin/avc-model" labels --booth "$tmp/booth.csv" "$tmp/noclock"
echo "booth_labels_test: ok"
