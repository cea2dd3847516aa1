#!/bin/sh
# The test command: installs what is missing, builds, and runs every test (GoogleTest via
# ctest, then the Python tests, then bounded fuzz runs). Exit code non-zero when anything fails.
#
# The extra stages are scripts/tests.d/*.sh, run in name order by scripts/tests/run_stages.sh.
# A stage exits 0 when it passed, 77 when it could not run here (automake's "skipped": no
# network namespaces, no clang, ...; it writes the reason to $ARMENV_STAGE_SKIP_FILE), anything
# else when it failed. A stage must stop every process it started: one still running after it
# ended fails the run. The last line is "test.sh: all tests passed", or "test.sh: all tests
# passed (skipped: 45-hosts: REASON)" when a stage skipped; under CI (ARMENV_CI=1, set by
# .ci/run, where every stage can run) a skipped stage fails the run.
set -eu
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="${ARMENV_BUILD_DIR:-$ROOT/build}"
cd "$ROOT"

"$ROOT/scripts/install_deps.sh"
"$ROOT/scripts/build.sh"

# every C++ test, two at a time (the machine has two cores)
ctest --test-dir "$BUILD" --output-on-failure -j 2 --timeout 600

# extra stages (python tests, fuzzers, multi-process tests) live in scripts/tests.d, in order;
# the runner prints the summary line
export ARMENV_BUILD_DIR="$BUILD"
exec sh "$ROOT/scripts/tests/run_stages.sh" "$ROOT/scripts/tests.d"
