#!/bin/bash
# Rebuilds the shipped models (models/README.md) and their features fingerprints, the one place
# their recipes are written down.
#
#   tools/build_models.sh [default|rs232 ...]       rebuild models/NAME.avcm + models/NAME.features.txt
#                                                   (both when none given; needs the host-release build)
#   tools/build_models.sh --fingerprint NAME BIN OUT
#                                                   the features fingerprint of NAME's recipe with the
#                                                   binaries in BIN (avc-sim, avc-fingerprint), to OUT
#
# A recipe is: the simulator datasets (one per shape variety, the link options, passes per class,
# seed) and the avc-model build options. The fingerprint is avc-fingerprint's digest of the
# features (front-end cloud, device descriptors, geometry) of one pass per class of each of the
# recipe's datasets (same link, variety and seed, --per-class 1; --cloud-step 0.5 only makes the
# unused ground-truth cloud.pcd cheaper), with today's code:
# tests/model/fingerprint_test.sh recomputes it in the test command and fails when it differs from
# the committed one, i.e. when the simulator, the front end or the descriptors changed what the
# shipped model was trained on. Then rebuild: tools/build_models.sh NAME, and commit both files.
#
# Environment: NICE=0 runs without nice (default: nice -n 10); DATA=DIR (default build/data).
set -euo pipefail
cd "$(dirname "$0")/.."

# recipe NAME: sets PREFIX, LINK (avc-sim options), VARIETIES, PER_CLASS, SEED, BUILD (avc-model
# build options) and ID.
# The recipe chosen in session 7 (docs/generalisation.md, "Broad variety in the recipe"): the
# three shape varieties, 67 passes per class each (2,010 passes; the previous recipe had two
# varieties x 100), every choice inside the build by cross-validation.
recipe() {
  PER_CLASS=67
  SEED=1001
  VARIETIES="default wide broad"
  BUILD=(--vocab 128 --seed 1 --block-weights auto --target-precision 0.99 --vfh-db-per-class 100)
  case $1 in
    default) PREFIX=default_train LINK=() ID=avc-default-k128-broad ;;
    rs232) PREFIX=rs232_train LINK=(--baud 38400 --resolution 1) ID=avc-rs232-1deg-k128-broad ;;
    *) echo "build_models.sh: unknown model '$1' (default, rs232)" >&2; exit 2 ;;
  esac
}

model_file() { [ "$1" = rs232 ] && echo models/rs232-1deg.avcm || echo models/default.avcm; }

# dataset_args VARIETY: the avc-sim options of that variety's dataset (without --per-class, --out).
dataset_args() {
  DARGS=(--seed "$SEED" "${LINK[@]}")
  [ "$1" = default ] || DARGS+=(--variety "$1")
}

# fingerprint NAME BIN OUT
fingerprint() {
  local name=$1 bin=$2 out=$3 tmp data=()
  recipe "$name"
  tmp=$(mktemp -d "${TMPDIR:-/tmp}/avc_fp_${name}_XXXXXX")
  for v in $VARIETIES; do
    dataset_args "$v"
    "$bin/avc-sim" dataset --per-class 1 --cloud-step 0.5 "${DARGS[@]}" --out "$tmp/$v" --quiet
    data+=(--data "$tmp/$v")
  done
  "$bin/avc-fingerprint" "${data[@]}" > "$tmp/fp.txt"
  {
    echo "# features of $(model_file "$name") (recipe '$name' of tools/build_models.sh): avc-fingerprint of"
    for v in $VARIETIES; do dataset_args "$v"; echo "#   avc-sim dataset --per-class 1 --cloud-step 0.5 ${DARGS[*]}"; done
    cat "$tmp/fp.txt"
  } > "$out"
  rm -rf "$tmp"
}

build_one() {
  local name=$1 B=build/host-release/bin data=() file
  local data_dir=${DATA:-build/data} nice=(nice -n 10)
  [ "${NICE:-1}" = 0 ] && nice=()
  recipe "$name"
  file=$(model_file "$name")
  mkdir -p "$data_dir"
  for v in $VARIETIES; do
    dataset_args "$v"
    local d="$data_dir/$PREFIX"
    [ "$v" = default ] || d="${d}_$v"
    rm -rf "$d"
    echo "== $name: avc-sim dataset --per-class $PER_CLASS ${DARGS[*]} --out $d" >&2
    "${nice[@]}" "$B/avc-sim" dataset --per-class "$PER_CLASS" "${DARGS[@]}" --out "$d" --quiet
    data+=(--data "$d")
  done
  echo "== $name: avc-model build ${data[*]} -o $file ${BUILD[*]} --id $ID" >&2
  "${nice[@]}" "$B/avc-model" build "${data[@]}" -o "$file" "${BUILD[@]}" --id "$ID"
  fingerprint "$name" "$B" "${file%.avcm}.features.txt"
  { echo "# model content_hash $("$B/avcd" info "$file" | awk '$1 == "content_hash" {print $2}')"; cat "${file%.avcm}.features.txt"; } \
    > "${file%.avcm}.features.tmp" && mv "${file%.avcm}.features.tmp" "${file%.avcm}.features.txt"
  echo "== $name: wrote $file and ${file%.avcm}.features.txt" >&2
}

if [ "${1:-}" = --fingerprint ]; then
  [ $# -eq 4 ] || { echo "usage: build_models.sh --fingerprint NAME BIN OUT" >&2; exit 2; }
  fingerprint "$2" "$3" "$4"
  exit 0
fi
export CCACHE_BASEDIR=${CCACHE_BASEDIR:-/work} CCACHE_DIR=${CCACHE_DIR:-/work/.ccache}
[ -f build/host-release/CMakeCache.txt ] ||
  cmake --preset host-release -DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache
cmake --build build/host-release --target avc-sim avc-model avc-fingerprint avcd -j2
for name in "${@:-default rs232}"; do
  for n in $name; do build_one "$n"; done
done
