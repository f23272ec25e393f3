#!/usr/bin/env bash
# The project's test command (README quick start; .ci/run calls it).
#   1. tools/setup.sh        install what a fresh Debian 12 machine lacks
#   2. tools/check_core.sh   the portable core has no OS/device/PCL headers and never throws
#   3. host preset           Debug + ASan + UBSan: unit, integration and pty tests (all but the
#                            label 'heavy': simulated camera sessions, 3 min under ASan)
#   4. host-release preset   Release build of everything (tools, benchmarks built, not run); runs
#                            the tests that need PCL (labels parity, pcl) and the heavy ones
#   5. aarch64 preset        cross build; portable tests under qemu-aarch64
#   6. fuzz preset           libFuzzer targets, each run for a bounded time (AVC_FUZZ_SECONDS)
# Each step prints its duration; the script stops at the first failure and ends with one
# summary line "N passed, N failed".
set -euo pipefail
cd "$(dirname "$0")/.."
FUZZ_SECONDS=${AVC_FUZZ_SECONDS:-30}
JOBS=${AVC_JOBS:-$(nproc)}
total_pass=0; total_fail=0
t_all=$(date +%s)

step() { echo; echo "=== $* ($(date +%H:%M:%S))"; }
timed() { local t0; t0=$(date +%s); "$@"; echo "--- $(( $(date +%s) - t0 )) s: $*"; }

run_ctest() {  # $1 preset, rest: ctest options
  local log; log=$(mktemp)
  local preset=$1; shift
  set +e
  ctest --preset "$preset" -j"$JOBS" "$@" 2>&1 | tee "$log"
  local rc=${PIPESTATUS[0]}
  set -e
  local line p f
  line=$(grep -E '^[0-9]+% tests passed, [0-9]+ tests failed out of [0-9]+' "$log" | tail -1 || true)
  if [ -n "$line" ]; then
    f=$(echo "$line" | sed -E 's/.* ([0-9]+) tests failed out of ([0-9]+).*/\1/')
    p=$(( $(echo "$line" | sed -E 's/.*out of ([0-9]+).*/\1/') - f ))
    total_pass=$((total_pass + p)); total_fail=$((total_fail + f))
  fi
  rm -f "$log"
  if [ "$rc" -ne 0 ]; then summary; echo "check.sh: ctest --preset $preset $* failed" >&2; exit 1; fi
}

summary() {
  echo; echo "check.sh: total $(( $(date +%s) - t_all )) s"
  echo "${total_pass} passed, ${total_fail} failed"
}

step "setup"; timed tools/setup.sh
step "core portability"; timed tools/check_core.sh

step "host (Debug, ASan+UBSan)"
timed cmake --preset host >/dev/null
timed cmake --build --preset host -j"$JOBS"
timed run_ctest host -LE heavy

step "host-release (tools, PCL parity, benchmarks)"
timed cmake --preset host-release >/dev/null
timed cmake --build --preset host-release -j"$JOBS"
timed run_ctest host-release -L 'parity|pcl|heavy'

step "aarch64 (cross, tests under qemu)"
timed cmake --preset aarch64 >/dev/null
timed cmake --build --preset aarch64 -j"$JOBS"
timed run_ctest aarch64

step "fuzz (libFuzzer, ${FUZZ_SECONDS} s per target)"
timed cmake --preset fuzz >/dev/null
timed cmake --build --preset fuzz -j"$JOBS" --target fuzzers
for f in build/fuzz/bin/fuzz-*; do
  [ -x "$f" ] || continue
  if timed tools/run_fuzz.sh "$f" "$FUZZ_SECONDS"; then total_pass=$((total_pass + 1)); else
    total_fail=$((total_fail + 1)); summary; echo "check.sh: fuzzer $f failed" >&2; exit 1; fi
done

summary
