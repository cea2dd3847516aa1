#!/bin/sh
# The install list itself: every header, library, command, runtime and Python module the build
# and the tests use must come from a package scripts/install_deps.sh lists (or one it pulls in),
# because a fresh Debian 12 (debootstrap --variant=minbase) has nothing else. Skips (exit 77), saying
# why, off Debian.
set -eu
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
BUILD="${ARMENV_BUILD_DIR:-$ROOT/build}"
# (reason) => skipped: the reason printed and left for scripts/tests/run_stages.sh, exit 77
skip() {
  echo "install-list: skipped: $1"
  [ -z "${ARMENV_STAGE_SKIP_FILE:-}" ] || echo "$1" > "$ARMENV_STAGE_SKIP_FILE"
  exit 77
}
for tool in dpkg apt-cache; do
  command -v "$tool" >/dev/null 2>&1 || skip "$tool not found (not a Debian system)"
done
exec /usr/bin/python3 "$ROOT/scripts/tests/check_install_list.py" "$BUILD"
