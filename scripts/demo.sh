#!/bin/sh
# The main job: installs what is missing, builds, then runs the model pipeline on the paper arm.
set -eu
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="${ARMENV_BUILD_DIR:-$ROOT/build}"
cd "$ROOT"
"$ROOT/scripts/install_deps.sh"
"$ROOT/scripts/build.sh"
BIN="$BUILD/bin"
OUT="${ARMENV_DEMO_OUT:-$BUILD/demo}"
mkdir -p "$OUT"
"$BIN/armenv" --help
