#!/bin/sh
# Two one-thread servers against one, as separate `armenv serve` processes (docs/protocol.md, "Pool over
# many servers"): in a private network namespace (nothing leaves it), one server of N envs and
# two of N/2 run side by side; each repeat drives the one server with `armenv agent` and then
# the pair with `armenv agent --pool`, same seed and policy, and prints both env steps/s and
# their ratio; the last line is the median of the per-repeat ratios. Needs root (or the rights
# to make a network namespace) and the build (scripts/build.sh).
# With --async the pair also runs asynchronously, N/2 envs received at a time (`--batch-size`),
# and that ratio is printed too.
#   scripts/bench_pool.sh [--envs N] [--steps K] [--repeats R] [--policy random|zero] [--async]
set -eu
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BIN="${ARMENV_BUILD_DIR:-$ROOT/build}/bin/armenv"
MODEL="$ROOT/mjcf/models/paper_arm5.xml"
ENVS=64 STEPS=1000 REPEATS=7 POLICY=random ASYNC=0
while [ $# -gt 0 ]; do
  case "$1" in
    --envs) ENVS=$2; shift 2 ;;
    --steps) STEPS=$2; shift 2 ;;
    --repeats) REPEATS=$2; shift 2 ;;
    --policy) POLICY=$2; shift 2 ;;
    --async) ASYNC=1; shift ;;
    *) echo "bench_pool.sh: unknown argument '$1' (--envs N --steps K --repeats R --policy P --async)" >&2
       exit 2 ;;
  esac
done
case "$ENVS$STEPS$REPEATS" in *[!0-9]*|'') echo "bench_pool.sh: --envs, --steps and --repeats take positive integers" >&2; exit 2 ;; esac
[ "$ENVS" -ge 2 ] && [ $((ENVS % 2)) -eq 0 ] || { echo "bench_pool.sh: --envs must be even and >= 2" >&2; exit 2; }
[ -x "$BIN" ] || { echo "bench_pool.sh: no $BIN (run scripts/build.sh)" >&2; exit 1; }

if [ "${ARMENV_BENCH_POOL_NS:-}" != 1 ]; then
  # a private network namespace: loopback only, multicast routed over it, ttl 0
  command -v unshare > /dev/null 2>&1 || { echo "bench_pool.sh: needs unshare (util-linux)" >&2; exit 1; }
  exec unshare -n env ARMENV_BENCH_POOL_NS=1 sh "$0" --envs "$ENVS" --steps "$STEPS" \
    --repeats "$REPEATS" --policy "$POLICY" $([ "$ASYNC" = 1 ] && echo --async)
fi
ip link set lo up
ip link set lo multicast on
ip route add 224.0.0.0/4 dev lo
export LCM_DEFAULT_URL="udpm://239.255.76.67:7667?ttl=0"
LOGS=$(mktemp -d)
HALF=$((ENVS / 2))
"$BIN" serve --model "$MODEL" --envs "$ENVS" --threads 1 --name one > "$LOGS/one.log" 2>&1 &
P1=$!
"$BIN" serve --model "$MODEL" --envs "$HALF" --threads 1 --name half_a > "$LOGS/a.log" 2>&1 &
P2=$!
"$BIN" serve --model "$MODEL" --envs "$HALF" --threads 1 --name half_b > "$LOGS/b.log" 2>&1 &
P3=$!
trap 'kill $P1 $P2 $P3 2> /dev/null; rm -rf "$LOGS"' EXIT
sleep 2
rate() { sed -n 's/.*env steps\/s \([0-9][0-9]*\).*/\1/p' | head -n 1; }
echo "bench_pool: $ENVS envs, $STEPS steps per run, policy $POLICY, load $(cut -d' ' -f1-3 /proc/loadavg)"
RATIOS="" ASYNC_RATIOS=""
r=1
while [ "$r" -le "$REPEATS" ]; do
  one=$("$BIN" agent --policy "$POLICY" --envs "$ENVS" --steps "$STEPS" --name one | rate)
  two=$("$BIN" agent --policy "$POLICY" --envs "$ENVS" --steps "$STEPS" --pool \
    --servers half_a,half_b | rate)
  [ -n "$one" ] && [ -n "$two" ] || { echo "bench_pool.sh: an agent run failed; the servers said:" >&2; tail -n 3 "$LOGS"/*.log >&2; exit 1; }
  ratio=$(awk -v a="$two" -v b="$one" 'BEGIN { printf "%.3f", a / b }')
  line="repeat $r: one server $one env steps/s, two servers $two, ratio $ratio"
  RATIOS="$RATIOS $ratio"
  if [ "$ASYNC" = 1 ]; then
    async=$("$BIN" agent --policy "$POLICY" --envs "$ENVS" --steps "$STEPS" --pool \
      --servers half_a,half_b --batch-size "$HALF" | rate)
    [ -n "$async" ] || { echo "bench_pool.sh: the async agent run failed" >&2; exit 1; }
    aratio=$(awk -v a="$async" -v b="$one" 'BEGIN { printf "%.3f", a / b }')
    line="$line; two servers async (batch $HALF) $async, ratio $aratio"
    ASYNC_RATIOS="$ASYNC_RATIOS $aratio"
  fi
  echo "$line"
  r=$((r + 1))
done
# (label, ratios) => "bench_pool: LABEL: median M of R (min, max)"
median() {
  echo "$2" | tr ' ' '\n' | sed '/^$/d' | sort -n |
    awk -v l="$1" '{ v[NR] = $1 } END { printf "bench_pool: %s: median %.3f of %d (min %.3f, max %.3f)\n", l, v[int((NR + 1) / 2)], NR, v[1], v[NR] }'
}
median "two one-thread servers / one" "$RATIOS"
[ "$ASYNC" = 0 ] || median "two one-thread servers, async batch $HALF / one (sync)" "$ASYNC_RATIOS"
