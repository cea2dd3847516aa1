"""The shared core of the off-policy goal learners (sac_her.py, tqc_her.py): networks, a replay
buffer over goal-env observations that relabels with hindsight (HER, Andrychowicz et al. 2017,
"Hindsight Experience Replay", arXiv:1707.01495, its `future` strategy), observation and goal
normalisation as in that paper, the training loop, evaluation, checkpoints and the command line.
Written from the papers; Debian's python3-torch, CPU.

The env is a vector env of Gymnasium-Robotics' goal-env contract: Dict observations
{observation, achieved_goal, desired_goal} of (N, d) arrays, Gymnasium 1.x's NEXT_STEP
autoreset (the step after an episode's end ignores its action and returns the next episode's
first observation), info["is_success"], and a vectorised compute_reward(achieved_goal,
desired_goal, info) on the env (or on its first sub-env, for a SyncVectorEnv). Relabelled
rewards are always the env's compute_reward: nothing here knows what the reward is.

HER's `future` strategy: a sampled transition t of an episode keeps its goal with probability
1/(k+1); otherwise its goal becomes the achieved goal of the same episode at a step t' >= t+1
drawn uniformly (the achieved goal after transition j, j uniform in [t, T-1]), so k relabelled
goals per real one on average (k = --her-k, 4 by default: relabel ratio 0.8).

The critic treats episodes as never-ending (HER's and Fetch's convention: the goal reward is -1
per step until success, 0 while at the goal; a task that ends its episode on success ends it
where staying has value 0, which the bootstrap reproduces). The targets are clipped to
[-1/(1-gamma), 0], the range of a -1/0 goal reward's discounted return (the HER paper does it).
"""
import csv
import json
import math
import os
import re
import sys
import time

import numpy as np

try:
    import torch
    from torch import nn
    from torch.nn import functional as F
except ImportError:
    sys.exit("python3-torch missing: apt-get install python3-torch (run with /usr/bin/python3)")

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))
sys.path.insert(0, HERE)
if os.environ.get("ARMENV_GYMNASIUM_PATH"):
    sys.path.insert(0, os.environ["ARMENV_GYMNASIUM_PATH"])

CHECKPOINT_VERSION = 1
CHECKPOINT_MAX_BYTES = 256 << 20
# the share of MemAvailable a replay buffer may take (the rest is the learner's, torch's and
# the machine's other users')
BUFFER_MEMORY_SHARE = 0.8
# HER's normalisation (Andrychowicz et al. 2017, appendix): raw values clipped to +-200,
# normalised ones to +-5, a standard deviation of at least 0.01
OBS_CLIP = 200.0
NORM_CLIP = 5.0
NORM_STD_MIN = 1e-2
# the identity keys a checkpoint must share with the env it is evaluated on
IDENTITY_KEYS = ("task", "reward", "model", "joints", "obs_layout", "goal", "mode",
                 "action_dim", "obs_dim", "goal_dim")


class Refused(Exception):
    """Bad input: one line, exit 1."""


# ---------------------------------------------------------------------------------------------
# memory

def mem_available_bytes(meminfo="/proc/meminfo"):
    """() => MemAvailable of /proc/meminfo in bytes (None when unreadable)."""
    try:
        with open(meminfo) as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def buffer_bytes_per_transition(obs_dim, goal_dim, act_dim):
    """Bytes one stored transition takes: observation and next observation, action (float32),
    desired goal and the achieved goals before and after the step (float64: relabelled rewards
    are computed from exactly what the env observed), steps left in the episode (int32)."""
    return 4 * (2 * obs_dim + act_dim) + 8 * (3 * goal_dim) + 4


def check_buffer_memory(capacity, obs_dim, goal_dim, act_dim, available=None):
    """(transitions, sizes, bytes available or None: read /proc/meminfo) => bytes needed;
    Refused, before anything is allocated, when they exceed BUFFER_MEMORY_SHARE of what is
    available."""
    if capacity < 1:
        raise Refused("--buffer-size must be at least 1, got %d" % capacity)
    per = buffer_bytes_per_transition(obs_dim, goal_dim, act_dim)
    need = capacity * per
    if available is None:
        available = mem_available_bytes()
    if available is not None and need > BUFFER_MEMORY_SHARE * available:
        raise Refused("a replay buffer of %d transitions needs %.2f GB (%d bytes each), more "
                      "than %.0f%% of the %.2f GB available (MemAvailable): give a smaller "
                      "--buffer-size (at most %d)" % (
                          capacity, need / 1e9, per, 100 * BUFFER_MEMORY_SHARE, available / 1e9,
                          int(BUFFER_MEMORY_SHARE * available) // per))
    return need


def blas_in_use(maps="/proc/self/maps"):
    """() => the path of the BLAS library this process mapped (torch's matrix products), or
    None: Debian's python3-torch links libblas.so.3, which is the reference (netlib) BLAS unless
    an optimised one (libopenblas0-pthread) is installed as its alternative."""
    try:
        with open(maps) as f:
            for line in f:
                path = line.split()[-1] if len(line.split()) >= 6 else ""
                if re.search(r"lib(open)?blas[^/]*\.so", os.path.basename(path)):
                    return os.path.realpath(path)
    except OSError:
        return None
    return None


def blas_warning(maps="/proc/self/maps"):
    """() => a warning line when torch runs on the reference BLAS, else None."""
    path = blas_in_use(maps)
    if path and "openblas" not in path and "mkl" not in path and "blis" not in path:
        return ("warning: torch's matrix products run on the reference BLAS (%s): an update "
                "takes about 10x longer than with OpenBLAS (apt-get install "
                "libopenblas0-pthread)" % path)
    return None


# ---------------------------------------------------------------------------------------------
# normalisation

class Normalizer:
    """Running mean and standard deviation (sums kept in float64), clipped as in HER."""

    def __init__(self, dim):
        self.sum = np.zeros(dim)
        self.sumsq = np.zeros(dim)
        self.count = 0.0
        self.mean = np.zeros(dim)
        self.std = np.ones(dim)

    def update(self, x):
        x = np.clip(np.asarray(x, dtype=np.float64).reshape(-1, self.sum.shape[0]),
                    -OBS_CLIP, OBS_CLIP)
        self.sum += x.sum(axis=0)
        self.sumsq += (x * x).sum(axis=0)
        self.count += x.shape[0]
        self.mean = self.sum / self.count
        var = np.maximum(self.sumsq / self.count - self.mean ** 2, 0.0)
        self.std = np.maximum(np.sqrt(var), NORM_STD_MIN)

    def __call__(self, x):
        x = np.clip(x, -OBS_CLIP, OBS_CLIP)
        return np.clip((x - self.mean) / self.std, -NORM_CLIP, NORM_CLIP)

    def state(self, prefix):
        return {prefix + "/mean": self.mean, prefix + "/std": self.std,
                prefix + "/count": np.array([self.count])}

    def load(self, arrays, prefix):
        self.mean = np.asarray(arrays[prefix + "/mean"], dtype=np.float64)
        self.std = np.asarray(arrays[prefix + "/std"], dtype=np.float64)
        self.count = float(arrays[prefix + "/count"][0])


class InputNormalizer:
    """The networks' input: the normalised observation, the normalised desired goal, and the
    goal's offset from the achieved goal in units of the goals' standard deviation (clipped to
    +-NORM_CLIP): g - ag, computed from the (possibly relabelled) goal, so it stays consistent
    with it, and small offsets are not lost in the subtraction of two normalised positions."""

    def __init__(self, obs_dim, goal_dim):
        self.obs = Normalizer(obs_dim)
        self.goal = Normalizer(goal_dim)

    @staticmethod
    def dim(obs_dim, goal_dim):
        return obs_dim + 2 * goal_dim

    def __call__(self, o, g, ag):
        rel = np.clip((np.asarray(g) - ag) / self.goal.std, -NORM_CLIP, NORM_CLIP)
        return np.concatenate([self.obs(o), self.goal(g), rel], axis=-1).astype(np.float32)

    def state(self):
        return dict(self.obs.state("norm_obs"), **self.goal.state("norm_goal"))

    def load(self, arrays):
        self.obs.load(arrays, "norm_obs")
        self.goal.load(arrays, "norm_goal")


# ---------------------------------------------------------------------------------------------
# the replay buffer with hindsight relabelling

class HerBuffer:
    """A ring of transitions written one whole episode at a time (episodes are contiguous modulo
    the capacity), each knowing how many of its episode's transitions follow it. When the ring
    overwrites an old episode it overwrites its first transitions first, so a surviving
    transition's later ones survive too and `future` goals never leave their episode."""

    def __init__(self, capacity, obs_dim, goal_dim, act_dim, compute_reward, her_k=4,
                 rng=None):
        if her_k < 0:
            raise Refused("--her-k must be >= 0, got %d" % her_k)
        check_buffer_memory(capacity, obs_dim, goal_dim, act_dim)
        self.capacity = capacity
        self.obs = np.zeros((capacity, obs_dim), dtype=np.float32)
        self.obs2 = np.zeros((capacity, obs_dim), dtype=np.float32)
        self.act = np.zeros((capacity, act_dim), dtype=np.float32)
        self.goal = np.zeros((capacity, goal_dim), dtype=np.float64)
        self.ag = np.zeros((capacity, goal_dim), dtype=np.float64)
        self.ag2 = np.zeros((capacity, goal_dim), dtype=np.float64)
        self.left = np.zeros(capacity, dtype=np.int32)  # transitions of its episode after it
        self.compute_reward = compute_reward
        self.future_p = her_k / (her_k + 1.0)
        self.rng = rng or np.random.default_rng()
        self.pos = 0
        self.size = 0

    def add_episode(self, obs, act, goal, obs2, ag2, ag=None):
        """(obs (T, od), actions (T, ad), desired goals (T, gd), next obs (T, od), achieved goals
        after each step (T, gd), achieved goals before each step (T, gd); default: the step's
        start is the previous step's end) => stored."""
        t_len = len(obs)
        if t_len == 0:
            return
        if t_len > self.capacity:
            raise Refused("an episode of %d steps does not fit a replay buffer of %d "
                          "transitions (--buffer-size)" % (t_len, self.capacity))
        idx = (self.pos + np.arange(t_len)) % self.capacity
        self.obs[idx] = obs
        self.act[idx] = act
        self.goal[idx] = goal
        self.obs2[idx] = obs2
        self.ag2[idx] = ag2
        self.ag[idx] = ag if ag is not None else np.concatenate([ag2[:1], ag2[:-1]])
        self.left[idx] = np.arange(t_len - 1, -1, -1)
        self.pos = (self.pos + t_len) % self.capacity
        self.size = min(self.capacity, self.size + t_len)

    def _valid_start(self):
        """Oldest stored slot whose episode's later transitions are all still stored."""
        return 0 if self.size < self.capacity else self.pos

    def sample(self, n):
        """(batch size) => dict of obs, act, goal (relabelled), obs2, reward, relabelled (mask),
        index and future index (for tests)."""
        idx = (self._valid_start() + self.rng.integers(0, self.size, n)) % self.capacity
        goal = self.goal[idx].copy()
        relabel = self.rng.random(n) < self.future_p
        # future: the achieved goal after a transition j of the same episode, j uniform in
        # [t, T-1] (a goal achieved at a later state t+1..T)
        offset = np.floor(self.rng.random(n) * (self.left[idx] + 1)).astype(np.int64)
        fut = (idx + offset) % self.capacity
        goal[relabel] = self.ag2[fut[relabel]]
        reward = np.asarray(self.compute_reward(self.ag2[idx], goal, {}), dtype=np.float64)
        if reward.shape != (n,):
            raise RuntimeError("the env's compute_reward returned shape %s for %d goals"
                               % (reward.shape, n))
        return {"obs": self.obs[idx], "act": self.act[idx], "goal": goal,
                "obs2": self.obs2[idx], "ag": self.ag[idx], "ag2": self.ag2[idx],
                "reward": reward, "relabelled": relabel, "index": idx, "future": np.where(relabel, fut, -1)}


# ---------------------------------------------------------------------------------------------
# networks

class Ensemble(nn.Module):
    """E independent MLPs of the same shape evaluated in one batched matmul per layer:
    (E, B, in) or (B, in) => (E, B, out). ReLU between layers (as SAC's and TQC's papers)."""

    def __init__(self, members, n_in, hidden, n_out):
        super().__init__()
        sizes = [n_in] + list(hidden) + [n_out]
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for a, b in zip(sizes[:-1], sizes[1:]):
            bound = 1.0 / math.sqrt(a)  # torch.nn.Linear's default initialisation
            self.weights.append(nn.Parameter(torch.empty(members, a, b).uniform_(-bound, bound)))
            self.biases.append(nn.Parameter(torch.empty(members, 1, b).uniform_(-bound, bound)))
        self.members = members

    def forward(self, x):
        if x.dim() == 2:
            x = x.unsqueeze(0).expand(self.members, -1, -1)
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases)):
            x = torch.baddbmm(b, x, w)
            if i < last:
                x = F.relu(x)
        return x


LOG_STD_MIN, LOG_STD_MAX = -20.0, 2.0


class SquashedGaussianActor(nn.Module):
    """SAC's policy (Haarnoja et al. 2018, appendix C): a Gaussian over u, action tanh(u) in
    [-1, 1], log-likelihood corrected by the tanh's Jacobian."""

    def __init__(self, n_in, hidden, act_dim):
        super().__init__()
        self.body = Ensemble(1, n_in, hidden[:-1], hidden[-1])
        self.head = nn.Linear(hidden[-1], 2 * act_dim)
        self.act_dim = act_dim

    def forward(self, x, deterministic=False, with_log_prob=True):
        h = F.relu(self.body(x)[0])
        mean, log_std = self.head(h).split(self.act_dim, dim=-1)
        if deterministic:
            return torch.tanh(mean), None
        log_std = log_std.clamp(LOG_STD_MIN, LOG_STD_MAX)
        std = log_std.exp()
        u = mean + std * torch.randn_like(mean)
        a = torch.tanh(u)
        if not with_log_prob:
            return a, None
        # log N(u; mean, std) - sum log(1 - tanh(u)^2), the latter as 2 (log 2 - u -
        # softplus(-2u)), exact and stable for large |u|
        logp = (-0.5 * ((u - mean) / std) ** 2 - log_std - 0.5 * math.log(2 * math.pi)).sum(-1)
        logp = logp - (2.0 * (math.log(2.0) - u - F.softplus(-2.0 * u))).sum(-1)
        return a, logp


def soft_update(target, source, tau):
    with torch.no_grad():
        for t, s in zip(target.parameters(), source.parameters()):
            t.mul_(1.0 - tau).add_(s, alpha=tau)


class EntropyTemperature(nn.Module):
    """SAC's automatic temperature (Haarnoja et al. 2018, section 5): alpha minimises
    E[-alpha (log pi(a|s) + target entropy)], target entropy -|A|."""

    def __init__(self, act_dim, lr, init=1.0):
        super().__init__()
        self.log_alpha = nn.Parameter(torch.tensor(math.log(init)))
        self.target = -float(act_dim)
        self.opt = torch.optim.Adam([self.log_alpha], lr=lr)

    @property
    def alpha(self):
        return self.log_alpha.exp().detach()

    def update(self, logp):
        loss = -(self.log_alpha * (logp.detach() + self.target)).mean()
        self.opt.zero_grad()
        loss.backward()
        self.opt.step()
        return loss.item()


# ---------------------------------------------------------------------------------------------
# the goal env: what the learner needs of it

def _unwrap(env):
    return getattr(env, "unwrapped", env)


def find_compute_reward(env):
    """(vector goal env) => its vectorised compute_reward: the vector env's own, else that of its
    first sub-env (gymnasium SyncVectorEnv's envs[0].unwrapped)."""
    for e in (env, _unwrap(env)):
        f = getattr(e, "compute_reward", None)
        if callable(f):
            return f
    subs = getattr(_unwrap(env), "envs", None)
    if subs:
        f = getattr(_unwrap(subs[0]), "compute_reward", None)
        if callable(f):
            return f
    raise Refused("the env has no compute_reward (not a goal env: Gymnasium-Robotics' "
                  "contract, e.g. armenv/Reach-v1)")


def env_identity(env):
    """(vector goal env) => what a checkpoint must match: for an armenv server the spec's task,
    goal reward, model, joints, observation layout and goal fields; else the env's own
    `identity` dict."""
    u = _unwrap(env)
    spec = getattr(u, "server_spec", None)
    if spec is not None:
        raw = getattr(spec, "raw", None)
        goal = (getattr(spec, "goal_achieved_field", None),
                getattr(spec, "goal_desired_field", None))
        return {"task": spec.task, "reward": getattr(spec, "goal_reward", None),
                "model": getattr(raw, "model_name", None),
                "joints": list(spec.joint_names),
                "obs_layout": sorted([k, int(v[0]), int(v[1])]
                                     for k, v in spec.obs_fields.items()),
                "goal": [str(x) for x in goal],
                "mode": getattr(u, "mode_name", None),
                "spec_hash": int(spec.spec_hash), "server": spec.server_name}
    ident = getattr(u, "identity", None)
    if isinstance(ident, dict):
        return dict(ident)
    return {"task": type(u).__name__}


def check_identity(saved, current, what):
    """(checkpoint's identity, env's identity, checkpoint path) => Refused naming the first
    difference."""
    for k in IDENTITY_KEYS:
        if k in saved or k in current:
            if saved.get(k) != current.get(k):
                raise Refused("%s was trained on another %s: %s %r, this env has %r" % (
                    what, "arm" if k in ("model", "joints") else "task or layout", k,
                    saved.get(k), current.get(k)))


class GoalVec:
    """The learner's view of a Gymnasium vector goal env with NEXT_STEP autoreset: sizes, the
    action mapping from [-1, 1], and stepping in two halves (step_async, then step_wait) so
    that the learner's updates run while the env steps: through the env's own step_async /
    step_wait when it has them (Gymnasium's AsyncVectorEnv), else with env.step on a worker
    thread (the client waits for the server's reply in the compiled module's C++ client, which
    lets go of Python's lock, and torch's kernels let go of it too). threaded=False steps in
    step_wait, after the updates."""

    def __init__(self, env, threaded=True):
        self.env = env
        self.num_envs = env.num_envs
        sp = env.single_observation_space
        try:
            self.obs_dim = int(np.prod(sp["observation"].shape))
            self.goal_dim = int(np.prod(sp["desired_goal"].shape))
            if int(np.prod(sp["achieved_goal"].shape)) != self.goal_dim:
                raise Refused("the env's achieved_goal and desired_goal differ in size")
        except (KeyError, TypeError, IndexError):
            raise Refused("the env's observation is not a goal env's Dict {observation, "
                          "achieved_goal, desired_goal}")
        a = env.single_action_space
        self.act_dim = int(np.prod(a.shape))
        self.low = np.asarray(a.low, dtype=np.float64).reshape(-1)
        self.high = np.asarray(a.high, dtype=np.float64).reshape(-1)
        if not (np.all(np.isfinite(self.low)) and np.all(np.isfinite(self.high))):
            raise Refused("the env's action space is unbounded; the learners act in a box")
        self.compute_reward = find_compute_reward(env)
        self.identity = env_identity(env)
        self.identity.update(obs_dim=self.obs_dim, goal_dim=self.goal_dim,
                             action_dim=self.act_dim)
        if callable(getattr(env, "step_async", None)) and \
                callable(getattr(env, "step_wait", None)):
            self.stepping = "env"
        else:
            self.stepping = "thread" if threaded else "sync"
        self._pool = None
        self._pending = None

    def to_env(self, a):
        """[-1, 1] => the env's action box."""
        return self.low + (np.clip(a, -1.0, 1.0) + 1.0) * 0.5 * (self.high - self.low)

    def reset(self, seed):
        obs, _ = self.env.reset(seed=seed)
        return obs

    def step_async(self, a):
        act = self.to_env(a)
        if self.stepping == "env":
            self.env.step_async(act)
        elif self.stepping == "thread":
            if self._pool is None:
                from concurrent.futures import ThreadPoolExecutor
                self._pool = ThreadPoolExecutor(1, thread_name_prefix="env-step")
            self._pending = self._pool.submit(self.env.step, act)
        else:
            self._pending = act

    def step_wait(self):
        if self.stepping == "env":
            return self.env.step_wait()
        pending, self._pending = self._pending, None
        if self.stepping == "thread":
            return pending.result()  # re-raises the step's exception here
        return self.env.step(pending)

    def close(self):
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None


def success_of(info, i, terminated):
    """(vector info, env row, terminated) => the episode's success: info["is_success"] of its
    last step (Gymnasium-Robotics), else `terminated` (a task that ends on success)."""
    s = info.get("is_success") if isinstance(info, dict) else None
    if s is not None:
        mask = info.get("_is_success")
        if mask is None or mask[i]:
            return bool(s[i])
    return bool(terminated)


# ---------------------------------------------------------------------------------------------
# training

class Timer:
    def __init__(self):
        self.t = {}

    def add(self, key, dt):
        self.t[key] = self.t.get(key, 0.0) + dt


def default_config():
    """The learners' settings (HER's and the zoo's choices for Fetch tasks, on a CPU budget)."""
    return {"total_steps": 20000, "buffer_size": 1_000_000, "batch_size": 256,
            "hidden": [256, 256], "lr": 1e-3, "gamma": 0.98, "tau": 0.05,
            "learning_starts": 500, "updates_per_step": 1.0, "her_k": 4, "seed": 0,
            "clip_target": True, "log_every": 2000, "async_step": True,
            "alpha_init": 1.0, "max_wall_s": None, "demos": 0, "bc_weight": 0.0,
            "demo_batch_size": 128}


def train(algo_cls, env, cfg, out=None, name="offpolicy", log=print):
    """(algorithm class, vector goal env (Gymnasium), settings, output folder or None) =>
    (algorithm, input normaliser, summary dict). Writes OUT/NAME.npz, OUT/NAME_curve.csv and
    OUT/NAME_curve.png when out is given."""
    torch.manual_seed(cfg["seed"])
    rng = np.random.default_rng(cfg["seed"])
    g = GoalVec(env, threaded=bool(cfg.get("async_step")))
    n = g.num_envs
    buf = HerBuffer(cfg["buffer_size"], g.obs_dim, g.goal_dim, g.act_dim, g.compute_reward,
                    cfg["her_k"], rng)
    norm = InputNormalizer(g.obs_dim, g.goal_dim)
    algo = algo_cls(InputNormalizer.dim(g.obs_dim, g.goal_dim), g.act_dim, cfg)
    timer = Timer()
    use_async = g.stepping != "sync"
    obs = g.reset(cfg["seed"])
    staging = [[] for _ in range(n)]
    reset_next = np.zeros(n, dtype=bool)  # the env's next step is its autoreset step
    ep_return = np.zeros(n)
    returns, successes, rows = [], [], []
    steps, updates, owed = 0, 0, 0.0
    start = time.monotonic()
    next_log = cfg["log_every"]
    last_losses = {}
    log("%s: %d envs, obs %d, goal %d, actions %d, buffer %d, her k %d, %s" % (
        name, n, g.obs_dim, g.goal_dim, g.act_dim, cfg["buffer_size"], cfg["her_k"],
        {"env": "the env's step_async/step_wait", "thread": "env steps on a thread",
         "sync": "synchronous"}[g.stepping]))
    stopped = "total_steps"
    demo = None
    if cfg.get("demos"):
        import demos  # the scripted policy's demonstrations (demos.py)
        demo = demos.DemoPolicy(env, n)
    demo_eps, demo_buf, demo_success = [], None, []
    while steps < cfg["total_steps"]:
        t0 = time.monotonic()
        # a wall-time cap (a shared machine's deadline): stop between two vector steps
        if cfg.get("max_wall_s") is not None and t0 - start >= cfg["max_wall_s"]:
            stopped = "max_wall_s"
            break
        demoing = demo is not None and len(demo_eps) < cfg["demos"]
        if demoing:
            a = demo.act(obs)
        elif steps < cfg["learning_starts"]:
            a = rng.uniform(-1.0, 1.0, (n, g.act_dim))
        else:
            x = torch.as_tensor(norm(obs["observation"], obs["desired_goal"],
                                     obs["achieved_goal"]))
            with torch.no_grad():
                a = algo.actor(x)[0].numpy().astype(np.float64)
        timer.add("act", time.monotonic() - t0)
        t0 = time.monotonic()
        g.step_async(a)
        timer.add("env_send", time.monotonic() - t0)
        steps += n
        # the updates this step owes run while the server steps (asynchronous) or after it
        if steps > cfg["learning_starts"] and buf.size >= cfg["batch_size"]:
            owed += n * cfg["updates_per_step"]
        t0 = time.monotonic()
        while owed >= 1.0:
            b = batch_tensors(buf.sample(cfg["batch_size"]), norm)
            if demo_buf is not None and cfg.get("bc_weight", 0.0) > 0:
                b["demo"] = batch_tensors(demo_buf.sample(cfg["demo_batch_size"]), norm)
                b["bc_weight"] = cfg["bc_weight"]
            last_losses = algo.update(b)
            owed -= 1.0
            updates += 1
        timer.add("update", time.monotonic() - t0)
        t0 = time.monotonic()
        obs2, reward, term, trunc, info = g.step_wait()
        timer.add("env_wait", time.monotonic() - t0)
        t0 = time.monotonic()
        for i in range(n):
            if reset_next[i]:
                continue  # the autoreset step: its action was ignored
            staging[i].append((obs["observation"][i], a[i], obs["desired_goal"][i],
                               obs2["observation"][i], obs2["achieved_goal"][i],
                               obs["achieved_goal"][i]))
            ep_return[i] += reward[i]
            if term[i] or trunc[i]:
                ep = staging[i]
                o, act, goal, o2, ag2, ag = (np.array(c) for c in zip(*ep))
                buf.add_episode(o, act, goal, o2, ag2, ag)
                if demoing:
                    demo_eps.append((o, act, goal, o2, ag2, ag))
                    demo_success.append(success_of(info, i, term[i]))
                norm.obs.update(o)
                norm.goal.update(np.concatenate([goal, ag2]))
                returns.append(float(ep_return[i]))
                successes.append(success_of(info, i, term[i]))
                staging[i], ep_return[i] = [], 0.0
        reset_next = np.logical_or(term, trunc)
        obs = obs2
        if demoing and len(demo_eps) >= cfg["demos"]:
            # the demonstrations also go to a buffer of their own for the cloning term
            demo_buf = HerBuffer(sum(len(e[0]) for e in demo_eps), g.obs_dim, g.goal_dim,
                                 g.act_dim, g.compute_reward, cfg["her_k"], rng)
            for e in demo_eps:
                demo_buf.add_episode(*e)
            log("%s: %d demonstrations (the scripted policy), %d env steps, success %.2f" % (
                name, len(demo_eps), demo_buf.size, float(np.mean(demo_success))))
        timer.add("store", time.monotonic() - t0)
        if steps >= next_log or steps >= cfg["total_steps"] or (
                cfg.get("max_wall_s") is not None
                and time.monotonic() - start >= cfg["max_wall_s"]):
            next_log += cfg["log_every"]
            wall = time.monotonic() - start
            succ = float(np.mean(successes[-100:])) if successes else float("nan")
            ret = float(np.mean(returns[-100:])) if returns else float("nan")
            rows.append((steps, ret, succ, len(returns)))
            log("%s: steps %7d  episodes %5d  return %8.2f  success %.3f  updates %7d  %s "
                "%5.0f steps/s  server wait %.0f%%  wall %.0fs" % (
                    name, steps, len(returns), ret, succ, updates,
                    " ".join("%s %.3g" % kv for kv in sorted(last_losses.items())),
                    steps / wall, 100 * timer.t.get("env_wait", 0) / wall, wall))
            if out:
                write_curve(os.path.join(out, name + "_curve.csv"), rows)
    wall = time.monotonic() - start
    g.close()
    summary = {"env_steps": steps, "updates": updates, "episodes": len(returns),
               "wall_s": wall, "steps_per_s": steps / wall,
               "server_wait_share": timer.t.get("env_wait", 0.0) / wall,
               "times_s": dict(timer.t), "async": use_async, "stepping": g.stepping,
               "stopped_by": stopped,
               "demos": len(demo_eps),
               "demo_success": float(np.mean(demo_success)) if demo_success else None,
               "train_success_last100": float(np.mean(successes[-100:])) if successes else None}
    if out:
        save_checkpoint(os.path.join(out, name + ".npz"), algo, norm, g, cfg, name, summary)
        write_curve(os.path.join(out, name + "_curve.csv"), rows)
        plot_curve(os.path.join(out, name + "_curve.csv"), os.path.join(out, name + "_curve.png"),
                   "%s seed %d" % (name, cfg["seed"]))
    return algo, norm, summary


def batch_tensors(b, norm):
    return {"x": torch.as_tensor(norm(b["obs"], b["goal"], b["ag"])),
            "x2": torch.as_tensor(norm(b["obs2"], b["goal"], b["ag2"])),
            "a": torch.as_tensor(b["act"]),
            "r": torch.as_tensor(b["reward"], dtype=torch.float32)}


def write_curve(path, rows):
    with open(path + ".tmp", "w", newline="") as f:
        w = csv.writer(f)
        # ppo_reach.py's columns (plot_curves.py reads them)
        w.writerow(["env_steps", "mean_return", "success_rate", "episodes"])
        w.writerows(rows)
    os.replace(path + ".tmp", path)


def plot_curve(csv_path, png_path, label):
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return
    import plot_curves
    plot_curves.main(["--out", png_path, "--title", "%s: training episodes (sampled actions)"
                      % label, "%s=%s" % (label, csv_path)])


# ---------------------------------------------------------------------------------------------
# evaluation

def evaluate(actor, norm, env, episodes, seed):
    """(actor, normaliser, vector goal env, episodes, seed) => (success rate, episodes): the
    deterministic policy (tanh of the Gaussian's mean); env i runs a number of episodes fixed
    before any result (episodes // N, one more for the first episodes % N envs)."""
    g = GoalVec(env, threaded=False)
    n = g.num_envs
    quota = np.array([episodes // n + (1 if i < episodes % n else 0) for i in range(n)])
    counts = np.zeros(n, dtype=int)
    wins = np.zeros(n, dtype=int)
    obs = g.reset(seed)
    reset_next = np.zeros(n, dtype=bool)
    while (counts < quota).any():
        x = torch.as_tensor(norm(obs["observation"], obs["desired_goal"],
                                 obs["achieved_goal"]))
        with torch.no_grad():
            a = actor(x, deterministic=True)[0].numpy().astype(np.float64)
        g.step_async(a)
        obs, _, term, trunc, info = g.step_wait()
        for i in range(n):
            if not reset_next[i] and (term[i] or trunc[i]) and counts[i] < quota[i]:
                counts[i] += 1
                wins[i] += int(success_of(info, i, term[i]))
        reset_next = np.logical_or(term, trunc)
    total = int(counts.sum())
    return float(wins.sum()) / total, total


# ---------------------------------------------------------------------------------------------
# checkpoints: an .npz of arrays plus one JSON document (no pickle: a checkpoint cannot carry
# code), with the env's identity

def save_checkpoint(path, algo, norm, g, cfg, name, summary):
    meta = {"version": CHECKPOINT_VERSION, "algorithm": name, "identity": g.identity,
            "hidden": list(cfg["hidden"]), "train_seed": cfg["seed"],
            "train_envs": g.num_envs, "settings": {k: v for k, v in cfg.items()},
            "summary": summary}
    arrays = {"actor/" + k: v.detach().cpu().numpy() for k, v in algo.actor.state_dict().items()}
    arrays.update(norm.state())
    arrays["meta.json"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    with open(path + ".tmp", "wb") as f:
        np.savez(f, **arrays)
    os.replace(path + ".tmp", path)


def load_checkpoint(path, name):
    """(path, algorithm name) => (meta, arrays); Refused with one line for a missing, foreign or
    oversized file, or one of another algorithm."""
    import zipfile
    try:
        if not os.path.isfile(path):
            raise Refused("%s: no such checkpoint file" % path)
        with zipfile.ZipFile(path) as z:
            if sum(i.file_size for i in z.infolist()) > CHECKPOINT_MAX_BYTES:
                raise Refused("%s: the checkpoint unpacks to more than %d bytes"
                              % (path, CHECKPOINT_MAX_BYTES))
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        meta = json.loads(arrays.pop("meta.json").tobytes().decode())
    except Refused:
        raise
    except Exception as e:  # noqa: BLE001 - any unreadable file is one line
        raise Refused("%s: not a checkpoint of this learner (%s)" % (path, str(e).split("\n")[0]))
    if meta.get("version") != CHECKPOINT_VERSION or meta.get("algorithm") != name:
        raise Refused("%s: a checkpoint of %r version %s, not of %s version %d" % (
            path, meta.get("algorithm"), meta.get("version"), name, CHECKPOINT_VERSION))
    return meta, arrays


def restore_actor(meta, arrays, in_dim, act_dim):
    actor = SquashedGaussianActor(in_dim, meta["hidden"], act_dim)
    actor.load_state_dict({k[len("actor/"):]: torch.as_tensor(v) for k, v in arrays.items()
                           if k.startswith("actor/")})
    return actor


def evaluate_checkpoint(path, name, env, episodes, seed):
    """(checkpoint, algorithm name, vector goal env, episodes, seed) => (rate, episodes, meta);
    Refused for a checkpoint of another task or arm, or an evaluation seed whose envs' seeds
    overlap the training envs' (the targets must be new)."""
    meta, arrays = load_checkpoint(path, name)
    g = GoalVec(env, threaded=False)
    check_identity(meta["identity"], g.identity, path)
    s0, n0 = meta["train_seed"], meta["train_envs"]
    if s0 - g.num_envs < seed < s0 + n0:
        raise Refused("--seed %d overlaps the training seeds %d..%d of %s (env k of a vector "
                      "env seeded s runs seed s + k): evaluate on seeds of their own, e.g. "
                      "--seed %d" % (seed, s0, s0 + n0 - 1, path, s0 + 1000))
    norm = InputNormalizer(g.obs_dim, g.goal_dim)
    norm.load(arrays)
    actor = restore_actor(meta, arrays, InputNormalizer.dim(g.obs_dim, g.goal_dim), g.act_dim)
    rate, total = evaluate(actor, norm, env, episodes, seed)
    return rate, total, meta


# ---------------------------------------------------------------------------------------------
# the command line (the same as ppo_reach.py's)

def parser(name, description):
    import argparse
    d = default_config()
    p = argparse.ArgumentParser(prog=name + ".py", description=description)
    p.add_argument("--server", default=None, help="the armenv server's name")
    p.add_argument("--url", default=None, help="LCM URL (default: $LCM_DEFAULT_URL)")
    p.add_argument("--mode", default="ee_delta_pos", help="the env's action mode")
    p.add_argument("--envs", type=int, default=2, help="envs stepped together")
    p.add_argument("--total-steps", type=int, default=d["total_steps"])
    p.add_argument("--out", default=name + "_out")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--eval", default=None, metavar="CKPT",
                   help="evaluate this checkpoint instead of training")
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--her-k", type=int, default=d["her_k"],
                   help="relabelled goals per real one (future strategy; ratio k/(k+1))")
    p.add_argument("--buffer-size", type=int, default=d["buffer_size"])
    p.add_argument("--batch-size", type=int, default=d["batch_size"])
    p.add_argument("--hidden", type=int, nargs="+", default=d["hidden"])
    p.add_argument("--lr", type=float, default=d["lr"])
    p.add_argument("--gamma", type=float, default=d["gamma"])
    p.add_argument("--tau", type=float, default=d["tau"])
    p.add_argument("--learning-starts", type=int, default=d["learning_starts"])
    p.add_argument("--updates-per-step", type=float, default=d["updates_per_step"])
    p.add_argument("--alpha-init", type=float, default=d["alpha_init"],
                   help="the entropy temperature's first value (tuned from there)")
    p.add_argument("--log-every", type=int, default=d["log_every"])
    p.add_argument("--max-wall-s", type=float, default=None,
                   help="stop training after this many seconds (then checkpoint as at the end; "
                        "the summary's env_steps say how far it got)")
    p.add_argument("--sync", action="store_true",
                   help="step the env, then update (default: update while the server steps)")
    p.add_argument("--demos", type=int, default=0,
                   help="first run the scripted policy (scripted_policy.py) for this many "
                        "episodes, into the replay buffer (their env steps count in "
                        "--total-steps; ee_delta_pos, the object tasks and reach)")
    p.add_argument("--bc-weight", type=float, default=0.0,
                   help="with --demos: the weight of the Q-filtered behaviour-cloning term on "
                        "the demonstrations in the actor's loss (Nair et al. 2018; 0: none)")
    p.add_argument("--demo-batch-size", type=int, default=d["demo_batch_size"],
                   help="demonstration transitions per update for the cloning term")
    p.add_argument("--torch-threads", type=int, default=1)
    from armenv_client.cli import add_backend_arguments
    return add_backend_arguments(p)


def config_from_args(args):
    cfg = default_config()
    cfg.update(total_steps=args.total_steps, buffer_size=args.buffer_size,
               batch_size=args.batch_size, hidden=list(args.hidden), lr=args.lr,
               gamma=args.gamma, tau=args.tau, learning_starts=args.learning_starts,
               updates_per_step=args.updates_per_step, her_k=args.her_k, seed=args.seed,
               log_every=args.log_every, async_step=not args.sync,
               alpha_init=args.alpha_init, max_wall_s=args.max_wall_s, demos=args.demos,
               bc_weight=args.bc_weight, demo_batch_size=args.demo_batch_size)
    return cfg


def check_args(args):
    for k in ("envs", "total_steps", "episodes", "batch_size", "buffer_size"):
        if getattr(args, k) < 1:
            raise Refused("--%s must be at least 1, got %d" % (k.replace("_", "-"),
                                                              getattr(args, k)))
    if args.her_k < 0:
        raise Refused("--her-k must be >= 0, got %d" % args.her_k)
    if not 0.0 < args.gamma < 1.0 or not 0.0 < args.tau <= 1.0:
        raise Refused("--gamma must be in (0, 1) and --tau in (0, 1]")
    if args.max_wall_s is not None and not args.max_wall_s > 0:
        raise Refused("--max-wall-s must be > 0, got %g" % args.max_wall_s)
    if not args.alpha_init > 0:
        raise Refused("--alpha-init must be > 0, got %g" % args.alpha_init)
    if args.demos < 0 or not args.bc_weight >= 0 or args.demo_batch_size < 1:
        raise Refused("--demos and --bc-weight must be >= 0 and --demo-batch-size >= 1")
    if args.bc_weight > 0 and args.demos == 0:
        raise Refused("--bc-weight %g clones demonstrations: give --demos N" % args.bc_weight)
    if args.updates_per_step < 0 or any(h < 1 for h in args.hidden):
        raise Refused("--updates-per-step must be >= 0 and every --hidden size >= 1")


GOAL_REWARDS = ("sparse", "dense")


def make_server_env(args):
    """(args) => the goal vector env (armenv_client.VectorArmEnv, Dict observations,
    compute_reward) of --server's first --envs envs, with the task and the reward kind its spec
    serves; Refused with one line when the server serves no goal reward."""
    from armenv_client import VectorArmEnv
    from armenv_client.cli import env_kwargs
    try:
        # --server NAME, or --backend local --model MJCF (with --task and --reward as serve's)
        kw = env_kwargs(args)
        probe = VectorArmEnv(num_envs=1, mode=args.mode, **kw)
    except (ValueError, RuntimeError) as e:
        raise Refused(str(e).split("\n")[0])
    spec = probe.server_spec
    probe.close()
    reward = getattr(spec, "goal_reward", None)
    if reward not in GOAL_REWARDS:
        raise Refused("server %r serves the %r task with %s reward, not a goal reward: start it "
                      "with a goal reward, e.g. armenv serve --model MJCF --task %s --reward "
                      "sparse" % (spec.server_name, spec.task,
                                  "the task's own" if reward in (None, "task") else repr(reward),
                                  spec.task if spec.task != "none" else "reach"))
    if kw.get("backend") != "local" and args.envs > spec.num_envs:
        raise Refused("--envs %d: server %r has %d envs" % (args.envs, spec.server_name,
                                                            spec.num_envs))
    if kw.get("backend") != "local":
        kw["server"] = spec.server_name
    kw.update(task=spec.task, reward=reward)
    try:
        return VectorArmEnv(num_envs=args.envs, mode=args.mode, **kw)
    except (ValueError, RuntimeError) as e:
        raise Refused(str(e).split("\n")[0])


def main(name, algo_cls, description, argv=None, make_env=None):
    """The learner's command line: train (--server, --total-steps, --out, --seed) or --eval CKPT
    --episodes N --seed S printing `success rate X over N episodes`. Bad input: one line, exit
    1."""
    p = parser(name, description)
    from armenv_client.cli import check_backend_arguments
    args = check_backend_arguments(p, p.parse_args(argv))
    torch.set_num_threads(args.torch_threads)
    env = None
    try:
        check_args(args)
        env = (make_env or make_server_env)(args)
        if args.eval:
            rate, total, _ = evaluate_checkpoint(args.eval, name, env, args.episodes, args.seed)
            print("%s: success rate %.3f over %d episodes" % (name, rate, total), flush=True)
            return 0
        os.makedirs(args.out, exist_ok=True)
        cfg = config_from_args(args)
        warning = blas_warning()
        if warning:
            print("%s: %s" % (name, warning), flush=True)  # stdout: errors alone go to stderr
        _, _, summary = train(algo_cls, env, cfg, args.out, name,
                              log=lambda s: print(s, flush=True))
        print("%s: trained %d env steps in %.0f s (%.0f steps/s, server wait %.0f%%)%s; "
              "checkpoint %s" % (name, summary["env_steps"], summary["wall_s"],
                                 summary["steps_per_s"], 100 * summary["server_wait_share"],
                                 ", stopped by --max-wall-s %g of --total-steps %d" % (
                                     args.max_wall_s, args.total_steps)
                                 if summary["stopped_by"] == "max_wall_s" else "",
                                 os.path.join(args.out, name + ".npz")), flush=True)
        with open(os.path.join(args.out, name + "_summary.json"), "w") as f:
            json.dump(summary, f, indent=1)
        return 0
    except Refused as e:
        print("%s: %s" % (name, e), file=sys.stderr)
        return 1
    except (ValueError, RuntimeError, OSError) as e:
        print("%s: %s" % (name, str(e).split("\n")[0]), file=sys.stderr)
        return 1
    finally:
        if env is not None:
            env.close()
