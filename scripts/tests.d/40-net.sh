#!/bin/sh
# Multi-process LCM tests over udpm inside a private network namespace (DESIGN.md, network
# rules): armenv serve + armenv agent, the Python client's pytest, lcm-logger recording a
# session that then decodes with our types, and SIGTERM shutdown. Skips, saying why, when a
# network namespace cannot be made (not root, or no unshare).
set -eu
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
BUILD="${ARMENV_BUILD_DIR:-$ROOT/build}"
if ! command -v unshare >/dev/null 2>&1; then
  echo "net: skipped: unshare not installed (util-linux)"
  exit 0
fi
if ! unshare -n true 2>/dev/null; then
  echo "net: skipped: cannot create a network namespace (needs root or CAP_SYS_ADMIN)"
  exit 0
fi
MODEL="$ROOT/mjcf/models/paper_arm5.xml"
[ -f "$MODEL" ] || MODEL="$ROOT/tests/testdata/env_arm5.xml"
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
export ROOT BUILD MODEL WORK
exec unshare -n sh -eu -c '
  ip link set lo up; ip link set lo multicast on; ip route add 224.0.0.0/4 dev lo
  export LCM_DEFAULT_URL="udpm://239.255.76.67:7667?ttl=0"
  A="$BUILD/bin/armenv"
  # every wait below is bounded
  lcm-logger --quiet "$WORK/session.lcmlog" > /dev/null 2>&1 &
  LOGGER=$!
  "$A" serve --model "$MODEL" --envs 4 --task reach --max-episode-steps 30 --name nettest \
    --camera-size 84x84 > "$WORK/serve.out" 2> "$WORK/serve.err" &
  SERVER=$!
  # the agent finds the server through its heartbeat and drives it over udpm
  timeout 120 "$A" agent --policy random --envs 4 --steps 100 > "$WORK/agent.out"
  cat "$WORK/agent.out" | tail -2
  grep -q "steps 400, episodes " "$WORK/agent.out" || { echo "net: agent summary wrong"; exit 1; }
  timeout 120 "$A" agent --policy pid-steps --envs 2 --steps 60 --name nettest \
    --images --save-image "$WORK/agent.png" > "$WORK/agent2.out"
  tail -3 "$WORK/agent2.out"
  grep -q "images 120 of 84x84" "$WORK/agent2.out" || { echo "net: agent images wrong"; exit 1; }
  /usr/bin/python3 -c "import sys, zlib, struct; b = open(sys.argv[1], \"rb\").read(); \
assert b[:8] == b\"\\x89PNG\\r\\n\\x1a\\n\" and struct.unpack(\">II\", b[16:24]) == (84, 84), b[:24]" \
    "$WORK/agent.png" || { echo "net: agent image is not an 84x84 PNG"; exit 1; }
  kill -TERM $SERVER; wait $SERVER || { echo "net: serve exited non-zero"; cat "$WORK/serve.err"; exit 1; }
  grep "stopped; requests=" "$WORK/serve.out" || { echo "net: no counters on exit"; exit 1; }
  kill -INT $LOGGER; wait $LOGGER || true
  /usr/bin/python3 "$ROOT/scripts/tests/lcm_log_check.py" "$WORK/session.lcmlog"
  # the Python client against a real server
  cd "$ROOT/scripts/tests" && timeout 300 /usr/bin/python3 -m pytest -q -p no:cacheprovider test_armenv_client.py
  # the PPO learner: a smoke run, its checkpoint reloaded (skips, saying why, without torch)
  timeout 600 /usr/bin/python3 -m pytest -q -rs -p no:cacheprovider test_ppo_reach.py
'
