"""pytest for the Python client against a real `armenv serve` (started by the test, over the
LCM URL in LCM_DEFAULT_URL; scripts/tests.d/40-net.sh runs this inside a private network
namespace with udpm ttl=0)."""
import os
import subprocess
import sys
import time
import warnings

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from armenv_client import ArmEnv, Client, Lcm, RequestError, VectorArmEnv  # noqa: E402
from armenv_client import derive_env_seed  # noqa: E402
import lcm_msgs as msgs  # noqa: E402 (the lcm-gen classes, to forge a server)
from armenv_client.client import ProtocolError, TimeoutError_  # noqa: E402
from armenv_client.client import MODE_TORQUE, load_auth_key  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("ARMENV_BUILD_DIR", os.path.join(ROOT, "build"))
SERVER = "pytest%d" % os.getpid()
NUM_ENVS = 4
IMAGE_W, IMAGE_H = 48, 32


def model_path():
    """The committed paper arm (never a stand-in: a missing file fails the test that loads it)."""
    return os.path.join(ROOT, "mjcf", "models", "paper_arm5.xml")


@pytest.fixture(scope="module")
def server():
    if "udpm" not in os.environ.get("LCM_DEFAULT_URL", ""):
        pytest.skip("needs LCM_DEFAULT_URL=udpm://...?ttl=0 inside a private network namespace "
                    "(scripts/tests.d/40-net.sh sets it up)")
    proc = subprocess.Popen([os.path.join(BUILD, "bin", "armenv"), "serve", "--model",
                             model_path(), "--envs", str(NUM_ENVS), "--task", "reach",
                             "--max-episode-steps", "20", "--name", SERVER,
                             "--camera-size", "%dx%d" % (IMAGE_W, IMAGE_H)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        lcm = Lcm()
        client = Client(lcm, SERVER, timeout_ms=200, attempts=50)
        client.spec()  # waits (bounded by the attempts) until the server answers
    except BaseException:
        proc.kill()  # the server never outlives a failed start
        proc.communicate(timeout=10)
        raise
    yield lcm
    client.close()
    proc.terminate()
    out, err = proc.communicate(timeout=10)
    assert proc.returncode == 0, err
    assert "stopped; requests=" in out


def test_spec_and_spaces(server):
    env = ArmEnv(SERVER, lcm=server, mode="torque")
    spec = env.server_spec
    assert spec.protocol_version == 6
    assert spec.image_shape == (IMAGE_H, IMAGE_W, 3)
    assert spec.camera == "reach"
    assert spec.num_envs == NUM_ENVS
    assert env.action_space.shape == (spec.action_dim,)
    assert env.observation_space.shape == (spec.obs_dim,)
    assert "qpos" in spec.obs_fields and "target" in spec.obs_fields
    # the joint modes (one value per joint) and the Cartesian ones the five-joint arm can serve
    # (no 6-value pose modes), each with its own length
    assert set(spec.modes) == {"torque", "position", "normalized_torque", "normalized_position",
                               "ee_delta_pos", "ee_pos", "ee_delta_cyl", "osc_pos"}
    assert spec.mode_dims["torque"] == spec.action_dim and spec.mode_dims["ee_pos"] == 3
    assert spec.ee_step > 0 and np.all(spec.workspace_low < spec.workspace_high)
    env.close()


def test_gymnasium_api_and_bounds(server):
    env = ArmEnv(SERVER, env_id=1, lcm=server, mode="torque")
    obs, info = env.reset(seed=3)
    assert obs.shape == env.observation_space.shape
    ends = 0
    for _ in range(45):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert np.all(np.isfinite(obs)) and np.isfinite(reward)
        assert env.observation_space.contains(obs)
        ends += terminated or truncated
        if terminated or truncated:
            env.reset()
    assert ends >= 2  # max_episode_steps 20: truncated twice, reset in between
    env.close()


def test_same_seed_same_trajectory(server):
    env = ArmEnv(SERVER, env_id=2, lcm=server, mode="torque")
    runs = []
    for _ in range(2):
        obs, _ = env.reset(seed=11)
        traj = [obs]
        for k in range(5):
            traj.append(env.step(np.full(env.server_spec.action_dim, 0.1 * k))[0])
        runs.append(np.array(traj))
    np.testing.assert_array_equal(runs[0], runs[1])
    env.close()


def test_vector_env_and_autoreset(server):
    venv = VectorArmEnv(SERVER, lcm=server, mode="torque")
    obs, info = venv.reset(seed=1)
    assert obs.shape == (NUM_ENVS, venv.server_spec.obs_dim)
    autoresets = 0
    ended = np.zeros(NUM_ENVS, dtype=bool)
    for _ in range(25):
        obs, reward, terminated, truncated, info = venv.step(venv.action_space.sample())
        assert reward.shape == (NUM_ENVS,)
        # NEXT_STEP: the step after an end is the next episode's first (reward 0, no info)
        autoresets += int(ended.sum())
        has_step_info = info.get("_episode_step", np.zeros(NUM_ENVS, dtype=bool))
        assert np.all(reward[ended] == 0) and not np.any(has_step_info[ended])
        assert np.all(obs[ended, -1] == 0)  # episode_step of the first observation
        ended = terminated | truncated
    assert autoresets == NUM_ENVS  # step 21 of each env is its autoreset
    np.testing.assert_array_equal(venv.observe(), obs)
    venv.close()


def test_errors_come_back_and_server_survives(server):
    client = Client(server, SERVER)
    client.reset([0])
    with pytest.raises(RequestError) as e:
        client.step([0], np.full((1, 99), 0.0), MODE_TORQUE)
    assert "INVALID_ARGUMENT" in str(e.value)
    with pytest.raises(RequestError) as e:
        client.observe([NUM_ENVS + 5])
    assert "NOT_FOUND" in str(e.value)
    with pytest.raises(RequestError):
        client.step([0], np.array([[np.nan] * client.spec().action_dim]), MODE_TORQUE)
    # garbage on the step channel is dropped and counted
    before = client.status().dropped
    for n in range(20):
        server.publish("ARMENV/%s/STEP" % SERVER, bytes(range(n)))
    time.sleep(0.2)
    assert client.status().dropped - before == 20
    assert client.step([0], np.zeros((1, client.spec().action_dim)), MODE_TORQUE) is not None
    client.close()


def test_camera_images_follow_the_env(server):
    env = ArmEnv(SERVER, env_id=2, lcm=server, mode="position", render_mode="rgb_array")
    env.reset(seed=5)
    first = env.render()
    assert first.shape == (IMAGE_H, IMAGE_W, 3) and first.dtype == np.uint8
    assert first.std() > 0  # not a uniform image
    assert np.array_equal(env.render(), first)  # rendering steps nothing
    target = np.zeros(env.server_spec.action_dim)
    target[1] = 1.0
    for _ in range(10):
        env.step(target)
    moved = env.render()
    assert np.count_nonzero(np.any(moved != first, axis=2)) > 0.002 * IMAGE_W * IMAGE_H
    vec = VectorArmEnv(SERVER, lcm=server, env_ids=[2, 3])
    assert vec.images().shape == (2, IMAGE_H, IMAGE_W, 3)
    with pytest.raises(RequestError):
        vec.client.image(NUM_ENVS)  # unknown env: an error reply
    assert np.array_equal(vec.images()[0], moved)  # and the server goes on
    vec.close()
    env.close()
    with pytest.raises(ValueError):
        ArmEnv(SERVER, lcm=server, render_mode="human")


def test_vector_env_equals_armenv_rollout(server, tmp_path):
    # the same seed gives the same episodes as `armenv rollout` (C++ Batch): env k is reset with
    # derive_env_seed(seed, k) = seed + k, and zero torques are rollout's --policy zero
    seed, n = 12, 3
    out = tmp_path / "zero.h5"
    subprocess.run([os.path.join(BUILD, "bin", "armenv"), "rollout", "--model", model_path(),
                    "--task", "reach", "--max-episode-steps", "20", "--policy", "zero",
                    "--episodes", str(n), "--seed", str(seed), "--out", str(out)],
                   check=True, capture_output=True, timeout=120)
    h5py = pytest.importorskip("h5py")
    venv = VectorArmEnv(SERVER, lcm=server, mode="torque", env_ids=[0, 1, 2])
    traj = [venv.reset(seed=seed)[0]]
    for _ in range(20):
        traj.append(venv.step(np.zeros(venv.action_space.shape))[0])
    traj = np.array(traj)
    with h5py.File(out, "r") as f:
        for k in range(n):
            g = f["episode_%06d" % k]
            assert int(g.attrs["seed"]) == derive_env_seed(seed, k)
            rows = g["observations"][()]
            np.testing.assert_array_equal(traj[:len(rows), k], rows)
    venv.close()


def test_reset_options_are_checked_before_acting(server):
    client = Client(server, SERVER)
    spec = client.spec()
    client.reset([1], seeds=[3])
    before = client.observe([1]).observation
    joint = "q_" + spec.joint_names[0]
    low, high = spec.reset_option_ranges[joint]
    for bad in ({joint: 100.0}, {joint: 1e308},
                {"target_x": 1e200, "target_y": 1e200, "target_z": 1e200}):
        with pytest.raises(RequestError) as e:
            client.reset([1], options=bad)
        assert "INVALID_ARGUMENT" in str(e.value)
        np.testing.assert_array_equal(client.observe([1]).observation, before)
    b = client.reset([1], options={joint: 0.5 * (low + high)})
    assert abs(b.observation[0, 0] - 0.5 * (low + high)) < 1e-12
    client.close()


def test_forged_replies_raise_a_protocol_error(server):
    """A peer that answers first (here: the only one answering under the name "forger") with
    an OK reply of zero envs, or a NaN observation: a ProtocolError, never a crash."""
    real_spec = Client(server, SERVER).spec()
    real = real_spec.raw  # the spec reply's header fields and document
    forge = {"kind": "zero envs"}

    def on_spec(channel, data):
        r = msgs.spec_request_t.decode(data)
        s = msgs.spec_reply_t()
        for k, v in vars(real).items():
            setattr(s, k, v)
        s.status, s.message = 0, ""
        s.client_id, s.request_id, s.server_name = r.client_id, r.request_id, "forger"
        server.publish("ARMENV/forger/SPEC_REPLY", s.encode())

    def on_reset(channel, data):
        r = msgs.reset_request_t.decode(data)
        m = msgs.batch_reply_t()
        m.client_id, m.request_id = r.client_id, r.request_id
        m.kind, m.status = msgs.batch_reply_t.KIND_RESET, 0
        m.incarnation_id, m.spec_hash = real.incarnation_id, real.spec_hash
        m.obs_dim = real_spec.obs_dim
        n = 0 if forge["kind"] == "zero envs" else r.num_envs
        m.num_envs, m.env_ids = n, list(r.env_ids)[:n]
        m.observation = [[float("nan")] * real_spec.obs_dim for _ in range(n)]
        m.reward, m.discount, m.episode_step = [0.0] * n, [1.0] * n, [0] * n
        m.action_clipped, m.success = [0] * n, [0] * n
        m.terminated, m.truncated, m.diverged, m.step_type = [0] * n, [0] * n, [0] * n, [0] * n
        server.publish("ARMENV/forger/REPLY", m.encode())
    tokens = [server.subscribe("ARMENV/forger/SPEC_REQUEST", on_spec),
              server.subscribe("ARMENV/forger/RESET", on_reset)]
    try:
        for kind in ("zero envs", "NaN observation"):
            forge["kind"] = kind
            client = Client(server, "forger", timeout_ms=500, attempts=4)
            with pytest.raises(ProtocolError) as e:
                client.reset([0, 1])
            assert "protocol error from server 'forger'" in str(e.value), kind
            client.close()
    finally:
        for t in tokens:
            server.unsubscribe(t)


def test_auth_key(server, tmp_path):
    """A server with --auth-key-file answers clients with the key (Python's hmac) and drops,
    and counts, the others."""
    key_file = tmp_path / "key"
    key_file.write_bytes(b"correct horse battery staple\n")
    key_file.chmod(0o600)
    name = SERVER + "k"
    proc = subprocess.Popen([os.path.join(BUILD, "bin", "armenv"), "serve", "--model",
                             model_path(), "--envs", "2", "--name", name, "--auth-key-file",
                             str(key_file)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        keyed = Client(server, name, timeout_ms=200, attempts=50, auth_key_file=str(key_file))
        keyed.reset([0, 1], seeds=[1, 2])
        keyed.step([0, 1], np.zeros((2, keyed.spec().action_dim)), MODE_TORQUE)
        # without the key, or with another, the client says the server may require one
        plain = Client(server, name, timeout_ms=100, attempts=3)
        with pytest.raises(TimeoutError_, match="it may require a key"):
            plain.spec()
        wrong = Client(server, name, timeout_ms=100, attempts=2, auth_key=b"x" * 32)
        with pytest.raises(TimeoutError_, match="it may require another key"):
            wrong.spec()
        st = keyed.status()
        assert st.unauthenticated == 5 and st.env_steps == 2, st.unauthenticated
        for c in (keyed, plain, wrong):
            c.close()
        # Gymnasium's envs take the key too (issue 29: a keyed server was unusable from them)
        env = ArmEnv(name, lcm=server, mode="torque", auth_key_file=str(key_file))
        obs, _ = env.reset(seed=3)
        obs, _, _, _, info = env.step(np.zeros(env.action_space.shape))
        assert obs.shape == env.observation_space.shape
        env.close()
        venv = VectorArmEnv(name, lcm=server, mode="torque", auth_key=key_file.read_bytes().strip())
        venv.reset(seed=3)
        venv.step(np.zeros(venv.action_space.shape))
        venv.close()
        with pytest.raises(TimeoutError_, match="it may require a key"):
            ArmEnv(name, lcm=server, timeout_ms=100, attempts=2)
        st = Client(server, name, auth_key_file=str(key_file)).status()
        assert st.env_steps == 2 + 1 + 2 and st.env_resets == 2 + 1 + 2, (st.env_steps,
                                                                          st.env_resets)
    finally:
        proc.terminate()
        out, err = proc.communicate(timeout=10)
    assert proc.returncode == 0, err
    assert "unauthenticated=7" in out, out


def test_a_replayed_heartbeat_stops_no_keyed_server(server, tmp_path):
    """Issue 29: a keyed server's signed heartbeat, recorded from an earlier run and replayed,
    made the restarted server exit ("another server announces the name"), while it listened and
    after it served. Now it ignores the recording and serves on."""
    key_file = tmp_path / "key"
    key_file.write_bytes(b"correct horse battery staple\n")
    key_file.chmod(0o600)
    name = SERVER + "r"

    def serve():
        return subprocess.Popen([os.path.join(BUILD, "bin", "armenv"), "serve", "--model",
                                 model_path(), "--envs", "1", "--name", name, "--listen", "1",
                                 "--auth-key-file", str(key_file)], stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
    recorded = []
    token = server.subscribe("ARMENV_ANNOUNCE", lambda c, d: recorded.append(d)
                             if msgs.announce_t.decode(d).server_name == name else None)
    earlier = serve()
    try:
        for _ in range(200):  # bounded: the first heartbeat comes after the 1 s of listening
            server.handle_timeout(50)
            if recorded:
                break
    finally:
        server.unsubscribe(token)
        earlier.terminate()
        earlier.communicate(timeout=10)
    assert recorded, "no heartbeat of %s heard" % name
    restarted = serve()
    try:
        # replayed through its listening second and on while it serves
        keyed = Client(server, name, timeout_ms=100, attempts=60, auth_key_file=str(key_file))
        for _ in range(15):
            server.publish("ARMENV_ANNOUNCE", recorded[0])
            time.sleep(0.1)
        keyed.reset([0])
        for _ in range(15):
            server.publish("ARMENV_ANNOUNCE", recorded[0])
            time.sleep(0.1)
        keyed.step([0], np.zeros((1, keyed.spec().action_dim)), MODE_TORQUE)
        assert restarted.poll() is None, restarted.stderr.read()
        keyed.close()
    finally:
        restarted.terminate()
        out, err = restarted.communicate(timeout=10)
    assert "another server" not in err, err
    assert "announces_ignored=" in out and "announces_ignored=0 " not in out, out


def test_a_key_file_others_can_read_gets_a_warning(tmp_path):
    key_file = tmp_path / "key"
    key_file.write_bytes(b"correct horse battery staple\n")
    key_file.chmod(0o600)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert load_auth_key(str(key_file)) == b"correct horse battery staple"
    key_file.chmod(0o644)
    with pytest.warns(UserWarning, match="accessible by others .mode 0644.*chmod 600"):
        assert load_auth_key(str(key_file)) == b"correct horse battery staple"
