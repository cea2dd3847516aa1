"""The compiled module armenv (tools/python) and the Gymnasium envs over it (backend="local"),
in process, without LCM (ctest python_module_py; the comparison with a real server is
test_local_vs_server.py in scripts/tests.d/40-net.sh).

Properties: the spec is the server's fields; results do not depend on the thread count, the
split of ids, or sync step against send/recv; bad input (shapes, dtypes, NaN, unknown ids, modes,
tasks, options, a bad config file) raises a Python exception with the C++ side's message and
changes no env; every call after close() raises; Gymnasium's check_env and a VectorArmEnv equal
to a SyncVectorEnv of single envs on the local backend (skip without Gymnasium).
"""
import os
import re
import subprocess
import sys
import threading

import numpy as np
import pytest

from conftest import ROOT, require_module

BUILD = require_module()
import armenv  # noqa: E402

MODEL = os.path.join(ROOT, "mjcf", "models", "paper_arm5.xml")
NUM_ENVS = 4
MAX_STEPS = 20


def make(num_envs=NUM_ENVS, num_threads=2, **kw):
    kw.setdefault("max_episode_steps", MAX_STEPS)
    kw.setdefault("task", "reach")
    return armenv.Batch(MODEL, num_envs=num_envs, num_threads=num_threads, **kw)


def client_spec(batch):
    """(batch) => its spec as the Python client reads a server's (armenv_client.client.Spec)."""
    sys.path.insert(0, os.path.join(ROOT, "scripts"))
    import types
    from armenv_client.client import Spec
    return Spec(types.SimpleNamespace(**batch.spec()))


def rollout(batch, mode, steps, seed, split=False):
    """(batch, mode name, steps, seed, step the ids in two requests) => every result, copied."""
    out = [batch.reset(seeds=[seed + k for k in range(batch.num_envs)]).copy()]
    dim = client_spec(batch).mode_dims[mode]
    rng = np.random.default_rng(seed)
    n = batch.num_envs
    for _ in range(steps):
        a = rng.uniform(-1.2, 1.2, size=(n, dim))
        if split:
            # odd ids first, then even ones (the results are the batch's buffers: copy each)
            obs = np.empty((n, batch.obs_dim))
            rew = np.empty(n)
            r = batch.step(a[1::2].copy(), list(range(1, n, 2)), mode)
            obs[1::2], rew[1::2] = r[0], r[1]
            r = batch.step(a[0::2].copy(), list(range(0, n, 2)), mode)
            obs[0::2], rew[0::2] = r[0], r[1]
            out += [obs, rew]
        else:
            obs, rew, term, trunc, info = batch.step(a, None, mode)
            out += [obs.copy(), rew.copy(), term.copy(), trunc.copy(),
                    info["step_type"].copy()]
    return out


def test_spec_is_the_servers_document():
    b = make()
    s = b.spec()
    assert s["num_envs"] == NUM_ENVS and s["max_envs_per_request"] == NUM_ENVS
    # the env's declared spec is the document a server sends, read by the same client code
    spec = client_spec(b)
    assert spec.task == "reach" and spec.max_episode_steps == MAX_STEPS
    assert spec.obs_dim == b.obs_dim == len(spec.obs_low)
    assert list(b.modes) == list(spec.modes)
    assert "normalized_position" in spec.modes
    assert spec.reset_options[:3] == ["target_x", "target_y", "target_z"]
    b.close()


@pytest.mark.parametrize("mode", ["normalized_position", "ee_delta_pos", "torque"])
def test_results_do_not_depend_on_threads_or_split(mode):
    one, two = make(num_threads=1), make(num_threads=2)
    a = rollout(one, mode, 2 * MAX_STEPS + 5, seed=3)
    b = rollout(two, mode, 2 * MAX_STEPS + 5, seed=3)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
    # episodes ended and autoreset (step_type FIRST rows) within the run
    assert any((st == 0).any() for st in a[5::5])
    split = rollout(make(num_threads=2), mode, 10, seed=3, split=True)
    plain = rollout(make(num_threads=1), mode, 10, seed=3)
    np.testing.assert_array_equal(split[0], plain[0])
    for k in range(10):
        np.testing.assert_array_equal(split[1 + 2 * k], plain[1 + 5 * k])
        np.testing.assert_array_equal(split[2 + 2 * k], plain[2 + 5 * k])


def test_send_recv_equals_step_and_python_runs_meanwhile():
    sync, asyn = make(), make()
    sync.reset(seeds=[1, 2, 3, 4])
    asyn.reset(seeds=[1, 2, 3, 4])
    rng = np.random.default_rng(0)
    for _ in range(30):
        a = rng.uniform(-1, 1, size=(NUM_ENVS, 5))
        expect = [x.copy() for x in sync.step(a, None, "normalized_position")[:4]]
        asyn.send(a, None, "normalized_position")
        a[:] = np.nan  # the actions were copied at send()
        # the batch is busy until recv(): other calls raise, nothing changes
        with pytest.raises(RuntimeError, match="call recv"):
            asyn.step(a, None, "normalized_position")
        with pytest.raises(RuntimeError, match="call recv"):
            asyn.reset()
        got = asyn.recv()
        for x, y in zip(expect, got[:4]):
            np.testing.assert_array_equal(x, y)
    with pytest.raises(RuntimeError, match="without a send"):
        asyn.recv()
    # an env's own error (NaN) comes at recv(); the batch stays usable
    bad = np.zeros((NUM_ENVS, 5))
    bad[2, 1] = np.nan
    asyn.send(bad, None, "normalized_position")
    with pytest.raises(armenv.StatusError, match="INVALID_ARGUMENT"):
        asyn.recv()
    asyn.step(np.zeros((NUM_ENVS, 5)), None, "normalized_position")
    # another Python thread may call in while a step runs: it is refused, never interleaved
    errors = []

    def other():
        for _ in range(200):
            try:
                sync.step(np.zeros((NUM_ENVS, 5)), None, "normalized_position")
            except RuntimeError as e:
                errors.append(str(e))
    t = threading.Thread(target=other)
    t.start()
    for _ in range(200):
        try:
            sync.step(np.zeros((NUM_ENVS, 5)), None, "normalized_position")
        except RuntimeError as e:
            errors.append(str(e))
    t.join()
    assert all("another call on this batch is running" in e for e in errors), errors[:3]


def test_bad_input_raises_and_changes_nothing():
    b = make()
    with pytest.raises(armenv.StatusError) as e:
        b.step(np.zeros((NUM_ENVS, 5)))
    assert e.value.status == 9 and str(e.value).startswith("FAILED_PRECONDITION: ")
    b.reset(seeds=[5, 6, 7, 8])
    before = b.observe().copy()

    def refused(exc, match, fn):
        with pytest.raises(exc, match=match):
            fn()
        np.testing.assert_array_equal(b.observe(), before)
    z = np.zeros((NUM_ENVS, 5))
    refused(armenv.StatusError, r"^INVALID_ARGUMENT: action length 3, expected 5 for mode torque$",
            lambda: b.step(np.zeros((NUM_ENVS, 3)), None, "torque"))
    refused(armenv.StatusError, r"^INVALID_ARGUMENT: actions must be \(4, action_dim\), got \(4,\)",
            lambda: b.step(np.zeros(NUM_ENVS), None, "torque"))
    refused(TypeError, "actions must be float64, got int64",
            lambda: b.step(np.zeros((NUM_ENVS, 5), dtype=np.int64)))
    refused(TypeError, "actions must be float64, got float32",
            lambda: b.step(np.zeros((NUM_ENVS, 5), dtype=np.float32)))
    refused(TypeError, "actions must be a numpy float64 array", lambda: b.step([[0.0] * 5] * 4))
    nan = z.copy()
    nan[3, 0] = np.nan
    refused(armenv.StatusError, "^INVALID_ARGUMENT: ", lambda: b.step(nan, None, "torque"))
    refused(armenv.StatusError, r"^NOT_FOUND: unknown env id 9",
            lambda: b.step(np.zeros((1, 5)), [9], "torque"))
    refused(armenv.StatusError, r"^INVALID_ARGUMENT: .*(repeat|twice|more than once)",
            lambda: b.step(np.zeros((2, 5)), [1, 1], "torque"))
    refused(armenv.StatusError, r"^INVALID_ARGUMENT: the request names no env",
            lambda: b.step(np.zeros((0, 5)), [], "torque"))
    refused(armenv.StatusError, r"^INVALID_ARGUMENT: action mode 'fly' is not one",
            lambda: b.step(z, None, "fly"))
    refused(armenv.StatusError, r"^INVALID_ARGUMENT: ", lambda: b.step(z, None, 99))
    refused(TypeError, "mode must be", lambda: b.step(z, None, 1.5))
    refused(armenv.StatusError, r"^INVALID_ARGUMENT: unknown reset option 'nope' \(known: ",
            lambda: b.reset(options={"nope": 1.0}))
    refused(armenv.StatusError, r"^INVALID_ARGUMENT: reset option 'target_x' is not finite",
            lambda: b.reset(options={"target_x": np.inf, "target_y": 0, "target_z": 0}))
    refused(armenv.StatusError, r"^INVALID_ARGUMENT: give all of target_x, target_y, target_z",
            lambda: b.reset(options={"target_x": 0.1}))
    refused(armenv.StatusError, r"^INVALID_ARGUMENT: 2 seeds for 4 envs \(give none or one per",
            lambda: b.reset(seeds=[1, 2]))
    refused(TypeError, "seeds must be ints", lambda: b.reset(seeds=[1.5, 2, 3, 4]))
    refused(TypeError, "env ids must be ints", lambda: b.observe(["a"]))
    # still usable
    b.step(z, None, "torque")
    b.close()


def test_bad_config_task_and_reward_are_value_errors(tmp_path):
    with pytest.raises(ValueError, match="--task must be one of .*got 'fly'"):
        make(task="fly")
    with pytest.raises(ValueError, match="task track is not a goal task"):
        make(task="track", reward="sparse")
    bad = tmp_path / "bad.yaml"
    bad.write_text("timestep: 0.002\nnot_a_key: 3\n")
    with pytest.raises(ValueError, match="^" + re.escape(str(bad)) + ":2: unknown key 'not_a_key'"):
        make(config=str(bad), task=None)
    with pytest.raises(ValueError, match="num_envs must be >= 1"):
        make(num_envs=0)
    with pytest.raises(ValueError):
        armenv.Batch(str(tmp_path / "missing.xml"))


def test_every_call_after_close_raises():
    b = make()
    b.reset()
    b.close()
    assert b.closed
    b.close()  # a second close is allowed
    z = np.zeros((NUM_ENVS, 5))
    for call in (lambda: b.reset(), lambda: b.step(z), lambda: b.send(z), lambda: b.recv(),
                 lambda: b.observe(), lambda: b.spec(), lambda: b.num_envs, lambda: b.modes):
        with pytest.raises(RuntimeError, match="closed"):
            call()
    # a send() still in flight is finished before close() frees the envs
    c = make()
    c.reset()
    c.send(z, None, "torque")
    c.close()
    with pytest.raises(RuntimeError, match="closed"):
        c.recv()


# the Gymnasium envs on the local backend (skip without Gymnasium; conftest.py puts
# ../shared/peers/python on sys.path when it is there)
def gymnasium_or_skip():
    try:
        import gymnasium
        return gymnasium
    except ImportError:
        pytest.skip("Gymnasium not found (set ARMENV_GYMNASIUM_PATH or put it in "
                    "../shared/peers/python)")


def test_check_env_on_the_local_backend():
    gymnasium = gymnasium_or_skip()
    from gymnasium.utils.env_checker import check_env
    from gym_checks import gym_warnings
    import armenv_client  # noqa: F401 (registers the ids)
    for env_id, mode in (("armenv/Reach-v0", None), ("armenv/Reach-v0", "ee_delta_pos"),
                         ("armenv/Reach-v1", None)):
        env = gymnasium.make(env_id, backend="local", model=MODEL, mode=mode)
        assert env.unwrapped.backend == "local"
        gym_warnings(lambda: check_env(env.unwrapped),
                     allowed=("is out of date", "recommend using a symmetric and normalized"))
        env.close()
        with pytest.raises(RuntimeError, match="closed"):
            env.unwrapped.step(env.action_space.sample())
    with pytest.raises(ValueError, match="has no camera"):
        gymnasium.make("armenv/Reach-v0", backend="local", model=MODEL, render_mode="rgb_array")
    with pytest.raises(ValueError, match="backend must be 'lcm'"):
        gymnasium.make("armenv/Reach-v0", backend="remote", model=MODEL)
    with pytest.raises(ValueError, match="has no 'fly' mode"):
        gymnasium.make("armenv/Reach-v0", backend="local", model=MODEL, mode="fly")


@pytest.mark.parametrize("autoreset", ["NextStep", "SameStep"])
def test_vector_env_equals_sync_vector_env_on_the_local_backend(autoreset):
    gymnasium = gymnasium_or_skip()
    from armenv_client import ArmEnv, AutoresetMode, VectorArmEnv
    from gym_checks import assert_same
    mode = AutoresetMode(autoreset)
    vec = gymnasium.make_vec("armenv/Reach-v0", num_envs=4, vectorization_mode="vector_entry_point",
                             backend="local", model=MODEL, max_episode_steps=MAX_STEPS,
                             num_threads=2, autoreset_mode=mode)
    assert isinstance(vec.unwrapped, VectorArmEnv)
    sync = gymnasium.vector.SyncVectorEnv(
        [lambda: ArmEnv(backend="local", model=MODEL, task="reach", max_episode_steps=MAX_STEPS)
         for _ in range(4)], autoreset_mode=mode)
    assert vec.single_observation_space == sync.single_observation_space
    assert vec.single_action_space == sync.single_action_space
    rng = np.random.default_rng(0)
    ends = 0
    for seed in (7, [3, None, 11, None]):
        assert_same(vec.reset(seed=seed), sync.reset(seed=seed), "reset")
        for k in range(2 * MAX_STEPS + 3):
            a = rng.uniform(-1.3, 1.3, size=vec.action_space.shape)
            if k % 2:  # the asynchronous path gives the same
                vec.unwrapped.send(a)
                rv = vec.unwrapped.recv()
            else:
                rv = vec.step(a)
            rs = sync.step(a)
            for name, x, y in zip(("obs", "reward", "terminated", "truncated", "info"), rv, rs):
                assert_same(x, y, "step %d %s" % (k, name))
            ends += int(np.sum(rv[2] | rv[3]))
    assert ends >= 8
    vec.close()
    sync.close()
    with pytest.raises(RuntimeError, match="closed"):
        vec.unwrapped.step(np.zeros(vec.action_space.shape))


def test_a_learner_runs_on_the_local_backend(tmp_path):
    """ppo_reach.py with --backend local: a few hundred env steps, its checkpoint evaluated."""
    try:
        import torch  # noqa: F401
    except ImportError:
        pytest.skip("torch not installed (python3-torch)")
    env = dict(os.environ, ARMENV_BUILD_DIR=BUILD)
    local = ["--backend", "local", "--model", MODEL, "--max-episode-steps", "50", "--envs", "4"]
    ppo = ["/usr/bin/python3", os.path.join(ROOT, "scripts", "agents", "ppo_reach.py")]
    p = subprocess.run(ppo + local + ["--total-steps", "512", "--num-steps", "64", "--epochs",
                                      "1", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=600, env=env)
    assert p.returncode == 0, p.stderr
    assert "trained 512 env steps" in p.stdout, p.stdout
    p = subprocess.run(ppo + local + ["--eval", str(tmp_path / "ppo_reach.npz"), "--episodes",
                                      "4", "--seed", "7"],
                       capture_output=True, text=True, timeout=600, env=env)
    assert p.returncode == 0, p.stderr
    assert "success rate" in p.stdout.splitlines()[-1], p.stdout
    # the other backend's flags are one usage error
    p = subprocess.run(ppo + local + ["--server", "x"], capture_output=True, text=True,
                       timeout=600, env=env)
    assert p.returncode == 2 and "--server and --url are the LCM backend's" in p.stderr, p.stderr


def test_the_docs_first_example_runs_as_written():
    """docs/python_module.md's first Python block, run from the repository's root."""
    from conftest import GYMNASIUM_PATH
    if GYMNASIUM_PATH is None:
        pytest.skip("Gymnasium not found (set ARMENV_GYMNASIUM_PATH or put it in "
                    "../shared/peers/python)")
    text = open(os.path.join(ROOT, "docs", "python_module.md")).read()
    code = text.split("```python\n", 1)[1].split("```", 1)[0]
    env = dict(os.environ, PYTHONPATH=GYMNASIUM_PATH, ARMENV_BUILD_DIR=BUILD)
    p = subprocess.run(["/usr/bin/python3", "-c", code + "\nprint(obs.shape == (16, envs.unwrapped."
                        "server_spec.obs_dim), reward.shape, sorted(env.observation_space))"],
                       cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == ("True (16,) ['achieved_goal', 'desired_goal', 'observation']"), \
        p.stdout
