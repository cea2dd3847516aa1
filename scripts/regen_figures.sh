#!/bin/sh
# Regenerates the tune page's figures (docs/tuning.md) from a built tree:
#   scripts/figures/chart4_paper_gains.png  armenv curves (paper arm, Table 6 gains) -> the CSVs
#                                           -> scripts/plot_response.py, joint 4 (Chart 4);
#   the "paper gains vs Ziegler-Nichols vs refined" table, written into docs/tuning.md between its
#                                           markers by scripts/tune_table.py from the reports of
#                                           armenv tune --method zn-step | refine | zn-ultimate
#                                           --joint all --duration 8 on the paper arm.
# Brings the armenv binary up to date first (like regen_models.sh), so the figures never come
# from a stale build; ARMENV_BUILD_DIR overrides the build folder. Needs /usr/bin/python3 with
# python3-matplotlib. Takes about 15 s of wall time. Not part of the tests: run it by hand after a
# change to env/tune or env/sim, and commit what changed.
set -eu
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="${ARMENV_BUILD_DIR:-$ROOT/build}"
ARMENV="$BUILD/bin/armenv"
PYTHON=/usr/bin/python3
MODEL="$ROOT/mjcf/models/paper_arm5.xml"
GAINS="$ROOT/mjcf/models/paper_arm5_controllers.yaml"
CHART_JOINT=link_03_link_04

if [ ! -f "$BUILD/CMakeCache.txt" ]; then
  echo "regen_figures: no build in $BUILD (run scripts/build.sh first)" >&2
  exit 1
fi
cmake --build "$BUILD" --target armenv
WORK="$(mktemp -d "${TMPDIR:-/tmp}/armenv_figures.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT INT TERM

# Chart 4: the step sequence of armenv rollout --policy pid-steps with the paper's gains
"$ARMENV" curves --model "$MODEL" --controllers "$GAINS" --out "$WORK/curves" \
  >"$WORK/curves.log" 2>&1 || {
  cat "$WORK/curves.log" >&2
  exit 1
}
"$PYTHON" "$ROOT/scripts/plot_response.py" "$WORK/curves" --joints "$CHART_JOINT" \
  --out "$WORK/charts" --title-prefix "paper gains (Table 6, run as PD): " >/dev/null
cp "$WORK/charts/$CHART_JOINT.png" "$ROOT/scripts/figures/chart4_paper_gains.png"
echo "regen_figures: wrote scripts/figures/chart4_paper_gains.png"

# the table: every joint with each method, 8 s records (zn-ultimate with its default lag)
for method in zn-step refine zn-ultimate; do
  "$ARMENV" tune --model "$MODEL" --controllers "$GAINS" --joint all --method "$method" \
    --duration 8 --out "$WORK/$method.yaml" --report "$WORK/$method.md" \
    >/dev/null 2>"$WORK/$method.log" || {
    echo "regen_figures: armenv tune --method $method failed:" >&2
    cat "$WORK/$method.log" >&2
    exit 1
  }
done
"$PYTHON" "$ROOT/scripts/tune_table.py" --zn-step "$WORK/zn-step.md" --refine "$WORK/refine.md" \
  --zn-ultimate "$WORK/zn-ultimate.md" --readme "$ROOT/docs/tuning.md" >/dev/null
echo "regen_figures: wrote the tune table into docs/tuning.md"
