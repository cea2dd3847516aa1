"""pytest for the off-policy goal learners against real servers (a smoke test, not a learning
result): sac_her.py and tqc_her.py train a few hundred env steps on `armenv serve --task reach
--reward sparse` (no YAML), write their checkpoint, curve CSV/PNG and summary, and --eval prints
`success rate X over N episodes`; the same checkpoint on a server of another arm is refused
with one line, and so is a server whose reward is not a goal reward (the message says to start
it with --reward sparse). Needs python3-torch and LCM_DEFAULT_URL=udpm://...?ttl=0 in a private
network namespace (scripts/tests.d/40-net.sh); skipped, saying so, otherwise."""
import json
import os
import re
import subprocess
import sys
import time

import pytest

pytest.importorskip("torch", reason="python3-torch not installed (apt-get install "
                    "python3-torch): the learners need it")

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
AGENTS = os.path.join(ROOT, "scripts", "agents")
BUILD = os.environ.get("ARMENV_BUILD_DIR", os.path.join(ROOT, "build"))
PAPER_ARM = os.path.join(ROOT, "mjcf", "models", "paper_arm5.xml")
TEST_ARM = os.path.join(ROOT, "tests", "testdata", "env_arm5.xml")
TAG = os.getpid()
SMALL = ["--learning-starts", "100", "--batch-size", "32", "--hidden", "32", "32",
         "--buffer-size", "20000", "--log-every", "100"]


def serve(name, model, *extra):
    return subprocess.Popen([os.path.join(BUILD, "bin", "armenv"), "serve", "--model", model,
                             "--task", "reach", "--envs", "2", "--max-episode-steps", "40",
                             "--name", name] + list(extra),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.fixture(scope="module")
def servers():
    if "udpm" not in os.environ.get("LCM_DEFAULT_URL", ""):
        pytest.skip("needs LCM_DEFAULT_URL=udpm://...?ttl=0 inside a private network namespace "
                    "(scripts/tests.d/40-net.sh sets it up)")
    procs = {"sparse": serve("hers%d" % TAG, PAPER_ARM, "--reward", "sparse"),
             "other_arm": serve("hera%d" % TAG, TEST_ARM, "--reward", "sparse"),
             "task": serve("hert%d" % TAG, PAPER_ARM)}
    time.sleep(2.0)  # each listens for its name before it serves
    yield {k: p for k, p in procs.items()}
    for p in procs.values():
        p.terminate()
    for p in procs.values():
        _, err = p.communicate(timeout=10)
        assert p.returncode == 0, err


def run(script, args, cwd, ok=True):
    p = subprocess.run([sys.executable, os.path.join(AGENTS, script)] + args,
                       capture_output=True, text=True, timeout=300, cwd=cwd)
    if ok:
        assert p.returncode == 0, p.stdout + p.stderr
    return p


@pytest.mark.parametrize("script", ["sac_her.py", "tqc_her.py"])
def test_train_evaluate_and_refuse(servers, tmp_path, script):
    name = script[:-3]
    out = str(tmp_path / "run")
    p = run(script, ["--server", "hers%d" % TAG, "--total-steps", "300", "--out", out,
                     "--seed", "3"] + SMALL, str(tmp_path))
    assert "trained 300 env steps" in p.stdout, p.stdout
    for f in (".npz", "_curve.csv", "_curve.png", "_summary.json"):
        assert os.path.isfile(os.path.join(out, name + f)), f
    with open(os.path.join(out, name + "_summary.json")) as f:
        s = json.load(f)
    assert s["env_steps"] == 300 and 0.0 <= s["server_wait_share"] < 1.0
    assert s["stepping"] == "thread"
    ckpt = os.path.join(out, name + ".npz")
    p = run(script, ["--server", "hers%d" % TAG, "--eval", ckpt, "--episodes", "4", "--seed",
                     "1001"], str(tmp_path))
    assert re.search(r"success rate [0-9.]+ over 4 episodes", p.stdout), p.stdout
    # a checkpoint of the paper arm on the test arm's server: one line, exit 1
    p = run(script, ["--server", "hera%d" % TAG, "--eval", ckpt, "--episodes", "4", "--seed",
                     "1001"], str(tmp_path), ok=False)
    assert p.returncode == 1 and "trained on another arm" in p.stderr, p.stderr
    assert p.stderr.count("\n") == 1, p.stderr
    # a server whose reward is the task's own: one line naming the flag
    p = run(script, ["--server", "hert%d" % TAG, "--total-steps", "100", "--out", out],
            str(tmp_path), ok=False)
    assert p.returncode == 1 and "--reward sparse" in p.stderr, p.stderr
    assert p.stderr.count("\n") == 1, p.stderr
