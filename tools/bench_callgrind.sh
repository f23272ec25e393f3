#!/usr/bin/env bash
# Instruction counts (callgrind Ir) per descriptor stage, ours vs PCL 1.13, for figures that do
# not depend on machine load. Runs bench-features under valgrind with collection toggled around
# each stage (CALLGRIND_TOGGLE_COLLECT / CALLGRIND_DUMP_STATS_AT in tests/bench/bench_features.cpp)
# and prints one line per stage with the PCL/ours ratio.
#
#   tools/bench_callgrind.sh [BUILD_DIR] [--vehicle sedan|bus] [--no-pcl] [--arm-build ARM_BUILD_DIR]
#
# BUILD_DIR defaults to build/host-release (needs -DAVC_BUILD_BENCH=ON -DAVC_WITH_PCL=ON).
# Also tries the aarch64 instruction count under qemu (see the end of this script).
set -euo pipefail
cd "$(dirname "$0")/.."
build=build/host-release
vehicle=sedan
pcl=--pcl
arm_build=build/aarch64
while [ $# -gt 0 ]; do
  case "$1" in
    --vehicle) vehicle="$2"; shift 2 ;;
    --no-pcl) pcl=""; shift ;;
    --arm-build) arm_build="$2"; shift 2 ;;
    -*) echo "unknown option $1" >&2; exit 2 ;;
    *) build="$1"; shift ;;
  esac
done
bench="$build/bin/bench-features"
[ -x "$bench" ] || { echo "bench_callgrind: $bench not found (configure with -DAVC_BUILD_BENCH=ON -DAVC_WITH_PCL=ON)" >&2; exit 1; }
command -v valgrind >/dev/null || { echo "bench_callgrind: valgrind is not installed" >&2; exit 1; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "callgrind: $bench --callgrind --vehicle $vehicle $pcl (this takes a few minutes)" >&2
valgrind --tool=callgrind --collect-atstart=no --callgrind-out-file="$out/cg.%p" \
  "$bench" --callgrind --vehicle "$vehicle" $pcl >"$out/log.txt" 2>"$out/valgrind.txt" || {
  cat "$out/valgrind.txt" >&2; exit 1; }
# Each dump file has "desc: Trigger: Client Request: <vehicle>/<variant>/<stage>" (or pcl/<stage>)
# and "summary: <Ir>".
for f in "$out"/cg.*; do
  name=$(sed -n 's/^desc: Trigger: Client Request: //p' "$f")
  ir=$(sed -n 's/^summary: //p' "$f")
  [ -n "$name" ] && [ -n "$ir" ] && echo "$name $ir"
done | sort >"$out/counts.txt"
/usr/bin/python3 - "$out/counts.txt" "$vehicle" <<'PY'
import sys, collections
rows = [l.split() for l in open(sys.argv[1]) if l.strip()]
ir = collections.defaultdict(dict)
for name, n in rows:
    parts = name.split('/')
    if parts[0] == 'pcl':
        ir['pcl'][parts[1]] = int(n)
    else:
        ir[parts[1]][parts[2]] = int(n)
stages = ['filter', 'normals', 'keypoints', 'fpfh', 'vfh']
variants = [v for v in ['ours', 'ours-grid', 'ours-fixed', 'pcl'] if v in ir]
print(f"instructions (callgrind Ir, millions), {sys.argv[2]}, one run per variant")
print(f"{'stage':<10}" + ''.join(f"{v:>14}" for v in variants) + ("      PCL/ours" if 'pcl' in ir else ''))
tot = collections.Counter()
for s in stages:
    line = f"{s:<10}"
    for v in variants:
        n = ir[v].get(s)
        tot[v] += n or 0
        line += f"{(n or 0)/1e6:14.1f}" if n is not None else f"{'-':>14}"
    if 'pcl' in ir and ir['ours'].get(s) and ir['pcl'].get(s):
        line += f"{ir['pcl'][s]/ir['ours'][s]:14.1f}"
    print(line)
line = f"{'total':<10}" + ''.join(f"{tot[v]/1e6:14.1f}" for v in variants)
if 'pcl' in ir:
    line += f"{tot['pcl']/tot['ours']:14.1f}"
print(line)
PY

# aarch64: qemu-user counts guest instructions only through a TCG plugin (libinsn.so), which
# Debian's qemu-user does not ship; tools/qemu_insn_count.sh builds a minimal one.
tools/qemu_insn_count.sh "$arm_build" --vehicle "$vehicle" || true
