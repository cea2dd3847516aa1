#!/bin/sh
# Regenerates the generated files in mjcf/models from their hand-written sources, for each of
# paper_arm5, paper_arm5_gripper and desk_arm6_gripper (paper_arm5 shown):
#   paper_arm5.yaml --(armenv model urdf)--> paper_arm5.urdf
#   paper_arm5.urdf + paper_arm5_controllers.yaml --(urdf2mjcf --prune-collisions --contact-pairs)
#   --> paper_arm5.xml (self-collision pruning: 10000 configurations within the joint limits,
#   seed 1; the kept pairs as explicit <pair>s under collision="predefined")
# Builds armenv and urdf2mjcf first. urdf_writer_test, paper_arm5_mjcf_test and gripper_mjcf_test
# (tests/mjcf) prove the committed files are what this script writes. ARMENV_BUILD_DIR overrides
# the build folder.
set -eu
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="${ARMENV_BUILD_DIR:-$ROOT/build}"
BIN="$BUILD/bin"
# build (or bring up to date) the tool first, so the output never comes from a stale binary
if [ -f "$BUILD/CMakeCache.txt" ]; then
  cmake --build "$BUILD" --target armenv urdf2mjcf
else
  "$ROOT/scripts/build.sh"
fi
cd "$ROOT/mjcf/models"
# every model: its spec, its hand-written controllers, the same converter options
for MODEL in paper_arm5 paper_arm5_gripper desk_arm6_gripper; do
  "$BIN/armenv" model urdf "$MODEL.yaml" -o "$MODEL.urdf"
  echo "regen_models: wrote mjcf/models/$MODEL.urdf"
  "$BIN/urdf2mjcf" "$MODEL.urdf" --controllers "${MODEL}_controllers.yaml" --prune-collisions \
    --contact-pairs \
    --quiet -o "$MODEL.xml"
  echo "regen_models: wrote mjcf/models/$MODEL.xml"
done
# the fuzz seeds are copies of the committed inputs, the models among them (fuzz_seeds_test)
/usr/bin/python3 "$ROOT/scripts/regen_fuzz_seeds.py" "$ROOT"
