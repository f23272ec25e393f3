#!/usr/bin/env bash
# avc-model loso end to end on a tiny wide-variety dataset (sedans, hatchbacks, trucks x 4 passes):
#   leave-one-subtype-out: one row per subtype of every class with >= 2 subtypes, its n equal to
#   index.json's count of that subtype, trained on every other vehicle (train_n + n = total),
#   recalls in [0, 1], the markdown table written; transfer (--test): one row per subtype of the
#   test set, every test vehicle counted once; --base-subtypes: rows are the base subtypes with
#   their variants' counts; --geometry measurements is recorded in the JSON (default silhouette),
#   an unknown layout is refused naming it; a missing dataset: exit 1 naming it.
#   tests/model/loso_test.sh BIN_DIR
set -euo pipefail
bin=$1
tmp=$(mktemp -d "${TMPDIR:-/tmp}/avc_loso_test.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
fail() { echo "loso_test: FAIL: $*" >&2; exit 1; }

"$bin/avc-sim" dataset --per-class 4 --seed 11 --variety wide --classes sedan,hatchback,truck --out "$tmp/data" --quiet
opts=(--vocab 8 --c-grid 0.0625,1 --features-cache "$tmp/cache")
"$bin/avc-model" loso --data "$tmp/data" "${opts[@]}" --json "$tmp/loso.json" --md "$tmp/loso.md" > "$tmp/loso.txt" 2> "$tmp/loso.err" ||
  { cat "$tmp/loso.err"; fail "loso"; }
grep -q "macro recall" "$tmp/loso.txt" || fail "no macro recall line"
grep -q "| class | subtype | n | recall |" "$tmp/loso.md" || fail "no markdown table"
"$bin/avc-model" loso --data "$tmp/data" "${opts[@]}" --test "$tmp/data" --test-cache "$tmp/cache" --json "$tmp/transfer.json" \
  > "$tmp/transfer.txt" 2> "$tmp/transfer.err" || { cat "$tmp/transfer.err"; fail "loso --test"; }
/usr/bin/python3 - "$tmp/data/index.json" "$tmp/loso.json" "$tmp/transfer.json" <<'PY' || fail "tables"
import collections, json, sys
index = json.load(open(sys.argv[1]))["vehicles"]
loso, transfer = json.load(open(sys.argv[2])), json.load(open(sys.argv[3]))
count = collections.Counter((v["class"], v["subtype"]) for v in index)
per_class = collections.Counter(v["class"] for v in index)
subtypes = collections.defaultdict(set)
for c, s in count: subtypes[c].add(s)
want = {k for k in count if len(subtypes[k[0]]) >= 2}
got = {(r["class"], r["subtype"]): r for r in loso["subtypes"]}
assert set(got) == want, f"loso rows {sorted(got)} != subtypes of multi-subtype classes {sorted(want)}"
for k, r in got.items():
    assert r["n"] == count[k], f"{k}: n {r['n']} != {count[k]}"
    assert r["train_n"] + r["n"] == len(index), f"{k}: trained on {r['train_n']} + held out {r['n']} != {len(index)}"
    assert 0.0 <= r["recall"] <= 1.0
    assert sum(r["predicted"].values()) == r["n"]
assert {(r["class"], r["subtype"]) for r in transfer["subtypes"]} == set(count)
assert sum(r["n"] for r in transfer["subtypes"]) == len(index)
assert all(r["train_n"] == len(index) for r in transfer["subtypes"])
assert transfer["mode"] == "transfer" and loso["mode"] == "leave-one-subtype-out"
print(f"loso_test: {len(got)} held-out subtypes, transfer over {len(count)} subtypes, macro {loso['macro_recall']:.3f}")
PY
"$bin/avc-model" loso --data "$tmp/data" "${opts[@]}" --base-subtypes --json "$tmp/base.json" > /dev/null 2> "$tmp/base.err" ||
  { cat "$tmp/base.err"; fail "loso --base-subtypes"; }
/usr/bin/python3 - "$tmp/data/index.json" "$tmp/base.json" <<'PY' || fail "base subtypes"
import collections, json, re, sys
index = json.load(open(sys.argv[1]))["vehicles"]
rows = json.load(open(sys.argv[2]))["subtypes"]
suffix = re.compile(r"(_3door|_5door|_softtop|_canopy|_rollbar|_rack|_passenger|_cargo|_highroof|_lowroof|_bonneted)+$")
count = collections.Counter((v["class"], suffix.sub("", v["subtype"])) for v in index)
for r in rows:
    assert not suffix.search(r["subtype"]), r["subtype"]
    assert r["n"] == count[(r["class"], r["subtype"])], r
print(f"loso_test: --base-subtypes: {len(rows)} base subtypes held out")
PY
"$bin/avc-model" loso --data "$tmp/data" "${opts[@]}" --test "$tmp/data" --test-cache "$tmp/cache" --geometry measurements \
  --json "$tmp/meas.json" > /dev/null 2> "$tmp/meas.err" || { cat "$tmp/meas.err"; fail "loso --geometry measurements"; }
/usr/bin/python3 -c 'import json, sys; g = [json.load(open(f))["geometry"] for f in sys.argv[1:]]; assert g == ["measurements", "silhouette"], g' \
  "$tmp/meas.json" "$tmp/transfer.json" || fail "the geometry layout is not recorded"
if "$bin/avc-model" loso --data "$tmp/data" --geometry cloudy > /dev/null 2> "$tmp/geom.err"; then fail "--geometry cloudy was accepted"; fi
grep -q -- "--geometry silhouette|derived|measurements" "$tmp/geom.err" || { cat "$tmp/geom.err"; fail "no --geometry error"; }
if "$bin/avc-model" loso --data "$tmp/missing" > /dev/null 2> "$tmp/missing.err"; then fail "a missing dataset was accepted"; fi
grep -q "$tmp/missing" "$tmp/missing.err" || { cat "$tmp/missing.err"; fail "the error does not name the dataset"; }
echo "loso_test: ok"
