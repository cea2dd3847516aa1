#!/usr/bin/python3
"""Python's env steps per second on each backend beside the C++ Batch's, measured side by side
in one run (docs/python_module.md, "What each backend costs"). Prints figures; checks nothing.

Each repeat runs, one after another on the same load (in turned-around order every other
repeat):
  1. `armenv bench --json --envs N --threads T` (the C++ sim::Batch::StepAll, wall time; its
     batch_env_steps_per_s_Tthreads) and the same with --envs 1 --threads 1,
  2. VectorArmEnv(backend="local") from Python: N envs on T threads, then 1 env on 1 thread,
     stepping through Gymnasium's API (numpy actions in, copied observations and infos out),
     and its armenv.Batch's own step() (the binding without the Gymnasium layer),
  3. with --lcm: VectorArmEnv over LCM against an `armenv serve --envs N --threads T` started
     here (run inside a private network namespace: scripts/bench_python.sh does that), N envs
     in one request and 1 env alone; with --compare-client DIR also the VectorArmEnv of the
     armenv_client package in DIR (another revision's, e.g. unpacked with `git archive REV
     scripts/armenv_client`) against the same server, so two client cores are compared in
     one run.
All drive position mode with one constant hold action (the reset pose) and episodes that never
end, as `armenv bench` does. The last lines are the medians over the repeats and the medians of
the per-repeat ratios, and the per-call overhead of the 1-env local step in microseconds
(1 / Python's rate - 1 / C++'s rate).

    scripts/bench_python.py [--envs 16] [--threads 2] [--seconds 1] [--repeats 5] [--lcm]
        [--compare-client DIR]
"""
import argparse
import importlib.util
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "scripts"))
BUILD = os.environ.get("ARMENV_BUILD_DIR", os.path.join(ROOT, "build"))
MODEL = os.path.join(ROOT, "mjcf", "models", "paper_arm5.xml")
# episodes that never end in a run: armenv bench's EnvConfig (defaults; its 2^30 steps is past the
# config file's limit of 1e9)
CONFIG_TEXT = "max_episode_steps: 1000000000\n"


def cpp_rate(envs, threads, seconds):
    """(envs, threads, seconds) => armenv bench's batch env steps per second (wall time)."""
    out = subprocess.run([os.path.join(BUILD, "bin", "armenv"), "bench", "--model", MODEL,
                          "--envs", str(envs), "--threads", str(threads), "--seconds",
                          str(seconds), "--repeats", "1", "--breakdown-steps", "1", "--json"],
                         check=True, capture_output=True, text=True).stdout
    r = json.loads(out)
    key = "batch_env_steps_per_s_%dthreads" % threads if threads > 1 else \
        "batch_env_steps_per_s_1thread"
    return r[key]


def python_rate(env, seconds):
    """(a reset VectorArmEnv in position mode, seconds) => env steps per second through step()."""
    a = env._hold
    for _ in range(20):  # warm up
        env.step(a)
    steps = 0
    t0 = time.perf_counter()
    while True:
        for _ in range(50):
            env.step(a)
        steps += 50
        dt = time.perf_counter() - t0
        if dt >= seconds:
            return steps * env.num_envs / dt


def module_rate(env, seconds):
    """(a reset local VectorArmEnv, seconds) => env steps per second of its armenv.Batch's own
    step() (the binding alone: no Gymnasium layer, the results left in the Batch's buffers)."""
    batch, a, mode = env.client.batch, env._hold, int(env.mode)
    for _ in range(20):
        batch.step(a, None, mode)
    steps = 0
    t0 = time.perf_counter()
    while True:
        for _ in range(50):
            batch.step(a, None, mode)
        steps += 50
        dt = time.perf_counter() - t0
        if dt >= seconds:
            return steps * env.num_envs / dt


def make_local(envs, threads, config):
    from armenv_client import VectorArmEnv
    env = VectorArmEnv(backend="local", model=MODEL, config=config, num_envs=envs,
                       num_threads=threads, mode="position")
    return prepared(env)


def prepared(env):
    """(VectorArmEnv) => it reset, with its hold action (the reset pose of the actuated joints,
    what armenv bench's hold policy commands) as env._hold (N, nu)."""
    obs, _ = env.reset(seed=1)
    qpos = env.server_spec.field(obs, "qpos")
    env._hold = np.ascontiguousarray(qpos[:, :env.single_action_space.shape[0]])
    return env


def start_server(name, envs, threads, config, log):
    """=> `armenv serve` of the same envs, its output in the file `log` (never a pipe nobody
    reads: a full one would stall the server)."""
    with open(log, "w") as out:
        return subprocess.Popen([os.path.join(BUILD, "bin", "armenv"), "serve", "--model", MODEL,
                                 "--config", config, "--envs", str(envs), "--threads",
                                 str(threads), "--name", name], stdout=out,
                                stderr=subprocess.STDOUT)


def other_client(folder):
    """(folder holding an armenv_client package) => that package, imported as armenv_client_other
    beside this one (its relative imports resolve inside it)."""
    init = os.path.join(folder, "armenv_client", "__init__.py")
    if not os.path.isfile(init):
        raise SystemExit("bench_python.py: --compare-client: no %s" % init)
    spec = importlib.util.spec_from_file_location(
        "armenv_client_other", init,
        submodule_search_locations=[os.path.dirname(init)])
    module = importlib.util.module_from_spec(spec)
    sys.modules["armenv_client_other"] = module
    spec.loader.exec_module(module)
    return module


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--envs", type=int, default=16)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--seconds", type=float, default=1.0, help="per measurement")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--lcm", action="store_true",
                   help="the LCM path too (needs LCM_DEFAULT_URL=udpm://...?ttl=0 in a private "
                        "network namespace: scripts/bench_python.sh)")
    p.add_argument("--compare-client", metavar="DIR",
                   help="with --lcm: also the armenv_client package in DIR over the same server")
    args = p.parse_args()
    if args.envs < 1 or args.threads < 1 or args.repeats < 1 or not args.seconds > 0:
        p.error("--envs, --threads, --repeats must be >= 1 and --seconds > 0")
    if args.lcm and "udpm" not in os.environ.get("LCM_DEFAULT_URL", ""):
        p.error("--lcm needs LCM_DEFAULT_URL=udpm://...?ttl=0 inside a private network "
                "namespace (run scripts/bench_python.sh)")
    work = tempfile.mkdtemp(prefix="bench_python")
    config = os.path.join(work, "env.yaml")
    with open(config, "w") as f:
        f.write(CONFIG_TEXT)
    n, t = args.envs, args.threads
    server = lcm_env = lcm_1 = None
    others = []
    local_n = make_local(n, t, config)
    local_1 = make_local(1, 1, config)
    if args.lcm:
        from armenv_client import Client, Lcm, VectorArmEnv
        name = "benchpy%d" % os.getpid()
        server = start_server(name, n, t, config, os.path.join(work, "serve.log"))
        lcm = Lcm()
        Client(lcm, name, timeout_ms=200, attempts=100).spec()  # waits until it answers
        lcm_env = prepared(VectorArmEnv(name, lcm=lcm, num_envs=n, mode="position"))
        lcm_1 = prepared(VectorArmEnv(name, lcm=lcm, env_ids=[0], mode="position"))
        if args.compare_client:
            other = other_client(args.compare_client)
            # its own LCM instance (its transport), the same server
            others = [prepared(other.VectorArmEnv(name, url=os.environ["LCM_DEFAULT_URL"],
                                                  num_envs=n, mode="position")),
                      prepared(other.VectorArmEnv(name, url=os.environ["LCM_DEFAULT_URL"],
                                                  env_ids=[0], mode="position"))]
    rows = []
    try:
        for r in range(args.repeats):
            # the order turns around every repeat (C++ first, then Python first), so a drift
            # of the machine's load favours neither side
            jobs = [("cpp_n", lambda: cpp_rate(n, t, args.seconds)),
                    ("py_n", lambda: python_rate(local_n, args.seconds)),
                    ("mod_n", lambda: module_rate(local_n, args.seconds)),
                    ("cpp_1", lambda: cpp_rate(1, 1, args.seconds)),
                    ("py_1", lambda: python_rate(local_1, args.seconds)),
                    ("mod_1", lambda: module_rate(local_1, args.seconds))]
            if lcm_env is not None:
                jobs.append(("lcm_n", lambda: python_rate(lcm_env, args.seconds)))
                jobs.append(("lcm_1", lambda: python_rate(lcm_1, args.seconds)))
            if others:
                jobs.append(("other_n", lambda: python_rate(others[0], args.seconds)))
                jobs.append(("other_1", lambda: python_rate(others[1], args.seconds)))
            row = {key: job() for key, job in (jobs if r % 2 == 0 else jobs[::-1])}
            rows.append(row)
            print("repeat %d: C++ Batch %d envs/%d threads %.0f, Python local %.0f (%.3fx; "
                  "armenv.Batch alone %.0f)%s; 1 env: C++ %.0f, Python local %.0f (%.3fx; "
                  "armenv.Batch alone %.0f) env steps/s"
                  % (r + 1, n, t, row["cpp_n"], row["py_n"], row["py_n"] / row["cpp_n"],
                     row["mod_n"],
                     ", Python over LCM %.0f (%.3fx)" % (row["lcm_n"], row["lcm_n"] / row["cpp_n"])
                     if "lcm_n" in row else "", row["cpp_1"], row["py_1"],
                     row["py_1"] / row["cpp_1"], row["mod_1"]), flush=True)
            if "lcm_1" in row:
                print("repeat %d: over LCM, %d envs %.0f, 1 env %.0f env steps/s%s"
                      % (r + 1, n, row["lcm_n"], row["lcm_1"],
                         "; the compared client %.0f and %.0f" % (row["other_n"], row["other_1"])
                         if others else ""), flush=True)
    finally:
        local_n.close()
        local_1.close()
        for env in [lcm_env, lcm_1] + others:
            if env is not None:
                env.close()
        if server is not None:
            server.terminate()
            server.wait(timeout=10)
        shutil.rmtree(work, ignore_errors=True)

    def med(key):
        return statistics.median(row[key] for row in rows)

    def ratio(a, b):
        return statistics.median(row[a] / row[b] for row in rows)
    overhead = statistics.median((1 / row["py_1"] - 1 / row["cpp_1"]) * 1e6 for row in rows)
    binding = statistics.median((1 / row["mod_1"] - 1 / row["cpp_1"]) * 1e6 for row in rows)
    print("median of %d repeats, %d envs on %d threads: C++ Batch %.0f env steps/s, Python local "
          "%.0f (%.3fx the C++ Batch; armenv.Batch alone %.3fx)%s" % (
              len(rows), n, t, med("cpp_n"), med("py_n"), ratio("py_n", "cpp_n"),
              ratio("mod_n", "cpp_n"),
              ", Python over LCM %.0f (%.3fx; local / LCM %.1fx)" % (
                  med("lcm_n"), ratio("lcm_n", "cpp_n"), ratio("py_n", "lcm_n"))
              if lcm_env is not None else ""))
    print("median of %d repeats, 1 env on 1 thread: C++ %.0f env steps/s (%.1f us a step), Python "
          "local %.0f (%.3fx); per-call overhead %.1f us (armenv.Batch alone %.1f us)" % (
              len(rows), med("cpp_1"), 1e6 / med("cpp_1"), med("py_1"), ratio("py_1", "cpp_1"),
              overhead, binding))
    if lcm_env is not None:
        print("median of %d repeats over LCM: %d envs a request %.0f env steps/s, 1 env %.0f "
              "(%.0f us a step)" % (len(rows), n, med("lcm_n"), med("lcm_1"),
                                     1e6 / med("lcm_1")))
    if others:
        print("median of %d repeats over LCM, the compared client (%s): %d envs %.0f env steps/s "
              "(this one / it %.3fx), 1 env %.0f (%.0f us a step; this one / it %.3fx)"
              % (len(rows), args.compare_client, n, med("other_n"), ratio("lcm_n", "other_n"),
                 med("other_1"), 1e6 / med("other_1"), ratio("lcm_1", "other_1")))
    return 0


if __name__ == "__main__":
    sys.exit(main())
