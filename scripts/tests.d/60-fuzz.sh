#!/bin/sh
# Bounded libFuzzer runs under ASan+UBSan (clang 14). Each target runs for the seconds its
# armenv_add_fuzzer() call names; ARMENV_FUZZ_SCALE multiplies them (e.g. 60 for a long run by
# hand). Skips (exit 77), saying why, when clang is absent.
set -eu
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
FUZZ_BUILD="${ARMENV_FUZZ_BUILD_DIR:-$ROOT/build-fuzz}"
SCALE="${ARMENV_FUZZ_SCALE:-1}"
# (reason) => skipped: the reason printed and left for scripts/tests/run_stages.sh, exit 77
skip() {
  echo "fuzz: skipped: $1"
  [ -z "${ARMENV_STAGE_SKIP_FILE:-}" ] || echo "$1" > "$ARMENV_STAGE_SKIP_FILE"
  exit 77
}
command -v clang++ >/dev/null 2>&1 || skip "clang++ not installed (apt-get install clang)"
if [ ! -f "$ROOT/tests/fuzz/CMakeLists.txt" ]; then
  echo "fuzz: FAILED: tests/fuzz is committed but missing (a broken checkout)"
  exit 1
fi
GEN=""
command -v ninja >/dev/null 2>&1 && GEN="-G Ninja"
if [ ! -f "$FUZZ_BUILD/CMakeCache.txt" ]; then
  # shellcheck disable=SC2086
  CC=clang CXX=clang++ cmake -S "$ROOT" -B "$FUZZ_BUILD" $GEN -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DARMENV_BUILD_FUZZERS=ON -DARMENV_SANITIZE=ON -DARMENV_BUILD_BENCHMARKS=OFF >/dev/null
fi
cmake --build "$FUZZ_BUILD" --target armenv_fuzzers -j "$(nproc)"
export ASAN_OPTIONS="detect_leaks=0:abort_on_error=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export ARMENV_QUIET_MUJOCO=1
ran=0
while read -r name seconds seeds; do
  [ -n "$name" ] || continue
  ran=$((ran + 1))
  total=$((seconds * SCALE))
  work="$FUZZ_BUILD/fuzz-corpus/$name"
  mkdir -p "$work"
  echo "fuzz: $name for ${total}s"
  # shellcheck disable=SC2086
  "$FUZZ_BUILD/fuzz/$name" -max_total_time="$total" -print_final_stats=1 -rss_limit_mb=4096 \
    "$work" $seeds 2>"$work.log" || { tail -50 "$work.log"; echo "fuzz: $name FAILED"; exit 1; }
  grep -E "stat::number_of_executed_units" "$work.log" || true
done < "$FUZZ_BUILD/fuzzers.txt"
if [ "$ran" -eq 0 ]; then
  echo "fuzz: FAILED: no fuzz target listed in $FUZZ_BUILD/fuzzers.txt"
  exit 1
fi
echo "fuzz: all $ran targets ran clean"
