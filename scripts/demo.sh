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

# the model pipeline on the paper arm: spec -> DH table, transforms, Table 5 check -> URDF
SPEC="$ROOT/mjcf/models/paper_arm5.yaml"
echo "== armenv model table $SPEC"
"$BIN/armenv" model table "$SPEC"
"$BIN/armenv" model table "$SPEC" --json > "$OUT/paper_arm5_table.json"
"$BIN/armenv" model urdf "$SPEC" -o "$OUT/paper_arm5.urdf"
echo "demo: wrote $OUT/paper_arm5.urdf and $OUT/paper_arm5_table.json"
if command -v check_urdf >/dev/null 2>&1; then
  check_urdf "$OUT/paper_arm5.urdf" | tail -n +2
fi
