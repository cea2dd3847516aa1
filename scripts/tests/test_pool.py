"""The pool from Python (armenv_client.Pool over the C++ net::Pool, VectorArmEnv(num_envs=N,
servers=[...])) against
real `armenv serve` processes started here over LCM_DEFAULT_URL (scripts/tests.d/45-hosts.sh
runs this inside a private network namespace): the same observations over one, two and three
servers as over one server directly, SAME_STEP autoreset through the pool, Gymnasium's vector
checks where they apply (spaces, a vector wrapper), and failover when a server is killed: its
envs' episodes end truncated with info["lost"], they move and start anew, and the survivors'
own step counters equal the pool's (exactly once).
"""
import hashlib
import hmac
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT

import armenv_client  # noqa: E402
import lcm_msgs  # noqa: E402 (the lcm-gen classes, to forge heartbeats)
from armenv_client import AutoresetMode, Client, Lcm, Pool, VectorArmEnv  # noqa: E402

BUILD = os.environ.get("ARMENV_BUILD_DIR", os.path.join(ROOT, "build"))
TAG = os.getpid()
NAMES = ["pool%da" % TAG, "pool%db" % TAG, "pool%dc" % TAG]
NUM_ENVS = 6
MAX_STEPS = 12  # episodes cross autoresets within the run
STEPS = 30
SEED = 4242


def start(name, envs, *extra, max_steps=MAX_STEPS):
    return subprocess.Popen([os.path.join(BUILD, "bin", "armenv"), "serve", "--model",
                             os.path.join(ROOT, "mjcf", "models", "paper_arm5.xml"),
                             "--max-episode-steps", str(max_steps), "--task", "reach",
                             "--threads", "1", "--envs", str(envs), "--name", name, "--listen",
                             "0"] + list(extra), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def wait_ready(lcm, name, proc, auth_key=None):
    c = Client(lcm, name, timeout_ms=200, attempts=50, auth_key=auth_key)
    try:
        c.spec()
    except Exception:
        if proc.poll() is not None:
            raise RuntimeError("armenv serve %s exited: %s" % (name, proc.stderr.read()))
        raise
    finally:
        c.close()


@pytest.fixture(scope="module")
def lcm():
    if "udpm" not in os.environ.get("LCM_DEFAULT_URL", ""):
        pytest.skip("needs LCM_DEFAULT_URL=udpm://... inside a private network namespace "
                    "(scripts/tests.d/45-hosts.sh sets it up)")
    procs = [start(n, NUM_ENVS) for n in NAMES]
    lcm = Lcm()
    try:
        for n, p in zip(NAMES, procs):
            wait_ready(lcm, n, p)
    except BaseException:
        for p in procs:
            p.kill()
            p.communicate(timeout=10)
        raise
    yield lcm
    lcm.close()
    for p in procs:
        p.terminate()
        p.communicate(timeout=10)


def actions(t, n, dim):
    """A fixed action per (step, env), inside [-1, 1]."""
    rng = np.random.default_rng(1000 + t)
    return rng.uniform(-0.5, 0.5, size=(n, dim))


def run(env):
    """(env) => its observations over a seeded run of fixed actions, (STEPS + 1, n, obs_dim)."""
    obs, _ = env.reset(seed=SEED)
    out = [obs]
    for t in range(STEPS):
        obs, _, _, _, _ = env.step(actions(t, env.num_envs, env.single_action_space.shape[0]))
        out.append(obs)
    env.close()
    return np.array(out)


def test_same_observations_over_one_two_three_servers(lcm):
    direct = run(VectorArmEnv(NAMES[0], num_envs=NUM_ENVS, lcm=lcm))
    for k in (1, 2, 3):
        env = VectorArmEnv(num_envs=NUM_ENVS, servers=NAMES[:k], lcm=lcm)
        counts = [s.envs for s in env.client.servers]
        assert sum(counts) == NUM_ENVS and len(counts) == k
        assert max(counts) - min(counts) <= 1  # equal capacities: an even spread
        pooled = run(env)
        np.testing.assert_array_equal(pooled, direct)  # bit for bit
    # observe over the pool: the current observations, nothing stepped
    env = VectorArmEnv(num_envs=NUM_ENVS, servers=NAMES, lcm=lcm)
    obs, _ = env.reset(seed=SEED)
    np.testing.assert_array_equal(env.observe(), obs)
    np.testing.assert_array_equal(env.client.observe_batch([5, 0]).observation, obs[[5, 0]])
    env.close()


def test_async_send_recv_equals_sync(lcm):
    sync = run(VectorArmEnv(NAMES[0], num_envs=NUM_ENVS, lcm=lcm, mode="normalized_torque"))
    pool = Pool(lcm, NUM_ENVS, NAMES[:2], discover_s=0)
    try:
        mode = pool.spec().modes["normalized_torque"][0]
        obs = pool.reset_all(SEED).observation
        np.testing.assert_array_equal(obs, sync[0])
        t = [0] * NUM_ENVS
        dim = pool.spec().action_dim
        pool.send(range(NUM_ENVS), actions(0, NUM_ENVS, dim), mode, batch_size=NUM_ENVS // 2)
        received = 0
        while received < NUM_ENVS * STEPS:
            b = pool.recv()
            assert len(b.env_ids) == NUM_ENVS // 2
            again = []
            for r, k in enumerate(b.env_ids):
                t[k] += 1
                received += 1
                np.testing.assert_array_equal(b.observation[r], sync[t[k]][k])
                if t[k] < STEPS:
                    again.append(int(k))
            if again:
                # env k's action at step t[k] is row k of actions(t[k], ...), as run() sends
                pool.send(again, np.stack([actions(t[k], NUM_ENVS, dim)[k] for k in again]),
                          mode)
        assert pool.in_flight() == 0
    finally:
        pool.close()


def test_same_step_autoreset_through_the_pool(lcm):
    def episode_ends(env):
        env.reset(seed=SEED)
        ends = []
        for t in range(STEPS):
            _, _, _, _, info = env.step(
                actions(t, env.num_envs, env.single_action_space.shape[0]))
            if "final_obs" in info:
                ends.append(np.stack([o for o in info["final_obs"] if o is not None]))
        env.close()
        return ends
    one = episode_ends(VectorArmEnv(NAMES[0], num_envs=4, lcm=lcm,
                                    autoreset_mode=AutoresetMode.SAME_STEP))
    three = episode_ends(VectorArmEnv(num_envs=4, servers=NAMES, lcm=lcm,
                                      autoreset_mode=AutoresetMode.SAME_STEP))
    assert len(one) >= 2 and len(one) == len(three)
    for a, b in zip(one, three):
        np.testing.assert_array_equal(a, b)


def test_gymnasium_vector_checks(lcm):
    if not armenv_client.HAVE_GYMNASIUM:
        pytest.skip("Gymnasium not found (set ARMENV_GYMNASIUM_PATH or put it in "
                    "../shared/peers/python)")
    import gymnasium
    from gymnasium.wrappers.vector import RecordEpisodeStatistics
    env = VectorArmEnv(num_envs=NUM_ENVS, servers=NAMES[:2], lcm=lcm)
    assert isinstance(env, gymnasium.vector.VectorEnv)
    wrapped = RecordEpisodeStatistics(env)
    obs, info = wrapped.reset(seed=3)
    assert env.observation_space.contains(obs)
    episodes = 0
    for _ in range(2 * MAX_STEPS + 2):
        a = env.action_space.sample()
        assert env.action_space.contains(a)
        obs, reward, terminated, truncated, info = wrapped.step(a)
        assert obs.shape == env.observation_space.shape and obs.dtype == np.float64
        assert np.all(np.isfinite(obs))
        assert reward.shape == (NUM_ENVS,) and terminated.dtype == np.bool_
        if "episode" in info:
            episodes += int(np.sum(info["_episode"]))
    assert episodes >= NUM_ENVS
    wrapped.close()
    # the registered id's vector entry point takes servers= too
    venv = gymnasium.make_vec("armenv/Reach-v0", num_envs=4,
                              vectorization_mode="vector_entry_point", servers=NAMES, lcm=lcm)
    assert [s.envs for s in venv.unwrapped.client.servers] == [2, 1, 1]
    obs, _ = venv.reset(seed=SEED)
    assert venv.observation_space.contains(obs)
    venv.close()


def test_pool_rejects_bad_input(lcm):
    with pytest.raises(ValueError, match="host"):
        Pool(lcm, 3 * NUM_ENVS + 1, NAMES, discover_s=0)
    with pytest.raises(ValueError, match="twice"):
        Pool(lcm, 2, [NAMES[0], NAMES[0]], discover_s=0)
    p = Pool(lcm, 2, NAMES[:2], discover_s=0)
    try:
        p.reset_all(1)
        with pytest.raises(ValueError, match="non-finite"):
            p.step_batch([0, 1], np.full((2, p.spec().action_dim), np.nan), 2)
        with pytest.raises(ValueError, match="pool env id 0 twice"):
            p.step_batch([0, 0], np.zeros((2, p.spec().action_dim)), 2)
    finally:
        p.close()


def test_failover_when_a_server_is_killed(lcm):
    names = ["fail%da" % TAG, "fail%db" % TAG]
    procs = [start(n, 4) for n in names]
    try:
        for n, p in zip(names, procs):
            wait_ready(lcm, n, p)
        env = VectorArmEnv(num_envs=4, servers=names, lcm=lcm, timeout_ms=50, attempts=4,
                           mode="torque")
        pool = env.client
        assert [s.envs for s in pool.servers] == [2, 2]
        env.reset(seed=SEED)
        zero = np.zeros((4, env.single_action_space.shape[0]))
        for _ in range(3):
            env.step(zero)
        procs[1].send_signal(signal.SIGKILL)
        procs[1].communicate(timeout=10)
        obs, reward, terminated, truncated, info = env.step(zero)
        assert not pool.servers[1].alive
        assert list(truncated) == [False, False, True, True]
        assert list(terminated) == [False, False, False, False]
        assert "lost" in info and list(info["_lost"]) == [False, False, True, True]
        assert names[1] in info["lost"][2]
        assert "key" not in info["lost"][2], info["lost"][2]  # it answered before: no key talk
        assert [pool.placement[k][0] for k in range(4)] == [0, 0, 0, 0]
        # the moved envs start anew on the survivor: that step does not act on them
        obs, reward, terminated, truncated, info = env.step(zero)
        assert reward[2] == 0.0 and reward[3] == 0.0 and "lost" not in info
        for _ in range(4):
            env.step(zero)
        status = pool.status(0)
        assert status.env_steps == pool.servers[0].env_steps == 2 * 9 + 2 * 4
        assert status.env_resets == pool.servers[0].env_resets == 2 + 2
        env.close()
    finally:
        for p in procs:
            if p.poll() is None:
                p.terminate()
                p.communicate(timeout=10)


def test_a_keyed_pool_keeps_a_live_server_on_forged_or_replayed_heartbeats(lcm, tmp_path):
    """Issue 29: one unsigned forged heartbeat of a new incarnation dropped a live keyed server
    (the Python pool ignored the key); a signed one dated before the running incarnation's spec
    (what a recording of an earlier run is) must not either."""
    key = b"k" * 32
    key_file = tmp_path / "key"
    key_file.write_bytes(key)
    key_file.chmod(0o600)
    name = "keyed%d" % TAG
    proc = start(name, 2, "--auth-key-file", str(key_file))
    try:
        wait_ready(lcm, name, proc, auth_key=key)
        pool = Pool(lcm, 2, [name], auth_key_file=str(key_file), discover_s=0)
        pool.reset_all(SEED)
        spec_utime = pool.spec().raw.utime  # the one server's spec reply

        def announce(utime, incarnation):
            a = lcm_msgs.announce_t()
            a.utime = utime
            a.server_name = name
            a.channel_prefix = "ARMENV/%s/" % name
            a.protocol_version = armenv_client.client.PROTOCOL_VERSION
            a.num_envs = 2
            a.incarnation_id = incarnation
            return a.encode()
        forged = announce(spec_utime + 10 ** 6, 4242)
        recorded = announce(spec_utime - 10 ** 6, 4343)
        recorded += hmac.new(key, recorded, hashlib.sha256).digest()
        for data in (forged, recorded):
            lcm.publish("ARMENV_ANNOUNCE", data)
        b = pool.step_batch([0, 1], np.zeros((2, pool.spec().action_dim)), 2)
        assert pool.servers[0].alive, pool.servers[0].lost_reason
        assert len(pool.servers) == 1 and b.lost == ["", ""]
        assert pool.status(0).env_steps == 2
        pool.close()
    finally:
        proc.terminate()
        proc.communicate(timeout=10)


def test_pools_of_different_envs_say_what_differs(lcm):
    names = ["diff%da" % TAG, "diff%db" % TAG]
    procs = [start(names[0], 1), start(names[1], 1, max_steps=7)]
    try:
        for n, p in zip(names, procs):
            wait_ready(lcm, n, p)
        with pytest.raises(ValueError) as e:
            Pool(lcm, 2, names, discover_s=0)
        assert "serves another env than server %r: max_episode_steps: 7 vs %d" \
            % (names[0], MAX_STEPS) in str(e.value), str(e.value)
    finally:
        for p in procs:
            p.terminate()
            p.communicate(timeout=10)


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"]))
