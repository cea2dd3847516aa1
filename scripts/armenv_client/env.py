"""Gymnasium-style envs over the protocol: ArmEnv (one env id) and VectorArmEnv (N ids).

Autoreset (the server's, DESIGN.md "Episodes"): after a step that ends an episode
(terminated or truncated), the next step ignores its action and starts a new episode; it
returns the first observation with reward 0 and info["autoreset"] = True. ArmEnv hides this by
resetting on the next step() call if the caller did not; VectorArmEnv passes it through, as
Gymnasium's next-step autoreset vector envs do.
"""
import struct
import time

import numpy as np

from . import _msgs as m
from .client import MODE_POSITION, MODE_TORQUE, Box, Client
from .lcm_ctypes import Lcm

STEP_FIRST = m.batch_reply_t.STEP_FIRST


def discover_servers(lcm, wait_s=2.0):
    """(Lcm, seconds) => {server name: announce_t} heard on ARMENV_ANNOUNCE."""
    found = {}

    def on(channel, data):
        try:
            a = m.announce_t.decode(data)
            found[a.server_name] = a
        except Exception:
            pass
    token = lcm.subscribe("ARMENV_ANNOUNCE", on)
    deadline = time.monotonic() + wait_s
    while time.monotonic() < deadline and not found:
        lcm.handle_timeout(50)
    lcm.unsubscribe(token)
    return found


class VectorArmEnv:
    """N envs of one server. reset(seed=None, options=None) -> (obs (N, obs_dim), info);
    step(actions (N, action_dim)) -> (obs, reward, terminated, truncated, info)."""

    def __init__(self, server=None, num_envs=None, mode="position", url=None, lcm=None,
                 env_ids=None, timeout_ms=200, attempts=25):
        self.lcm = lcm or Lcm(url)
        if server is None:
            servers = discover_servers(self.lcm)
            if not servers:
                raise RuntimeError("no armenv server announced itself on ARMENV_ANNOUNCE")
            server = sorted(servers)[0]
        self.client = Client(self.lcm, server, timeout_ms=timeout_ms, attempts=attempts)
        self.spec = self.client.spec()
        if env_ids is None:
            env_ids = list(range(num_envs or self.spec.num_envs))
        self.env_ids = list(env_ids)
        self.num_envs = len(self.env_ids)
        if mode not in self.spec.modes:
            raise ValueError("server %r has no %r mode (has %s)" % (server, mode,
                                                                 sorted(self.spec.modes)))
        self.mode_name = mode
        self.mode, low, high = self.spec.modes[mode]
        self.single_action_space = Box(low, high)
        self.single_observation_space = Box(self.spec.obs_low, self.spec.obs_high)
        self.action_space = Box(np.tile(low, (self.num_envs, 1)), np.tile(high, (self.num_envs, 1)))
        self.observation_space = Box(np.tile(self.spec.obs_low, (self.num_envs, 1)),
                                     np.tile(self.spec.obs_high, (self.num_envs, 1)))

    def _info(self, b):
        return {"env_ids": b.env_ids, "diverged": b.diverged, "step_type": b.step_type,
                "discount": b.discount, "episode_step": b.episode_step,
                "autoreset": b.step_type == STEP_FIRST}

    def reset(self, seed=None, options=None):
        seeds = None
        if seed is not None:
            seeds = [int(seed) * 1000003 + k for k in range(self.num_envs)]
            self.action_space.seed(seed)
            self.single_action_space.seed(seed)
        b = self.client.reset_batch(self.env_ids, seeds, options)
        return b.observation, self._info(b)

    def step(self, actions):
        b = self.client.step_batch(self.env_ids, actions, self.mode)
        return b.observation, b.reward, b.terminated, b.truncated, self._info(b)

    def observe(self):
        return self.client.observe_batch(self.env_ids).observation

    def images(self):
        """() => every env's camera image now, (N, height, width, 3) uint8 (one request per env:
        one image fills most of a message)."""
        return np.stack([self.client.image(i) for i in self.env_ids])

    def close(self):
        self.client.close()


class ArmEnv:
    """One env of a server, Gymnasium-style: reset(seed=None, options=None) -> (obs, info),
    step(action) -> (obs, reward, terminated, truncated, info); render() -> the env's camera
    image (Gymnasium's render_mode "rgb_array", served when the server has a camera)."""

    metadata = {"render_modes": ["rgb_array"]}

    def __init__(self, server=None, env_id=0, mode="position", url=None, lcm=None,
                 render_mode=None, **kw):
        self._vec = VectorArmEnv(server, mode=mode, url=url, lcm=lcm, env_ids=[env_id], **kw)
        if render_mode not in (None, "rgb_array"):
            raise ValueError("render_mode must be None or 'rgb_array', got %r" % (render_mode,))
        if render_mode is not None and self._vec.spec.image_shape is None:
            raise ValueError("server %r has no camera (start it with --camera-size WxH)"
                             % self._vec.client.server)
        self.render_mode = render_mode
        self.spec = self._vec.spec
        self.action_space = self._vec.single_action_space
        self.observation_space = self._vec.single_observation_space
        self._needs_reset = True

    def reset(self, seed=None, options=None):
        seeds = None if seed is None else [int(seed)]
        if seed is not None:
            self.action_space.seed(seed)
        b = self._vec.client.reset(self._vec.env_ids, seeds, options)
        self._needs_reset = False
        return b.observation[0], {"episode_step": int(b.episode_step[0])}

    def step(self, action):
        if self._needs_reset:
            self.reset()
        b = self._vec.client.step(self._vec.env_ids, np.asarray(action)[None, :], self._vec.mode)
        terminated, truncated = bool(b.terminated[0]), bool(b.truncated[0])
        self._needs_reset = terminated or truncated
        info = {"diverged": bool(b.diverged[0]), "discount": float(b.discount[0]),
                "episode_step": int(b.episode_step[0]), "step_type": int(b.step_type[0])}
        return b.observation[0], float(b.reward[0]), terminated, truncated, info

    def render(self):
        """() => (height, width, 3) uint8 image of the env now, or None without render_mode."""
        if self.render_mode is None:
            return None
        return self._vec.client.image(self._vec.env_ids[0])

    def close(self):
        self._vec.close()
