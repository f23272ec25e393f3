#!/bin/bash
# The shipped model NAME (default | rs232) is not stale: today's simulator, front end and
# descriptors compute the same features for its recipe's fingerprint subset (one pass per class of
# each training dataset, tools/build_models.sh) as when it was built (models/NAME.features.txt,
# written by the build), and models/NAME.avcm is the file that fingerprint was written with
# (content hash). Fails naming the model file and the rebuild command.
#   fingerprint_test.sh BIN_DIR NAME
set -euo pipefail
BIN=$1
NAME=$2
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
case $NAME in default) MODEL=models/default.avcm ;; rs232) MODEL=models/rs232-1deg.avcm ;; *) echo "unknown model $NAME" >&2; exit 2 ;; esac
EXPECTED="$ROOT/${MODEL%.avcm}.features.txt"
REBUILD="rebuild it with 'tools/build_models.sh $NAME' (models/README.md) and commit $MODEL and ${MODEL%.avcm}.features.txt"
TMP=$(mktemp -d "${TMPDIR:-/tmp}/avc_fp_test_${NAME}_XXXXXX")
trap 'rm -rf "$TMP"' EXIT
fail() { echo "FAIL: $MODEL: $*; $REBUILD" >&2; exit 1; }

[ -f "$EXPECTED" ] || fail "no features fingerprint ${MODEL%.avcm}.features.txt"
want_hash=$(awk '$1 == "#" && $2 == "model" && $3 == "content_hash" {print $4}' "$EXPECTED")
have_hash=$("$BIN/avcd" info "$ROOT/$MODEL" | awk '$1 == "content_hash" {print $2}')
[ -n "$want_hash" ] || fail "${MODEL%.avcm}.features.txt names no model content_hash"
[ "$want_hash" = "$have_hash" ] ||
  fail "content hash $have_hash, but its features fingerprint was written for the model with content hash $want_hash"

"$ROOT/tools/build_models.sh" --fingerprint "$NAME" "$BIN" "$TMP/now.txt"
grep -v '^#' "$EXPECTED" > "$TMP/want"
grep -v '^#' "$TMP/now.txt" > "$TMP/have"
[ "$(wc -l < "$TMP/want")" -ge 10 ] || fail "${MODEL%.avcm}.features.txt holds fewer than 9 vehicles"
if ! diff -u "$TMP/want" "$TMP/have" > "$TMP/diff"; then
  cat "$TMP/diff" >&2
  fail "STALE: today's code computes other features for the passes it was trained on (diff above: committed fingerprint '-', today's '+')"
fi
echo "$MODEL: content hash $have_hash, features of $(($(wc -l < "$TMP/have") - 1)) fingerprint vehicles as committed: not stale"
