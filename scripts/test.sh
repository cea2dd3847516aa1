#!/bin/sh
# The test command: installs what is missing, builds, and runs every test (GoogleTest via
# ctest, then the Python tests, then bounded fuzz runs). Exit code non-zero when anything fails.
set -eu
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="${ARMENV_BUILD_DIR:-$ROOT/build}"
cd "$ROOT"

"$ROOT/scripts/install_deps.sh"
"$ROOT/scripts/build.sh"

# every C++ test, two at a time (the machine has two cores)
ctest --test-dir "$BUILD" --output-on-failure -j 2 --timeout 600

# extra stages (python tests, fuzzers, multi-process tests) live in scripts/tests.d, in order
for stage in "$ROOT"/scripts/tests.d/*.sh; do
  [ -f "$stage" ] || continue
  echo "== $(basename "$stage")"
  ARMENV_BUILD_DIR="$BUILD" sh "$stage"
done
echo "test.sh: all tests passed"
