#!/bin/sh
# Configures and builds armenv into build/ (binaries in build/bin). Extra arguments go to cmake.
# ARMENV_BUILD_DIR overrides the folder; ARMENV_CI=1 turns warnings into errors.
set -eu
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="${ARMENV_BUILD_DIR:-$ROOT/build}"
WERROR=OFF
[ "${ARMENV_CI:-0}" = "1" ] && WERROR=ON
GEN=""
command -v ninja >/dev/null 2>&1 && GEN="-G Ninja"
if [ ! -f "$BUILD/CMakeCache.txt" ]; then
  # shellcheck disable=SC2086
  cmake -S "$ROOT" -B "$BUILD" $GEN -DCMAKE_BUILD_TYPE=RelWithDebInfo -DARMENV_WERROR=$WERROR "$@"
elif [ "$#" -gt 0 ]; then
  cmake "$BUILD" "$@"
fi
cmake --build "$BUILD" -j "$(nproc)"
