"""Gymnasium envs over the protocol: ArmEnv (one env id) and VectorArmEnv (N ids).

When `import gymnasium` works, ArmEnv is a gymnasium.Env and VectorArmEnv a
gymnasium.vector.VectorEnv, their spaces are gymnasium.spaces.Box, and the ids armenv/Reach-v0,
armenv/Track-v0 and the goal envs' (armenv/Reach-v1, ...) are registered
(armenv_client/registration.py). Without Gymnasium the same classes run on small stand-ins (the
client's Box, a np.random.Generator np_random) with the same API, so Gymnasium stays optional.

Goal envs (goal.py; Gymnasium-Robotics' convention, for HER): with reward="sparse" or "dense"
the server must serve a goal task with that reward, and the observation is the Dict
{"observation", "achieved_goal", "desired_goal"} built from the spec's goal fields;
compute_reward / compute_terminated / compute_truncated recompute the server's values from any
goals, vectorised; info["is_success"] is the server's success flag (every env has it).

Seeding (docs/protocol.md, "Python client"): reset(seed=s) sends s to the server, which reseeds the env's
RNG; reset() sends no seed and the env continues its own stream, so reset(seed=s); reset() is
reproducible. A vector env seeded with an int s gives env k the seed derive_env_seed(s, k) =
s + k, the rule of Gymnasium's SyncVectorEnv, C++ Batch::ResetAll and `armenv rollout`; a list
gives each env its own seed (None: that env continues its stream).

Autoreset (the server's, docs/env.md "Episodes"): after a step that ends an episode, the server's
next step ignores its action and starts a new episode (NEXT_STEP: reward 0, terminated and
truncated False, the reset's info). VectorArmEnv passes that through with autoreset_mode
NEXT_STEP (the default) or, with SAME_STEP, resets the ended envs within the step and returns
their last observation and info under info["final_obs"] / info["final_info"]. ArmEnv needs a
reset() after the end of an episode, like every Gymnasium env.
"""
import enum
import os

import numpy as np

from .client import (STEP_FIRST, Box, Client, Lcm, Pool, check_auth_key, derive_env_seed,
                     load_module)
from .goal import GOAL_REWARDS, GoalLayout, check_served, start_hint

# the oldest Gymnasium the client runs on: 1.1 has gymnasium.vector.AutoresetMode (NEXT_STEP,
# SAME_STEP), which the vector env's autoreset follows; an older one (CleanRL pins 0.29) is
# refused with one message instead of being taken for no Gymnasium at all
MIN_GYMNASIUM = (1, 1)


def _version_tuple(text):
    """("1.4.0", "0.29.1", "1.1.0rc1") => (1, 4, 0), (0, 29, 1), (1, 1, 0)."""
    out = []
    for part in str(text).split(".")[:3]:
        digits = ""
        for ch in part:
            if not ch.isdigit():
                break
            digits += ch
        out.append(int(digits or 0))
    return tuple(out)


def check_gymnasium_version(module):
    """(the imported gymnasium module) => nothing; ImportError naming the version needed when
    it is older than MIN_GYMNASIUM."""
    version = getattr(module, "__version__", "unknown")
    if version == "unknown" or _version_tuple(version) < MIN_GYMNASIUM:
        raise ImportError(
            "armenv_client needs Gymnasium >= %s, found gymnasium %s at %s: upgrade it "
            "(python3 -m pip install 'gymnasium>=%s') or take it off sys.path to use the client "
            "without Gymnasium" % (".".join(map(str, MIN_GYMNASIUM)), version,
                                   os.path.dirname(getattr(module, "__file__", "?") or "?"),
                                   ".".join(map(str, MIN_GYMNASIUM))))


try:
    import gymnasium
except ImportError:
    gymnasium = None
if gymnasium is not None:
    check_gymnasium_version(gymnasium)
    from gymnasium import spaces as _gym_spaces
    from gymnasium.vector import AutoresetMode
    from gymnasium.vector.utils import batch_space as _batch_space
    HAVE_GYMNASIUM = True
    _EnvBase = gymnasium.Env
    _VectorEnvBase = gymnasium.vector.VectorEnv
else:
    HAVE_GYMNASIUM = False

    class AutoresetMode(enum.Enum):
        """Gymnasium's vector autoreset modes (gymnasium.vector.AutoresetMode)."""
        NEXT_STEP = "NextStep"
        SAME_STEP = "SameStep"
        DISABLED = "Disabled"

    class _EnvBase:
        """The part of gymnasium.Env the client uses, for machines without Gymnasium."""
        metadata = {"render_modes": []}
        render_mode = None
        spec = None
        _np_random = None
        _np_random_seed = None

        def reset(self, *, seed=None, options=None):
            if seed is not None:
                self._np_random = np.random.default_rng(seed)
                self._np_random_seed = seed

        @property
        def np_random(self):
            if self._np_random is None:
                self._np_random = np.random.default_rng()
            return self._np_random

        @property
        def unwrapped(self):
            return self

    class _VectorEnvBase(_EnvBase):
        """The part of gymnasium.vector.VectorEnv the client uses."""
        closed = False

        def _add_info(self, vector_infos, env_info, env_num):
            # Gymnasium's rule: one array per key (num_envs rows) and a boolean mask `_key`
            for key, value in env_info.items():
                if key == "final_obs":
                    array = vector_infos.get("final_obs")
                    if array is None:
                        array = np.full(self.num_envs, fill_value=None, dtype=object)
                    array[env_num] = value
                elif isinstance(value, dict):
                    array = self._add_info(vector_infos.get(key, {}), value, env_num)
                else:
                    array = vector_infos.get(key)
                    if array is None:
                        if type(value) in (int, float, bool) or isinstance(value, np.number):
                            array = np.zeros(self.num_envs, dtype=type(value))
                        elif isinstance(value, np.ndarray):
                            array = np.zeros((self.num_envs,) + value.shape, dtype=value.dtype)
                        else:
                            array = np.full(self.num_envs, fill_value=None, dtype=object)
                    array[env_num] = value
                mask = vector_infos.get("_" + key, np.zeros(self.num_envs, dtype=np.bool_))
                mask[env_num] = True
                vector_infos[key] = array
                vector_infos["_" + key] = mask
            return vector_infos


class DictSpace:
    """A Gymnasium-style Dict of Boxes (spaces, sample(), contains(), seed()), for machines
    without Gymnasium."""

    def __init__(self, spaces):
        self.spaces = dict(sorted(spaces.items()))
        self.shape = None
        self.dtype = None

    def seed(self, seed):
        for k, s in enumerate(self.spaces.values()):
            s.seed(None if seed is None else int(seed) + k)

    def sample(self):
        return {k: s.sample() for k, s in self.spaces.items()}

    def contains(self, x):
        return isinstance(x, dict) and x.keys() == self.spaces.keys() and \
            all(s.contains(x[k]) for k, s in self.spaces.items())

    def __getitem__(self, key):
        return self.spaces[key]

    def __repr__(self):
        return "Dict(%s)" % ", ".join("%s: %r" % kv for kv in self.spaces.items())


# mode names in the order a learner prefers them: the first one the server has is the default
MODE_PREFERENCE = ("normalized_position", "normalized_torque", "position", "torque")


def discover_servers(lcm, wait_s=2.0, auth_key=None):
    """(Lcm, seconds, key or None) => {server name: None} for the first server heard on
    ARMENV_ANNOUNCE within the wait (C++ net::DiscoverServer: with a key, only heartbeats signed
    with it); {} when none was."""
    name = load_module().discover_server(lcm, int(round(wait_s * 1000)),
                                         None if auth_key is None else bytes(auth_key))
    return {name: None} if name else {}


def _box(low, high):
    low = np.asarray(low, dtype=np.float64)
    high = np.asarray(high, dtype=np.float64)
    if HAVE_GYMNASIUM:
        return _gym_spaces.Box(low, high, dtype=np.float64)
    return Box(low, high)


def _goal_space(layout, num_envs=None):
    """(GoalLayout, envs or None) => the Dict space of its observations (one env, or num_envs
    rows each)."""
    parts = {}
    for key, (low, high) in layout.bounds().items():
        if num_envs is not None:
            low, high = np.tile(low, (num_envs, 1)), np.tile(high, (num_envs, 1))
        parts[key] = _box(low, high)
    return _gym_spaces.Dict(parts) if HAVE_GYMNASIUM else DictSpace(parts)


def _step_info(b, i):
    """(Batch, row) => the info of one env's step, the same for ArmEnv and VectorArmEnv."""
    info = {"diverged": bool(b.diverged[i]), "episode_step": int(b.episode_step[i]),
            # the task's success after the step (Gymnasium-Robotics' key and 1.0 / 0.0 values)
            "is_success": float(b.success[i])}
    if getattr(b, "action_clipped", None) is not None:
        info["action_clipped"] = bool(b.action_clipped[i])
    # a pool's env whose server was lost: its episode was cut (truncated), and why
    lost = getattr(b, "lost", None)
    if lost is not None and lost[i]:
        info["lost"] = lost[i]
    return info


def _vector_step_info(b, rows):
    """(Batch, bool mask (N)) => Gymnasium's vector info of _step_info for the masked rows
    (what _add_info gives row by row: each key's array, zero where unmasked, and its `_key`
    mask), in one pass of numpy (no loop over envs)."""
    count = np.count_nonzero(rows)  # (faster than rows.any() / rows.all())
    if count == 0:
        return {}
    n = len(rows)
    every = count == n  # the common step: no env autoresets
    infos = {}

    def put(key, values, dtype):
        if every:
            array = values.astype(dtype)
        else:
            array = np.zeros(n, dtype=dtype)
            array[rows] = values[rows]
        infos[key] = array
        infos["_" + key] = rows.copy()
    put("diverged", b.diverged, bool)
    put("episode_step", b.episode_step, int)
    put("is_success", b.success, float)
    if getattr(b, "action_clipped", None) is not None:
        put("action_clipped", b.action_clipped, bool)
    lost = getattr(b, "lost", None)
    if lost is not None:
        # a pool's env whose server was lost: why, for the rows that have a reason
        lost_rows = rows & np.array([bool(x) for x in lost], dtype=bool)
        if lost_rows.any():
            array = np.full(n, fill_value=None, dtype=object)
            array[lost_rows] = np.asarray(lost, dtype=object)[lost_rows]
            infos["lost"] = array
            infos["_lost"] = lost_rows
    return infos


def _take_spec(conn, task, reward, mode, what, have="has"):
    """(a connection whose .spec is read, the task and reward asked for (or None), the mode
    name (None: the first of MODE_PREFERENCE served), who serves it for the messages) => the
    spec checked against them; conn.goal, conn.mode_name, conn.mode and its action bounds set.
    Raises ValueError naming `what` for a mode it does not serve."""
    check_served(conn.spec, task, reward, what)
    conn.goal = GoalLayout(conn.spec, reward) if reward in GOAL_REWARDS else None
    if mode is None:
        mode = next(n for n in MODE_PREFERENCE if n in conn.spec.modes)
    if mode not in conn.spec.modes:
        raise ValueError("%s %s no %r mode (%s %s)" % (what, have, mode, have,
                                                       sorted(conn.spec.modes)))
    conn.mode_name = mode
    conn.mode, conn.action_low, conn.action_high = conn.spec.modes[mode]


class _Connection:
    """The client of one server: finds it (by name, or the first announced one with the
    requested task), checks the task and the mode, owns the Lcm it made."""

    def __init__(self, server, mode, task, url, lcm, timeout_ms, attempts, auth_key=None,
                 reward=None):
        self.own_lcm = lcm is None
        self.lcm = lcm or Lcm(url)
        self.auth_key = auth_key
        try:
            _check_reward_kind(reward)
            if server is None:
                server = self._find(task, reward, timeout_ms, attempts)
            self.client = Client(self.lcm, server, timeout_ms=timeout_ms, attempts=attempts,
                                 auth_key=auth_key)
            self.spec = self.client.spec()
            _take_spec(self, task, reward, mode, "server %r" % server)
        except BaseException:
            self.close()
            raise
        self.metadata = {"render_modes": ["rgb_array"] if self.spec.image_shape else [],
                         "render_fps": 1.0 / self.spec.control_timestep}

    def _find(self, task, reward, timeout_ms, attempts):
        servers = discover_servers(self.lcm, auth_key=self.auth_key)
        for name in sorted(servers):
            if task is None and reward is None:
                return name
            c = Client(self.lcm, name, timeout_ms=timeout_ms, attempts=attempts,
                       auth_key=self.auth_key)
            try:
                s = c.spec()
                if (task is None or s.task == task) and (reward is None or s.goal_reward == reward):
                    return name
            finally:
                c.close()
        if task is None and reward is None:
            raise RuntimeError("no armenv server announced itself on ARMENV_ANNOUNCE")
        what = ([] if task is None else ["the %r task" % task]) + \
            ([] if reward is None else ["the %s reward" % reward])
        raise RuntimeError("no armenv server with %s announced itself on ARMENV_ANNOUNCE; %s"
                           % (" and ".join(what), start_hint(task or "reach", reward or "task")))

    def check_render_mode(self, render_mode):
        _check_render_mode(self, render_mode)

    def close(self):
        client = getattr(self, "client", None)
        if client is not None:
            client.close()
            self.client = None
        if self.own_lcm and self.lcm is not None:
            self.lcm.close()
        self.lcm = None


class _PoolConnection:
    """A pool over many servers (pool.Pool) in the place of one server's client: servers is a
    list of names, or True for every server heard on ARMENV_ANNOUNCE."""

    def __init__(self, servers, num_envs, mode, task, url, lcm, timeout_ms, attempts,
                 auth_key=None, reward=None):
        if not num_envs:
            raise ValueError("a pool over servers needs num_envs")
        self.own_lcm = lcm is None
        self.lcm = lcm or Lcm(url)
        try:
            _check_reward_kind(reward)
            names = None if servers is True else list(servers)
            self.client = Pool(self.lcm, num_envs, names, timeout_ms=timeout_ms,
                               attempts=attempts, auth_key=auth_key)
            self.spec = self.client.spec()
            _take_spec(self, task, reward, mode, "the pool's servers", have="have")
        except BaseException:
            self.close()
            raise
        self.metadata = {"render_modes": ["rgb_array"] if self.spec.image_shape else [],
                         "render_fps": 1.0 / self.spec.control_timestep}

    def check_render_mode(self, render_mode):
        _check_render_mode(self, render_mode)

    def close(self):
        client = getattr(self, "client", None)
        if client is not None:
            client.close()
            self.client = None
        if self.own_lcm and self.lcm is not None:
            self.lcm.close()
        self.lcm = None


class _LocalConnection:
    """The in-process batch (backend="local": the compiled module armenv, local.py) in the
    place of a server's client: the envs `armenv serve --model MODEL --config CONFIG --task
    TASK --reward REWARD --envs N --threads T --seed BASE_SEED` would serve, the same spec, the
    same checks and errors, without LCM. task and reward select the task and its reward as
    those flags do (the registered ids fix them)."""

    own_lcm = False
    lcm = None

    def __init__(self, model, num_envs, mode, task, reward, config=None, controllers=None,
                 num_threads=None, max_episode_steps=None, randomize=None, base_seed=0):
        from .local import LocalClient
        _check_reward_kind(reward)
        if not model:
            raise ValueError("backend='local' needs model= (an MJCF file, e.g. "
                             "mjcf/models/paper_arm5.xml)")
        module = load_module()
        batch = module.Batch(str(model), num_envs=int(num_envs or 1),
                             num_threads=0 if num_threads is None else int(num_threads),
                             config=None if config is None else str(config),
                             controllers=None if controllers is None else str(controllers),
                             task=task, reward=reward, max_episode_steps=max_episode_steps,
                             randomize=None if randomize is None else str(randomize),
                             seed=int(base_seed))
        self.client = LocalClient(batch, module)
        try:
            self.spec = self.client.spec()
            _take_spec(self, task, reward, mode, "the local batch")
        except BaseException:
            self.close()
            raise
        self.metadata = {"render_modes": [], "render_fps": 1.0 / self.spec.control_timestep}

    def check_render_mode(self, render_mode):
        if render_mode is not None:
            raise ValueError("render_mode %r: the local backend has no camera (serve the env with "
                             "armenv serve --camera-size WxH and use the LCM backend)"
                             % (render_mode,))

    def close(self):
        if self.client is not None:
            self.client.close()
            self.client = None


BACKENDS = ("lcm", "local")


def _connect(backend, local, lcm_connect):
    """(backend name, the local backend's kwargs, () => the LCM connection) => a connection."""
    if backend not in BACKENDS:
        raise ValueError("backend must be 'lcm' (a server, server=NAME) or 'local' (in process, "
                         "model=MJCF), got %r" % (backend,))
    if backend == "local":
        return _LocalConnection(**local)
    unused = sorted(k for k, v in local.items()
                    if k not in ("num_envs", "mode", "task", "reward") and v not in (None, 0))
    if unused:
        raise ValueError("%s: only with backend='local' (the LCM backend's env is the server's)"
                         % ", ".join(unused))
    return lcm_connect()


def _check_reward_kind(reward):
    if reward not in (None, "task") + GOAL_REWARDS:
        raise ValueError("reward must be None, 'task', 'sparse' or 'dense', got %r" % (reward,))


class _GoalEnvMethods:
    """compute_reward / compute_terminated / compute_truncated of a goal env (self._goal a
    GoalLayout), vectorised over leading batch dims."""

    def _goal_layout(self, what):
        if self._goal is None:
            raise AttributeError("%s: not a goal env (make it with reward='sparse' or 'dense', "
                                 "e.g. armenv/Reach-v1)" % what)
        return self._goal

    def compute_reward(self, achieved_goal, desired_goal, info):
        """(achieved goals (..., n), desired goals (..., n) float64, info: None, a dict or an
        array of dicts) => (...) float64, the server's reward for those goals bit for bit."""
        return self._goal_layout("compute_reward").compute_reward(achieved_goal, desired_goal,
                                                                  info)

    def compute_terminated(self, achieved_goal, desired_goal, info):
        """(goals as compute_reward's) => (...) bool, whether the server ends the episode."""
        return self._goal_layout("compute_terminated").compute_terminated(achieved_goal,
                                                                          desired_goal, info)

    def compute_truncated(self, achieved_goal, desired_goal, info):
        """(goals as compute_reward's) => (...) False: episodes are truncated by their length
        (the server's max_episode_steps), never by the goals."""
        return self._goal_layout("compute_truncated").compute_truncated(achieved_goal,
                                                                        desired_goal, info)


def _check_render_mode(conn, render_mode):
    if render_mode is None:
        return
    if render_mode != "rgb_array":
        raise ValueError("render_mode must be None or 'rgb_array', got %r" % (render_mode,))
    if not conn.metadata["render_modes"]:
        raise ValueError("server %r has no camera (start it with --camera-size WxH)"
                         % conn.client.server)


class VectorArmEnv(_GoalEnvMethods, _VectorEnvBase):
    """N envs of one server (or of a pool over many). reset(seed=None, options=None) ->
    (obs (N, obs_dim), info);
    step(actions (N, action_dim)) -> (obs, reward, terminated, truncated, info).

    server: its name (None: the first announced server with `task`); num_envs or env_ids: which
    of its envs (default all); servers: a list of server names (or True: every server heard on
    ARMENV_ANNOUNCE) to pool num_envs envs over, placed by the servers' capacity, each step sent
    to all at once (pool.Pool; env k's seed stays derive_env_seed(s, k) whatever server runs it,
    and an env whose server was lost ends its episode truncated with info["lost"] saying why);
    mode: a mode name of the server's spec (default the first of
    MODE_PREFERENCE it has); task: "reach" / "track" to insist on it; reward: "task",
    "sparse" or "dense" to insist on the server's reward kind, and with sparse or dense the
    goal env (Dict observations of (N, ...) arrays, compute_reward; goal.py); autoreset_mode:
    NEXT_STEP (the server's) or SAME_STEP; url or lcm: the LCM to use (an Lcm made from `url` is
    owned and closed by close()); auth_key (bytes) or auth_key_file: the key of servers started with
    --auth-key-file (requests signed, unsigned replies and heartbeats ignored)."""

    metadata = {"render_modes": ["rgb_array"], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, server=None, num_envs=None, mode=None, url=None, lcm=None, env_ids=None,
                 timeout_ms=200, attempts=25, task=None, render_mode=None,
                 autoreset_mode=AutoresetMode.NEXT_STEP, servers=None, auth_key=None,
                 auth_key_file=None, reward=None, backend="lcm", model=None, config=None,
                 controllers=None, num_threads=None, max_episode_steps=None, randomize=None,
                 base_seed=0):
        autoreset_mode = AutoresetMode(autoreset_mode)
        auth_key = check_auth_key(auth_key, auth_key_file)
        if autoreset_mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            raise ValueError("autoreset_mode must be NEXT_STEP or SAME_STEP, got %s"
                             % autoreset_mode)
        if backend == "local" and (server, servers, url, lcm, env_ids, auth_key) != (None,) * 6:
            raise ValueError("backend='local' hosts its own envs 0..num_envs-1: give no server, "
                             "servers, url, lcm, env_ids or auth key")

        def lcm_connect():
            if servers is not None:
                if server is not None or env_ids is not None:
                    raise ValueError("servers= pools envs 0..num_envs-1; give no server or "
                                     "env_ids")
                return _PoolConnection(servers, num_envs, mode, task, url, lcm, timeout_ms,
                                       attempts, auth_key, reward)
            return _Connection(server, mode, task, url, lcm, timeout_ms, attempts, auth_key,
                               reward)
        self._conn = _connect(backend, dict(
            model=model, num_envs=num_envs, mode=mode, task=task, reward=reward, config=config,
            controllers=controllers, num_threads=num_threads, max_episode_steps=max_episode_steps,
            randomize=randomize, base_seed=base_seed), lcm_connect)
        self.backend = backend
        try:
            self._conn.check_render_mode(render_mode)
        except BaseException:
            self._conn.close()
            raise
        self.lcm = self._conn.lcm
        self.client = self._conn.client
        self.server_spec = self._conn.spec
        if env_ids is None:
            env_ids = list(range(num_envs or self.server_spec.num_envs))
        self.env_ids = list(env_ids)
        self.num_envs = len(self.env_ids)
        self.mode_name, self.mode = self._conn.mode_name, self._conn.mode
        self.render_mode = render_mode
        self.autoreset_mode = autoreset_mode
        self.metadata = dict(self._conn.metadata, autoreset_mode=autoreset_mode)
        self._goal = self._conn.goal
        self.single_action_space = _box(self._conn.action_low, self._conn.action_high)
        if self._goal is not None:
            self.single_observation_space = _goal_space(self._goal)
        else:
            self.single_observation_space = _box(self.server_spec.obs_low,
                                                 self.server_spec.obs_high)
        if HAVE_GYMNASIUM:
            self.action_space = _batch_space(self.single_action_space, self.num_envs)
            self.observation_space = _batch_space(self.single_observation_space, self.num_envs)
        else:
            n = self.num_envs
            self.action_space = Box(np.tile(self._conn.action_low, (n, 1)),
                                    np.tile(self._conn.action_high, (n, 1)))
            self.observation_space = (_goal_space(self._goal, n) if self._goal is not None else
                                      Box(np.tile(self.server_spec.obs_low, (n, 1)),
                                          np.tile(self.server_spec.obs_high, (n, 1))))
        self._obs = np.zeros((self.num_envs, self.server_spec.obs_dim))

    def _out(self, obs):
        """(flat observation(s)) => what the env returns: a copy, or the goal env's Dict."""
        return self._goal.split(obs) if self._goal is not None else np.array(obs, copy=True)

    def _seeds(self, seed):
        """(None, int or list) => one seed or None per env."""
        if seed is None:
            return [None] * self.num_envs
        if isinstance(seed, (int, np.integer)):
            return [derive_env_seed(int(seed), k) for k in range(self.num_envs)]
        seeds = list(seed)
        if len(seeds) != self.num_envs:
            raise ValueError("%d seeds for %d envs" % (len(seeds), self.num_envs))
        return [None if s is None else int(s) for s in seeds]

    def _reset_rows(self, rows, seeds, options):
        """(rows of env_ids, a seed or None per row, wire options) => self._obs rows reset;
        seeded and unseeded rows go in separate requests (a request seeds all or none)."""
        for seeded in (True, False):
            sel = [r for r in rows if (seeds[r] is not None) == seeded]
            if not sel:
                continue
            b = self.client.reset_batch([self.env_ids[r] for r in sel],
                                        [seeds[r] for r in sel] if seeded else None, options)
            self._obs[sel] = b.observation

    def reset(self, *, seed=None, options=None):
        """(seed: None, int or list of num_envs ints/None; options: the server's reset options
        by name, plus Gymnasium's "reset_mask" (num_envs bools)) => (obs, info)."""
        super().reset(seed=seed if isinstance(seed, (int, np.integer)) else None)
        seeds = self._seeds(seed)
        options = dict(options or {})
        rows = list(range(self.num_envs))
        if "reset_mask" in options:
            mask = np.asarray(options.pop("reset_mask"))
            if mask.shape != (self.num_envs,) or mask.dtype != np.bool_:
                raise ValueError("reset_mask must be (%d,) bools" % self.num_envs)
            rows = [r for r in rows if mask[r]]
        if isinstance(seed, (int, np.integer)) and isinstance(self.client, Pool):
            self.client.seed = int(seed)  # the seeds of envs moved off a lost server
        self._reset_rows(rows, seeds, options)
        if isinstance(seed, (int, np.integer)):
            self.action_space.seed(int(seed))
            self.single_action_space.seed(int(seed))
        return self._out(self._obs), {}

    def step(self, actions):
        return self._finish(self.client.step_batch(self.env_ids, actions, self.mode))

    def send(self, actions):
        """(actions (N, action_dim)) => nothing: the envs step on the local batch's own thread
        while Python continues (EnvPool's send); recv() returns step()'s result. Only with
        backend='local'; another call before recv() raises."""
        if self.backend != "local":
            raise NotImplementedError("send/recv need backend='local' (step() over LCM)")
        self.client.send(self.env_ids, actions, self.mode)

    def recv(self):
        """() => (obs, reward, terminated, truncated, info) of the last send()."""
        if self.backend != "local":
            raise NotImplementedError("send/recv need backend='local' (step() over LCM)")
        return self._finish(self.client.recv(self.env_ids))

    def _finish(self, b):
        """(the step's rows) => step()'s result, autoreset as self.autoreset_mode."""
        obs = b.observation
        reward = b.reward.copy()
        terminated, truncated = b.terminated.copy(), b.truncated.copy()
        infos = {}
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            # the server's autoreset rows carry the new episode's first observation
            first = b.step_type == STEP_FIRST
            if np.count_nonzero(first):
                reward[first] = 0.0
            infos = _vector_step_info(b, ~first)
            self._obs = obs.copy()
        else:
            ended = [i for i in range(self.num_envs) if terminated[i] or truncated[i]]
            final = {i: {"final_obs": self._out(obs[i]), "final_info": _step_info(b, i)}
                     for i in ended}
            self._obs = obs.copy()
            # SAME_STEP: the ended envs start their next episode now, continuing their streams
            self._reset_rows(ended, [None] * self.num_envs, {})
            for i in range(self.num_envs):
                if i in final:
                    self._add_info(infos, final[i], i)
                else:
                    self._add_info(infos, _step_info(b, i), i)
        return self._out(self._obs), reward, terminated, truncated, infos

    def observe(self):
        """() => every env's observation now (flat, or the goal env's Dict), nothing stepped."""
        return self._out(self.client.observe_batch(self.env_ids).observation)

    def images(self):
        """() => every env's camera image now, (N, height, width, 3) uint8 (one request per env:
        one image fills most of a message)."""
        return np.stack([self.client.image(i) for i in self.env_ids])

    def render(self):
        """() => a tuple of every env's (height, width, 3) image, or None without render_mode."""
        if self.render_mode is None:
            return None
        return tuple(self.images())

    def close_extras(self, **kwargs):
        self._conn.close()

    def close(self, **kwargs):
        if self.closed:
            return
        self.close_extras(**kwargs)
        self.closed = True


class ArmEnv(_GoalEnvMethods, _EnvBase):
    """One env of a server as a Gymnasium env: reset(seed=None, options=None) -> (obs, info),
    step(action) -> (obs, reward, terminated, truncated, info); render() -> the env's camera
    image (render_mode "rgb_array", offered only when the server has a camera). The server's
    spec is `server_spec` (Gymnasium's `spec` is the registration's EnvSpec). Arguments as
    VectorArmEnv's, with env_id the server's env to drive; with reward "sparse" or "dense" a
    goal env (Dict observations, compute_reward, info["is_success"]; goal.py)."""

    # what the class can do (gymnasium.make checks it); an instance's metadata says what its
    # server can: no render modes without a camera, render_fps the control rate
    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, server=None, env_id=0, mode=None, url=None, lcm=None, render_mode=None,
                 timeout_ms=200, attempts=25, task=None, auth_key=None, auth_key_file=None,
                 reward=None, backend="lcm", model=None, config=None, controllers=None,
                 max_episode_steps=None, randomize=None, base_seed=0):
        auth_key = check_auth_key(auth_key, auth_key_file)
        if backend == "local" and ((server, url, lcm, auth_key) != (None,) * 4 or env_id != 0):
            raise ValueError("backend='local' hosts its own env: give no server, url, lcm, "
                             "env_id or auth key")
        self._conn = _connect(backend, dict(
            model=model, num_envs=1, mode=mode, task=task, reward=reward, config=config,
            controllers=controllers, num_threads=None, max_episode_steps=max_episode_steps,
            randomize=randomize, base_seed=base_seed),
            lambda: _Connection(server, mode, task, url, lcm, timeout_ms, attempts, auth_key,
                                reward))
        self.backend = backend
        try:
            self._conn.check_render_mode(render_mode)
        except BaseException:
            self._conn.close()
            raise
        self.client = self._conn.client
        self.server_spec = self._conn.spec
        self.env_id = int(env_id)
        self.mode_name, self.mode = self._conn.mode_name, self._conn.mode
        self.metadata = dict(self._conn.metadata)
        self.render_mode = render_mode
        self._goal = self._conn.goal
        self.action_space = _box(self._conn.action_low, self._conn.action_high)
        self.observation_space = (_goal_space(self._goal) if self._goal is not None else
                                  _box(self.server_spec.obs_low, self.server_spec.obs_high))

    def _out(self, obs):
        # a copy: the local backend's rows are its buffers, overwritten by the next step
        return self._goal.split(obs) if self._goal is not None else np.array(obs, copy=True)

    def reset(self, *, seed=None, options=None):
        """(seed or None: continue the env's stream, the server's reset options by name)
        => (first observation, {})."""
        super().reset(seed=seed)
        b = self.client.reset([self.env_id], None if seed is None else [int(seed)], options)
        return self._out(b.observation[0]), {}

    def step(self, action):
        a = np.asarray(action, dtype=np.float64).reshape(1, -1)
        b = self.client.step([self.env_id], a, self.mode)
        return (self._out(b.observation[0]), float(b.reward[0]), bool(b.terminated[0]),
                bool(b.truncated[0]), _step_info(b, 0))

    def render(self):
        """() => (height, width, 3) uint8 image of the env now, or None without render_mode."""
        if self.render_mode is None:
            return None
        return self.client.image(self.env_id)

    def close(self):
        if self._conn is not None:
            self._conn.close()
            self._conn = None
