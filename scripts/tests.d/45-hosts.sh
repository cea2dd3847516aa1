#!/bin/sh
# Several hosts on one private LAN (docs/protocol.md, "Across hosts, tested"): network namespaces
# h1 h2 h3 (one `armenv serve` each) and hp (the pool) joined by veth pairs to a bridge, link-local
# addresses, multicast routed over the bridge, LCM ttl=1. The pool (`armenv agent --pool`) runs
# over the three servers, h2's server is killed mid-run, and the counts are checked: the lost
# server's envs moved, every step of a surviving env acted exactly once (each server's own
# env_steps counter equals the pool's count, and the steps add up). Then the Python pool's tests
# (scripts/tests/test_pool.py) run on host hp. Traffic stays inside these namespaces: the outer one
# is private (unshare -n), and so is its mount namespace (for `ip netns`).
# Skips (exit 77), saying why, when the namespaces cannot be made (not root, no unshare or no ip;
# a minbase debootstrap chroot has no mount namespace). Stops every process it started (the
# servers in h1 h3, also when a check fails) before its namespaces go away.
set -eu
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
BUILD="${ARMENV_BUILD_DIR:-$ROOT/build}"
# (reason) => skipped: the reason printed and left for scripts/tests/run_stages.sh, exit 77
skip() {
  echo "hosts: skipped: $1"
  [ -z "${ARMENV_STAGE_SKIP_FILE:-}" ] || echo "$1" > "$ARMENV_STAGE_SKIP_FILE"
  exit 77
}
for tool in unshare ip; do
  command -v "$tool" >/dev/null 2>&1 || skip "$tool not installed (util-linux, iproute2)"
done
unshare -m -n true 2>/dev/null ||
  skip "cannot create network and mount namespaces (needs root or CAP_SYS_ADMIN)"
# lcm-spy's view of our types: with the jar built (a JDK and liblcm-java present), every type
# is a class on scripts/lcm-spy.sh's classpath
if CP="$(ARMENV_BUILD_DIR="$BUILD" sh "$ROOT/scripts/lcm-spy.sh" --print-classpath 2>/dev/null)" &&
  command -v javap > /dev/null 2>&1; then
  for f in "$ROOT"/lcm_types/*.lcm; do
    t="$(basename "$f" .lcm)"
    javap -cp "$CP" "armenv_msgs.$t" | grep -q "LCM_FINGERPRINT" ||
      { echo "hosts: armenv_msgs.$t not in the lcm-spy classpath"; exit 1; }
  done
  echo "hosts: lcm-spy.sh classpath holds every armenv type"
else
  echo "hosts: lcm-spy check skipped: no JDK, lcm.jar or armenv_msgs.jar"
fi
MODEL="$ROOT/mjcf/models/paper_arm5.xml"
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
# bad pool flags: one line, exit 2, before any LCM is opened
usage() {
  rc=0
  "$BUILD/bin/armenv" agent "$@" > /dev/null 2> "$WORK/usage.err" || rc=$?
  [ "$rc" = 2 ] && grep -q "$EXPECT" "$WORK/usage.err" ||
    { echo "hosts: armenv agent $*: exit $rc"; cat "$WORK/usage.err"; exit 1; }
}
EXPECT="need --pool" usage --batch-size 2
EXPECT="batch-size must be" usage --pool --envs 4 --batch-size 5
EXPECT="not --name" usage --pool --name a
EXPECT="heartbeat-timeout" usage --pool --heartbeat-timeout -1
export ROOT BUILD MODEL WORK
# not exec: the trap above removes $WORK once the namespaces are done
rc=0
unshare -m -n sh -eu -c '
  mount --make-rprivate /
  mkdir -p /run/netns
  mount -t tmpfs hosts-netns /run/netns
  # the LAN: a bridge flooding multicast (no IGMP querier here), one veth pair per host
  ip link set lo up
  ip link add lan type bridge mcast_snooping 0
  ip link set lan up
  i=1
  for h in h1 h2 h3 hp; do
    ip netns add $h
    ip link add "v$h" type veth peer name eth0 netns $h
    ip link set "v$h" master lan up
    ip -n $h link set lo up
    ip -n $h addr add 169.254.10.$i/16 dev eth0
    ip -n $h link set eth0 up multicast on
    ip -n $h route add 224.0.0.0/4 dev eth0
    i=$((i + 1))
  done
  export LCM_DEFAULT_URL="udpm://239.255.76.67:7667?ttl=1"
  A="$BUILD/bin/armenv"
  # a failed check must not leave processes running in the namespace: on any exit, stop every
  # job and wait for it (dash lists no jobs inside $(jobs -p), so they go through a file)
  stop_jobs() {
    jobs -p > "$WORK/jobs" 2>/dev/null || true
    for p in $(cat "$WORK/jobs"); do kill "$p" 2>/dev/null || true; done
    for p in $(cat "$WORK/jobs"); do wait "$p" 2>/dev/null || true; done
  }
  trap stop_jobs EXIT
  for h in h1 h2 h3; do
    ip netns exec $h "$A" serve --model "$MODEL" --envs 6 --threads 1 --task reach \
      --max-episode-steps 50 --name "server_$h" > "$WORK/$h.out" 2> "$WORK/$h.err" &
    eval "PID_$h=\$!"
  done
  # the pool on its own host: 6 envs over the three servers (2 each), h2 killed mid-run
  ip netns exec hp timeout 120 "$A" agent --pool --servers server_h1,server_h2,server_h3 \
    --envs 6 --steps 4000 --policy random --timeout-ms 100 --attempts 25 \
    --heartbeat-timeout 5 > "$WORK/pool.out" 2> "$WORK/pool.err" &
  POOL=$!
  # kill h2 once the pool is stepping (a bounded wait for its placement line, then 1 s of steps)
  for _ in $(seq 600); do
    grep -q "placed: " "$WORK/pool.out" 2>/dev/null && break
    sleep 0.1
  done
  grep "placed: " "$WORK/pool.out" || { echo "hosts: the pool did not start"; cat "$WORK/pool.err"; exit 1; }
  sleep 1
  kill -KILL $PID_h2
  wait $POOL || { echo "hosts: the pool failed"; cat "$WORK/pool.err" "$WORK/pool.out" | tail -20; exit 1; }
  grep "pool of\|pool server" "$WORK/pool.out"
  grep -q "steps 24000, " "$WORK/pool.out" || { echo "hosts: not every requested step came back"; exit 1; }
  grep -q "cut episodes 2$" "$WORK/pool.out" || { echo "hosts: expected the 2 envs of h2 cut"; exit 1; }
  grep -q "pool server server_h2: lost: " "$WORK/pool.out" || { echo "hosts: h2 not dropped"; exit 1; }
  # each survivor: its own count equals the pool count, and the 6 envs ended on the survivors
  for h in h1 h3; do
    line=$(grep "pool server server_$h: alive" "$WORK/pool.out") || { echo "hosts: $h not alive"; exit 1; }
    pool_steps=$(echo "$line" | sed -n "s/.*env steps \([0-9]*\) (server counted \([0-9]*\)).*/\1 \2/p")
    set -- $pool_steps
    [ "$#" = 2 ] && [ "$1" = "$2" ] || { echo "hosts: $h counts differ: $line"; exit 1; }
  done
  # the steps add up: 4 envs stayed on h1 and h3 for all 4000 steps; the 2 moved envs acted on
  # every step after the one that cut them and the next (their new episode start)
  lost=$(sed -n "s/.*pool server server_h2: lost: .* env steps \([0-9]*\) .*/\1/p" "$WORK/pool.out")
  survived=$(grep "alive, envs" "$WORK/pool.out" | sed -n "s/.* env steps \([0-9]*\) .*/\1/p" | awk "{s += \$1} END {print s}")
  expected=$((4 * 4000 + 2 * (4000 - lost / 2 - 2)))
  [ "$survived" = "$expected" ] || { echo "hosts: survivors stepped $survived env steps, expected $expected"; exit 1; }
  envs=$(grep -o "alive, envs [0-9]*" "$WORK/pool.out" | awk "{s += \$3} END {print s}")
  [ "$envs" = 6 ] || { echo "hosts: $envs envs on the survivors, expected 6"; exit 1; }
  echo "hosts: h2 killed mid-run; its envs moved; survivors acted every step exactly once"
  # a pool over a server nobody runs: one clear error, exit 1
  rc=0
  ip netns exec hp timeout 60 "$A" agent --pool --servers nobody --envs 1 --steps 1 \
    --timeout-ms 20 --attempts 3 > /dev/null 2> "$WORK/nobody.err" || rc=$?
  [ "$rc" = 1 ] && grep -q "no reply from server .nobody." "$WORK/nobody.err" ||
    { echo "hosts: pool over no server: exit $rc"; cat "$WORK/nobody.err"; exit 1; }
  # the surviving servers stop on SIGTERM, cleanly, before their namespaces go away
  kill -TERM $PID_h1 $PID_h3
  for h in h1 h3; do
    eval "wait \$PID_$h" || { echo "hosts: server_$h exited non-zero on SIGTERM"; cat "$WORK/$h.err"; exit 1; }
  done
  # the Python pool on host hp (its own servers there), with Gymnasium when found
  cd "$ROOT/scripts/tests" && ip netns exec hp timeout 300 /usr/bin/python3 -m pytest -q \
    -p no:cacheprovider -rs test_pool.py
' || rc=$?
exit $rc
