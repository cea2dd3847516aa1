#!/bin/sh
# Regenerates scripts/figures/scripted_<arm>_<task>.gif: one successful episode of
# scripts/agents/scripted_policy.py per object task (reach, push, pick_place, lift) on the desk
# arm and the paper arm's gripper model, as `armenv rollout` runs it in a policy process
# (scripts/agents/scripted_rollout.py), with no YAML beyond --task (the task's recommended
# config, as `armenv serve --task` serves it).
#
# Deterministic: seed SEED (default 7). A first rollout of EPISODES episodes (default 8) finds
# the first whose last step has the success flag (Minari's infos/success); a second one records
# that episode (320x240, 10 frames/s, the fixed `reach` camera) and checks that it succeeded
# again. No episode succeeding is an error (exit 1).
#
#   scripts/record_task_videos.sh            # ARMENV_BUILD_DIR names the build (default build/)
#   ARMS=desk TASKS="push lift" scripts/record_task_videos.sh
set -eu
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="${ARMENV_BUILD_DIR:-$ROOT/build}"
ARMENV="$BUILD/bin/armenv"
PY=/usr/bin/python3
SEED="${SEED:-7}"
EPISODES="${EPISODES:-8}"
ARMS="${ARMS:-desk paper}"
TASKS="${TASKS:-reach push pick_place lift}"
OUT="$ROOT/scripts/figures"
POLICY="python:$ROOT/scripts/agents/scripted_rollout.py:scripted"

[ -x "$ARMENV" ] || { echo "record_task_videos: armenv not built at $ARMENV (set ARMENV_BUILD_DIR)" >&2; exit 1; }
command -v ffmpeg >/dev/null 2>&1 || { echo "record_task_videos: ffmpeg missing (apt-get install ffmpeg)" >&2; exit 1; }
"$PY" -c "import h5py, numpy" 2>/dev/null || { echo "record_task_videos: needs python3-h5py and python3-numpy" >&2; exit 1; }
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT

# (minari dataset directory, first episode to look at) => the first successful episode, or -1
first_success() {
  "$PY" - "$1" "$2" <<'EOF'
import sys
import h5py
with h5py.File(sys.argv[1] + "/data/main_data.hdf5", "r") as f:
    n = len([k for k in f if k.startswith("episode_")])
    hits = [j for j in range(int(sys.argv[2]), n) if f["episode_%d" % j]["infos/success"][-1]]
print(hits[0] if hits else -1)
EOF
}

for arm in $ARMS; do
  case "$arm" in
    desk) model="$ROOT/mjcf/models/desk_arm6_gripper.xml" ;;
    paper) model="$ROOT/mjcf/models/paper_arm5_gripper.xml" ;;
    *) echo "record_task_videos: unknown arm '$arm' (desk or paper)" >&2; exit 1 ;;
  esac
  for task in $TASKS; do
    run="$ARMENV rollout --model $model --task $task --seed $SEED --envs 2 --threads 2 --policy $POLICY --format minari --quiet"
    # shellcheck disable=SC2086
    $run --episodes "$EPISODES" --out "$TMP/find_${arm}_$task" >/dev/null
    j="$(first_success "$TMP/find_${arm}_$task" 0)"
    if [ "$j" -lt 0 ]; then
      echo "record_task_videos: no episode of $EPISODES of $task on the $arm arm succeeded (seed $SEED)" >&2
      exit 1
    fi
    gif="$OUT/scripted_${arm}_$task.gif"
    # shellcheck disable=SC2086
    $run --episodes "$((j + 1))" --out "$TMP/rec_${arm}_$task" --video "$gif" --video-episode "$j" \
      --video-fps 10 --video-width 320 --video-height 240 >/dev/null
    [ "$(first_success "$TMP/rec_${arm}_$task" "$j")" = "$j" ] || {
      echo "record_task_videos: episode $j of $task on the $arm arm did not succeed again" >&2
      exit 1
    }
    echo "$gif: episode $j of seed $SEED, $(wc -c <"$gif") bytes"
  done
done
