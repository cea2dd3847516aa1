#!/bin/sh
# The install list itself: every header, library, command, runtime and Python module the build
# and the tests use must come from a package scripts/install_deps.sh lists (or one it pulls in),
# because a fresh Debian 12 (debootstrap --variant=minbase) has nothing else. Skips, saying why,
# off Debian.
set -eu
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
BUILD="${ARMENV_BUILD_DIR:-$ROOT/build}"
for tool in dpkg apt-cache; do
  if ! command -v "$tool" >/dev/null 2>&1; then
    echo "install-list: skipped: $tool not found (not a Debian system)"
    exit 0
  fi
done
exec /usr/bin/python3 "$ROOT/scripts/tests/check_install_list.py" "$BUILD"
