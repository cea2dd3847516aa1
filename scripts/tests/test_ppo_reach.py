"""pytest for scripts/agents/ppo_reach.py: GAE with NEXT_STEP masks, actions, features and
checkpoints (no server), and smoke runs against a real `armenv serve` with the learner's env
config, ppo_reach_env_modes.yaml (a few thousand env steps in the env's ee_delta_cyl mode, the
default, and in joint space: losses finite, checkpoint and curve written, the checkpoint reloads
for --eval and drives `armenv rollout --policy ppo:CKPT`), plus scripts/agents/scripted_reach.py
reaching through the env's own modes. Needs python3-torch (skipped, saying so, without it) and,
for the runs, LCM_DEFAULT_URL=udpm://...?ttl=0 in a private network namespace
(scripts/tests.d/40-net.sh)."""
import json
import math
import os
import re
import subprocess
import sys

import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="python3-torch not installed (apt-get install "
                            "python3-torch): the PPO learner needs it")

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
AGENTS = os.path.join(ROOT, "scripts", "agents")
sys.path.insert(0, AGENTS)
import ppo_reach  # noqa: E402

BUILD = os.environ.get("ARMENV_BUILD_DIR", os.path.join(ROOT, "build"))
SERVER = "ppotest%d" % os.getpid()
PPO = [sys.executable, os.path.join(AGENTS, "ppo_reach.py"), "--server", SERVER]


def test_gae_masks_reset_steps_and_bootstraps_only_truncation():
    gamma, lam = 0.9, 0.8
    # one env: steps 0-1 an episode that terminates at 1, step 2 the reset step (action ignored,
    # reward 0), steps 3-4 an episode truncated at 4
    r = np.array([[-1.0], [-2.0], [0.0], [-1.0], [-1.0]])
    v = np.array([[5.0], [4.0], [100.0], [3.0], [2.0]])
    nv = np.array([[4.0], [100.0], [3.0], [2.0], [7.0]])
    term = np.array([[0.0], [1.0], [0.0], [0.0], [0.0]])
    done = np.array([[0.0], [1.0], [0.0], [0.0], [1.0]])
    adv = ppo_reach.gae(r, v, nv, term, done, gamma, lam)[:, 0]
    # terminated: no bootstrap from the (huge) value after it
    assert adv[1] == pytest.approx(-2.0 - 4.0)
    assert adv[0] == pytest.approx((-1.0 + gamma * 4.0 - 5.0) + gamma * lam * adv[1])
    # truncated: bootstraps from V(final observation) and ends the chain
    assert adv[4] == pytest.approx(-1.0 + gamma * 7.0 - 2.0)
    assert adv[3] == pytest.approx((-1.0 + gamma * 2.0 - 3.0) + gamma * lam * adv[4])
    # the reset step's own (garbage) advantage never reaches the episode before it
    r2 = r.copy()
    r2[2] = 1e6
    assert ppo_reach.gae(r2, v, nv, term, done, gamma, lam)[:2, 0] == pytest.approx(adv[:2])


def test_the_log_std_floor_holds_the_exploration_and_nothing_else():
    net = ppo_reach.ActorCritic(4, 3, 8, -3.0, log_std_min=-1.2)
    x = torch.zeros((2, 4))
    d = net.dist(x, torch.zeros((2, 3)))
    np.testing.assert_allclose(d.stddev.detach().numpy(), math.exp(-1.2), rtol=1e-6)
    free = ppo_reach.ActorCritic(4, 3, 8, -3.0)
    free.load_state_dict(net.state_dict())
    np.testing.assert_allclose(free.dist(x, torch.zeros((2, 3))).stddev.detach().numpy(),
                               math.exp(-3.0), rtol=1e-6)
    # the mean is the same network's either way (evaluation runs the mean)
    np.testing.assert_allclose(d.mean.detach().numpy(),
                               free.dist(x, torch.zeros((2, 3))).mean.detach().numpy())


def test_running_mean_std_matches_numpy():
    rng = np.random.default_rng(1)
    x = rng.normal(3.0, 2.0, size=(1000, 4))
    rms = ppo_reach.RunningMeanStd(4)
    for chunk in np.array_split(x, 7):
        rms.update(chunk)
    np.testing.assert_allclose(rms.mean, x.mean(axis=0), rtol=1e-6)
    np.testing.assert_allclose(rms.var, x.var(axis=0), rtol=1e-4)


class FakeLayout:
    """The part of ppo_reach.Layout that actions and features read: obs = qpos (2) + ee_pos +
    target."""

    def __init__(self):
        self.low, self.high = np.array([-1.0, -3.0]), np.array([1.0, 3.0])
        self.action_dim = 2
        self.fields = {"qpos": (0, 2), "ee_pos": (2, 3), "target": (5, 3)}

    def field(self, obs, name):
        off, size = self.fields[name]
        return np.asarray(obs)[..., off:off + size]


def test_delta_action_holds_the_pose_moves_by_the_scale_and_clips_to_the_range():
    lay = FakeLayout()
    obs = np.zeros((3, 8))
    obs[:, :2] = [[0.0, 0.0], [0.5, -1.5], [0.95, 2.9]]
    hold = ppo_reach.env_action(lay, obs, np.zeros((3, 2)), "delta", 0.2)
    # a = 0: the normalised action of the current pose
    np.testing.assert_allclose(hold, [[0.0, 0.0], [0.5, -0.5], [0.95, 2.9 / 3.0]], atol=1e-6)
    step = ppo_reach.env_action(lay, obs, np.full((3, 2), 0.5), "delta", 0.2)
    # +0.1 rad on each joint, normalised by the half-range (1 and 3 rad); the last clips at high
    np.testing.assert_allclose(step[:2], [[0.1, 0.1 / 3], [0.6, -0.5 + 0.1 / 3]], atol=1e-6)
    np.testing.assert_allclose(step[2], [1.0, 1.0], atol=1e-6)
    # samples beyond [-1, 1] count as +-1 (at most DELTA_SCALE rad per step)
    big = ppo_reach.env_action(lay, obs, np.full((3, 2), -50.0), "delta", 0.2)
    np.testing.assert_allclose(big[0], [-0.2, -0.2 / 3], atol=1e-6)
    # the other joint policies send the sample itself
    a = np.full((3, 2), 0.3, dtype=np.float32)
    assert ppo_reach.env_action(lay, obs, a, "absolute", 0.2) is a


def test_env_mode_actions_are_the_clipped_sample_of_three_values():
    lay = FakeLayout()
    obs = np.zeros((2, 8))
    for policy in ppo_reach.ENV_MODES:
        assert ppo_reach.policy_dim(lay, policy) == 3
        assert ppo_reach.hold_action(lay, obs, policy).shape == (2, 3)
        a = np.array([[0.5, -2.0, 7.0], [-0.25, 0.0, 1.0]], dtype=np.float32)
        # the env's mode takes the action as it is; samples beyond +-1 count as +-1
        np.testing.assert_array_equal(ppo_reach.env_action(lay, obs, a, policy, 1.0),
                                      [[0.5, -1.0, 1.0], [-0.25, 0.0, 1.0]])


def test_features_add_the_tool_error_and_sin_cos_of_the_angles():
    lay = FakeLayout()
    obs = np.arange(8, dtype=float).reshape(1, 8) / 10
    f = ppo_reach.features(lay, obs, "obs+delta+sincos")
    assert f.shape == (1, ppo_reach.feature_dim(8, 2, "obs+delta+sincos")) == (1, 15)
    np.testing.assert_allclose(f[0, 8:11], obs[0, 5:8] - obs[0, 2:5])
    np.testing.assert_allclose(f[0, 11:13], np.sin(obs[0, :2]))
    np.testing.assert_allclose(f[0, 13:15], np.cos(obs[0, :2]))
    assert ppo_reach.features(lay, obs).shape == (1, ppo_reach.feature_dim(8, 2, "obs+delta"))
    # +cyl: the target's cylindrical offset from the tool, raw and in CYL_UNIT clipped to +-1
    f = ppo_reach.features(lay, obs, "obs+delta+sincos+cyl")
    assert f.shape == (1, ppo_reach.feature_dim(8, 2, "obs+delta+sincos+cyl")) == (1, 21)
    cyl = ppo_reach.cylindrical_error(obs[:, 2:5], obs[:, 5:8])
    np.testing.assert_allclose(f[0, 15:18], cyl[0])
    np.testing.assert_allclose(f[0, 18:21], np.clip(cyl[0] / ppo_reach.CYL_UNIT, -1, 1))


# the actor runs in float32 and the rollout calls it with its envs' batch, the test with a whole
# episode: BLAS may sum in another order for another batch size, so the same observation's
# target can differ in its last float32 bits (9.7e-9 rad seen with Debian's reference BLAS in a
# minbase chroot); a wrong mapping is off by far more, rad
FLOAT32_ACTION_TOL = 1e-6


def test_the_cylindrical_feature_is_the_offset_that_reaches_the_target():
    rng = np.random.default_rng(5)
    tool = rng.uniform(-2, 2, size=(60, 3))
    tool = tool[np.hypot(tool[:, 0], tool[:, 1]) > 0.3][:30]  # off the axis
    r = np.hypot(tool[:, 0], tool[:, 1])
    phi = np.arctan2(tool[:, 1], tool[:, 0])
    # the error to a target is what reaches it: radius, azimuth (the short way) and height
    target = rng.uniform(-2, 2, size=(30, 3))
    err = ppo_reach.cylindrical_error(tool, target)
    assert np.all(np.abs(err[:, 1]) <= np.pi)
    back = np.stack([(r + err[:, 0]) * np.cos(phi + err[:, 1]),
                     (r + err[:, 0]) * np.sin(phi + err[:, 1]), tool[:, 2] + err[:, 2]], axis=1)
    np.testing.assert_allclose(back, target, atol=1e-12)


@pytest.fixture(scope="module")
def server():
    if "udpm" not in os.environ.get("LCM_DEFAULT_URL", ""):
        pytest.skip("needs LCM_DEFAULT_URL=udpm://...?ttl=0 inside a private network namespace "
                    "(scripts/tests.d/40-net.sh sets it up)")
    model = os.path.join(ROOT, "mjcf", "models", "paper_arm5.xml")
    assert os.path.exists(model), "%s is committed: missing means a broken checkout" % model
    proc = subprocess.Popen([os.path.join(BUILD, "bin", "armenv"), "serve", "--model", model,
                             "--config", os.path.join(AGENTS, "ppo_reach_env_modes.yaml"),
                             "--controllers",
                             os.path.join(AGENTS, "ppo_reach_controllers.yaml"),
                             # short episodes: a smoke run of the mechanics, not a reach
                             "--max-episode-steps", "50", "--envs", "4", "--name", SERVER],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    yield proc
    proc.terminate()
    out, err = proc.communicate(timeout=10)
    assert proc.returncode == 0, err


def gymnasium_path():
    """Gymnasium's folder as conftest.py finds it (the learner runs in a subprocess)."""
    for c in (os.environ.get("ARMENV_GYMNASIUM_PATH"),
              os.path.join(ROOT, "..", "shared", "peers", "python")):
        if c and os.path.isfile(os.path.join(c, "gymnasium", "__init__.py")):
            return os.path.abspath(c)
    return None


def run(args, timeout):
    env = dict(os.environ)
    if gymnasium_path():
        env["ARMENV_GYMNASIUM_PATH"] = gymnasium_path()
    p = subprocess.run(PPO + args, capture_output=True, text=True, timeout=timeout, env=env)
    return p.returncode, p.stdout + p.stderr


def rollout(ckpt, data, max_steps=20):
    """`armenv rollout --policy ppo:CKPT` on the learner's env config: (returncode, output).
    The policy process runs this checkout's scripts (ARMENV_SCRIPTS_DIR), whichever build
    ARMENV_BUILD_DIR names."""
    env = dict(os.environ, ARMENV_SCRIPTS_DIR=os.path.join(ROOT, "scripts"))
    p = subprocess.run([os.path.join(BUILD, "bin", "armenv"), "rollout", "--model",
                        os.path.join(ROOT, "mjcf", "models", "paper_arm5.xml"), "--config",
                        os.path.join(AGENTS, "ppo_reach_env_modes.yaml"), "--controllers",
                        os.path.join(AGENTS, "ppo_reach_controllers.yaml"),
                        "--max-episode-steps", str(max_steps), "--envs", "2", "--episodes", "2",
                        "--policy", "ppo:" + ckpt, "--seed", "5", "--out", data, "--quiet"],
                       capture_output=True, text=True, timeout=300, env=env)
    return p.returncode, p.stdout + p.stderr


def dataset_policy(f, c, ckpt, modes):
    """(an open rollout dataset, its checkpoint's dict and path, the modes the arm serves) =>
    ppo_reach.rollout_policy of the checkpoint, on the handshake the dataset's rollout had."""
    fields = [x.split(":") for x in f.attrs["observation_fields"].split(",")]
    hello = {"observation_fields": [{"name": n, "offset": int(o), "size": int(z)}
                                    for n, o, z in fields],
             "position_low": list(c["action_low"]), "position_high": list(c["action_high"]),
             "action_size": c["action_dim"], "observation_size": c["obs_dim"],
             "arg": ckpt, "task": "reach", "modes": modes}
    return ppo_reach.rollout_policy(hello)


def test_smoke_train_then_eval(server, tmp_path):
    # the default policy: the actor's three values go to the env's ee_delta_cyl mode as they
    # are, in training, --eval and `armenv rollout --policy ppo:CKPT` alike
    out = str(tmp_path / "ppo")
    rc, log = run(["--total-steps", "3072", "--num-steps", "64", "--epochs", "2",
                   "--minibatches", "4", "--log-every", "1", "--out", out, "--seed", "3"], 300)
    assert rc == 0, log
    assert "policy env-cylindrical, 3" in log, log
    losses = [float(x) for x in re.findall(r"loss (\S+) ", log)]
    assert len(losses) == 12, log  # 3072 / (4 envs x 64 steps) updates, one line each
    assert all(math.isfinite(x) for x in losses), log
    assert "trained 3072 env steps" in log, log
    for name in ("ppo_reach.npz", "ppo_reach_curve.csv"):
        assert os.path.getsize(os.path.join(out, name)) > 0, name
    # the curve: one row per update once an episode has ended, steps increasing
    rows = open(os.path.join(out, "ppo_reach_curve.csv")).read().split()
    assert rows[0] == "env_steps,mean_return,success_rate,episodes"
    steps = [int(r.split(",")[0]) for r in rows[1:]]
    assert steps == sorted(steps) and steps[-1] == 3072
    # the checkpoint reloads and drives the env on targets of another seed
    ckpt = os.path.join(out, "ppo_reach.npz")
    rc, log = run(["--eval", ckpt, "--episodes", "6", "--seed", "11"], 300)
    assert rc == 0, log
    m = re.search(r"^success rate (\d\.\d+) over 6 episodes$", log, re.M)
    assert m and 0.0 <= float(m.group(1)) <= 1.0, log
    assert re.search(r"6 evaluation targets; 0 equal a training target", log), log
    # --sample draws from the policy's Gaussian, seeded: the same seed gives the same figure
    sampled = []
    for _ in range(2):
        rc, log = run(["--eval", ckpt, "--episodes", "6", "--seed", "11", "--sample"], 300)
        assert rc == 0, log
        m = re.search(r"^sampled policy: success rate (\d\.\d+) over 6 episodes$", log, re.M)
        assert m, log
        sampled.append(log[log.index("final distance"):])
    assert sampled[0] == sampled[1], sampled
    # evaluating on the training seed is refused: those targets are not new
    rc, log = run(["--eval", ckpt, "--episodes", "2", "--seed", "3"], 120)
    assert rc != 0 and "training seed" in log, log
    # so is a seed whose envs' seeds (s + k) overlap the training envs' (3..6)
    rc, log = run(["--eval", ckpt, "--episodes", "2", "--seed", "5"], 120)
    assert rc != 0 and "overlap the training seeds 3..6" in log, log
    c = ppo_reach.read_checkpoint(ckpt)
    # nothing of the arm's kinematics on this side, and the reward is the env's own: the
    # checkpoint records the policy and the learner's settings, no chain and no shaping
    assert c["policy"] == "env-cylindrical" and "chain" not in c, c.keys()
    t = c["train_settings"]
    assert t["log_std_min"] == -1.2 and t["total_steps"] == 3072 and t["epochs"] == 2, t
    assert not {"progress_reward", "success_bonus", "env_reward_weight"} & set(t), t
    # the checkpoint as an `armenv rollout` policy: the dataset's actions are the actor's own
    # values for the dataset's own observations, in the env's mode
    h5py = pytest.importorskip("h5py", reason="python3-h5py not installed")
    data = str(tmp_path / "ppo_rollout.h5")
    rc, log = rollout(ckpt, data)
    assert rc == 0, log
    with h5py.File(data, "r") as f:
        assert f.attrs["action_mode"] == "ee_delta_cyl"
        policy = dataset_policy(f, c, ckpt, {"ee_delta_cyl": 3})
        assert policy.action_mode == "ee_delta_cyl"
        episodes = [k for k in f.keys() if k.startswith("episode_")]
        assert len(episodes) == 2
        for k in episodes:
            obs, act = f[k]["observations"][:], f[k]["actions"][:]
            # a continuous function of the observation: no client-side IK in between
            assert len(act) > 0 and act.shape[1] == 3 and np.all(np.abs(act) <= 1.0)
            np.testing.assert_allclose(act, policy(obs[:-1], None, None), rtol=0,
                                       atol=FLOAT32_ACTION_TOL)


def test_a_joint_space_policy_trains_and_rolls_out_in_position_mode(server, tmp_path):
    # --policy delta (kept as the joint-space baseline): normalized_position actions in
    # training; its rollout's actions are the joint targets, within the joint ranges
    h5py = pytest.importorskip("h5py", reason="python3-h5py not installed")
    out = str(tmp_path / "delta")
    rc, log = run(["--policy", "delta", "--total-steps", "1024", "--num-steps", "64",
                   "--epochs", "1", "--minibatches", "2", "--out", out, "--seed", "3"], 300)
    assert rc == 0 and "policy delta, 5" in log, log
    ckpt = os.path.join(out, "ppo_reach.npz")
    c = ppo_reach.read_checkpoint(ckpt)
    assert c["policy"] == "delta" and c["delta_scale"] == ppo_reach.DEFAULT_DELTA_SCALE
    data = str(tmp_path / "delta.h5")
    rc, log = rollout(ckpt, data)
    assert rc == 0, log
    with h5py.File(data, "r") as f:
        assert f.attrs["action_mode"] == "position"
        policy = dataset_policy(f, c, ckpt, {"position": c["action_dim"]})
        for k in [k for k in f.keys() if k.startswith("episode_")]:
            obs, act = f[k]["observations"][:], f[k]["actions"][:]
            assert len(act) > 0 and act.shape[1] == c["action_dim"] and np.all(np.isfinite(act))
            assert np.all(act >= c["action_low"] - 1e-12) and np.all(act <= c["action_high"] + 1e-12)
            np.testing.assert_allclose(act, policy(obs[:-1], None, None), rtol=0,
                                       atol=FLOAT32_ACTION_TOL)


def one_error_line(log):
    """The lines of a failed run's output, which must be exactly one (no Traceback)."""
    lines = [x for x in log.splitlines() if x.strip()]
    assert len(lines) == 1 and "Traceback" not in log, log
    return lines[0]


def test_the_removed_client_side_policies_are_one_clear_error(tmp_path):
    # on the command line: refused before any server is asked
    for policy, mode in (("cylindrical", "ee_delta_cyl"), ("cartesian", "ee_delta_pos")):
        rc, log = run(["--policy", policy, "--total-steps", "256", "--out",
                       str(tmp_path / "o")], 120)
        line = one_error_line(log)
        assert rc == 1 and "--policy %s" % policy in line and "removed" in line, log
        assert "--policy env-%s" % policy in line and mode in line, log
    # their options went with them (--model is now the local backend's MJCF: refused with a
    # server)
    rc, log = run(["--model", "x.xml", "--total-steps", "256"], 120)
    assert rc == 2 and "--model: only with --backend local" in log, log
    rc, log = run(["--progress-reward", "40", "--total-steps", "256"], 120)
    assert rc == 2 and "unrecognized arguments: --progress-reward" in log, log
    # a checkpoint of one (as the earlier version wrote it: the policy and its chain): --eval,
    # the rollout policy and `armenv rollout --policy ppo:CKPT` refuse it with one line
    lay, args = _fake_layout(), _fake_args()
    dim = ppo_reach.feature_dim(lay.obs_dim, lay.action_dim, args.features)
    net = ppo_reach.ActorCritic(dim, 3, args.hidden, 0.0)
    path = str(tmp_path / "cyl.npz")
    ppo_reach.save_checkpoint(path, net, ppo_reach.ObsNormalizer(dim), lay, args, [], 1)
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(bytes(arrays["meta.json"]).decode())
    meta.update(policy="cylindrical", policy_dim=3, chain={"bodies": []})
    arrays["meta.json"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    with open(path, "wb") as f:
        np.savez(f, **arrays)
    with pytest.raises(SystemExit) as e:
        ppo_reach.load_policy(path)
    msg = str(e.value)
    assert path in msg and "removed" in msg and "env-cylindrical" in msg, msg
    assert "\n" not in msg, msg
    with pytest.raises(SystemExit) as e:
        ppo_reach.rollout_policy({"arg": path})
    assert str(e.value) == msg
    rc, log = run(["--eval", path, "--seed", "100"], 120)
    assert rc == 1 and one_error_line(log) == msg, log
    if os.path.exists(os.path.join(BUILD, "bin", "armenv")):
        rc, log = rollout(path, str(tmp_path / "cyl.h5"))
        assert rc != 0 and msg in log and "Traceback" not in log, log
    # an unknown policy name is one line too
    meta["policy"] = "teleport"
    arrays["meta.json"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    with open(path, "wb") as f:
        np.savez(f, **arrays)
    with pytest.raises(SystemExit) as e:
        ppo_reach.load_policy(path)
    assert "unknown policy 'teleport'" in str(e.value) and "\n" not in str(e.value)


def test_bad_checkpoint_is_one_clear_error(tmp_path):
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a checkpoint")
    rc, log = run(["--eval", str(bad), "--seed", "1"], 120)
    assert rc != 0 and "cannot be read" in log and "Traceback" not in log, log
    rc, log = run(["--eval", str(tmp_path / "missing.pt"), "--seed", "1"], 120)
    assert rc != 0 and "no such file" in log and "Traceback" not in log, log


# scripts/agents/scripted_reach.py on the learner's config: 1.00 (ee_delta_cyl) and 0.99
# (ee_delta_pos) over 100 episodes of seed 7; a broken mode, IK or posture term misses most
# (0.64 and 0.68 without the posture term): the least success of 8 episodes taken as working
SCRIPTED_MIN_SUCCESS = 0.75


def test_scripted_reach_reaches_through_the_envs_modes(tmp_path):
    # its own server: the full 250-step episodes of the config (the fixture's are 50 steps)
    if "udpm" not in os.environ.get("LCM_DEFAULT_URL", ""):
        pytest.skip("needs LCM_DEFAULT_URL=udpm://...?ttl=0 inside a private network namespace "
                    "(scripts/tests.d/40-net.sh sets it up)")
    name = "scripted%d" % os.getpid()
    log = open(tmp_path / "serve.log", "w+")
    proc = subprocess.Popen([os.path.join(BUILD, "bin", "armenv"), "serve", "--model",
                             os.path.join(ROOT, "mjcf", "models", "paper_arm5.xml"), "--config",
                             os.path.join(AGENTS, "ppo_reach_env_modes.yaml"), "--controllers",
                             os.path.join(AGENTS, "ppo_reach_controllers.yaml"), "--envs", "8",
                             "--name", name], stdout=log, stderr=subprocess.STDOUT, text=True)
    try:
        env = dict(os.environ)
        if gymnasium_path():
            env["ARMENV_GYMNASIUM_PATH"] = gymnasium_path()
        for mode in ("ee_delta_cyl", "ee_delta_pos"):
            p = subprocess.run([sys.executable, os.path.join(AGENTS, "scripted_reach.py"),
                                "--server", name, "--mode", mode, "--episodes", "8", "--seed",
                                "5"], capture_output=True, text=True, timeout=300, env=env)
            out = p.stdout + p.stderr
            assert p.returncode == 0, out
            m = re.search(r"^success rate (\d\.\d+) over 8 episodes$", out, re.M)
            assert m and float(m.group(1)) >= SCRIPTED_MIN_SUCCESS, (mode, out)
    finally:
        proc.terminate()
        proc.wait(timeout=10)
        log.close()
    assert proc.returncode == 0, open(tmp_path / "serve.log").read()


def _fake_layout(obs_dim=21, action_dim=5):
    from types import SimpleNamespace
    return SimpleNamespace(obs_dim=obs_dim, action_dim=action_dim, chain=None,
                           spec=SimpleNamespace(joint_names=["j%d" % k for k in range(action_dim)]),
                           low=-np.arange(1.0, action_dim + 1), high=np.arange(1.0, action_dim + 1))


def _fake_args(**kw):
    from types import SimpleNamespace
    a = {k: 0.5 for k in ppo_reach.TRAIN_SETTINGS}
    a.update(seed=3, hidden=8, policy="delta", delta_scale=0.25, features="obs", train_envs=4)
    a.update(kw)
    return SimpleNamespace(**a)


def test_checkpoint_round_trip_without_pickle(tmp_path):
    # (issue 29.1) a checkpoint is an .npz of numbers plus JSON: saved and read back equal
    lay, args = _fake_layout(), _fake_args()
    dim = ppo_reach.feature_dim(lay.obs_dim, lay.action_dim, args.features)
    net = ppo_reach.ActorCritic(dim, lay.action_dim, args.hidden, -0.5)
    norm = ppo_reach.ObsNormalizer(dim)
    norm.rms.mean = np.linspace(-1, 1, dim)
    path = str(tmp_path / "c.npz")
    ppo_reach.save_checkpoint(path, net, norm, lay, args, [[0.1, 0.2, 0.3]], 1234)
    net2, norm2, c = ppo_reach.load_policy(path)
    assert c["version"] == ppo_reach.CHECKPOINT_VERSION and c["env_steps"] == 1234
    np.testing.assert_array_equal(norm2.rms.mean, norm.rms.mean)
    np.testing.assert_array_equal(c["action_low"], lay.low)
    np.testing.assert_array_equal(c["train_targets"], [[0.1, 0.2, 0.3]])
    for k, v in net.state_dict().items():
        assert torch.equal(v, net2.state_dict()[k]), k
    # every member of the archive is a plain array: nothing needs the unpickler
    with np.load(path, allow_pickle=False) as z:
        assert all(z[k].dtype != object for k in z.files)


class _Payload:
    """A pickle that runs code on load (its __reduce__ calls exec): what issue 29.1 reproduced."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (exec, ("open(%r, 'w').write('ran')" % self.marker,))


def test_checkpoint_that_runs_code_is_refused_and_never_run(tmp_path):
    import pickle
    marker = str(tmp_path / "ran")
    payloads = {}
    with open(tmp_path / "raw.pkl", "wb") as f:
        pickle.dump(_Payload(marker), f)
    payloads["raw pickle"] = str(tmp_path / "raw.pkl")
    torch.save({"version": 4, "model": _Payload(marker)}, str(tmp_path / "zip.pt"))
    payloads["torch.save zip"] = str(tmp_path / "zip.pt")
    np.savez(str(tmp_path / "obj.npz"), **{"meta.json": np.array([_Payload(marker)],
                                                                  dtype=object)})
    payloads["npz object array"] = str(tmp_path / "obj.npz")
    for what, path in payloads.items():
        with pytest.raises(SystemExit) as e:
            ppo_reach.load_policy(path)
        msg = str(e.value)
        assert path in msg and "\n" not in msg, (what, msg)
        assert not os.path.exists(marker), "%s ran its payload" % what
    # the same through the command line (--eval reads the checkpoint before any server)
    p = subprocess.run(PPO + ["--eval", payloads["torch.save zip"], "--episodes", "1"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode != 0 and "checkpoint" in p.stderr + p.stdout, p.stdout + p.stderr
    assert not os.path.exists(marker)


def test_checkpoint_with_inconsistent_arrays_is_one_line(tmp_path):
    lay, args = _fake_layout(), _fake_args()
    dim = ppo_reach.feature_dim(lay.obs_dim, lay.action_dim, args.features)
    net = ppo_reach.ActorCritic(dim, lay.action_dim, args.hidden, -0.5)
    path = str(tmp_path / "c.npz")
    ppo_reach.save_checkpoint(path, net, ppo_reach.ObsNormalizer(dim), lay, args, [], 1)
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["obs_rms/mean"] = np.zeros(3)
    with open(path, "wb") as f:
        np.savez(f, **arrays)
    with pytest.raises(SystemExit) as e:
        ppo_reach.load_policy(path)
    assert "inconsistent" in str(e.value), str(e.value)
