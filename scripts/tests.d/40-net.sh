#!/bin/sh
# Multi-process LCM tests over udpm inside a private network namespace (docs/testing.md, network
# rules): armenv serve + armenv agent, the Python client's and the goal envs' pytest (with
# Gymnasium's checkers when Gymnasium is in $ARMENV_GYMNASIUM_PATH or ../shared/peers/python),
# sysid's round trip through a served fitted spec (test_sysid_serve.py),
# lcm-logger recording a session that then decodes with our types, SIGTERM shutdown, a second
# server under a taken name refusing to start, the shared key (--auth-key-file), kernel socket
# drops counted, a short run of scripts/bench_pool.sh and of scripts/bench_python.py, the README's
# LCM Python example, and the local backend (the module armenv) against a server bit for bit.
# Skips (exit 77), saying why, when a network namespace cannot be made (not root, or no unshare).
# Stops every process it started, also when a check fails.
set -eu
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
BUILD="${ARMENV_BUILD_DIR:-$ROOT/build}"
# (reason) => skipped: the reason printed and left for scripts/tests/run_stages.sh, exit 77
skip() {
  echo "net: skipped: $1"
  [ -z "${ARMENV_STAGE_SKIP_FILE:-}" ] || echo "$1" > "$ARMENV_STAGE_SKIP_FILE"
  exit 77
}
command -v unshare >/dev/null 2>&1 || skip "unshare not installed (util-linux)"
unshare -n true 2>/dev/null ||
  skip "cannot create a network namespace (needs root or CAP_SYS_ADMIN)"
MODEL="$ROOT/mjcf/models/paper_arm5.xml"
[ -f "$MODEL" ] || MODEL="$ROOT/tests/testdata/env_arm5.xml"
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
export ROOT BUILD MODEL WORK
# not exec: the trap above removes $WORK once the namespace is done
rc=0
unshare -n sh -eu -c '
  ip link set lo up; ip link set lo multicast on; ip route add 224.0.0.0/4 dev lo
  export LCM_DEFAULT_URL="udpm://239.255.76.67:7667?ttl=0"
  A="$BUILD/bin/armenv"
  # a failed check must not leave processes running in the namespace: on any exit, stop every
  # job and wait for it (dash lists no jobs inside $(jobs -p), so they go through a file)
  stop_jobs() {
    jobs -p > "$WORK/jobs" 2>/dev/null || true
    for p in $(cat "$WORK/jobs"); do kill "$p" 2>/dev/null || true; done
    for p in $(cat "$WORK/jobs"); do wait "$p" 2>/dev/null || true; done
  }
  trap stop_jobs EXIT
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
  # a peer answering first with an OK reply of zero envs: the agent reports a protocol error
  timeout 60 /usr/bin/python3 "$ROOT/scripts/tests/forged_server.py" nettest forger 30 > "$WORK/forger.out" &
  FORGER=$!
  for _ in $(seq 100); do grep -q answering "$WORK/forger.out" 2>/dev/null && break; sleep 0.1; done
  rc=0
  timeout 60 "$A" agent --policy zero --envs 2 --steps 5 --name forger > /dev/null 2> "$WORK/forged.err" || rc=$?
  kill $FORGER 2>/dev/null || true
  [ "$rc" = 1 ] && grep -q "protocol error from server .forger." "$WORK/forged.err" || { echo "net: agent on a forged reply: exit $rc"; cat "$WORK/forged.err"; exit 1; }
  cat "$WORK/forged.err"
  # a second server under a taken name hears the first one announce it and refuses to start
  if timeout 30 "$A" serve --model "$MODEL" --envs 1 --name nettest > "$WORK/dup.out" 2> "$WORK/dup.err"; then
    echo "net: a second server named nettest started"; exit 1
  fi
  grep -q "another server announces the name .nettest." "$WORK/dup.err" || { echo "net: no name-conflict message"; cat "$WORK/dup.err"; exit 1; }
  head -1 "$WORK/dup.err"
  timeout 60 "$A" agent --policy zero --envs 1 --steps 5 --name nettest > /dev/null || { echo "net: the first server stopped serving"; exit 1; }
  kill -TERM $SERVER; wait $SERVER || { echo "net: serve exited non-zero"; cat "$WORK/serve.err"; exit 1; }
  grep "stopped; requests=" "$WORK/serve.out" || { echo "net: no counters on exit"; exit 1; }
  kill -INT $LOGGER; wait $LOGGER || true
  /usr/bin/python3 "$ROOT/scripts/tests/lcm_log_check.py" "$WORK/session.lcmlog"
  # the shared key: the agent with it drives the server, one without it gets no answer, and
  # the server counts what it dropped
  head -c 32 /dev/urandom | od -An -tx1 | tr -d " \\n" > "$WORK/key"
  chmod 600 "$WORK/key"
  "$A" serve --model "$MODEL" --envs 2 --name keyed --auth-key-file "$WORK/key" > "$WORK/keyed.out" 2>&1 &
  KEYED=$!
  timeout 60 "$A" agent --policy zero --envs 2 --steps 20 --name keyed --auth-key-file "$WORK/key" > "$WORK/keyed_agent.out" || { echo "net: keyed agent failed"; cat "$WORK/keyed.out"; exit 1; }
  if timeout 30 "$A" agent --policy zero --envs 1 --steps 1 --name keyed --timeout-ms 50 --attempts 3 > /dev/null 2> "$WORK/keyless.err"; then
    echo "net: an agent without the key was served"; exit 1
  fi
  grep -q "it may require a key" "$WORK/keyless.err" || { echo "net: the keyless agent does not say the server may require a key"; cat "$WORK/keyless.err"; exit 1; }
  tail -1 "$WORK/keyless.err"
  kill -TERM $KEYED; wait $KEYED
  grep -o "unauthenticated=[0-9]*" "$WORK/keyed.out"
  grep -q "unauthenticated=3 " "$WORK/keyed.out" || { echo "net: unauthenticated requests not counted"; cat "$WORK/keyed.out"; exit 1; }
  # a flood into a stopped server overflows its socket buffer: the kernel drops show in the
  # status reply and the stop line
  "$A" serve --model "$MODEL" --envs 1 --name drops --listen 0 \
    --lcm-url "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=65536" > "$WORK/drops.out" 2>&1 &
  DROPS=$!
  timeout 60 /usr/bin/python3 "$ROOT/scripts/tests/socket_drops_check.py" "$DROPS" drops || { echo "net: socket drops not reported"; cat "$WORK/drops.out"; exit 1; }
  kill -TERM $DROPS; wait $DROPS
  grep -o "socket_drops=[0-9]*" "$WORK/drops.out" | grep -qv "socket_drops=0" || { echo "net: no socket drops in the stop line"; cat "$WORK/drops.out"; exit 1; }
  grep -o "socket_drops=[0-9]*" "$WORK/drops.out"
  # the two-servers benchmark script runs (a few steps; its figures are not checked)
  timeout 120 sh "$ROOT/scripts/bench_pool.sh" --envs 4 --steps 50 --repeats 1 > "$WORK/bench_pool.out" 2>&1 || { echo "net: bench_pool.sh failed"; cat "$WORK/bench_pool.out"; exit 1; }
  grep -q "two one-thread servers / one: median" "$WORK/bench_pool.out" || { echo "net: bench_pool.sh printed no median"; cat "$WORK/bench_pool.out"; exit 1; }
  tail -1 "$WORK/bench_pool.out"
  # the Python benchmark runs, LCM path included (a short run; its figures are not checked)
  timeout 300 /usr/bin/python3 "$ROOT/scripts/bench_python.py" --lcm --envs 4 --repeats 1 --seconds 0.1 > "$WORK/bench_python.out" 2>&1 || { echo "net: bench_python.py failed"; cat "$WORK/bench_python.out"; exit 1; }
  grep -q "^median of 1 repeats, 1 env on 1 thread" "$WORK/bench_python.out" || { echo "net: bench_python.py printed no median"; cat "$WORK/bench_python.out"; exit 1; }
  tail -1 "$WORK/bench_python.out"
  # the Python client against a real server
  cd "$ROOT/scripts/tests" && timeout 300 /usr/bin/python3 -m pytest -q -p no:cacheprovider -rs test_armenv_client.py \
    test_gymnasium.py
  # the local backend (the module armenv in process) is the server bit for bit, errors included
  timeout 600 /usr/bin/python3 -m pytest -q -p no:cacheprovider -rs test_local_vs_server.py
  # sysid (issue 27): the fitted spec served replays the held-out data as the fit did, and the
  # session log of it, commands included, is read back by sysid fit
  timeout 900 /usr/bin/python3 -m pytest -q -p no:cacheprovider -rs test_sysid_serve.py
  # the goal envs: the served reward is compute_reward bit for bit, relabelled goals included
  timeout 1500 /usr/bin/python3 -m pytest -q -p no:cacheprovider -rs test_goal_env.py
  # the PPO learners and the HER learners (SAC, TQC): smoke runs, their checkpoints reloaded
  # and refused on another arm (skips, saying why, without torch)
  timeout 900 /usr/bin/python3 -m pytest -q -rs -p no:cacheprovider test_ppo_reach.py test_ppo_standard.py \
    test_offpolicy_server.py
  # the scripted policy on the object tasks (issue 25 item 5)
  timeout 300 /usr/bin/python3 -m pytest -q -rs -p no:cacheprovider test_scripted_policy.py
  # the LCM Python example of README.md, as written, against the server it starts
  timeout 300 /usr/bin/python3 -m pytest -q -rs -p no:cacheprovider test_readme_examples.py -k lcm_python_example
' || rc=$?
exit $rc
