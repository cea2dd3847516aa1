"""The local backend (the module armenv in process) against a real `armenv serve` of the same
config: the same spaces, and seeds, observations, rewards, episode ends and infos bit for bit
over a few hundred steps, in a joint mode, a Cartesian mode and two goal tasks; the same error
messages for the same bad requests (scripts/tests.d/40-net.sh runs this inside a private
network namespace; it skips without LCM_DEFAULT_URL=udpm://... or without the module).
"""
import os
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT, require_module
from gym_checks import assert_same

BUILD = require_module()

from armenv_client import Client, Lcm, RequestError, VectorArmEnv  # noqa: E402

MODEL = os.path.join(ROOT, "mjcf", "models", "paper_arm5.xml")
NUM_ENVS = 4
MAX_STEPS = 25
STEPS = 300
PID = os.getpid()
# name => the serve flags (and the local backend's kwargs) of each env compared
SERVERS = {
    "lvs_reach%d" % PID: {"task": "reach"},
    "lvs_goal%d" % PID: {"task": "reach", "reward": "sparse"},
    "lvs_push%d" % PID: {"task": "push", "reward": "dense"},
}


@pytest.fixture(scope="module")
def lcm():
    if "udpm" not in os.environ.get("LCM_DEFAULT_URL", ""):
        pytest.skip("needs LCM_DEFAULT_URL=udpm://...?ttl=0 inside a private network namespace "
                    "(scripts/tests.d/40-net.sh sets it up)")
    procs = []
    for name, kw in SERVERS.items():
        cmd = [os.path.join(BUILD, "bin", "armenv"), "serve", "--model", MODEL, "--envs",
               str(NUM_ENVS), "--threads", "2", "--max-episode-steps", str(MAX_STEPS), "--name",
               name, "--task", kw["task"]]
        if "reward" in kw:
            cmd += ["--reward", kw["reward"]]
        procs.append(subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                      text=True))
    lcm = Lcm()
    try:
        for name, proc in zip(SERVERS, procs):
            c = Client(lcm, name, timeout_ms=200, attempts=100)
            try:
                c.spec()
            except Exception:
                if proc.poll() is not None:
                    raise RuntimeError("armenv serve %s exited: %s" % (name, proc.stderr.read()))
                raise
            c.close()
        yield lcm
    finally:
        lcm.close()
        for p in procs:
            p.terminate()
            p.communicate(timeout=10)


def pair(lcm, name, mode):
    kw = SERVERS[name]
    served = VectorArmEnv(name, lcm=lcm, num_envs=NUM_ENVS, mode=mode, task=kw["task"],
                          reward=kw.get("reward"))
    local = VectorArmEnv(backend="local", model=MODEL, num_envs=NUM_ENVS, num_threads=2,
                         max_episode_steps=MAX_STEPS, mode=mode, task=kw["task"],
                         reward=kw.get("reward"))
    return served, local


def same_spaces(a, b):
    for attr in ("single_observation_space", "single_action_space", "observation_space",
                 "action_space"):
        sa, sb = getattr(a, attr), getattr(b, attr)
        assert repr(sa) == repr(sb), attr
        if hasattr(sa, "spaces"):
            for k in sa.spaces:
                np.testing.assert_array_equal(sa[k].low, sb[k].low)
                np.testing.assert_array_equal(sa[k].high, sb[k].high)
        else:
            np.testing.assert_array_equal(sa.low, sb.low)
            np.testing.assert_array_equal(sa.high, sb.high)
    assert a.mode_name == b.mode_name and a.mode == b.mode
    sa, sb = a.server_spec, b.server_spec
    for field in ("obs_fields", "reset_options", "reset_option_ranges", "task", "goal_reward",
                  "goal_threshold", "goal_terminates", "control_timestep", "max_episode_steps",
                  "joint_names", "mode_dims", "mode_units"):
        assert getattr(sa, field) == getattr(sb, field), field
    assert sorted(sa.modes) == sorted(sb.modes)
    for m in sa.modes:
        assert sa.modes[m][0] == sb.modes[m][0]
        np.testing.assert_array_equal(sa.modes[m][1], sb.modes[m][1])
        np.testing.assert_array_equal(sa.modes[m][2], sb.modes[m][2])


@pytest.mark.parametrize("name,mode", [
    ("lvs_reach%d" % PID, "normalized_position"),
    ("lvs_reach%d" % PID, "ee_delta_pos"),
    ("lvs_goal%d" % PID, "ee_delta_pos"),
    ("lvs_push%d" % PID, "ee_delta_pos"),
])
def test_local_is_the_server_bit_for_bit(lcm, name, mode):
    served, local = pair(lcm, name, mode)
    same_spaces(served, local)
    rng = np.random.default_rng(11)
    ends = 0
    for k in range(STEPS):
        if k % 100 == 0:
            seed = [5 + k, None, 7, None] if k else 123
            assert_same(served.reset(seed=seed), local.reset(seed=seed), "reset %d" % k)
        a = rng.uniform(-1.2, 1.2, size=served.action_space.shape)  # some clipped
        r1, r2 = served.step(a), local.step(a)
        assert_same(r1, r2, "step %d" % k)
        ends += int(np.sum(r1[2] | r1[3]))
    assert ends >= NUM_ENVS * (STEPS // MAX_STEPS) // 2  # episodes ended and autoreset
    # reset options by name: the same episode
    opts = {"q_" + served.server_spec.joint_names[0]: 0.1}
    assert_same(served.reset(seed=1, options=opts), local.reset(seed=1, options=opts), "options")
    served.close()
    local.close()


def test_the_same_errors(lcm):
    name = "lvs_reach%d" % PID
    served, local = pair(lcm, name, "torque")
    served.reset(seed=0)
    local.reset(seed=0)
    nan = np.zeros((NUM_ENVS, 5))
    nan[1, 2] = np.nan
    torque = served.mode

    def message(client, call, what):
        with pytest.raises(RequestError) as e:
            call(client)
        return e.value.status, str(e.value)
    calls = {
        "nan": lambda c: c.step(list(range(NUM_ENVS)), nan, torque),
        "unknown id": lambda c: c.step([0, 17], np.zeros((2, 5)), torque),
        "repeated id": lambda c: c.step([2, 2], np.zeros((2, 5)), torque),
        "action length": lambda c: c.step([0], np.zeros((1, 3)), torque),
        "unknown mode": lambda c: c.step([0], np.zeros((1, 5)), 42),
        "out of range": lambda c: c.step([0], np.full((1, 3), 50.0), 6),  # ee_pos rejects
        "reset option": lambda c: c.reset([0], None, {"nope": 1.0}),
        "option range": lambda c: c.reset([0], None, {"target_x": 1e6, "target_y": 0,
                                                      "target_z": 0}),
        "seed count": lambda c: c.reset([0, 1], [1], None),
        "partial target": lambda c: c.reset([0], None, {"target_x": 0.1}),
    }
    for what, call in calls.items():
        served_error = message(served.client, call, what)
        assert served_error == message(local.client, call, what), what
        print(what, served_error)
    # the gymnasium layer's own checks are the same code on both
    for env in (served, local):
        with pytest.raises(ValueError, match=r"actions must be \(4, action_dim\)"):
            env.step(np.zeros(5))
    served.close()
    local.close()
