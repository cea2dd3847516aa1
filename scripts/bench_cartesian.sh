#!/bin/sh
# The Cartesian modes' tracking figures (docs/action_modes.md) on the paper arm and on two arms
# drawn from its spec with `armenv model draw` (DH lengths and shape sizes +-15 %, densities
# x0.8..1.25), each with the paper's gains and gravity compensation, then the per-mode env step
# cost. Usage: scripts/bench_cartesian.sh [extra benchmark flags]
set -eu
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="${ARMENV_BUILD_DIR:-$ROOT/build}"
BIN="$BUILD/bin"
[ -x "$BIN/cartesian_bench" ] || { echo "bench_cartesian: build first (scripts/build.sh)"; exit 1; }
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
cat > "$WORK/draws.yaml" <<'YAML'
dh_a: {scale: {uniform: [0.85, 1.15]}}
dh_d: {scale: {uniform: [0.85, 1.15]}}
shape_size: {scale: {uniform: [0.85, 1.15]}}
density: {scale: {log_uniform: [0.8, 1.25]}}
YAML
ARMS=""
for seed in 1 2; do
  "$BIN/armenv" model draw "$ROOT/mjcf/models/paper_arm5.yaml" --draws "$WORK/draws.yaml" \
    --seed "$seed" -o "$WORK/drawn$seed.urdf" 2> "$WORK/draw$seed.log"
  "$BIN/urdf2mjcf" "$WORK/drawn$seed.urdf" --controllers "$ROOT/mjcf/models/paper_arm5_controllers.yaml" \
    --prune-collisions --quiet -o "$WORK/drawn$seed.xml" 2> "$WORK/convert$seed.log"
  ARMS="$ARMS --arm $WORK/drawn$seed.xml"
done
# shellcheck disable=SC2086
"$BIN/cartesian_bench" $ARMS "$@"
