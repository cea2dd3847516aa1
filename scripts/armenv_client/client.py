"""Blocking request/reply over LCM: retries resend the same bytes (same request_id), so the
server's reply cache makes every step happen exactly once."""
import random
import struct
import time

import numpy as np

from . import _msgs as m

PROTOCOL_VERSION = m.spec_reply_t.PROTOCOL_VERSION
MODE_POSITION = m.step_request_t.MODE_POSITION
MODE_TORQUE = m.step_request_t.MODE_TORQUE
STATUS_NAMES = {
    m.batch_reply_t.STATUS_OK: "OK",
    m.batch_reply_t.STATUS_INVALID_ARGUMENT: "INVALID_ARGUMENT",
    m.batch_reply_t.STATUS_NOT_FOUND: "NOT_FOUND",
    m.batch_reply_t.STATUS_RESOURCE_EXHAUSTED: "RESOURCE_EXHAUSTED",
    m.batch_reply_t.STATUS_FAILED_PRECONDITION: "FAILED_PRECONDITION",
    m.batch_reply_t.STATUS_INTERNAL: "INTERNAL",
}


def derive_env_seed(seed, index):
    """(seed, env index) => the seed of env `index` of a vector env seeded `seed`: seed + index
    modulo 2^64 (C++ armenv::sim::DeriveEnvSeed, Gymnasium's SyncVectorEnv)."""
    return (int(seed) + int(index)) % (1 << 64)


def _wire_seed(seed):
    """(seed in 0 .. 2^64-1, or a negative int64) => the int64 the wire carries (same bits)."""
    s = int(seed) % (1 << 64)
    return s - (1 << 64) if s >= (1 << 63) else s


class RequestError(RuntimeError):
    """The server answered with a status other than OK."""

    def __init__(self, status, message):
        super().__init__("%s: %s" % (STATUS_NAMES.get(status, status), message))
        self.status = status


class TimeoutError_(TimeoutError):
    """No reply after every attempt."""


class Box:
    """A Gymnasium-style Box: shape, low, high (float64 arrays), sample(), contains()."""

    def __init__(self, low, high, rng=None):
        self.low = np.asarray(low, dtype=np.float64)
        self.high = np.asarray(high, dtype=np.float64)
        self.shape = self.low.shape
        self.dtype = np.float64
        self._rng = rng or np.random.default_rng()

    def seed(self, seed):
        self._rng = np.random.default_rng(seed)

    def sample(self):
        # unbounded sides draw from a unit range around the finite one (or around 0)
        low = np.where(np.isfinite(self.low), self.low, np.where(np.isfinite(self.high),
                                                                  self.high - 1, -1))
        high = np.where(np.isfinite(self.high), self.high, low + 2)
        return self._rng.uniform(low, high)

    def contains(self, x):
        x = np.asarray(x, dtype=np.float64)
        return x.shape == self.shape and bool(np.all(x >= self.low) and np.all(x <= self.high))

    def __repr__(self):
        return "Box(shape=%s)" % (self.shape,)


class Spec:
    """The server's spec_reply_t with numpy views: action spaces per mode, observation fields."""

    def __init__(self, r):
        self.raw = r
        self.server_name = r.server_name
        self.protocol_version = r.protocol_version
        self.spec_hash = r.spec_hash
        self.num_envs = r.num_envs
        self.max_envs_per_request = r.max_envs_per_request
        self.joint_names = list(r.joint_names)
        self.physics_timestep = r.physics_timestep
        self.control_timestep = r.control_timestep
        self.max_episode_steps = r.max_episode_steps
        self.task = r.task
        self.action_dim = r.action_dim
        self.obs_dim = r.obs_dim
        self.modes = {}
        for k in range(r.num_modes):
            self.modes[r.mode_names[k]] = (r.mode_ids[k], np.array(r.action_low[k]),
                                           np.array(r.action_high[k]))
        self.obs_low = np.array(r.obs_low, dtype=np.float64)
        self.obs_high = np.array(r.obs_high, dtype=np.float64)
        self.obs_fields = {r.obs_field_names[k]: (r.obs_field_offsets[k], r.obs_field_sizes[k])
                           for k in range(r.num_obs_fields)}
        self.reset_options = list(r.reset_option_names)
        # camera images: (height, width, 3) uint8, or None when the server has no camera
        self.camera = r.camera
        self.image_shape = ((r.image_height, r.image_width, 3)
                            if r.image_width > 0 and r.image_height > 0 else None)

    def field(self, obs, name):
        """(observation(s) (..., obs_dim), field name) => that field's slice."""
        off, size = self.obs_fields[name]
        return np.asarray(obs)[..., off:off + size]


class Batch:
    """One batch reply as numpy arrays (n rows, in the request's env order)."""

    def __init__(self, r):
        self.env_ids = np.array(r.env_ids, dtype=np.int32)
        self.observation = np.array(r.observation, dtype=np.float64).reshape(r.num_envs,
                                                                             r.obs_dim)
        self.reward = np.array(r.reward, dtype=np.float64)
        self.terminated = np.array(r.terminated, dtype=bool)
        self.truncated = np.array(r.truncated, dtype=bool)
        self.diverged = np.array(r.diverged, dtype=bool)
        self.step_type = np.array(r.step_type, dtype=np.int8)
        self.discount = np.array(r.discount, dtype=np.float64)
        self.episode_step = np.array(r.episode_step, dtype=np.int32)
        # 1 when the action was clipped to its bounds (protocol 3; None from older servers)
        clipped = getattr(r, "action_clipped", None)
        self.action_clipped = None if clipped is None else np.array(clipped, dtype=bool)

    @staticmethod
    def concat(parts):
        out = parts[0]
        for p in parts[1:]:
            for k in vars(out):
                if getattr(out, k) is not None:
                    setattr(out, k, np.concatenate([getattr(out, k), getattr(p, k)]))
        return out


class Client:
    """Blocking client of one server. timeout_ms per attempt, attempts sends per request."""

    def __init__(self, lcm, server_name, timeout_ms=200, attempts=25, client_id=None):
        self.lcm = lcm
        self.server = server_name
        self.prefix = "ARMENV/%s/" % server_name
        self.timeout_ms = timeout_ms
        self.attempts = attempts
        self.client_id = client_id or random.SystemRandom().randrange(1, 2 ** 63)
        self.next_id = 1
        self.retries = 0
        self.ignored = 0
        self.last_round_trip_s = 0.0
        self._spec = None
        self._want = None  # (kind, request_id)
        self._got = None
        self._tokens = [
            lcm.subscribe(self.prefix + "SPEC_REPLY", lambda c, d: self._on(c, d, "spec")),
            lcm.subscribe(self.prefix + "REPLY", lambda c, d: self._on(c, d, "batch")),
            lcm.subscribe(self.prefix + "STATUS_REPLY", lambda c, d: self._on(c, d, "status")),
            lcm.subscribe(self.prefix + "IMAGE_REPLY", lambda c, d: self._on(c, d, "image")),
        ]

    def close(self):
        for t in self._tokens:
            self.lcm.unsubscribe(t)
        self._tokens = []

    def _on(self, channel, data, kind):
        # peek at client_id and request_id (after fingerprint and utime) before decoding
        if self._want is None or self._got is not None or len(data) < 32 or \
                kind != self._want[0]:
            self.ignored += 1
            return
        cid, rid = struct.unpack(">qq", data[16:32])
        if cid != self.client_id or rid != self._want[1]:
            self.ignored += 1
            return
        cls = {"spec": m.spec_reply_t, "batch": m.batch_reply_t, "status": m.status_reply_t,
               "image": m.image_reply_t}[kind]
        try:
            self._got = cls.decode(data)
        except Exception:
            self.ignored += 1

    def _call(self, channel, msg, kind):
        data = msg.encode()
        self._want = (kind, msg.request_id)
        self._got = None
        start = time.monotonic()
        try:
            for attempt in range(self.attempts):
                if attempt:
                    self.retries += 1
                self.lcm.publish(self.prefix + channel, data)
                deadline = time.monotonic() + self.timeout_ms / 1000.0
                while self._got is None:
                    left = deadline - time.monotonic()
                    if left <= 0:
                        break
                    if self.lcm.handle_timeout(max(1, int(left * 1000))) < 0:
                        raise RuntimeError("LCM failed while waiting for a reply")
                if self._got is not None:
                    self.last_round_trip_s = time.monotonic() - start
                    return self._got
        finally:
            self._want = None
        raise TimeoutError_("no reply from server %r on %s after %d attempts of %d ms"
                            % (self.server, channel, self.attempts, self.timeout_ms))

    def _header(self, msg):
        msg.utime = int(time.time() * 1e6)
        msg.client_id = self.client_id
        msg.request_id = self.next_id
        self.next_id += 1
        return msg

    def spec(self):
        """() => Spec (fetched once)."""
        if self._spec is None:
            r = self._header(m.spec_request_t())
            r.protocol_version = PROTOCOL_VERSION
            reply = self._call("SPEC_REQUEST", r, "spec")
            if reply.status != 0:
                raise RequestError(reply.status, reply.message)
            self._spec = Spec(reply)
        return self._spec

    def _batch(self, channel, msg):
        reply = self._call(channel, msg, "batch")
        if reply.status != 0:
            raise RequestError(reply.status, reply.message)
        return Batch(reply)

    def reset(self, env_ids, seeds=None, options=None):
        """(env ids, seeds (one per env) or None, {name: value}) => Batch of first observations."""
        r = self._header(m.reset_request_t())
        r.env_ids = [int(i) for i in env_ids]
        r.num_envs = len(r.env_ids)
        r.seeds = [_wire_seed(s) for s in seeds] if seeds is not None else []
        r.num_seeds = len(r.seeds)
        options = options or {}
        r.option_names = list(options.keys())
        r.option_values = [float(v) for v in options.values()]
        r.num_options = len(r.option_names)
        return self._batch("RESET", r)

    def step(self, env_ids, actions, mode=MODE_POSITION):
        """(env ids, actions (n x action_dim), mode) => Batch of results."""
        a = np.asarray(actions, dtype=np.float64)
        r = self._header(m.step_request_t())
        r.mode = int(mode)
        r.env_ids = [int(i) for i in env_ids]
        r.num_envs = len(r.env_ids)
        if a.ndim != 2 or a.shape[0] != r.num_envs:
            raise ValueError("actions must be (%d, action_dim), got %s" % (r.num_envs, a.shape))
        r.action_dim = a.shape[1]
        r.actions = a.tolist()
        return self._batch("STEP", r)

    def observe(self, env_ids):
        """(env ids) => Batch of current observations (nothing stepped)."""
        r = self._header(m.observe_request_t())
        r.env_ids = [int(i) for i in env_ids]
        r.num_envs = len(r.env_ids)
        return self._batch("OBSERVE", r)

    def image(self, env_id):
        """(env id) => its camera image now, (height, width, 3) uint8 RGB, row 0 at the top;
        nothing is stepped. RequestError FAILED_PRECONDITION when the server has no camera."""
        r = self._header(m.image_request_t())
        r.env_id = int(env_id)
        reply = self._call("IMAGE", r, "image")
        if reply.status != 0:
            raise RequestError(reply.status, reply.message)
        pixels = np.frombuffer(bytes(reply.pixels), dtype=np.uint8)
        return pixels.reshape(reply.height, reply.width, reply.channels)

    def status(self):
        """() => the server's status_reply_t (counters)."""
        return self._call("STATUS_REQUEST", self._header(m.status_request_t()), "status")

    # batch helpers: any number of envs, split into requests the server accepts
    def _chunks(self, n):
        k = self.spec().max_envs_per_request
        return [(b, min(n, b + k)) for b in range(0, n, k)]

    def reset_batch(self, env_ids, seeds=None, options=None):
        env_ids = list(env_ids)
        return Batch.concat([self.reset(env_ids[b:e], None if seeds is None else seeds[b:e],
                                        options) for b, e in self._chunks(len(env_ids))])

    def step_batch(self, env_ids, actions, mode=MODE_POSITION):
        env_ids = list(env_ids)
        a = np.asarray(actions, dtype=np.float64)
        return Batch.concat([self.step(env_ids[b:e], a[b:e], mode)
                             for b, e in self._chunks(len(env_ids))])

    def observe_batch(self, env_ids):
        env_ids = list(env_ids)
        return Batch.concat([self.observe(env_ids[b:e]) for b, e in self._chunks(len(env_ids))])
