#!/usr/bin/python3
"""The scorecard of the goal learners (issue 26 item 3): task x learner x seeds, one run at a
time, each trained against a fresh `armenv serve --task TASK --reward sparse` (no YAML) and
evaluated on 100 held-out episodes (evaluation seed = training seed + 1000), written as a
markdown table (success, env steps, wall time, env steps/s, the share of the training wall
time spent waiting for the server, target met or not) and one figure of the training curves.

Run it inside a private network namespace (the servers publish on LCM's multicast group):

    ../shared/tools/netns-run sh -c "LCM_DEFAULT_URL='udpm://239.255.76.67:7667?ttl=0' \\
        scripts/agents/scorecard.py --tasks reach --learners sac,tqc --seeds 1,2,3 \\
        --out runs/scorecard"

Targets (issue 26; docs/agents_her.md): reach >= 0.9 within 20k env steps, push >= 0.8 within 1M,
pick_place >= 0.7 within 2M, lift >= 0.8 within 1M. --total-steps overrides a task's budget
(the row then says it ran fewer steps than the target allows).
"""
import argparse
import json
import os
import re
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
TARGETS = {"reach": (0.9, 20_000), "push": (0.8, 1_000_000), "pick_place": (0.7, 2_000_000),
           "lift": (0.8, 1_000_000)}
LEARNERS = {"sac": "sac_her.py", "tqc": "tqc_her.py"}
EVAL_EPISODES = 100
EVAL_SEED_OFFSET = 1000


def fail(msg):
    print("scorecard: %s" % msg, file=sys.stderr)
    sys.exit(1)


def parse(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--tasks", default="reach")
    p.add_argument("--learners", default="sac,tqc")
    p.add_argument("--seeds", default="1,2,3")
    p.add_argument("--total-steps", type=int, default=None,
                   help="env steps per run (default: the task's target budget)")
    p.add_argument("--envs", type=int, default=2, help="the server's envs, all used")
    p.add_argument("--model", default=os.path.join(ROOT, "mjcf", "models", "paper_arm5.xml"))
    p.add_argument("--armenv", default=os.path.join(
        os.environ.get("ARMENV_BUILD_DIR", os.path.join(ROOT, "build")), "bin", "armenv"))
    p.add_argument("--out", required=True)
    p.add_argument("--learner-args", default="", help="extra flags for every learner run")
    a = p.parse_args(argv)
    a.tasks = [t for t in a.tasks.split(",") if t]
    a.learners = [x for x in a.learners.split(",") if x]
    try:
        a.seeds = [int(s) for s in a.seeds.split(",") if s]
    except ValueError:
        fail("--seeds must be integers separated by commas, got %r" % a.seeds)
    for t in a.tasks:
        if t not in TARGETS:
            fail("unknown task %r (known: %s)" % (t, ", ".join(sorted(TARGETS))))
    for x in a.learners:
        if x not in LEARNERS:
            fail("unknown learner %r (known: %s)" % (x, ", ".join(sorted(LEARNERS))))
    if not a.seeds or len(set(a.seeds)) != len(a.seeds):
        fail("--seeds must name distinct seeds")
    if a.total_steps is not None and a.total_steps < 1:
        fail("--total-steps must be at least 1")
    if not os.access(a.armenv, os.X_OK):
        fail("%s is not an executable (build first: cmake --build build)" % a.armenv)
    if "udpm" not in os.environ.get("LCM_DEFAULT_URL", ""):
        fail("LCM_DEFAULT_URL must be a udpm URL with ttl=0 inside a private network namespace "
             "(../shared/tools/netns-run)")
    return a


def start_server(a, task, name, log):
    cmd = [a.armenv, "serve", "--model", a.model, "--task", task, "--reward", "sparse",
           "--envs", str(a.envs), "--name", name]
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
    return proc, " ".join(["armenv"] + cmd[1:])


def run(cmd, log_path):
    with open(log_path, "w") as log:
        p = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, timeout=6 * 3600)
    with open(log_path) as f:
        text = f.read()
    if p.returncode != 0:
        fail("%s failed (exit %d): %s" % (" ".join(cmd[1:3]), p.returncode,
                                          (text.strip().splitlines() or ["?"])[-1]))
    return text


def main(argv=None):
    a = parse(argv)
    os.makedirs(a.out, exist_ok=True)
    rows, curves = [], []
    for task in a.tasks:
        target, budget = TARGETS[task]
        steps = a.total_steps or budget
        name = "score%d%s" % (os.getpid(), task.replace("_", ""))
        with open(os.path.join(a.out, "serve_%s.log" % task), "w") as slog:
            server, serve_cmd = start_server(a, task, name, slog)
            try:
                time.sleep(2.0)  # the server listens for its name before it serves
                for learner in a.learners:
                    for seed in a.seeds:
                        out = os.path.join(a.out, "%s_%s_s%d" % (task, learner, seed))
                        script = os.path.join(HERE, LEARNERS[learner])
                        train = [sys.executable, script, "--server", name, "--total-steps",
                                 str(steps), "--out", out, "--seed", str(seed)] + \
                            a.learner_args.split()
                        os.makedirs(out, exist_ok=True)
                        run(train, os.path.join(out, "train.log"))
                        base = LEARNERS[learner][:-3]
                        with open(os.path.join(out, base + "_summary.json")) as f:
                            s = json.load(f)
                        ev = run([sys.executable, script, "--server", name, "--eval",
                                  os.path.join(out, base + ".npz"), "--episodes",
                                  str(EVAL_EPISODES), "--seed", str(seed + EVAL_SEED_OFFSET)],
                                 os.path.join(out, "eval.log"))
                        m = re.search(r"success rate ([0-9.]+) over (\d+) episodes", ev)
                        if not m:
                            fail("no success line in %s" % os.path.join(out, "eval.log"))
                        rate = float(m.group(1))
                        met = rate >= target and s["env_steps"] <= budget
                        rows.append((task, learner, seed, rate, int(m.group(2)),
                                     s["env_steps"], s["wall_s"], s["steps_per_s"],
                                     s["server_wait_share"], met))
                        curves.append("%s %s seed %d=%s" % (task, learner, seed, os.path.join(
                            out, base + "_curve.csv")))
                        print("scorecard: %s %s seed %d: success %.2f, %d env steps, %.0f s"
                              % (task, learner, seed, rate, s["env_steps"], s["wall_s"]),
                              flush=True)
            finally:
                server.terminate()
                server.wait(timeout=30)
    table = ["| task | learner | seed | success (%d held-out) | env steps | wall | env steps/s "
             "| server wait | target |" % EVAL_EPISODES,
             "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | --- |"]
    for task, learner, seed, rate, n, steps, wall, sps, wait, met in rows:
        target, budget = TARGETS[task]
        table.append("| %s | %s | %d | %.2f | %d | %.0f s | %.0f | %.0f %% | %s (>= %.1f in "
                     "%s) |" % (task, learner, seed, rate, steps, wall, sps, 100 * wait,
                                "met" if met else "**missed**", target,
                                "%dk" % (budget // 1000)))
    md = os.path.join(a.out, "scorecard.md")
    with open(md, "w") as f:
        f.write("\n".join(table) + "\n")
    print("\n".join(table))
    import plot_curves
    plot_curves.main(["--out", os.path.join(a.out, "scorecard_curves.png"), "--title",
                      "HER learners on armenv goal tasks (training episodes, sampled actions)"]
                     + curves)
    print("scorecard: wrote %s" % md)
    return 0


if __name__ == "__main__":
    sys.path.insert(0, HERE)
    sys.exit(main())
