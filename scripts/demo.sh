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

# a picture of the paper arm (headless EGL; a missing EGL is reported, the demo goes on)
"$BIN/armenv" render --model "$ROOT/mjcf/models/paper_arm5.xml" --q 0,0.5,0.6,0.3,0 \
  -o "$OUT/paper_arm5.png" || echo "demo: rendering unavailable, see the message above"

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

# the LCM server on the paper arm and an agent that learns over LCM. Server and agent are two
# processes, so memq:// (in-process only) cannot carry them: they talk udpm with ttl=0, inside a
# private network namespace when we can make one (root), so nothing leaves the machine.
MJCF="$ROOT/mjcf/models/paper_arm5.xml"
[ -f "$MJCF" ] || MJCF="$ROOT/tests/testdata/env_arm5.xml"
cat > "$OUT/lcm_demo.sh" <<'INNER'
set -eu
export LCM_DEFAULT_URL="udpm://239.255.76.67:7667?ttl=0"
# (log file) => returns once the server writing it serves (it loads its model and listens for a
# name conflict first), or after 60 s; clients give up after a few seconds without replies
wait_serving() {
  for _ in $(seq 600); do grep -q " serving " "$1" 2>/dev/null && break; sleep 0.1; done
  cat "$1"
}
"$BIN/armenv" serve --model "$MJCF" --envs 16 --task reach --max-episode-steps 100 --name demo \
  --camera-size 84x84 --camera pose > "$OUT/serve.log" &
SERVER=$!
# the server never outlives the demo, whatever fails below
trap 'kill -TERM $SERVER 2>/dev/null || true' EXIT
wait_serving "$OUT/serve.log"
"$BIN/armenv" agent --policy pid-steps --envs 4 --steps 250 --name demo \
  --save-image "$OUT/agent_env0.png"
/usr/bin/python3 "$ROOT/scripts/agents/learn_reach.py" --server demo --iterations 8
kill -TERM $SERVER
wait $SERVER
# PPO on the learner's reach config (its default policy acts in the env's ee_delta_cyl mode):
# a short training, then the evaluation of what it trained on targets of another seed (the
# docs/agents.md has the full run and what it reached)
if /usr/bin/python3 -c "import torch" 2>/dev/null; then
  "$BIN/armenv" serve --model "$MJCF" --config "$ROOT/scripts/agents/ppo_reach_env_modes.yaml" \
    --controllers "$ROOT/scripts/agents/ppo_reach_controllers.yaml" \
    --envs 16 --name ppodemo > "$OUT/ppo_serve.log" &
  SERVER=$!
  wait_serving "$OUT/ppo_serve.log"
  /usr/bin/python3 "$ROOT/scripts/agents/ppo_reach.py" --server ppodemo \
    --total-steps "${ARMENV_DEMO_PPO_STEPS:-65536}" --log-every 4 --out "$OUT/ppo" --seed 1
  /usr/bin/python3 "$ROOT/scripts/agents/ppo_reach.py" --server ppodemo \
    --eval "$OUT/ppo/ppo_reach.npz" --episodes 32 --seed 1000
  echo "demo: learning curve $OUT/ppo/ppo_reach_curve.png"
  kill -TERM $SERVER
  wait $SERVER
else
  echo "demo: python3-torch missing (apt-get install python3-torch): PPO skipped"
fi
INNER
echo "== LCM: armenv serve on $(basename "$MJCF"), armenv agent and learn_reach.py over udpm ttl=0"
export BIN MJCF ROOT OUT
if [ "$(id -u)" -eq 0 ] && command -v unshare >/dev/null 2>&1 && unshare -n true 2>/dev/null; then
  unshare -n sh -c 'ip link set lo up && ip link set lo multicast on &&
    ip route add 224.0.0.0/4 dev lo && sh "$1"' demo "$OUT/lcm_demo.sh"
else
  echo "demo: no private network namespace (not root): udpm with ttl=0 on this host instead"
  sh "$OUT/lcm_demo.sh"
fi
