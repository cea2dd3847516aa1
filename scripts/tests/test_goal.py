"""The goal envs' arithmetic without a server (armenv_client/goal.py): the goal distance sums in
index order (what the server's GoalDistance does, so relabelled rewards equal the server's bit
for bit; scripts/tests/test_goal_env.py checks that against a real server), the Dict layout
leaves the desired goal out of "observation", and bad goals or info keys are one clear error
each. Runs as ctest's goal_py (no network)."""
import math
import types

import numpy as np
import pytest

import conftest  # noqa: F401  (puts scripts/ on sys.path)
from armenv_client.goal import GoalLayout, goal_distance, goal_reward

# a reach-like layout: qpos (2), ee_pos (3), target (3), time (1)
FIELDS = {"qpos": (0, 2), "ee_pos": (2, 3), "target": (5, 3), "time": (8, 1)}
THRESHOLD = 0.05
# relabelled goals drawn per property
SAMPLES = 20000


def fake_spec(terminates=False):
    low = np.arange(9, dtype=np.float64) - 10.0
    return types.SimpleNamespace(server_name="fake", task="reach", goal_achieved_field="ee_pos",
                                 goal_desired_field="target", goal_threshold=THRESHOLD,
                                 goal_terminates=terminates, goal_size=3, obs_fields=FIELDS,
                                 obs_dim=9, obs_low=low, obs_high=low + 20.0)


def sequential_distance(a, b):
    """The C++ loop in Python floats: sum = 0; sum += d * d in index order; sqrt."""
    total = 0.0
    for x, y in zip(a, b):
        d = x - y
        total += d * d
    return math.sqrt(total)


def test_the_distance_is_summed_in_index_order_bit_for_bit():
    rng = np.random.default_rng(1)
    # wide magnitudes, so a pairing other than index order would round differently somewhere
    a = rng.normal(size=(SAMPLES, 3)) * 10.0 ** rng.integers(-6, 3, size=(SAMPLES, 3))
    b = a + rng.normal(size=(SAMPLES, 3)) * 10.0 ** rng.integers(-6, 3, size=(SAMPLES, 3))
    got = goal_distance(a, b)
    want = np.array([sequential_distance(x, y) for x, y in zip(a, b)])
    assert np.array_equal(got, want)
    # a longer goal (numpy's pairwise sum kicks in from 8 terms): still index order
    a8, b8 = rng.normal(size=(500, 11)), rng.normal(size=(500, 11))
    assert np.array_equal(goal_distance(a8, b8),
                          [sequential_distance(x, y) for x, y in zip(a8, b8)])


def test_sparse_and_dense_rewards_follow_fetch_and_vectorise():
    rng = np.random.default_rng(2)
    a = rng.uniform(-0.1, 0.1, size=(4, 5, 3))
    b = rng.uniform(-0.1, 0.1, size=(4, 5, 3))
    d = goal_distance(a, b)
    sparse = goal_reward("sparse", THRESHOLD, a, b)
    assert sparse.shape == (4, 5) and sparse.dtype == np.float64
    assert np.array_equal(sparse, np.where(d < THRESHOLD, 0.0, -1.0))
    assert 0 < np.sum(sparse == 0.0) < sparse.size  # both outcomes occur
    assert np.array_equal(goal_reward("dense", THRESHOLD, a, b), -d)
    # one goal pair gives one value, equal to the batch's entry
    assert goal_reward("sparse", THRESHOLD, a[1, 2], b[1, 2]) == sparse[1, 2]
    # on the threshold is not inside (0.55 - 0.5 is 0.05000000000000004 in doubles)
    edge = goal_reward("sparse", THRESHOLD, np.array([0.3, -0.2, 0.55]), np.array([0.3, -0.2, 0.5]))
    assert edge == -1.0


def test_the_dict_layout_leaves_the_desired_goal_out_of_the_observation():
    layout = GoalLayout(fake_spec(), "sparse")
    flat = np.arange(18, dtype=np.float64).reshape(2, 9)
    d = layout.split(flat)
    assert list(d) == ["achieved_goal", "desired_goal", "observation"]
    assert np.array_equal(d["achieved_goal"], flat[:, 2:5])
    assert np.array_equal(d["desired_goal"], flat[:, 5:8])
    # the achieved goal stays in the observation (it is state, as Fetch's grip_pos), the desired
    # one does not (a relabelled goal would contradict its copy)
    assert np.array_equal(d["observation"], flat[:, [0, 1, 2, 3, 4, 8]])
    bounds = layout.bounds()
    assert np.array_equal(bounds["desired_goal"][0], fake_spec().obs_low[5:8])
    assert np.array_equal(bounds["observation"][1], fake_spec().obs_high[[0, 1, 2, 3, 4, 8]])
    d["observation"][0, 0] = -1  # copies, not views
    assert flat[0, 0] == 0


def test_compute_terminated_and_truncated():
    a = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    b = np.zeros((2, 3))
    assert GoalLayout(fake_spec(), "dense").compute_terminated(a, b, None).tolist() == [False,
                                                                                       False]
    assert GoalLayout(fake_spec(True), "dense").compute_terminated(a, b, {}).tolist() == [True,
                                                                                        False]
    assert GoalLayout(fake_spec(True), "sparse").compute_truncated(a, b, None).tolist() == [
        False, False]


def test_bad_goals_and_info_keys_are_one_clear_error_each():
    layout = GoalLayout(fake_spec(), "sparse")
    g = np.zeros((4, 3))
    cases = [
        ((np.zeros((4, 2)), g, None), r"achieved_goal must have shape \(\.\.\., 3\), got \(4, 2\)"),
        ((g, np.zeros(3, dtype=np.float32), None), "desired_goal must be float64"),
        ((g, np.zeros((4, 3), dtype=np.int64), None), "desired_goal must be float64"),
        ((g, np.zeros((5, 3)), None), r"achieved_goal \(4, 3\) and desired_goal \(5, 3\) differ"),
        ((np.float64(1.0), g, None), r"achieved_goal must have shape \(\.\.\., 3\), got \(\)"),
        ((g, g, {"is_sucess": 1.0}), "unknown info key 'is_sucess'"),
        ((g, g, np.array([{}, {"reward": 1}], dtype=object)), "unknown info key 'reward'"),
        ((g, g, [1, 2]), "info must be a dict or an array of dicts"),
        ((g, g, "info"), "info must be None, a dict or an array of dicts"),
    ]
    for args, message in cases:
        with pytest.raises(ValueError, match="compute_reward: " + message):
            layout.compute_reward(*args)
    # what the env and its wrappers put in an info is accepted, masks included
    info = {"diverged": False, "episode_step": 3, "action_clipped": False, "is_success": 0.0,
            "_is_success": True, "TimeLimit.truncated": False, "episode": {"r": 1}}
    assert layout.compute_reward(g, g, info).tolist() == [0.0] * 4
    assert layout.compute_reward(g, g, np.array([info] * 4, dtype=object)).shape == (4,)


def test_a_task_without_goals_is_not_a_goal_env():
    spec = fake_spec()
    spec.goal_achieved_field = None
    with pytest.raises(ValueError, match="not a goal task"):
        GoalLayout(spec, "sparse")
