"""The goal envs (issue 26 item 1) against real servers: `armenv serve --task reach --reward
sparse` (and dense) with no YAML, started here over LCM_DEFAULT_URL (scripts/tests.d/40-net.sh
runs this inside a private network namespace).

Properties: the server's reward equals compute_reward bit for bit (==) on more than 10,000 of
its transitions and on more than 10,000 with relabelled goals (HER-style: each episode replayed
with another step's achieved goal as its target, the same seed and actions, so the server itself
rewards the relabelled goal: the replay's achieved goals are checked to be the original ones);
info["is_success"] is the threshold test; compute_terminated is the server's terminated;
Gymnasium's check_env passes on armenv/Reach-v1 and armenv/ReachDense-v1, and the vector env
equals a SyncVectorEnv of single envs (Gymnasium has no vector env checker); an id whose task or
reward the server does not serve says what to start. Skips, saying why, without Gymnasium for
the tests that need it, and without udpm for all.
"""
import os
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT
from gym_checks import gym_warnings
from armenv_client import Client, Lcm, VectorArmEnv, goal_distance  # noqa: E402

try:
    import gymnasium
    from gymnasium.utils.env_checker import check_env
    HAVE_GYMNASIUM = True
except ImportError:
    HAVE_GYMNASIUM = False
needs_gymnasium = pytest.mark.skipif(not HAVE_GYMNASIUM, reason="Gymnasium not found (set "
                                     "ARMENV_GYMNASIUM_PATH or put it in ../shared/peers/python)")

BUILD = os.environ.get("ARMENV_BUILD_DIR", os.path.join(ROOT, "build"))
SERVERS = {"sparse": "goalsparse%d" % os.getpid(), "dense": "goaldense%d" % os.getpid()}
# the object tasks (issue 25) on the desk arm with its gripper, no YAML: (task, kind) => name
OBJECT_TASKS = ("push", "pick_place", "lift")
OBJECT_SERVERS = {(task, kind): "goal%s%s%d" % (task.replace("_", ""), kind, os.getpid())
                  for task in OBJECT_TASKS for kind in ("sparse", "dense")}
OBJECT_IDS = {("push", "sparse"): "armenv/Push-v0", ("push", "dense"): "armenv/PushDense-v0",
              ("pick_place", "sparse"): "armenv/PickAndPlace-v0",
              ("pick_place", "dense"): "armenv/PickAndPlaceDense-v0",
              ("lift", "sparse"): "armenv/Lift-v0", ("lift", "dense"): "armenv/LiftDense-v0"}
NUM_ENVS = 8
# transitions compared per reward kind, original and relabelled each (issue 26: >= 10,000)
MIN_TRANSITIONS = 10000
# the recommended goal reach's episode length on the paper arm (Fetch's 50 steps fitted to its size:
# FittedGoalEpisodeSteps)
EPISODE_STEPS = 100
# the one warning the client cannot avoid: qpos of a continuous joint and qvel are unbounded


def start(name, reward, task="reach", model="paper_arm5.xml"):
    model = os.path.join(ROOT, "mjcf", "models", model)
    return subprocess.Popen([os.path.join(BUILD, "bin", "armenv"), "serve", "--model", model,
                             "--task", task, "--reward", reward, "--envs", str(NUM_ENVS),
                             "--name", name], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


@pytest.fixture(scope="module")
def lcm():
    if "udpm" not in os.environ.get("LCM_DEFAULT_URL", ""):
        pytest.skip("needs LCM_DEFAULT_URL=udpm://...?ttl=0 inside a private network namespace "
                    "(scripts/tests.d/40-net.sh sets it up)")
    procs = {kind: start(name, kind) for kind, name in SERVERS.items()}
    for (task, kind), name in OBJECT_SERVERS.items():
        procs[name] = start(name, kind, task, "desk_arm6_gripper.xml")
    names = dict(SERVERS, **{name: name for name in OBJECT_SERVERS.values()})
    lcm = Lcm()
    try:
        for kind, name in names.items():
            c = Client(lcm, name, timeout_ms=200, attempts=50)
            try:
                c.spec()  # waits (bounded by the attempts) until the server answers
            except Exception:
                if procs[kind].poll() is not None:
                    raise RuntimeError("armenv serve %s exited: %s"
                                       % (name, procs[kind].stderr.read()))
                raise
            c.close()
    except BaseException:
        for p in procs.values():
            p.kill()
            p.communicate(timeout=10)
        raise
    yield lcm
    lcm.close()
    for p in procs.values():
        p.terminate()
        out, err = p.communicate(timeout=10)
        assert p.returncode == 0, err



def test_the_spec_declares_reachs_goals(lcm):
    for kind, name in SERVERS.items():
        env = VectorArmEnv(name, lcm=lcm, reward=kind)
        s = env.server_spec
        assert (s.task, s.goal_reward, s.goal_achieved_field, s.goal_desired_field) == \
            ("reach", kind, "ee_pos", "target")
        assert s.goal_threshold == 0.05 and not s.goal_terminates
        assert s.max_episode_steps == EPISODE_STEPS
        obs, info = env.reset(seed=1)
        assert set(obs) == {"observation", "achieved_goal", "desired_goal"}
        assert obs["achieved_goal"].shape == obs["desired_goal"].shape == (NUM_ENVS, 3)
        assert obs["observation"].shape == (NUM_ENVS, s.obs_dim - 3)
        flat = env.client.observe_batch(env.env_ids).observation
        np.testing.assert_array_equal(obs["desired_goal"], s.field(flat, "target"))
        np.testing.assert_array_equal(obs["achieved_goal"], s.field(flat, "ee_pos"))
        assert env.observation_space.contains(obs)
        env.close()


def run_episodes(env, rounds, rng, act=None):
    """(goal VectorArmEnv, rounds of one seeded episode per env, rng, policy of the flat
    observations (N, obs_dim) or None: uniform actions) => per round (seeds, actions (T, N, a),
    achieved (T, N, 3), desired (N, 3), rewards (T, N), success (T, N), terminated (T, N));
    every episode runs its T = max_episode_steps steps (none ends early)."""
    out = []
    steps = env.server_spec.max_episode_steps
    for r in range(rounds):
        seeds = [int(s) for s in rng.integers(0, 2 ** 31, size=env.num_envs)]
        obs, _ = env.reset(seed=seeds)
        desired = obs["desired_goal"]
        acts, ach, rew, succ, term = [], [], [], [], []
        for t in range(steps):
            a = rng.uniform(-1, 1, size=env.action_space.shape) if act is None else \
                act(env._obs)
            obs, reward, terminated, truncated, info = env.step(a)
            assert not info["diverged"].any()
            assert np.array_equal(obs["desired_goal"], desired)  # reach's target holds
            assert (truncated == (t == steps - 1)).all()
            acts.append(a)
            ach.append(obs["achieved_goal"])
            rew.append(reward)
            succ.append(info["is_success"])
            term.append(terminated)
        out.append((seeds, np.array(acts), np.array(ach), desired, np.array(rew), np.array(succ),
                    np.array(term)))
    return out


@pytest.mark.parametrize("kind", ["sparse", "dense"])
def test_the_servers_reward_is_compute_reward_bit_for_bit_relabelled_goals_too(lcm, kind):
    env = VectorArmEnv(SERVERS[kind], lcm=lcm, reward=kind)
    check_bit_for_bit(env, kind, np.random.default_rng(26))
    env.close()


@pytest.mark.parametrize("task,kind", sorted(OBJECT_SERVERS))
def test_the_object_tasks_reward_is_compute_reward_bit_for_bit_relabelled_goals_too(lcm, task,
                                                                                     kind):
    # the scripted policy's moves (scripts/agents/scripted_policy.py), so the object moves and
    # reaches its goal in some episodes; the replays send the recorded actions
    sys.path.insert(0, os.path.join(ROOT, "scripts", "agents"))
    from scripted_policy import Scripted
    env = VectorArmEnv(OBJECT_SERVERS[(task, kind)], lcm=lcm, reward=kind, mode="ee_delta_pos")
    policy = Scripted(env.server_spec, task, env.num_envs)
    check_bit_for_bit(env, kind, np.random.default_rng(25), policy.act)
    env.close()


def check_bit_for_bit(env, kind, rng, act=None):
    """(goal VectorArmEnv, reward kind, rng, policy or None) => asserts the server's rewards,
    success and termination equal compute_reward's, compute_terminated's and the threshold
    test's on >= MIN_TRANSITIONS transitions and as many relabelled ones."""
    steps = env.server_spec.max_episode_steps
    rounds = -(-MIN_TRANSITIONS // (NUM_ENVS * steps))
    episodes = run_episodes(env, rounds, rng, act)
    threshold = env.server_spec.goal_threshold
    # the original transitions: the reward, success and termination the server sent
    ach = np.concatenate([e[2] for e in episodes])                 # (T, N, 3)
    des = np.concatenate([np.broadcast_to(e[3], e[2].shape) for e in episodes])
    rew = np.concatenate([e[4] for e in episodes])
    assert rew.size >= MIN_TRANSITIONS
    assert np.array_equal(env.compute_reward(ach, des, None), rew)
    success = np.concatenate([e[5] for e in episodes])
    assert np.array_equal(success, (goal_distance(ach, des) < threshold).astype(np.float64))
    assert np.array_equal(env.compute_terminated(ach, des, None),
                          np.concatenate([e[6] for e in episodes]))
    assert not env.compute_truncated(ach, des, None).any()
    # relabelled: each episode again, with the same seed and actions, its target another step's
    # achieved goal (HER's "future" goals and earlier ones): the server rewards that goal
    relabelled, rewards, goals = 0, [], []
    for r, (seeds, acts, achieved, _, _, _, _) in enumerate(episodes):
        # another step's achieved goal: of the env's own episode (HER's "future" and earlier
        # ones), and every other round of the next env's (HER's "episode" strategy over envs)
        k = rng.integers(0, steps, size=NUM_ENVS)
        source = np.arange(NUM_ENVS) if r % 2 == 0 else np.roll(np.arange(NUM_ENVS), 1)
        goal = achieved[k, source]                                 # (N, 3)
        for i, env_id in enumerate(env.env_ids):
            env.client.reset([env_id], [seeds[i]], {"target_x": goal[i, 0],
                                                    "target_y": goal[i, 1],
                                                    "target_z": goal[i, 2]})
        for t in range(steps):
            b = env.client.step_batch(env.env_ids, acts[t], env.mode)
            split = env._goal.split(b.observation)
            # the same trajectory: the target moves no joint
            assert np.array_equal(split["achieved_goal"], achieved[t])
            np.testing.assert_array_equal(split["desired_goal"], goal)
            assert np.array_equal(env.compute_reward(achieved[t], goal, None), b.reward)
            assert np.array_equal(b.success, goal_distance(achieved[t], goal) < threshold)
            rewards.append(b.reward)
            relabelled += NUM_ENVS
        goals.append(goal)
    assert relabelled >= MIN_TRANSITIONS
    if kind == "sparse":
        # relabelled goals near the trajectory succeed: both outcomes were compared
        rewards = np.concatenate(rewards)
        assert 0 < np.sum(rewards == 0.0) < rewards.size
    # HER's batch call: every (achieved, other step's achieved) pair at once, as one array
    flat = ach.reshape(-1, 3)
    other = flat[rng.permutation(len(flat))]
    assert np.array_equal(env.compute_reward(flat, other, [{}] * len(flat)),
                          np.array([env.compute_reward(x, y, {}) for x, y in zip(flat, other)]))


@needs_gymnasium
@pytest.mark.parametrize("env_id,kind", [("armenv/Reach-v1", "sparse"),
                                         ("armenv/ReachDense-v1", "dense")])
def test_check_env_passes_on_the_goal_ids(lcm, env_id, kind):
    env = gymnasium.make(env_id, server=SERVERS[kind])
    assert isinstance(env.observation_space, gymnasium.spaces.Dict)
    assert env.unwrapped.server_spec.goal_reward == kind
    gym_warnings(lambda: check_env(env.unwrapped))
    obs, info = env.reset(seed=3)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert reward == env.unwrapped.compute_reward(obs["achieved_goal"], obs["desired_goal"], info)
    assert info["is_success"] in (0.0, 1.0)
    env.close()
    vec = gymnasium.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point",
                             server=SERVERS[kind])
    assert isinstance(vec.single_observation_space, gymnasium.spaces.Dict)
    obs, _ = vec.reset(seed=0)
    assert vec.observation_space.contains(obs)
    vec.close()


@needs_gymnasium
@pytest.mark.parametrize("task,kind", sorted(OBJECT_SERVERS))
def test_check_env_passes_on_the_object_goal_ids(lcm, task, kind):
    env = gymnasium.make(OBJECT_IDS[(task, kind)], server=OBJECT_SERVERS[(task, kind)])
    assert isinstance(env.observation_space, gymnasium.spaces.Dict)
    assert (env.unwrapped.server_spec.task, env.unwrapped.server_spec.goal_reward) == (task, kind)
    gym_warnings(lambda: check_env(env.unwrapped))
    obs, info = env.reset(seed=3)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert reward == env.unwrapped.compute_reward(obs["achieved_goal"], obs["desired_goal"], info)
    env.close()


@needs_gymnasium
@pytest.mark.parametrize("autoreset_mode", ["NextStep", "SameStep"])
def test_the_goal_vector_env_equals_a_sync_vector_env(lcm, autoreset_mode):
    from gymnasium.vector import AutoresetMode, SyncVectorEnv
    from armenv_client import ArmEnv
    mode = AutoresetMode(autoreset_mode)
    name = SERVERS["sparse"]
    vec = VectorArmEnv(name, env_ids=[0, 1, 2], lcm=lcm, reward="sparse", autoreset_mode=mode)
    sync = SyncVectorEnv([lambda k=k: ArmEnv(name, env_id=k + 4, lcm=lcm, reward="sparse")
                          for k in range(3)], autoreset_mode=mode)
    assert vec.single_observation_space == sync.single_observation_space
    rng = np.random.default_rng(5)

    def same(a, b, what):
        if isinstance(a, tuple):
            assert len(a) == len(b), what
            for k, (x, y) in enumerate(zip(a, b)):
                same(x, y, "%s[%d]" % (what, k))
        elif isinstance(a, dict):
            assert set(a) == set(b), what
            for k in a:
                same(a[k], b[k], what + "." + k)
        elif isinstance(a, np.ndarray) and a.dtype == object:
            for x, y in zip(a, b):
                same(x, y, what)
        else:
            np.testing.assert_array_equal(a, b, err_msg=what)
    same(vec.reset(seed=11), sync.reset(seed=11), "reset")
    for k in range(EPISODE_STEPS + 3):  # across an episode's end
        a = rng.uniform(-1, 1, size=vec.action_space.shape)
        for name_, x, y in zip(("obs", "reward", "terminated", "truncated", "info"),
                               vec.step(a), sync.step(a)):
            same(x, y, "step %d %s" % (k, name_))
    vec.close()
    sync.close()


def test_a_goal_env_over_a_pool_carries_success_and_the_same_rewards(lcm):
    # the pool's rows carry the wire's success flag like a direct client's
    env = VectorArmEnv(num_envs=4, servers=[SERVERS["dense"]], lcm=lcm, reward="dense")
    direct = VectorArmEnv(SERVERS["dense"], env_ids=[4, 5, 6, 7], lcm=lcm, reward="dense")
    threshold = env.server_spec.goal_threshold
    rng = np.random.default_rng(9)
    obs, _ = env.reset(seed=31)
    np.testing.assert_array_equal(obs["desired_goal"], direct.reset(seed=31)[0]["desired_goal"])
    for _ in range(EPISODE_STEPS + 5):  # across the episodes' ends
        a = rng.uniform(-1, 1, size=env.action_space.shape)
        obs, reward, terminated, truncated, info = env.step(a)
        d_obs, d_reward, _, _, d_info = direct.step(a)
        np.testing.assert_array_equal(reward, d_reward)
        np.testing.assert_array_equal(obs["achieved_goal"], d_obs["achieved_goal"])
        # the rows with an info are transitions (an autoreset row has none)
        rows = info.get("_is_success", np.zeros(4, dtype=bool))
        success = info.get("is_success", np.zeros(4))
        np.testing.assert_array_equal(success[rows], d_info.get("is_success", np.zeros(4))[rows])
        want = env.compute_reward(obs["achieved_goal"], obs["desired_goal"], None)
        assert np.array_equal(reward[rows], want[rows])
        hit = goal_distance(obs["achieved_goal"], obs["desired_goal"]) < threshold
        assert np.array_equal(success[rows], hit[rows].astype(np.float64))
    env.close()
    direct.close()


@needs_gymnasium
def test_an_id_the_server_does_not_serve_says_what_to_start(lcm):
    with pytest.raises(ValueError, match="serves the 'reach' task with the dense reward, not the "
                       "'reach' task with the sparse reward; start one with: armenv serve "
                       "--model MJCF --task reach --reward sparse"):
        gymnasium.make("armenv/Reach-v1", server=SERVERS["dense"])
    with pytest.raises(ValueError, match="start one with: armenv serve --model MJCF --task push "
                       "--reward dense"):
        gymnasium.make("armenv/PushDense-v0", server=SERVERS["dense"])
    # the flat layout of reach stays armenv/Reach-v0, whatever the reward
    env = gymnasium.make("armenv/Reach-v0", server=SERVERS["sparse"])
    assert isinstance(env.observation_space, gymnasium.spaces.Box)
    with pytest.raises(AttributeError, match="not a goal env"):
        env.unwrapped.compute_reward(np.zeros(3), np.zeros(3), None)
    env.close()
    for env_id in ("armenv/PickAndPlace-v0", "armenv/PickAndPlaceDense-v0", "armenv/Lift-v0",
                   "armenv/LiftDense-v0", "armenv/Push-v0"):
        assert env_id in gymnasium.envs.registry


def test_without_gymnasium_the_goal_env_runs(lcm):
    # a fresh interpreter where `import gymnasium` fails: the client's own Dict and Box spaces
    code = r"""
import sys
sys.modules["gymnasium"] = None
sys.path.insert(0, %r)
import numpy as np
from armenv_client import ArmEnv
env = ArmEnv(%r, env_id=3, reward="sparse")
obs, info = env.reset(seed=2)
assert env.observation_space.contains(obs), obs
obs, r, term, trunc, info = env.step(env.action_space.sample())
assert r == env.compute_reward(obs["achieved_goal"], obs["desired_goal"], info)
assert info["is_success"] == (0.0 if r == -1.0 else 1.0)
print("ok")
""" % (os.path.join(ROOT, "scripts"), SERVERS["sparse"])
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr
