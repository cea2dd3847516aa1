#!/usr/bin/python3
"""The scorecard of the goal learners (issue 26 item 3): task x learner x seeds, each trained
against a goal env of the task with the sparse reward and no YAML, and evaluated on 100 held-out
episodes (evaluation seed = training seed + 1000), written as a markdown table (success, env
steps, wall time, env steps/s, the share of the training wall time spent waiting for the env,
training success of the last 100 episodes, target met or not) and one figure of the training
curves per task.

Two backends, as the learners' own: `--backend lcm` (the default) starts one `armenv serve
--model MODEL --task TASK --reward sparse --envs N` per task and runs the learners one at a time
against it, inside a private network namespace (the servers publish on LCM's multicast group):

    ../shared/tools/netns-run sh -c "LCM_DEFAULT_URL='udpm://239.255.76.67:7667?ttl=0' \\
        scripts/agents/scorecard.py --tasks reach --learners sac,tqc --seeds 1,2,3 \\
        --out runs/scorecard"

`--backend local` runs each learner's envs in its own process (the compiled module armenv, the
learners' `--backend local --model MODEL --task TASK --reward sparse`): no server, no network,
and `--jobs J` learners at a time:

    scripts/agents/scorecard.py --backend local --model mjcf/models/desk_arm6_gripper.xml \\
        --tasks push --learners sac --seeds 1,2,3 --total-steps push=600000 --jobs 2 \\
        --learner-args "--envs 8 --updates-per-step 0.25 --threads 1" --out runs/score_push

Targets (issue 26; docs/agents_her.md): reach >= 0.9 within 20k env steps, push >= 0.8 within 1M,
pick_place >= 0.7 within 2M, lift >= 0.8 within 1M. --total-steps (N for every task, or
TASK=N,...) overrides a task's budget; a row that ran fewer steps than its budget says so (its
target is then not measured, whatever its success). --report-only writes the table and the
figures from the run folders already in --out (after a run was stopped, or to redraw them).
"""
import argparse
import concurrent.futures
import json
import os
import re
import subprocess
import sys
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
# task => (success to reach, within this many env steps)
TARGETS = {"reach": (0.9, 20_000), "push": (0.8, 1_000_000), "pick_place": (0.7, 2_000_000),
           "lift": (0.8, 1_000_000)}
LEARNERS = {"sac": "sac_her.py", "tqc": "tqc_her.py"}
EVAL_EPISODES = 100
EVAL_SEED_OFFSET = 1000
RUN_TIMEOUT_S = 6 * 3600


class Failed(Exception):
    """A run or an input that ends the scorecard: one line, exit 1."""


def fail(msg):
    print("scorecard: %s" % msg, file=sys.stderr)
    sys.exit(1)


def parse_steps(text, tasks):
    """('N' or 'TASK=N,TASK=N', the tasks run) => {task: steps or None (the task's budget)};
    Failed naming a bad entry or a task not run."""
    steps = {t: None for t in tasks}
    if text is None:
        return steps
    entries = [e for e in text.split(",") if e]
    try:
        if len(entries) == 1 and "=" not in entries[0]:
            n = int(entries[0])
            if n < 1:
                raise Failed("--total-steps must be at least 1, got %d" % n)
            return {t: n for t in tasks}
        for e in entries:
            task, sep, value = e.partition("=")
            if not sep:
                raise Failed("--total-steps %r: give N, or TASK=N for each task" % text)
            if task not in steps:
                raise Failed("--total-steps %r: %r is not one of --tasks (%s)"
                             % (text, task, ",".join(tasks)))
            steps[task] = int(value)
            if steps[task] < 1:
                raise Failed("--total-steps %s: at least 1" % e)
    except ValueError:
        raise Failed("--total-steps %r: steps must be integers" % text)
    return steps


def parse(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--tasks", default="reach")
    p.add_argument("--learners", default="sac,tqc")
    p.add_argument("--seeds", default="1,2,3")
    p.add_argument("--total-steps", default=None,
                   help="env steps per run: N, or TASK=N,... (default: the task's target budget)")
    p.add_argument("--backend", choices=("lcm", "local"), default="lcm",
                   help="lcm: one armenv serve per task; local: the envs in each learner's "
                        "process")
    p.add_argument("--envs", type=int, default=2,
                   help="lcm backend: the server's envs, all used (local: the learners' --envs)")
    p.add_argument("--jobs", type=int, default=1,
                   help="learners run at a time (local backend only)")
    p.add_argument("--model", default=os.path.join(ROOT, "mjcf", "models", "paper_arm5.xml"))
    p.add_argument("--armenv", default=os.path.join(
        os.environ.get("ARMENV_BUILD_DIR", os.path.join(ROOT, "build")), "bin", "armenv"))
    p.add_argument("--out", required=True)
    p.add_argument("--learner-args", default="",
                   help="extra flags for every learner run, training and evaluation")
    p.add_argument("--report-only", action="store_true",
                   help="write the table and figures from the runs already in --out")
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
    try:
        a.steps = parse_steps(a.total_steps, a.tasks)
    except Failed as e:
        fail(str(e))
    if a.jobs < 1:
        fail("--jobs must be at least 1, got %d" % a.jobs)
    if a.report_only:
        return a
    if a.backend == "lcm":
        if a.jobs != 1:
            fail("--jobs %d needs --backend local (over LCM a task's one server serves one "
                 "learner at a time)" % a.jobs)
        if not os.access(a.armenv, os.X_OK):
            fail("%s is not an executable (build first: cmake --build build)" % a.armenv)
        if "udpm" not in os.environ.get("LCM_DEFAULT_URL", ""):
            fail("LCM_DEFAULT_URL must be a udpm URL with ttl=0 inside a private network "
                 "namespace (../shared/tools/netns-run), or use --backend local")
    elif not os.path.isfile(a.model):
        fail("--model %s: no such file" % a.model)
    return a


def run_dir(a, task, learner, seed):
    return os.path.join(a.out, "%s_%s_s%d" % (task, learner, seed))


def env_flags(a, task, server):
    """(args, task, server name or None) => the learner's flags naming its env."""
    if a.backend == "local":
        return ["--backend", "local", "--model", a.model, "--task", task, "--reward", "sparse"]
    return ["--server", server]


def learner_commands(a, task, learner, seed, server=None):
    """(args, task, learner, seed, server name for lcm) => (training argv, evaluation argv)."""
    script = os.path.join(HERE, LEARNERS[learner])
    out = run_dir(a, task, learner, seed)
    steps = a.steps[task] or TARGETS[task][1]
    extra = a.learner_args.split()
    train = [sys.executable, script] + env_flags(a, task, server) + [
        "--total-steps", str(steps), "--out", out, "--seed", str(seed)] + extra
    ev = [sys.executable, script] + env_flags(a, task, server) + [
        "--eval", os.path.join(out, LEARNERS[learner][:-3] + ".npz"), "--episodes",
        str(EVAL_EPISODES), "--seed", str(seed + EVAL_SEED_OFFSET), "--out", out] + extra
    return train, ev


def run(cmd, log_path):
    """(argv, log file) => the log's text; Failed with the command's last line on a non-zero
    exit."""
    with open(log_path, "w") as log:
        log.write("# %s\n" % " ".join(cmd))
        log.flush()
        p = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, timeout=RUN_TIMEOUT_S)
    with open(log_path) as f:
        text = f.read()
    if p.returncode != 0:
        raise Failed("%s failed (exit %d; %s): %s" % (
            os.path.basename(cmd[1]), p.returncode, log_path,
            (text.strip().splitlines() or ["?"])[-1]))
    return text


def read_row(a, task, learner, seed):
    """(args, task, learner, seed) => the row of a finished run folder (its summary and its
    evaluation line), or None when the run has no evaluation yet."""
    out = run_dir(a, task, learner, seed)
    base = LEARNERS[learner][:-3]
    try:
        with open(os.path.join(out, base + "_summary.json")) as f:
            s = json.load(f)
        with open(os.path.join(out, "eval.log")) as f:
            ev = f.read()
    except (OSError, ValueError):
        return None
    m = re.search(r"success rate ([0-9.]+) over (\d+) episodes", ev)
    if not m:
        return None
    return {"task": task, "learner": learner, "seed": seed, "success": float(m.group(1)),
            "episodes": int(m.group(2)), "env_steps": int(s["env_steps"]),
            "wall_s": float(s["wall_s"]), "steps_per_s": float(s["steps_per_s"]),
            "server_wait_share": float(s["server_wait_share"]),
            "train_success": s.get("train_success_last100"),
            "curve": os.path.join(out, base + "_curve.csv")}


def verdict(row):
    """(row) => the target column: met (the target's success within the budget's env steps, at
    the budget or before it), missed (short of the target at the budget), or not measured (short
    of the target, the run stopped before the budget: what more steps would give is unknown)."""
    target, budget = TARGETS[row["task"]]
    goal = ">= %.1f in %s" % (target, steps_text(budget))
    if row["success"] >= target and row["env_steps"] <= budget:
        at = "" if row["env_steps"] == budget else ", at %s" % steps_text(row["env_steps"])
        return "met (%s%s)" % (goal, at)
    if row["env_steps"] < budget:
        return "not measured at the budget: %s of %s (%s)" % (
            steps_text(row["env_steps"]), steps_text(budget), goal)
    return "**missed** (%s)" % goal


def steps_text(n):
    """(env steps) => '20k', '1M', '2.5M', '612k'."""
    if n >= 1_000_000 and n % 100_000 == 0:
        return "%gM" % (n / 1e6)
    if n >= 1000:
        return "%gk" % round(n / 1000.0, 1)
    return str(n)


def table(rows):
    """(rows) => the markdown table's lines."""
    lines = ["| task | learner | seed | success (%d held-out) | env steps | wall | env steps/s "
             "| env wait | training success (last 100) | target |" % EVAL_EPISODES,
             "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |"]
    for r in rows:
        ts = r["train_success"]
        lines.append("| %s | %s | %d | **%.2f** | %d | %.0f s | %.0f | %.1f %% | %s | %s |" % (
            r["task"], r["learner"].upper(), r["seed"], r["success"], r["env_steps"],
            r["wall_s"], r["steps_per_s"], 100 * r["server_wait_share"],
            "%.2f" % ts if ts is not None else "-", verdict(r)))
    return lines


def write_report(a, rows):
    """(args, rows) => OUT/scorecard.md and OUT/scorecard_TASK.png (one figure per task)."""
    lines = table(rows)
    md = os.path.join(a.out, "scorecard.md")
    with open(md, "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        print("scorecard: python3-matplotlib missing: no figures", file=sys.stderr)
        return md
    import plot_curves
    for task in a.tasks:
        curves = ["%s seed %d=%s" % (r["learner"].upper(), r["seed"], r["curve"])
                  for r in rows if r["task"] == task and os.path.isfile(r["curve"])]
        if curves:
            plot_curves.main(["--out", os.path.join(a.out, "scorecard_%s.png" % task),
                              "--title", "%s, HER on %s (training episodes, sampled actions)"
                              % (task, os.path.basename(a.model))] + curves)
    print("scorecard: wrote %s" % md)
    return md


def run_one(a, task, learner, seed, server=None, lock=None):
    """(args, task, learner, seed, server name for lcm) => the row: trains, then evaluates."""
    out = run_dir(a, task, learner, seed)
    os.makedirs(out, exist_ok=True)
    train, ev = learner_commands(a, task, learner, seed, server)
    run(train, os.path.join(out, "train.log"))
    run(ev, os.path.join(out, "eval.log"))
    row = read_row(a, task, learner, seed)
    if row is None:
        raise Failed("no summary or success line in %s" % out)
    with lock or threading.Lock():
        print("scorecard: %s %s seed %d: success %.2f, %d env steps, %.0f s" % (
            task, learner, seed, row["success"], row["env_steps"], row["wall_s"]), flush=True)
    return row


def start_server(a, task, name, log):
    cmd = [a.armenv, "serve", "--model", a.model, "--task", task, "--reward", "sparse",
           "--envs", str(a.envs), "--name", name]
    return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)


def run_all(a):
    """(args) => rows of every task x learner x seed, in that order; on a failure the rows done
    so far are written and the failure raised."""
    order = [(t, x, s) for t in a.tasks for x in a.learners for s in a.seeds]
    done = {}
    try:
        if a.backend == "local":
            lock = threading.Lock()
            with concurrent.futures.ThreadPoolExecutor(a.jobs) as pool:
                futures = {pool.submit(run_one, a, *k, None, lock): k for k in order}
                for f in concurrent.futures.as_completed(futures):
                    done[futures[f]] = f.result()
        else:
            for task in a.tasks:
                name = "score%d%s" % (os.getpid(), task.replace("_", ""))
                with open(os.path.join(a.out, "serve_%s.log" % task), "w") as slog:
                    server = start_server(a, task, name, slog)
                    try:
                        time.sleep(2.0)  # the server listens for its name before it serves
                        for k in order:
                            if k[0] == task:
                                done[k] = run_one(a, *k, name)
                    finally:
                        server.terminate()
                        server.wait(timeout=30)
    finally:
        rows = [done[k] for k in order if k in done]
        if rows:
            write_report(a, rows)
    return rows


def main(argv=None):
    a = parse(argv)
    os.makedirs(a.out, exist_ok=True)
    if a.report_only:
        rows = [r for r in (read_row(a, t, x, s) for t in a.tasks for x in a.learners
                            for s in a.seeds) if r is not None]
        if not rows:
            fail("no finished run (NAME_summary.json and eval.log) under %s" % a.out)
        write_report(a, rows)
        return 0
    try:
        run_all(a)
    except Failed as e:
        fail(str(e))
    return 0


if __name__ == "__main__":
    sys.path.insert(0, HERE)
    sys.exit(main())
