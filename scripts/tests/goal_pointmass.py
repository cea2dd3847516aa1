"""A small goal env of Gymnasium-Robotics' contract for the off-policy learners' tests: N point
masses in a 3-D box, each moved by up to STEP per axis per step toward a goal drawn per episode.
Dict observation {observation: position and velocity (6), achieved_goal: position (3),
desired_goal: goal (3)}; sparse reward -1 until |position - goal| < THRESHOLD, then 0 (Fetch's
convention); info["is_success"]; truncated after HORIZON steps, never terminated; Gymnasium
1.x's NEXT_STEP autoreset (the step after an episode's end ignores its action and returns the
next episode's first observation, reward 0); a vectorised compute_reward(achieved_goal,
desired_goal, info) that refuses goals of the wrong shape. step_async/step_wait as Gymnasium's
AsyncVectorEnv has them. numpy only: Gymnasium's spaces are used when it imports."""
import numpy as np

try:
    from gymnasium import spaces as _spaces
except ImportError:
    _spaces = None

STEP = 0.2
THRESHOLD = 0.05
HORIZON = 25
BOX = 1.0


class _Box:
    def __init__(self, low, high, shape):
        self.low = np.full(shape, low, dtype=np.float64)
        self.high = np.full(shape, high, dtype=np.float64)
        self.shape = tuple(shape)


def _box(low, high, shape):
    if _spaces is not None:
        return _spaces.Box(low, high, shape, dtype=np.float64)
    return _Box(low, high, shape)


class PointMassGoalVec:
    identity = {"task": "pointmass", "reward": "sparse", "obs_layout": [["pos", 0, 3],
                                                                        ["vel", 3, 3]]}

    def __init__(self, num_envs=4):
        self.num_envs = num_envs
        g = _box(-BOX, BOX, (3,))
        parts = {"observation": _box(-np.inf, np.inf, (6,)), "achieved_goal": g,
                 "desired_goal": _box(-BOX, BOX, (3,))}
        self.single_observation_space = _spaces.Dict(parts) if _spaces is not None else parts
        self.single_action_space = _box(-1.0, 1.0, (3,))
        self.rng = np.random.default_rng(0)
        self.pos = np.zeros((num_envs, 3))
        self.vel = np.zeros((num_envs, 3))
        self.goal = np.zeros((num_envs, 3))
        self.t = np.zeros(num_envs, dtype=int)
        self.reset_next = np.zeros(num_envs, dtype=bool)
        self.env_steps = 0
        self.closed = False

    @property
    def unwrapped(self):
        return self

    def compute_reward(self, achieved_goal, desired_goal, info):
        a = np.asarray(achieved_goal, dtype=np.float64)
        d = np.asarray(desired_goal, dtype=np.float64)
        if a.shape != d.shape or a.shape[-1:] != (3,):
            raise ValueError("compute_reward: goals must be (..., 3) of equal shapes, got %s "
                             "and %s" % (a.shape, d.shape))
        return -(np.linalg.norm(a - d, axis=-1) >= THRESHOLD).astype(np.float64)

    def _new_episode(self, i):
        self.pos[i] = self.rng.uniform(-0.5 * BOX, 0.5 * BOX, 3)
        self.vel[i] = 0.0
        self.goal[i] = self.rng.uniform(-BOX, BOX, 3)
        self.t[i] = 0

    def _obs(self):
        return {"observation": np.concatenate([self.pos, self.vel], axis=1),
                "achieved_goal": self.pos.copy(), "desired_goal": self.goal.copy()}

    def reset(self, seed=None, options=None):
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        for i in range(self.num_envs):
            self._new_episode(i)
        self.reset_next[:] = False
        return self._obs(), {}

    def step(self, actions):
        a = np.clip(np.asarray(actions, dtype=np.float64).reshape(self.num_envs, 3), -1, 1)
        reward = np.zeros(self.num_envs)
        term = np.zeros(self.num_envs, dtype=bool)
        trunc = np.zeros(self.num_envs, dtype=bool)
        for i in range(self.num_envs):
            if self.reset_next[i]:
                self._new_episode(i)
                continue
            new = np.clip(self.pos[i] + STEP * a[i], -1.2 * BOX, 1.2 * BOX)
            self.vel[i] = new - self.pos[i]
            self.pos[i] = new
            self.t[i] += 1
            self.env_steps += 1
            trunc[i] = self.t[i] >= HORIZON
        ob = self._obs()
        success = np.linalg.norm(self.pos - self.goal, axis=1) < THRESHOLD
        live = ~self.reset_next
        reward[live] = self.compute_reward(self.pos[live], self.goal[live], {})
        info = {"is_success": success & live, "_is_success": live.copy()}
        self.reset_next = trunc | term
        return ob, reward, term, trunc, info

    def step_async(self, actions):
        self._pending = self.step(actions)

    def step_wait(self):
        out, self._pending = self._pending, None
        return out

    def close(self):
        self.closed = True
