"""Gymnasium's own checkers against the client and a real `armenv serve` (started here, over
LCM_DEFAULT_URL; scripts/tests.d/40-net.sh runs this inside a private network namespace).

Gymnasium is found by conftest.py ($ARMENV_GYMNASIUM_PATH, ../shared/peers/python, or
installed); every test here skips, saying why, when it is not. Properties checked: check_env on
the bare env and through gymnasium.make, the passive checker over random episodes, a
VectorArmEnv equal to a SyncVectorEnv of single envs (NEXT_STEP and SAME_STEP, int and list
seeds), Gymnasium's wrappers, the registered ids and their kwargs, the normalized mode's mapping.
"""
import os
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT
from gym_checks import NO_SPEC, assert_same, gym_warnings

try:
    import gymnasium
    from gymnasium.utils.env_checker import check_env
    from gymnasium.utils import passive_env_checker
except ImportError:
    pytest.skip("Gymnasium not found (set ARMENV_GYMNASIUM_PATH or put it in "
                "../shared/peers/python; see ../shared/peers/README.md)", allow_module_level=True)

import armenv_client  # noqa: E402
from armenv_client import ArmEnv, AutoresetMode, Client, Lcm, VectorArmEnv  # noqa: E402

BUILD = os.environ.get("ARMENV_BUILD_DIR", os.path.join(ROOT, "build"))
SERVER = "gym%d" % os.getpid()          # reach, a camera, 8 envs
TRACK_SERVER = "gymtrack%d" % os.getpid()  # track, no camera
NUM_ENVS = 8
MAX_STEPS = 20
# the one warning the client cannot avoid: qpos of a continuous joint and qvel are unbounded
# Gymnasium's own notice when an id has a newer version: armenv/Reach-v1 (reach's goal env, a
# Dict observation) exists beside the flat armenv/Reach-v0, which stays as it was
NEWER_VERSION = "armenv/Reach-v0 is out of date. You should consider upgrading to version `v1`"
# check_env's advice for a physical (not normalized) action space
NOT_NORMALIZED = "For Box action spaces, we recommend using a symmetric and normalized"


def model_path():
    """The committed paper arm (never a stand-in: a missing file fails the test that loads it)."""
    return os.path.join(ROOT, "mjcf", "models", "paper_arm5.xml")


def start(name, extra):
    proc = subprocess.Popen([os.path.join(BUILD, "bin", "armenv"), "serve", "--model",
                             model_path(), "--max-episode-steps", str(MAX_STEPS), "--name",
                             name] + extra, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    return proc


def stop(proc):
    proc.terminate()
    out, err = proc.communicate(timeout=10)
    assert proc.returncode == 0, err


@pytest.fixture(scope="module")
def lcm(tmp_path_factory):
    if "udpm" not in os.environ.get("LCM_DEFAULT_URL", ""):
        pytest.skip("needs LCM_DEFAULT_URL=udpm://...?ttl=0 inside a private network namespace "
                    "(scripts/tests.d/40-net.sh sets it up)")
    track = tmp_path_factory.mktemp("track") / "track.yaml"
    track.write_text("task:\n  kind: track\n  steps:\n"
                     "    - {time: 0.1, q: [0.3, 0.2, 0, 0.3, 0]}\n")
    procs = [start(SERVER, ["--envs", str(NUM_ENVS), "--task", "reach", "--camera-size", "32x24"]),
             start(TRACK_SERVER, ["--envs", "2", "--config", str(track)])]
    lcm = Lcm()
    try:
        for name, proc in zip((SERVER, TRACK_SERVER), procs):
            c = Client(lcm, name, timeout_ms=200, attempts=50)
            try:
                c.spec()  # waits (bounded by the attempts) until the server answers
            except Exception:
                if proc.poll() is not None:
                    raise RuntimeError("armenv serve %s exited: %s" % (name, proc.stderr.read()))
                raise
            c.close()
    except BaseException:
        for p in procs:
            p.kill()
            p.communicate(timeout=10)
        raise
    yield lcm
    lcm.close()
    for p in procs:
        stop(p)



def test_classes_are_gymnasiums(lcm):
    assert armenv_client.HAVE_GYMNASIUM
    env = ArmEnv(SERVER, lcm=lcm)
    assert isinstance(env, gymnasium.Env)
    assert isinstance(env.action_space, gymnasium.spaces.Box)
    assert isinstance(env.observation_space, gymnasium.spaces.Box)
    # the default mode is the learner's: [-1, 1] per joint, finite everywhere
    assert env.mode_name == "normalized_position"
    np.testing.assert_array_equal(env.action_space.low, -1.0)
    np.testing.assert_array_equal(env.action_space.high, 1.0)
    assert env.spec is None and env.server_spec.server_name == SERVER
    assert env.metadata["render_modes"] == ["rgb_array"]
    assert env.metadata["render_fps"] == pytest.approx(1.0 / env.server_spec.control_timestep)
    # every mode's bounds are finite, the continuous joint's too
    for name, (_, low, high) in env.server_spec.modes.items():
        assert np.all(np.isfinite(low)) and np.all(np.isfinite(high)) and np.all(low < high), name
    env.close()
    env.close()  # a second close is allowed
    vec = VectorArmEnv(SERVER, lcm=lcm, num_envs=2)
    assert isinstance(vec, gymnasium.vector.VectorEnv)
    assert vec.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    vec.close()


def test_check_env_on_the_bare_env(lcm):
    env = ArmEnv(SERVER, env_id=1, lcm=lcm)
    gym_warnings(lambda: check_env(env), allowed=(NO_SPEC,))
    env.close()
    # the torque and position modes pass too; their only extra remark is Gymnasium's advice
    # to use a normalized action space (which normalized_* is)
    for mode in ("position", "torque", "normalized_torque"):
        env = ArmEnv(SERVER, env_id=1, lcm=lcm, mode=mode)
        allowed = (NO_SPEC,) if mode.startswith("normalized") else (NO_SPEC, NOT_NORMALIZED)
        gym_warnings(lambda: check_env(env), allowed=allowed)
        env.close()


def test_check_env_through_make(lcm):
    env = gym_warnings(lambda: gymnasium.make("armenv/Reach-v0", server=SERVER, env_id=2),
                       allowed=(NEWER_VERSION,))
    assert env.unwrapped.spec.id == "armenv/Reach-v0"
    # check_env makes the render-mode and close variants itself through the spec
    gym_warnings(lambda: check_env(env.unwrapped), allowed=(NEWER_VERSION,))
    env.close()
    # the module:id form imports the registration
    env = gym_warnings(lambda: gymnasium.make("armenv_client:armenv/Reach-v0", server=SERVER,
                                              env_id=3, render_mode="rgb_array"),
                       allowed=(NEWER_VERSION,))
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (24, 32, 3) and frame.dtype == np.uint8
    env.close()


def test_passive_checker_over_random_episodes(lcm):
    env = gymnasium.make("armenv/Reach-v0", server=SERVER, env_id=4)
    base = env.unwrapped
    env.action_space.seed(5)

    def episodes():
        passive_env_checker.env_reset_passive_checker(base, seed=5)
        ends = 0
        for _ in range(3 * MAX_STEPS + 5):
            a = env.action_space.sample()
            obs, reward, terminated, truncated, info = \
                passive_env_checker.env_step_passive_checker(base, a)
            assert base.observation_space.contains(obs)
            if terminated or truncated:
                ends += 1
                passive_env_checker.env_reset_passive_checker(base)
        return ends
    assert gym_warnings(episodes) >= 3
    env.close()


def test_seeded_then_unseeded_resets_are_reproducible(lcm):
    env = gymnasium.make("armenv/Reach-v0", server=SERVER, env_id=5)
    other = gymnasium.make("armenv/Reach-v0", server=SERVER, env_id=6)

    def run(e):
        out = [e.reset(seed=42)[0]]
        for _ in range(3):
            out.append(e.reset()[0])
        return np.array(out)
    first = run(env)
    np.testing.assert_array_equal(first, run(env))
    np.testing.assert_array_equal(first, run(other))  # the env id does not matter
    target = env.unwrapped.server_spec.field(first, "target")
    assert len({tuple(t) for t in target}) == 4  # every episode has its own target
    env.close()
    other.close()


def vector_pair(lcm, autoreset_mode):
    """=> (VectorArmEnv over envs 0-3, SyncVectorEnv of ArmEnvs over envs 4-7)."""
    vec = VectorArmEnv(SERVER, lcm=lcm, env_ids=[0, 1, 2, 3], autoreset_mode=autoreset_mode)
    sync = gymnasium.vector.SyncVectorEnv(
        [lambda k=k: ArmEnv(SERVER, env_id=4 + k, lcm=lcm) for k in range(4)],
        autoreset_mode=autoreset_mode)
    return vec, sync


@pytest.mark.parametrize("autoreset_mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_vector_env_equals_sync_vector_env(lcm, autoreset_mode):
    vec, sync = vector_pair(lcm, autoreset_mode)
    assert vec.metadata["autoreset_mode"] == autoreset_mode
    rng = np.random.default_rng(0)
    ends = finals = 0
    for seed in (7, [3, None, 11, None]):
        obs_v, info_v = vec.reset(seed=seed)
        obs_s, info_s = sync.reset(seed=seed)
        assert_same(obs_v, obs_s, "reset obs")
        assert_same(info_v, info_s, "reset info")
        for k in range(2 * MAX_STEPS + 3):
            a = rng.uniform(-1.3, 1.3, size=vec.action_space.shape)  # some clipped
            rv, rs = vec.step(a), sync.step(a)
            for name, x, y in zip(("obs", "reward", "terminated", "truncated", "info"), rv, rs):
                assert_same(x, y, "step %d %s" % (k, name))
            ends += int(np.sum(rv[2] | rv[3]))
            finals += int(np.sum(rv[4].get("_final_obs", 0)))
    assert ends >= 8  # every env ended at least twice, so autoresets were compared
    assert finals == (ends if autoreset_mode == AutoresetMode.SAME_STEP else 0)
    vec.close()
    sync.close()


def test_int_seed_gives_env_k_the_seed_plus_k(lcm):
    vec = VectorArmEnv(SERVER, lcm=lcm, env_ids=[0, 1, 2])
    single = ArmEnv(SERVER, env_id=7, lcm=lcm)
    obs, _ = vec.reset(seed=100)
    for k in range(3):
        np.testing.assert_array_equal(obs[k], single.reset(seed=100 + k)[0])
    # reset_mask resets only the masked envs
    before = vec.step(np.zeros(vec.action_space.shape))[0]
    obs, _ = vec.reset(options={"reset_mask": np.array([False, True, False])})
    np.testing.assert_array_equal(obs[[0, 2]], before[[0, 2]])
    assert obs[1][-1] == 0  # episode_step of the reset env
    vec.close()
    single.close()


def test_wrappers_record_statistics_and_normalize(lcm):
    env = gymnasium.wrappers.NormalizeObservation(gymnasium.wrappers.RecordEpisodeStatistics(
        gymnasium.make("armenv/Reach-v0", server=SERVER, env_id=3)))
    env.reset(seed=9)
    env.action_space.seed(9)
    total, length, stats = 0.0, 0, []
    while len(stats) < 2:
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert np.all(np.isfinite(obs))
        total += reward
        length += 1
        if terminated or truncated:
            stats.append((info["episode"]["r"], info["episode"]["l"], total, length))
            total, length = 0.0, 0
            env.reset()
    for r, l, total, length in stats:
        assert l == length <= MAX_STEPS
        assert r == pytest.approx(total, rel=1e-6)
    env.close()
    # the vector versions on the vector env, as a PPO would use them
    vec = gymnasium.wrappers.vector.NormalizeObservation(
        gymnasium.wrappers.vector.RecordEpisodeStatistics(
            VectorArmEnv(SERVER, lcm=lcm, env_ids=[4, 5])))
    vec.reset(seed=1)
    episodes = 0
    for _ in range(MAX_STEPS + 2):
        obs, reward, terminated, truncated, info = vec.step(vec.action_space.sample())
        assert np.all(np.isfinite(obs))
        if "episode" in info:
            episodes += int(info["_episode"].sum())
            assert np.all(info["episode"]["l"][info["_episode"]] == MAX_STEPS)
    assert episodes == 2
    vec.close()


def test_registered_ids_and_their_kwargs(lcm):
    env = gymnasium.make("armenv/Track-v0", server=TRACK_SERVER, mode="position")
    assert env.unwrapped.server_spec.task == "track" and env.unwrapped.mode_name == "position"
    assert env.unwrapped.metadata["render_modes"] == []  # no camera
    gym_warnings(lambda: check_env(env.unwrapped), allowed=(NOT_NORMALIZED,))
    env.close()
    with pytest.raises(ValueError, match="track"):
        gymnasium.make("armenv/Reach-v0", server=TRACK_SERVER)
    with pytest.raises(ValueError, match="no camera"):
        gymnasium.make("armenv/Track-v0", server=TRACK_SERVER, render_mode="rgb_array")
    with pytest.raises(ValueError, match="no 'torqu' mode"):
        gymnasium.make("armenv/Track-v0", server=TRACK_SERVER, mode="torqu")
    vec = gymnasium.make_vec("armenv/Reach-v0", num_envs=3, vectorization_mode="vector_entry_point",
                             server=SERVER, autoreset_mode=AutoresetMode.SAME_STEP)
    assert isinstance(vec, VectorArmEnv) and vec.num_envs == 3
    assert vec.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    obs, _ = vec.reset(seed=0)
    assert obs.shape == (3, vec.server_spec.obs_dim)
    vec.close()


def test_normalized_mode_is_the_mapped_position_mode(lcm):
    norm = ArmEnv(SERVER, env_id=0, lcm=lcm, mode="normalized_position")
    pos = ArmEnv(SERVER, env_id=1, lcm=lcm, mode="position")
    low, high = pos.action_space.low, pos.action_space.high
    norm.reset(seed=4)
    pos.reset(seed=4)
    rng = np.random.default_rng(4)
    for k in range(MAX_STEPS - 1):
        a = rng.uniform(-1, 1, size=norm.action_space.shape)
        rn = norm.step(a)
        rp = pos.step(low + 0.5 * (a + 1.0) * (high - low))
        np.testing.assert_array_equal(rn[0], rp[0])
        assert rn[1] == rp[1] and not rn[4]["action_clipped"]
    # out of range: clipped to the bound and reported
    a = np.zeros(norm.action_space.shape)
    a[0] = 1.5
    assert norm.step(a)[4]["action_clipped"]
    norm.close()
    pos.close()


def test_without_gymnasium_the_same_api_runs(lcm):
    # a fresh interpreter where `import gymnasium` fails: the client's own spaces, same seeding
    code = r"""
import sys
sys.modules["gymnasium"] = None
sys.path.insert(0, %r)
import numpy as np
import armenv_client
from armenv_client import ArmEnv, VectorArmEnv, Box
assert not armenv_client.HAVE_GYMNASIUM
env = ArmEnv(%r, env_id=2)
assert isinstance(env.action_space, Box)
first = [env.reset(seed=42)[0], env.reset()[0]]
again = [env.reset(seed=42)[0], env.reset()[0]]
np.testing.assert_array_equal(first, again)
obs, r, term, trunc, info = env.step(env.action_space.sample())
assert env.observation_space.contains(obs) and set(info) >= {"diverged", "episode_step"}
vec = VectorArmEnv(%r, env_ids=[0, 1])
o, _ = vec.reset(seed=41)
np.testing.assert_array_equal(o[1], first[0])
o, r, term, trunc, info = vec.step(np.zeros(vec.action_space.shape))
assert info["_diverged"].all() and info["episode_step"].tolist() == [1, 1]
print("ok")
""" % (os.path.join(ROOT, "scripts"), SERVER, SERVER)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr


def test_cartesian_modes_pass_check_env_and_have_their_own_lengths(lcm):
    # (issue 24) the env's own Cartesian modes: three values in [-1, 1], Gymnasium's checker
    # finds nothing to remark (not even the normalisation advice), through make and make_vec
    for mode in ("ee_delta_pos", "ee_pos", "ee_delta_cyl", "osc_pos"):
        env = ArmEnv(SERVER, env_id=1, lcm=lcm, mode=mode)
        assert env.action_space.shape == (3,), mode
        assert np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)
        assert env.server_spec.mode_dims[mode] == 3
        gym_warnings(lambda: check_env(env), allowed=(NO_SPEC,))
        env.close()
    # a pose mode on the five-joint arm is not offered: the error names the mode and the list
    with pytest.raises(ValueError, match="no 'ee_delta_pose' mode"):
        ArmEnv(SERVER, env_id=1, lcm=lcm, mode="ee_delta_pose")
    vec = gymnasium.make_vec("armenv/Reach-v0", num_envs=2, vectorization_mode="vector_entry_point",
                             server=SERVER, mode="ee_delta_pos")
    assert vec.action_space.shape == (2, 3)
    obs, _ = vec.reset(seed=5)
    spec = vec.unwrapped.server_spec
    before = spec.field(obs, "ee_pos").copy()
    # a move of +z at full scale: the tool goes up (the goal is ee_step above it; from the
    # stretched-out reset pose the shoulder lifts the whole arm, so slowly: 4.8 mm in 3 steps
    # with the IK's posture term, which also turns the arm in its null space) and not sideways
    for _ in range(3):
        obs, reward, term, trunc, info = vec.step(np.tile([0.0, 0.0, 1.0], (2, 1)))
    assert np.all(np.isfinite(obs)) and np.all(np.isfinite(reward))
    moved = spec.field(obs, "ee_pos") - before
    assert np.all(moved[:, 2] > 0.002) and np.all(np.abs(moved[:, 1]) < 0.002), moved
    # wrong lengths are refused before anything is sent
    with pytest.raises(Exception):
        vec.step(np.zeros((2, 5)))
    vec.close()
