#!/usr/bin/env bash
# aarch64 instruction counts of the descriptor stage under qemu-aarch64, per stage, with a tiny
# counting TCG plugin (tools/qemu_insn_plugin.c; Debian's qemu-user ships none). Runs the
# PCL-free bench (bench-features-portable) of an aarch64 build in four configurations and
# subtracts: setup only / + normals / + keypoints and FPFH / + VFH.
#
#   tools/qemu_insn_count.sh [ARM_BUILD_DIR] [--vehicle sedan|bus]
#
# ARM_BUILD_DIR defaults to build/aarch64; it needs -DAVC_BUILD_BENCH=ON.
set -euo pipefail
cd "$(dirname "$0")/.."
build=build/aarch64
vehicle=sedan
while [ $# -gt 0 ]; do
  case "$1" in
    --vehicle) vehicle="$2"; shift 2 ;;
    -*) echo "unknown option $1" >&2; exit 2 ;;
    *) build="$1"; shift ;;
  esac
done
bench="$build/bin/bench-features-portable"
if [ ! -x "$bench" ]; then
  echo "aarch64 instruction count: $bench not found (aarch64 build with -DAVC_BUILD_BENCH=ON)"
  exit 0
fi
qemu=$(command -v qemu-aarch64 || command -v qemu-aarch64-static || true)
[ -n "$qemu" ] || { echo "aarch64 instruction count: qemu-aarch64 not found"; exit 0; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cc -O2 -shared -fPIC -o "$tmp/libinsn.so" tools/qemu_insn_plugin.c
count() {
  "$qemu" -L / -plugin "$tmp/libinsn.so" -d plugin "$bench" --vehicle "$vehicle" --stages "$1" 2>&1 >/dev/null |
    sed -n 's/^insns: //p'
}
a=$(count 0); b=$(count 1); c=$(count 2); d=$(count 3)
/usr/bin/python3 - "$vehicle" "$a" "$b" "$c" "$d" <<'PY'
import sys
v, a, b, c, d = sys.argv[1], *map(int, sys.argv[2:])
print(f"aarch64 guest instructions (qemu-aarch64 + counting plugin, millions), {v}, one run:")
print(f"  normals (incl. filter)   {(b - a) / 1e6:10.1f}")
print(f"  keypoints + FPFH         {(c - b) / 1e6:10.1f}")
print(f"  VFH                      {(d - c) / 1e6:10.1f}")
print(f"  whole descriptor stage   {(d - a) / 1e6:10.1f}")
PY
