#!/bin/sh
# The figures issue 14 compares before and after the redesign: the build from scratch (no ccache,
# 2 jobs, nice 10; wall and CPU = user + sys time of every compiler and linker it ran), `armenv
# bench` on the paper arm and net_bench's ProtocolStep, each a few times. On a shared machine the
# build's CPU time is the figure to compare; wall times measure the scheduler.
#
#   scripts/measure_redesign.sh BUILD_DIR OUT_DIR
#
# BUILD_DIR must not exist: it is configured (as scripts/build.sh does, RelWithDebInfo) and built
# from scratch from this script's source tree. ARMENV_MEASURE_REUSE=1 takes an existing build
# instead and skips the build timing. ARMENV_MEASURE_RUNS (default 3) is how many times each
# benchmark runs. OUT_DIR gets build_time.json, armenv_bench_N.json, net_bench.json (Google
# Benchmark's JSON), ctest_count.txt (ctest -N), loadavg.txt and summary.json (the medians), which is
# also printed.
set -eu
if [ "$#" -ne 2 ]; then
  echo "usage: measure_redesign.sh BUILD_DIR OUT_DIR" >&2
  exit 2
fi
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="$1"
OUT="$2"
RUNS="${ARMENV_MEASURE_RUNS:-3}"
case "$RUNS" in
  '' | *[!0-9]*) echo "measure_redesign.sh: ARMENV_MEASURE_RUNS must be a positive integer" >&2; exit 2 ;;
esac
[ -x /usr/bin/time ] || { echo "measure_redesign.sh: /usr/bin/time missing (Debian package time)" >&2; exit 1; }
mkdir -p "$OUT"
OUT="$(cd "$OUT" && pwd)"
cd "$ROOT"
echo "start $(date -u +%FT%TZ) $(git rev-parse --short HEAD 2>/dev/null || echo no-git) loadavg $(cat /proc/loadavg)" > "$OUT/loadavg.txt"

if [ "${ARMENV_MEASURE_REUSE:-0}" = "1" ]; then
  [ -x "$BUILD/bin/armenv" ] || { echo "measure_redesign.sh: $BUILD/bin/armenv not built" >&2; exit 1; }
  rm -f "$OUT/build_time.json"
else
  if [ -e "$BUILD" ]; then
    echo "measure_redesign.sh: $BUILD exists; a from-scratch build needs a new folder" >&2
    exit 1
  fi
  GEN=""
  command -v ninja >/dev/null 2>&1 && GEN="-G Ninja"
  # configure and build as one timed command; CCACHE_DISABLE in case a launcher comes from the
  # environment (the new cache has none)
  # shellcheck disable=SC2086
  CCACHE_DISABLE=1 /usr/bin/time -o "$OUT/build_time.json" \
    -f '{"wall_s": %e, "user_s": %U, "sys_s": %S, "jobs": 2, "nice": 10}' \
    nice -n 10 sh -c "cmake -S '$ROOT' -B '$BUILD' $GEN -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DARMENV_BUILD_BENCHMARKS=ON >'$OUT/build.log' 2>&1 && \
      cmake --build '$BUILD' -j 2 >>'$OUT/build.log' 2>&1" ||
    { tail -20 "$OUT/build.log"; echo "measure_redesign.sh: build failed (see $OUT/build.log)" >&2; exit 1; }
  echo "built $(date -u +%FT%TZ) loadavg $(cat /proc/loadavg)" >> "$OUT/loadavg.txt"
fi

# how many tests ctest knows (gtest cases are discovered at build time): equal before and after
ctest --test-dir "$BUILD" -N | sed -n 's/^Total Tests: //p' > "$OUT/ctest_count.txt"

# armenv bench: the paper arm with its Table 6 gains, random policy (docs/performance.md, `armenv bench`)
i=1
while [ "$i" -le "$RUNS" ]; do
  nice -n 10 "$BUILD/bin/armenv" bench --model mjcf/models/paper_arm5.xml \
    --controllers mjcf/models/paper_arm5_controllers.yaml --policy random --repeats 5 --json \
    > "$OUT/armenv_bench_$i.json"
  i=$((i + 1))
done
echo "armenv bench done $(date -u +%FT%TZ) loadavg $(cat /proc/loadavg)" >> "$OUT/loadavg.txt"

# net_bench over memq:// on the paper arm (docs/protocol.md)
ARMENV_BENCH_URL="memq://" ARMENV_BENCH_MODEL="$ROOT/mjcf/models/paper_arm5.xml" \
  nice -n 10 "$BUILD/bin/net_bench" --benchmark_filter=ProtocolStep \
  --benchmark_repetitions="$RUNS" --benchmark_out="$OUT/net_bench.json" \
  --benchmark_out_format=json > "$OUT/net_bench.txt"
echo "net_bench done $(date -u +%FT%TZ) loadavg $(cat /proc/loadavg)" >> "$OUT/loadavg.txt"

/usr/bin/python3 - "$OUT" "$RUNS" <<'EOF'
import json, os, statistics, sys

out, runs = sys.argv[1], int(sys.argv[2])
summary = {}
path = os.path.join(out, "build_time.json")
if os.path.exists(path):
    with open(path) as f:
        b = json.load(f)
    b["cpu_s"] = round(b["user_s"] + b["sys_s"], 2)
    summary["build_from_scratch"] = b
with open(os.path.join(out, "ctest_count.txt")) as f:
    summary["ctest_tests"] = int(f.read().strip() or 0)
benches = []
for i in range(1, runs + 1):
    with open(os.path.join(out, "armenv_bench_%d.json" % i)) as f:
        benches.append(json.load(f))
keys = ["env_physics_steps_per_s", "raw_physics_steps_per_s", "env_over_raw",
        "env_step_time_over_contacts_disabled", "batch_env_steps_per_s_1thread"]
summary["armenv_bench_median"] = {
    k: statistics.median(b[k] for b in benches) for k in keys if all(k in b for b in benches)}
with open(os.path.join(out, "net_bench.json")) as f:
    nb = json.load(f)
net = {}
to_us = {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}
for r in nb["benchmarks"]:
    if r.get("aggregate_name") == "median":
        u = to_us[r["time_unit"]]
        net[r["run_name"]] = {"cpu_time_us": round(r["cpu_time"] * u, 2),
                              "real_time_us": round(r["real_time"] * u, 2)}
summary["net_bench_median"] = net
with open(os.path.join(out, "summary.json"), "w") as f:
    json.dump(summary, f, indent=2)
    f.write("\n")
print(json.dumps(summary, indent=2))
EOF
