"""pytest for scripts/agents/scorecard.py: per-task step budgets, the learners' command lines on
the local backend, the target column (met, missed, or not measured when a run stopped short of
its budget), the one-line refusals, --report-only from run folders, and one tiny scorecard run
on the in-process backend (two seeds at once; skipped without the compiled module armenv)."""
import json
import os
import subprocess
import sys

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
AGENTS = os.path.join(ROOT, "scripts", "agents")
sys.path.insert(0, AGENTS)
import scorecard as sc  # noqa: E402

SCRIPT = os.path.join(AGENTS, "scorecard.py")
DESK = os.path.join(ROOT, "mjcf", "models", "desk_arm6_gripper.xml")
CURVE_HEADER = "env_steps,mean_return,success_rate,episodes\n"


def run(*args, env=None):
    p = subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True,
                       timeout=600, env=env)
    return p.returncode, p.stdout, p.stderr


def test_total_steps_for_every_task_or_per_task():
    assert sc.parse_steps(None, ["push", "lift"]) == {"push": None, "lift": None}
    assert sc.parse_steps("5000", ["push", "lift"]) == {"push": 5000, "lift": 5000}
    assert sc.parse_steps("push=7,lift=9", ["push", "lift"]) == {"push": 7, "lift": 9}
    # a task left out keeps its target's budget
    assert sc.parse_steps("lift=9", ["push", "lift"]) == {"push": None, "lift": 9}
    for bad in ("reach=5", "push=x", "push=0", "0", "push"):
        with pytest.raises(sc.Failed):
            sc.parse_steps(bad, ["push", "lift"])


def test_local_learner_commands_name_the_env_and_the_per_task_budget(tmp_path):
    a = sc.parse(["--backend", "local", "--model", DESK, "--tasks", "push,lift",
                  "--learners", "sac", "--total-steps", "push=600", "--out", str(tmp_path),
                  "--learner-args", "--envs 8 --updates-per-step 0.25"])
    train, ev = sc.learner_commands(a, "push", "sac", 3)
    for cmd in (train, ev):
        flags = cmd[2:]
        assert flags[:8] == ["--backend", "local", "--model", DESK, "--task", "push",
                             "--reward", "sparse"]
        assert flags[-4:] == ["--envs", "8", "--updates-per-step", "0.25"]
        assert "--server" not in flags
    assert train[train.index("--total-steps") + 1] == "600"
    assert train[train.index("--seed") + 1] == "3"
    assert ev[ev.index("--seed") + 1] == str(3 + sc.EVAL_SEED_OFFSET)
    assert ev[ev.index("--episodes") + 1] == str(sc.EVAL_EPISODES)
    # lift was given no steps: its target's budget
    train, _ = sc.learner_commands(a, "lift", "sac", 1)
    assert train[train.index("--total-steps") + 1] == str(sc.TARGETS["lift"][1])


def test_target_column_says_met_missed_or_not_measured():
    row = {"task": "push", "success": 0.85, "env_steps": 1_000_000}
    assert sc.verdict(row).startswith("met")
    assert sc.verdict(dict(row, success=0.5)).startswith("**missed**")
    # a run short of its budget meets the target when it is there already ("within" the
    # budget), and is not scored against it when it is not (more steps might get there)
    early = sc.verdict(dict(row, env_steps=412_000))
    assert early.startswith("met") and early.endswith(", at 412k)"), early
    short = sc.verdict(dict(row, env_steps=412_000, success=0.5))
    assert short.startswith("not measured at the budget: 412k of 1M"), short
    assert sc.steps_text(20_000) == "20k" and sc.steps_text(2_000_000) == "2M"


@pytest.mark.parametrize("args,words", [
    (["--tasks", "push", "--jobs", "2"], "--jobs 2 needs --backend local"),
    (["--tasks", "push", "--total-steps", "lift=5", "--backend", "local"], "'lift'"),
    (["--tasks", "wipe"], "unknown task 'wipe'"),
    (["--backend", "local", "--model", "/nonexistent.xml"], "/nonexistent.xml: no such file"),
])
def test_bad_input_is_one_line_and_exit_1(tmp_path, args, words):
    code, out, err = run(*args, "--out", str(tmp_path))
    assert code == 1
    assert len(err.strip().splitlines()) == 1 and words in err, err


def fake_run(folder, steps, success, curve_rows):
    os.makedirs(folder)
    with open(os.path.join(folder, "sac_her_summary.json"), "w") as f:
        json.dump({"env_steps": steps, "wall_s": 100.0, "steps_per_s": steps / 100.0,
                   "server_wait_share": 0.01, "train_success_last100": 0.3}, f)
    with open(os.path.join(folder, "eval.log"), "w") as f:
        f.write("sac_her: success rate %.3f over 100 episodes\n" % success)
    with open(os.path.join(folder, "sac_her_curve.csv"), "w") as f:
        f.write(CURVE_HEADER + "".join("%d,-50,%g,%d\n" % r for r in curve_rows))


def test_report_only_writes_the_table_and_a_figure_from_run_folders(tmp_path):
    fake_run(str(tmp_path / "push_sac_s1"), 4000, 0.42, [(2000, 0.0, 40), (4000, 0.1, 80)])
    fake_run(str(tmp_path / "push_sac_s2"), 4000, 0.40, [(2000, 0.0, 40), (4000, 0.2, 80)])
    # seed 3 never finished: it has no row
    os.makedirs(str(tmp_path / "push_sac_s3"))
    code, out, err = run("--report-only", "--tasks", "push", "--learners", "sac",
                         "--out", str(tmp_path))
    assert code == 0, err
    md = (tmp_path / "scorecard.md").read_text().splitlines()
    assert len(md) == 2 + 2
    assert "| push | SAC | 1 | **0.42** | 4000 |" in md[2]
    assert "not measured at the budget: 4k of 1M" in md[2]
    assert "| 0.30 |" in md[2]
    try:
        import matplotlib  # noqa: F401
        assert (tmp_path / "scorecard_push.png").stat().st_size > 0
    except ImportError:
        pass
    code, out, err = run("--report-only", "--tasks", "lift", "--out", str(tmp_path))
    assert code == 1 and "no finished run" in err


def have_module():
    env = dict(os.environ)
    env.setdefault("ARMENV_BUILD_DIR", os.path.join(ROOT, "build"))
    p = subprocess.run([sys.executable, "-c", "import sys; sys.path.insert(0, %r); "
                        "from armenv_client.client import load_module; load_module()"
                        % os.path.join(ROOT, "scripts")], env=env, capture_output=True)
    return p.returncode == 0


@pytest.mark.skipif(not have_module(), reason="the compiled module armenv is not built")
def test_a_tiny_local_scorecard_runs_two_seeds_at_once(tmp_path):
    pytest.importorskip("torch", reason="python3-torch not installed")
    env = dict(os.environ)
    env.setdefault("ARMENV_BUILD_DIR", os.path.join(ROOT, "build"))
    code, out, err = run("--backend", "local", "--model", DESK, "--tasks", "reach",
                         "--learners", "sac", "--seeds", "1,2", "--jobs", "2",
                         "--total-steps", "120", "--out", str(tmp_path), "--learner-args",
                         "--envs 2 --threads 1 --hidden 8 8 --batch-size 16 --learning-starts "
                         "40 --log-every 60", env=env)
    assert code == 0, err + out
    md = (tmp_path / "scorecard.md").read_text().splitlines()
    assert [line.split("|")[3].strip() for line in md[2:]] == ["1", "2"]
    for line in md[2:]:
        assert "| 120 |" in line and "not measured at the budget: 120 of 20k" in line
    for s in (1, 2):
        assert "over 100 episodes" in (tmp_path / ("reach_sac_s%d" % s) / "eval.log").read_text()
