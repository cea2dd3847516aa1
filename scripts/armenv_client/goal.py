"""Goal envs (Gymnasium-Robotics' goal-env convention) over the server's goal declaration.

A goal task's spec names the observation fields holding the achieved goal and the desired one
(reach: ee_pos and target), the reward kind ("sparse": 0 when the goal distance is below the
threshold, else -1, Fetch's; "dense": minus the distance) and the success threshold. From those:

  * the Dict observation {"observation", "achieved_goal", "desired_goal"}. As in Fetch, the
    observation keeps the achieved goal's field (it is state: Fetch's grip_pos / object_pos)
    and leaves the desired goal's out: a HER buffer relabels desired_goal, and a copy of the
    original goal left in "observation" would contradict the relabelled one;
  * compute_reward(achieved_goal, desired_goal, info), vectorised over leading batch dims and
    equal to the server's reward bit for bit: the distance is summed in index order, as the
    server's GoalDistance does (numpy's sum may pair the terms otherwise), then the same
    sqrt and the same threshold test;
  * compute_terminated (success ends the episode only when the server's goal_terminates says
    so) and compute_truncated (never: truncation is the episode length's, not the goals').

Not covered by compute_reward: a diverged step's reward is the server's divergence_reward
(info["diverged"] is True), and autoreset rows' rewards are 0.
"""
import numpy as np

# the keys of armenv's step info, and those that wrappers and learners put beside them (a
# Gymnasium vector env's "_key" masks, TimeLimit's and Stable-Baselines3's): any other key given
# to compute_reward is a mistake, refused
STEP_INFO_KEYS = ("diverged", "episode_step", "action_clipped", "is_success", "lost")
WRAPPER_INFO_KEYS = ("TimeLimit.truncated", "terminal_observation", "episode", "final_obs",
                     "final_info", "final_observation")
GOAL_REWARDS = ("sparse", "dense")


def goal_distance(achieved, desired):
    """(achieved (..., n), desired (..., n) float64) => (...) the distance, summed in index order
    (C++ armenv::sim::GoalDistance, bit for bit)."""
    d = achieved - desired
    total = d[..., 0] * d[..., 0]
    for i in range(1, d.shape[-1]):
        total = total + d[..., i] * d[..., i]
    return np.sqrt(total)


def goal_reward(kind, threshold, achieved, desired):
    """(kind "sparse" or "dense", threshold m, achieved (..., n), desired (..., n)) => (...)
    float64: sparse -1.0 unless the distance is below the threshold (then 0.0), dense minus the
    distance (C++ armenv::sim::GoalRewardValue)."""
    distance = goal_distance(achieved, desired)
    if kind == "dense":
        return -distance
    return np.where(distance < threshold, 0.0, -1.0)


def _check_info(info, what):
    """(info: None, a dict, or an array / list of dicts) => nothing; ValueError naming an
    unknown key or a value that is not a dict."""
    if info is None:
        return
    if isinstance(info, dict):
        for key in info:
            name = key[1:] if isinstance(key, str) and key.startswith("_") else key
            if name not in STEP_INFO_KEYS and name not in WRAPPER_INFO_KEYS:
                raise ValueError("%s: unknown info key %r (armenv's step info has %s; %s from "
                                 "wrappers are accepted too)"
                                 % (what, key, ", ".join(STEP_INFO_KEYS),
                                    ", ".join(WRAPPER_INFO_KEYS)))
        return
    if isinstance(info, (list, tuple, np.ndarray)):
        for item in np.asarray(info, dtype=object).ravel():
            if not isinstance(item, dict):
                raise ValueError("%s: info must be a dict or an array of dicts, got an element "
                                 "of type %s" % (what, type(item).__name__))
            _check_info(item, what)
        return
    raise ValueError("%s: info must be None, a dict or an array of dicts, got %s"
                     % (what, type(info).__name__))


class GoalLayout:
    """A goal task's layout in the flat observation, from the server's Spec."""

    def __init__(self, spec, reward):
        if not spec.goal_achieved_field:
            raise ValueError("server %r serves the %r task, which is not a goal task (no goal "
                             "fields in its spec)" % (spec.server_name, spec.task))
        self.kind = reward
        self.threshold = float(spec.goal_threshold)
        self.terminates = bool(spec.goal_terminates)
        self.size = spec.goal_size
        a_off, a_size = spec.obs_fields[spec.goal_achieved_field]
        d_off, d_size = spec.obs_fields[spec.goal_desired_field]
        self.achieved = np.arange(a_off, a_off + a_size)
        self.desired = np.arange(d_off, d_off + d_size)
        # the observation: every value but the desired goal's, in their order
        self.observation = np.array([k for k in range(spec.obs_dim)
                                     if not d_off <= k < d_off + d_size], dtype=np.int64)
        self.low, self.high = spec.obs_low, spec.obs_high

    def bounds(self):
        """() => {key: (low, high)} of the three parts (Fetch's order: sorted keys)."""
        return {key: (self.low[idx], self.high[idx]) for key, idx in
                (("achieved_goal", self.achieved), ("desired_goal", self.desired),
                 ("observation", self.observation))}

    def split(self, obs):
        """(flat observation(s) (..., obs_dim)) => {"achieved_goal", "desired_goal",
        "observation"}, copies."""
        obs = np.asarray(obs, dtype=np.float64)
        return {"achieved_goal": obs[..., self.achieved].copy(),
                "desired_goal": obs[..., self.desired].copy(),
                "observation": obs[..., self.observation].copy()}

    def goals(self, achieved_goal, desired_goal, info, what):
        """(goals, info, caller's name) => the goals as float64 arrays of one shape (..., size);
        ValueError naming a wrong shape or dtype, or an unknown info key."""
        out = []
        for name, g in (("achieved_goal", achieved_goal), ("desired_goal", desired_goal)):
            a = np.asarray(g)
            if a.dtype != np.float64:
                raise ValueError("%s: %s must be float64 (the observation's dtype: anything else "
                                 "would not give the server's reward bit for bit), got %s"
                                 % (what, name, a.dtype))
            if a.ndim < 1 or a.shape[-1] != self.size:
                raise ValueError("%s: %s must have shape (..., %d), got %s"
                                 % (what, name, self.size, a.shape))
            out.append(a)
        if out[0].shape != out[1].shape:
            raise ValueError("%s: achieved_goal %s and desired_goal %s differ in shape"
                             % (what, out[0].shape, out[1].shape))
        _check_info(info, what)
        return out

    # each returns an array of the goals' leading shape, a numpy scalar for one goal pair
    def compute_reward(self, achieved_goal, desired_goal, info):
        a, d = self.goals(achieved_goal, desired_goal, info, "compute_reward")
        return np.asarray(goal_reward(self.kind, self.threshold, a, d))[()]

    def compute_terminated(self, achieved_goal, desired_goal, info):
        a, d = self.goals(achieved_goal, desired_goal, info, "compute_terminated")
        if not self.terminates:
            return np.zeros(a.shape[:-1], dtype=bool)[()]
        return np.asarray(goal_distance(a, d) < self.threshold)[()]

    def compute_truncated(self, achieved_goal, desired_goal, info):
        a, _ = self.goals(achieved_goal, desired_goal, info, "compute_truncated")
        return np.zeros(a.shape[:-1], dtype=bool)[()]


def start_hint(task, reward):
    """(task, reward kind) => the command that serves it."""
    return "start one with: armenv serve --model MJCF --task %s --reward %s" % (task, reward)


def check_served(spec, task, reward, where):
    """(Spec, the task and reward kind asked (None: any), "server 'x'") => nothing; ValueError
    saying what is served and what to start."""
    if task is None and reward is None:
        return
    served_task, served_reward = spec.task, spec.goal_reward
    if (task is None or served_task == task) and (reward is None or served_reward == reward):
        return
    want_task = task or served_task
    raise ValueError("%s serves the %r task with the %s reward, not %s%s; %s"
                     % (where, served_task, served_reward, "the %r task" % want_task,
                        "" if reward is None else " with the %s reward" % reward,
                        start_hint(want_task, reward or "task")))
