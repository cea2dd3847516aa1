"""pytest for scripts/agents/ppo_standard.py (the standard PPO that knows nothing of armenv): a
smoke run against a real `armenv serve --task reach` with no YAML (the recommended config), a
few thousand env steps through gymnasium.make_vec, then --eval of its checkpoint, sampled (the
default, as CleanRL's evaluator does) and --deterministic, each printing `success rate X over N
episodes` and a JSON record; the sampled evaluation is reproducible from its seed. Needs
python3-torch and Gymnasium (skipped, saying so, without them) and LCM_DEFAULT_URL=udpm://...
?ttl=0 in a private network namespace (scripts/tests.d/40-net.sh)."""
import json
import os
import re
import subprocess
import sys

import pytest

pytest.importorskip("torch", reason="python3-torch not installed (apt-get install "
                    "python3-torch): the PPO learner needs it")

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
AGENTS = os.path.join(ROOT, "scripts", "agents")
BUILD = os.environ.get("ARMENV_BUILD_DIR", os.path.join(ROOT, "build"))
SERVER = "ppostd%d" % os.getpid()


def gymnasium_path():
    for c in (os.environ.get("ARMENV_GYMNASIUM_PATH"),
              os.path.join(ROOT, "..", "shared", "peers", "python")):
        if c and os.path.isdir(os.path.join(c, "gymnasium")):
            return c
    return None


@pytest.fixture(scope="module")
def server():
    if "udpm" not in os.environ.get("LCM_DEFAULT_URL", ""):
        pytest.skip("needs LCM_DEFAULT_URL=udpm://...?ttl=0 inside a private network namespace "
                    "(scripts/tests.d/40-net.sh sets it up)")
    if gymnasium_path() is None:
        pytest.skip("Gymnasium not found (set ARMENV_GYMNASIUM_PATH or put it in "
                    "../shared/peers/python): the standard PPO runs through gymnasium.make_vec")
    model = os.path.join(ROOT, "mjcf", "models", "paper_arm5.xml")
    proc = subprocess.Popen([os.path.join(BUILD, "bin", "armenv"), "serve", "--model", model,
                             "--task", "reach", "--max-episode-steps", "40", "--envs", "8",
                             "--name", SERVER],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    yield proc
    proc.terminate()
    _, err = proc.communicate(timeout=10)
    assert proc.returncode == 0, err


def run(args, tmp):
    env = dict(os.environ, ARMENV_GYMNASIUM_PATH=gymnasium_path())
    p = subprocess.run([sys.executable, os.path.join(AGENTS, "ppo_standard.py"), "--server",
                        SERVER] + args, capture_output=True, text=True, timeout=300, env=env,
                       cwd=tmp)
    assert p.returncode == 0, p.stdout + p.stderr
    return p.stdout


def test_train_then_evaluate_sampled_and_deterministic(server, tmp_path):
    out = str(tmp_path / "run")
    log = run(["--seed", "3", "--total-timesteps", "4096", "--out", out], str(tmp_path))
    assert "obs 31, actions 3" in log, log  # the recommended reach observes target_rel_pos
    ckpt = os.path.join(out, "ppo_standard.pt")
    assert os.path.exists(ckpt)
    rates = {}
    for flags in ([], ["--deterministic"], []):
        text = run(["--eval", ckpt, "--episodes", "16", "--seed", "11", "--out", out] + flags,
                   str(tmp_path))
        m = re.search(r"(sampled|deterministic) policy: success rate ([0-9.]+) over 16 episodes",
                      text)
        assert m, text
        assert m.group(1) == ("deterministic" if flags else "sampled")
        with open(os.path.join(out, "ppo_standard_eval.json")) as f:
            record = json.load(f)
        assert record["deterministic"] is bool(flags) and record["episodes"] == 16
        rates.setdefault(m.group(1), []).append(float(m.group(2)))
    # the sampled evaluation is seeded: the same seed gives the same episodes
    assert rates["sampled"][0] == rates["sampled"][1], rates
