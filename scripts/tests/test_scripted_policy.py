"""pytest for scripts/agents/scripted_policy.py: the scripted policy solves push, pick_place and
lift on the desk arm and pick_place and lift on the paper arm, served with no YAML beyond --task
(40 seeded episodes each), and refuses a task it does not know. Needs LCM_DEFAULT_URL=udpm://...?ttl=0 in a private network namespace
(scripts/tests.d/40-net.sh sets it up); skips, saying so, without it."""
import os
import re
import subprocess
import sys

import pytest

from conftest import gymnasium_path

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
AGENTS = os.path.join(ROOT, "scripts", "agents")
BUILD = os.environ.get("ARMENV_BUILD_DIR", os.path.join(ROOT, "build"))
DESK_ARM = os.path.join(ROOT, "mjcf", "models", "desk_arm6_gripper.xml")
PAPER_ARM = os.path.join(ROOT, "mjcf", "models", "paper_arm5_gripper.xml")
EPISODES = 40
# measured over 100 episodes of seeds 7, 8, 9 (docs/env.md "Solvability"): the desk arm 0.99
# (push) and 1.00, the paper arm 1.00 (pick_place, lift). A broken grasp, goal draw or
# orientation hold misses most, a push that jams on the table (friction 1, before the fitted
# scene's 0.5) 8 of 40 on the desk arm, the paper arm without the IK reference about 8 of 40
# (its pick_place was 0.80 over 100): at least 38 of 40, the 0.95, is taken as working.
# The paper arm's push (0.95, 0.98, 0.99 over 100) is left out: 40 episodes of it sit on the
# line (seed 3: 0.925)
MIN_SUCCESS = 0.95


def needs_net():
    if "udpm" not in os.environ.get("LCM_DEFAULT_URL", ""):
        pytest.skip("needs LCM_DEFAULT_URL=udpm://...?ttl=0 inside a private network namespace "
                    "(scripts/tests.d/40-net.sh sets it up)")


def run_policy(task, tmp_path, model=DESK_ARM):
    """(task, MJCF) => (the policy's output, its exit code) against a fresh server of that task."""
    name = "scripted_%s%d" % (task, os.getpid())
    log = open(tmp_path / ("serve_%s.log" % task), "w+")
    proc = subprocess.Popen([os.path.join(BUILD, "bin", "armenv"), "serve", "--model", model,
                             "--task", task, "--envs", "5", "--name", name],
                            stdout=log, stderr=subprocess.STDOUT, text=True)
    try:
        env = dict(os.environ)
        if gymnasium_path():
            env["ARMENV_GYMNASIUM_PATH"] = gymnasium_path()
        p = subprocess.run([sys.executable, os.path.join(AGENTS, "scripted_policy.py"),
                            "--server", name, "--episodes", str(EPISODES), "--seed", "3"],
                           capture_output=True, text=True, timeout=120, env=env)
    finally:
        proc.terminate()
        proc.wait(timeout=10)
        log.close()
    assert proc.returncode == 0, open(tmp_path / ("serve_%s.log" % task)).read()
    return p.stdout + p.stderr, p.returncode


@pytest.mark.parametrize("task,model", [
    ("push", DESK_ARM), ("pick_place", DESK_ARM), ("lift", DESK_ARM),
    ("pick_place", PAPER_ARM), ("lift", PAPER_ARM)],
    ids=["push-desk", "pick_place-desk", "lift-desk", "pick_place-paper", "lift-paper"])
def test_the_scripted_policy_solves_the_object_tasks(task, model, tmp_path):
    needs_net()
    out, rc = run_policy(task, tmp_path, model)
    assert rc == 0, out
    m = re.search(r"^success rate (\d\.\d+) over %d episodes$" % EPISODES, out, re.M)
    assert m and float(m.group(1)) >= MIN_SUCCESS, out


def test_a_task_the_policy_does_not_know_is_one_line(tmp_path):
    needs_net()
    out, rc = run_policy("none", tmp_path)
    assert rc == 1 and "Traceback" not in out, out
    assert "serves the 'none' task" in out, out
