#!/bin/sh
# Python's env steps per second on the local backend and over LCM beside the C++ Batch's, side
# by side in one run (scripts/bench_python.py --lcm; docs/python_module.md): in a private network
# namespace (loopback only, multicast routed to it), so the LCM path's server and client talk
# over udpm without any traffic leaving the machine. Needs root (or the rights to make a network
# namespace) and the build (scripts/build.sh). Arguments go to bench_python.py:
#   scripts/bench_python.sh [--envs 16] [--threads 2] [--seconds 1] [--repeats 5]
set -eu
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
export ARMENV_BUILD_DIR="${ARMENV_BUILD_DIR:-$ROOT/build}"
[ -x "$ARMENV_BUILD_DIR/bin/armenv" ] || { echo "bench_python.sh: no $ARMENV_BUILD_DIR/bin/armenv (run scripts/build.sh)" >&2; exit 1; }
unshare -n true 2>/dev/null || { echo "bench_python.sh: cannot create a network namespace (needs root or CAP_SYS_ADMIN)" >&2; exit 1; }
export ROOT
exec unshare -n sh -eu -c '
  ip link set lo up; ip link set lo multicast on; ip route add 224.0.0.0/4 dev lo
  export LCM_DEFAULT_URL="udpm://239.255.76.67:7667?ttl=0"
  exec /usr/bin/python3 "$ROOT/scripts/bench_python.py" --lcm "$@"
' bench_python "$@"
