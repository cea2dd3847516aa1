"""`armenv rollout` datasets read back with h5py the way their users' tools read them.

The readers here are written from the formats' published descriptions, not from our writer:
robomimic's HDF5 layout (data/demo_N with obs/next_obs/actions/rewards/dones/states, the
data attributes total and env_args, mask/<filter key> lists of demo names) and Minari's
dataset standards (a dataset directory with data/main_data.hdf5 holding episode_N groups and
data/metadata.json with the dataset id, totals and serialised spaces). Also: the default
layout, replay through the CLI, shards merged by `armenv rollout merge`, and the progress line.

Run: /usr/bin/python3 -m pytest scripts/tests/test_rollout_datasets.py (ARMENV_BUILD_DIR names
the build, default ./build); ctest runs it as rollout_datasets_py.
"""
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

h5py = pytest.importorskip("h5py", reason="python3-h5py not installed")

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("ARMENV_BUILD_DIR", os.path.join(ROOT, "build"))
ARMENV = os.path.join(BUILD, "bin", "armenv")
MODEL = os.path.join(ROOT, "tests", "testdata", "env_arm5.xml")
GAINS = os.path.join(ROOT, "tests", "testdata", "env_arm5_controllers.yaml")
EPISODES, STEPS = 5, 15
# MuJoCo's joint limits are soft: under random torques qpos was seen 2e-3 rad past the env's
# observation bounds (range + 0.2 rad); the bounds check allows this much more
SOFT_LIMIT_TOLERANCE = 1e-2


def test_armenv_is_built():
    """Every other test runs armenv: without it they fail, and this one says why."""
    assert os.access(ARMENV, os.X_OK), "armenv not built at %s (set ARMENV_BUILD_DIR)" % ARMENV


def rollout(out, *extra, check=True):
    cmd = [ARMENV, "rollout", "--model", MODEL, "--controllers", GAINS, "--task", "reach",
           "--max-episode-steps", str(STEPS), "--episodes", str(EPISODES), "--envs", "2",
           "--seed", "11", "--out", str(out)] + list(extra)
    r = subprocess.run(cmd, capture_output=True, text=True)
    if check:
        assert r.returncode == 0, r.stderr
    return r


# ---------------------------------------------------------------------------------------------
# robomimic, from its documented layout

def robomimic_demos(f):
    """The demo names in robomimic's order: sorted by their integer suffix."""
    return sorted(f["data"].keys(), key=lambda k: int(k.split("_")[1]))


def test_robomimic_layout(tmp_path):
    out = tmp_path / "rm.hdf5"
    rollout(out, "--format", "robomimic")
    with h5py.File(out, "r") as f:
        env_args = json.loads(f["data"].attrs["env_args"])
        assert set(env_args) >= {"env_name", "type", "env_kwargs"}
        assert isinstance(env_args["env_kwargs"], dict)
        demos = robomimic_demos(f)
        assert demos == ["demo_%d" % i for i in range(EPISODES)]
        total = 0
        for name in demos:
            d = f["data"][name]
            n = int(d.attrs["num_samples"])
            total += n
            assert 1 <= n <= STEPS
            assert d["actions"].shape == (n, 5)
            assert d["rewards"].shape == (n,) and d["dones"].shape == (n,)
            assert d["states"].shape[0] == n
            # the episode ends at its last sample, and only there
            assert d["dones"][-1] == 1 and not d["dones"][:-1].any()
            for key in d["obs"]:
                assert d["obs"][key].shape[0] == n and d["next_obs"][key].shape[0] == n
                # next_obs is obs one step on
                np.testing.assert_array_equal(d["next_obs"][key][:-1], d["obs"][key][1:])
            assert {"qpos", "qvel", "ee_pos", "target"} <= set(d["obs"])
            # states hold (time, qpos, qvel): qpos equals the obs key
            np.testing.assert_array_equal(d["states"][:, 1:1 + d["obs"]["qpos"].shape[1]],
                                          d["obs"]["qpos"][:])
        assert int(f["data"].attrs["total"]) == total
        # filter keys: lists of demo names, together every demo once
        masks = {k: [e.decode("utf-8") for e in np.array(f["mask"][k][:])] for k in f["mask"]}
        assert set(masks) == {"train", "valid"}
        assert sorted(masks["train"] + masks["valid"], key=lambda k: int(k[5:])) == demos


# ---------------------------------------------------------------------------------------------
# Minari, from its dataset standards (a small reader of our own)

def minari_space(d):
    """A serialised Gymnasium space (Box or Dict) => a dict with numpy bounds."""
    if d["type"] == "Dict":
        return {"type": "Dict", "subspaces": {k: minari_space(v) for k, v in d["subspaces"].items()}}
    assert d["type"] == "Box"
    shape = tuple(d["shape"])
    return {"type": "Box", "dtype": np.dtype(d["dtype"]), "shape": shape,
            "low": np.asarray(d["low"], dtype=np.float64).reshape(shape),
            "high": np.asarray(d["high"], dtype=np.float64).reshape(shape)}


def space_contains(space, x, tolerance=0.0):
    """Whether every row of x is in the space (bounds widened by tolerance)."""
    if space["type"] == "Dict":
        return all(space_contains(s, x[k], tolerance) for k, s in space["subspaces"].items())
    x = np.asarray(x)
    return (x.shape[1:] == space["shape"] and x.dtype == space["dtype"] and
            bool(np.all(x >= space["low"] - tolerance)) and
            bool(np.all(x <= space["high"] + tolerance)))


class MinariReader:
    """Loads a Minari dataset directory the way its standards describe it."""

    def __init__(self, path):
        self.path = path
        with open(os.path.join(path, "data", "metadata.json")) as f:
            self.metadata = json.load(f)
        self.observation_space = minari_space(json.loads(self.metadata["observation_space"]))
        self.action_space = minari_space(json.loads(self.metadata["action_space"]))
        self.file = h5py.File(os.path.join(path, "data", "main_data.hdf5"), "r")

    def episode_indices(self):
        return sorted(int(k.split("_")[1]) for k in self.file if k.startswith("episode_"))

    def episode(self, i):
        g = self.file["episode_%d" % i]

        def load(node):
            if isinstance(node, h5py.Group):
                return {k: load(node[k]) for k in node}
            return node[()]
        return {"id": int(g.attrs["id"]), "total_steps": int(g.attrs["total_steps"]),
                "seed": int(g.attrs["seed"]), "observations": load(g["observations"]),
                "actions": g["actions"][()], "rewards": g["rewards"][()],
                "terminations": g["terminations"][()], "truncations": g["truncations"][()],
                "infos": load(g["infos"])}


def check_minari(path, images=None):
    ds = MinariReader(str(path))
    md = ds.metadata
    assert md["data_format"] == "hdf5" and md["dataset_id"]
    assert md["total_episodes"] == EPISODES
    assert ds.episode_indices() == list(range(EPISODES))
    steps = 0
    for i in ds.episode_indices():
        e = ds.episode(i)
        t = e["total_steps"]
        steps += t
        assert e["id"] == i
        obs = e["observations"]
        first = obs if not isinstance(obs, dict) else obs["state"]
        assert len(first) == t + 1  # the reset observation and one a step
        assert space_contains(ds.observation_space, obs, SOFT_LIMIT_TOLERANCE)
        assert space_contains(ds.action_space, e["actions"]) and len(e["actions"]) == t
        assert e["terminations"].dtype == np.bool_ and e["truncations"].dtype == np.bool_
        assert e["terminations"][-1] or e["truncations"][-1]
        assert not (e["terminations"][:-1] | e["truncations"][:-1]).any()
        assert all(len(v) == t + 1 for v in e["infos"].values())
        if images:
            assert obs["image"].shape == (t + 1, images[1], images[0], 3)
    assert md["total_steps"] == steps
    json.loads(md["env_spec"])  # a Gymnasium EnvSpec as JSON
    return ds


def test_minari_layout(tmp_path):
    rollout(tmp_path / "ds", "--format", "minari", "--dataset-id", "armenv/reach/random-v0")
    ds = check_minari(tmp_path / "ds")
    assert ds.metadata["dataset_id"] == "armenv/reach/random-v0"
    assert ds.observation_space["type"] == "Box"


# ---------------------------------------------------------------------------------------------
# the default layout, replay, shards, images, progress

def test_default_layout_and_replay(tmp_path):
    a, b = tmp_path / "a.h5", tmp_path / "b.h5"
    rollout(a)
    rollout(b, "--policy", "actions:%s" % a, "--envs", "1")
    with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
        assert fa.attrs["format"] == "armenv"
        for i in range(EPISODES):
            g = "episode_%06d" % i
            # bit for bit: replaying the actions reproduces every observation
            assert np.array_equal(fa[g]["observations"][()], fb[g]["observations"][()])
            assert np.array_equal(fa[g]["actions"][()], fb[g]["actions"][()])


def test_shards_merged_equal_one_process(tmp_path):
    whole = tmp_path / "whole"
    rollout(whole, "--format", "minari")
    shards = []
    for i in range(3):
        shards.append(tmp_path / ("s%d" % i))
        rollout(shards[-1], "--format", "minari", "--shard", "%d/3" % i, "--quiet")
    merged = tmp_path / "merged"
    r = subprocess.run([ARMENV, "rollout", "merge", str(merged)] + [str(s) for s in shards],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    a, b = check_minari(whole), check_minari(merged)
    for i in range(EPISODES):
        ea, eb = a.episode(i), b.episode(i)
        for k in ("observations", "actions", "rewards", "terminations", "truncations"):
            assert np.array_equal(ea[k], eb[k]), (i, k)
    # an incomplete set of shards is refused with one line naming the gap
    r = subprocess.run([ARMENV, "rollout", "merge", str(tmp_path / "bad")] +
                       [str(s) for s in shards[:2]], capture_output=True, text=True)
    assert r.returncode == 1 and "in no shard" in r.stderr


def test_merge_refuses_shards_edited_with_h5py(tmp_path):
    """A shard changed after it was written (a dataset deleted, one action value changed, as
    h5py does it) is refused with one line naming it; OUT is not created."""
    shards = []
    for i in range(2):
        shards.append(tmp_path / ("s%d.h5" % i))
        rollout(shards[-1], "--shard", "%d/2" % i, "--quiet")
    for k, edit in enumerate(("delete", "change")):
        bad = tmp_path / ("bad%d.h5" % k)
        bad.write_bytes(shards[1].read_bytes())
        with h5py.File(bad, "r+") as f:
            if edit == "delete":
                del f["episode_000001/observations"]
            else:
                f["episode_000003/actions"][2, 1] += 1e-3
        out = tmp_path / "merged.h5"
        r = subprocess.run([ARMENV, "rollout", "merge", str(out), str(shards[0]), str(bad)],
                           capture_output=True, text=True)
        assert r.returncode == 1, (edit, r.stderr)
        assert len(r.stderr.splitlines()) == 1 and str(bad) in r.stderr, r.stderr
        assert ("is missing" if edit == "delete" else "does not match its digest") in r.stderr
        assert not out.exists()
        assert not [p for p in os.listdir(tmp_path) if ".tmp." in p]


def test_replay_names_an_unknown_action_mode(tmp_path):
    a = tmp_path / "a.h5"
    rollout(a, "--quiet")
    with h5py.File(a, "r+") as f:
        f.attrs["action_mode"] = "velocity"
    r = rollout(tmp_path / "b.h5", "--policy", "actions:%s" % a, "--quiet", check=False)
    assert r.returncode == 1 and "action_mode 'velocity'" in r.stderr, r.stderr


def test_camera_images_in_minari(tmp_path):
    r = rollout(tmp_path / "cam", "--format", "minari", "--camera", "32x24", check=False)
    if r.returncode != 0 and "EGL" in r.stderr:
        pytest.skip("no EGL rendering here: " + r.stderr.strip())
    assert r.returncode == 0, r.stderr
    ds = check_minari(tmp_path / "cam", images=(32, 24))
    assert ds.observation_space["type"] == "Dict"
    img = ds.file["episode_0/observations/image"]
    assert img.dtype == np.uint8 and img.chunks == (1, 24, 32, 3) and img.compression == "gzip"


def test_progress_and_quiet(tmp_path):
    r = rollout(tmp_path / "p.h5", "--progress-every", "0")
    lines = [l for l in r.stderr.splitlines() if l.startswith("armenv rollout:")]
    assert len(lines) >= 2
    assert "steps/s" in lines[0] and "ETA" in lines[0] and "episodes" in lines[0]
    assert "%d/%d episodes" % (EPISODES, EPISODES) in lines[-1]
    r = rollout(tmp_path / "q.h5", "--quiet")
    assert not [l for l in r.stderr.splitlines() if l.startswith("armenv rollout:")], r.stderr


def test_bad_flags_are_one_line_errors(tmp_path):
    for extra in (["--format", "rlds"], ["--shard", "3/3"], ["--shard", " 1/2"], ["--shard", "+1/2"],
                  ["--shard", ""], ["--shard", "7/10"], ["--out", "/dev/null"], ["--camera", "84"],
                  ["--camera", "2000x10"], ["--compression", "lzf"], ["--policy", "actions:"]):
        r = rollout(tmp_path / "x.h5", *extra, check=False)
        assert r.returncode == 2, (extra, r.stderr)
        assert r.stderr.startswith("armenv rollout:"), r.stderr
    r = rollout(tmp_path / "x.h5", "--policy", "actions:/nonexistent.h5", check=False)
    assert r.returncode == 1 and "nonexistent" in r.stderr
    # a checkpoint policy needs the learner's own loader; its absence is one clear line
    if not os.path.isfile(os.path.join(ROOT, "scripts", "agents", "ppo_reach.py")):
        r = rollout(tmp_path / "x.h5", "--policy", "ppo:%s" % (tmp_path / "c.pt"), check=False)
        assert r.returncode == 1 and "ppo_reach.py is missing" in r.stderr, r.stderr


def test_python_policy_actions_follow_its_rule(tmp_path):
    """damped: every recorded action is -gain * qvel of the observation the policy was sent,
    bit for bit (the float64s cross the pipe unchanged)."""
    out = tmp_path / "d.h5"
    rollout(out, "--policy", "python:%s:damped" % os.path.join(ROOT, "scripts", "agents",
                                                               "rollout_policies.py"),
            "--policy-arg", "1.5", "--quiet")
    with h5py.File(out, "r") as f:
        assert "damped gain 1.5" in f.attrs["policy"]
        fields = {n: (int(o), int(k)) for n, o, k in
                  (x.split(":") for x in f.attrs["observation_fields"].split(","))}
        qvel = slice(fields["qvel"][0], fields["qvel"][0] + fields["qvel"][1])
        for i in range(EPISODES):
            g = f["episode_%06d" % i]
            obs, act = g["observations"][()], g["actions"][()]
            np.testing.assert_array_equal(act, -1.5 * obs[:-1, qvel])


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"]))


# ---------------------------------------------------------------------------------------------
# a scene and a gripper (issue 25 item 6): both layouts carry the objects' fields, the scene's
# config and the gripper's finger

GRIPPER_MODEL = os.path.join(ROOT, "mjcf", "models", "desk_arm6_gripper.xml")
GRIPPER_GAINS = os.path.join(ROOT, "mjcf", "models", "desk_arm6_gripper_controllers.yaml")
SCENE = """max_episode_steps: 6
scene:
  table: {size: [0.3, 0.3], height: 0.2, position: [0, 0.45]}
  objects:
    - {name: cube, shape: box, size: [0.05, 0.05, 0.05], mass: 0.1,
       region: {low: [-0.05, 0.4], high: [0.05, 0.5]}}
"""
OBJECT_FIELDS = {"object_pos": 3, "object_quat": 4, "object_linvel": 3, "object_angvel": 3,
                 "object_rel_pos": 3}


def scene_rollout(tmp_path, fmt, out):
    config = tmp_path / "scene.yaml"
    config.write_text(SCENE)
    cmd = [ARMENV, "rollout", "--model", GRIPPER_MODEL, "--controllers", GRIPPER_GAINS,
           "--config", str(config), "--episodes", "2", "--seed", "3", "--format", fmt,
           "--out", str(out)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_scene_and_gripper_in_robomimic(tmp_path):
    out = tmp_path / "scene.hdf5"
    scene_rollout(tmp_path, "robomimic", out)
    with h5py.File(out, "r") as f:
        config = json.loads(f["data"].attrs["env_args"])["env_kwargs"]["config"]
        assert "scene:" in config and "name: cube" in config
        d = f["data"]["demo_0"]
        n = int(d.attrs["num_samples"])
        for name, size in OBJECT_FIELDS.items():
            assert d["obs"][name].shape == (n, size), name
        # the state is MuJoCo's whole (time, qpos, qvel): the arm's 6 joints, both fingers and
        # the cube's free joint (7 qpos, 6 qvel)
        assert d["states"].shape == (n, 1 + (6 + 2 + 7) + (6 + 2 + 6))
        # the cube's position in the state equals its observed position
        np.testing.assert_array_equal(d["states"][:, 1 + 8:1 + 8 + 3], d["obs"]["object_pos"][:])
        # the joint modes' action has the driven finger last (7 values)
        assert d["actions"].shape == (n, 7)
        qpos = d["obs"]["qpos"][:]
        assert qpos.shape == (n, 15)


def test_scene_and_gripper_in_minari(tmp_path):
    out = tmp_path / "scene_minari"
    scene_rollout(tmp_path, "minari", out)
    with h5py.File(out / "data" / "main_data.hdf5", "r") as f:
        fields = {}
        for entry in f.attrs["observation_fields"].split(","):
            name, offset, size = entry.split(":")
            fields[name] = (int(offset), int(size))
        for name, size in OBJECT_FIELDS.items():
            assert fields[name][1] == size, name
        obs = f["episode_0"]["observations"][:]
        width = max(o + s for o, s in fields.values())
        assert obs.shape[1] == width
    meta = json.loads((out / "data" / "metadata.json").read_text())
    assert "scene:" in json.loads(meta["env_spec"])["kwargs"]["config"]


# the arm's 6 joints come first in qpos and qvel, then the driven finger and the one that follows
# it (the desk arm's MJCF order)
DESK_FINGERS = slice(6, 8)


def test_gripper_as_robomimic_names_it(tmp_path):
    """robomimic's robot0_gripper_qpos / _qvel: the fingers' positions and velocities (the driven
    one, then its mimic), equal to the state's and to the flat observation's that Minari
    writes for the same seed; an arm without a gripper has neither."""
    scene_rollout(tmp_path, "robomimic", tmp_path / "rm.hdf5")
    scene_rollout(tmp_path, "minari", tmp_path / "mi")
    with h5py.File(tmp_path / "rm.hdf5", "r") as f, \
            h5py.File(tmp_path / "mi" / "data" / "main_data.hdf5", "r") as g:
        fields = {}
        for entry in g.attrs["observation_fields"].split(","):
            name, offset, size = entry.split(":")
            fields[name] = (int(offset), int(size))
        nq = fields["qpos"][1]
        for k in range(2):
            d = f["data"]["demo_%d" % k]
            n = int(d.attrs["num_samples"])
            states = d["states"][:]
            nv = states.shape[1] - 1 - nq
            for which, first in (("obs", 0), ("next_obs", 1)):
                qpos = d[which]["robot0_gripper_qpos"][:]
                qvel = d[which]["robot0_gripper_qvel"][:]
                assert qpos.shape == (n, 2) and qvel.shape == (n, 2)
                np.testing.assert_array_equal(qpos, d[which]["qpos"][:, DESK_FINGERS])
                np.testing.assert_array_equal(qvel, d[which]["qvel"][:, DESK_FINGERS])
                # Minari's flat observation holds the same values in its qpos and qvel fields
                obs = g["episode_%d" % k]["observations"][first:first + n]
                np.testing.assert_array_equal(qpos, obs[:, fields["qpos"][0] + DESK_FINGERS.start:
                                                         fields["qpos"][0] + DESK_FINGERS.stop])
                np.testing.assert_array_equal(qvel, obs[:, fields["qvel"][0] + DESK_FINGERS.start:
                                                         fields["qvel"][0] + DESK_FINGERS.stop])
            # and the state's qpos / qvel of the fingers
            np.testing.assert_array_equal(d["obs"]["robot0_gripper_qpos"][:],
                                          states[:, 1 + DESK_FINGERS.start:1 + DESK_FINGERS.stop])
            assert nv >= DESK_FINGERS.stop
    rollout(tmp_path / "plain.hdf5", "--format", "robomimic")
    with h5py.File(tmp_path / "plain.hdf5", "r") as f:
        assert "robot0_gripper_qpos" not in f["data"]["demo_0"]["obs"]


def test_scripted_policy_as_a_rollout_policy(tmp_path):
    """scripts/agents/scripted_rollout.py runs scripted_policy.py's Scripted in a policy process
    (the handshake carries ee_step): its lift episodes act in ee_delta_pos with the gripper's
    value, inside [-1, 1], and succeed as over the wire."""
    out = tmp_path / "lift"
    cmd = [ARMENV, "rollout", "--model", GRIPPER_MODEL, "--task", "lift", "--episodes", "2",
           "--seed", "7", "--format", "minari", "--quiet", "--out", str(out), "--policy",
           "python:%s:scripted" % os.path.join(ROOT, "scripts", "agents", "scripted_rollout.py")]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    with h5py.File(out / "data" / "main_data.hdf5", "r") as f:
        assert f.attrs["action_mode"] == "ee_delta_pos"
        assert "scripted_policy lift" in f.attrs["policy"]
        for k in range(2):
            e = f["episode_%d" % k]
            a = e["actions"][:]
            assert a.shape[1] == 4 and np.all(np.abs(a) <= 1)
            assert e["infos/success"][-1], "episode %d of seed 7 did not lift its cube" % k


# a red pixel of the goal's sphere (the desk arm, its table and cube have none)
RED_MIN, OTHER_MAX = 150, 60
# the push goal's sphere (0.05 m at 320x240 in the reach view) covers about 180 pixels
MIN_GOAL_PIXELS = 50


def test_video_draws_the_goal(tmp_path):
    """`--video` draws the task's goal as the camera images do: every frame of a push episode
    on the desk arm holds the red sphere."""
    if not shutil.which("ffmpeg"):
        pytest.skip("ffmpeg not installed")
    gif = tmp_path / "push.gif"
    cmd = [ARMENV, "rollout", "--model", GRIPPER_MODEL, "--task", "push", "--episodes", "1",
           "--seed", "7", "--policy", "zero", "--max-episode-steps", "5", "--quiet",
           "--out", str(tmp_path / "p.h5"), "--video", str(gif), "--video-width", "320",
           "--video-height", "240"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0 and "EGL" in r.stderr:
        pytest.skip("no headless rendering here: " + r.stderr.strip())
    assert r.returncode == 0, r.stderr
    raw = subprocess.run(["ffmpeg", "-loglevel", "error", "-i", str(gif), "-f", "rawvideo",
                          "-pix_fmt", "rgb24", "-"], capture_output=True, check=True).stdout
    frames = np.frombuffer(raw, np.uint8).reshape(-1, 240, 320, 3).astype(int)
    assert len(frames) == 6  # the reset and 5 steps, at the control rate
    red = ((frames[..., 0] > RED_MIN) & (frames[..., 1] < OTHER_MAX) &
           (frames[..., 2] < OTHER_MAX)).reshape(len(frames), -1).sum(axis=1)
    assert (red >= MIN_GOAL_PIXELS).all(), red
