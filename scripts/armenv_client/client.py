"""Blocking request/reply over LCM: retries resend the same bytes (same request_id), so the
server's reply cache makes every step happen exactly once.

Every reply is checked against its request and the spec (the server's incarnation id and spec
hash, env ids, sizes, finite values, known codes); a mismatch raises ProtocolError. With a
shared key (auth_key / auth_key_file, the server's --auth-key-file) requests carry an
HMAC-SHA256 trailer and replies without a valid one are ignored; a signed request (or heartbeat)
is accepted only inside the key's acceptance window, |receiver's clock - utime| <= 30 s
(AUTH_WINDOW_S, armenv serve --auth-window), so clocks of keyed hosts must agree."""
import hashlib
import hmac
import math
import os
import random
import stat
import struct
import time
import warnings

import numpy as np
import yaml

from . import _msgs as m

PROTOCOL_VERSION = m.spec_reply_t.PROTOCOL_VERSION
AUTH_TAG_BYTES = 32
MIN_AUTH_KEY_BYTES = 16
MAX_AUTH_KEY_FILE_BYTES = 4096
# the default acceptance window of signed messages, seconds either side (C++ kDefaultAuthWindowS)
AUTH_WINDOW_S = 30.0
MODE_POSITION = m.step_request_t.MODE_POSITION
MODE_TORQUE = m.step_request_t.MODE_TORQUE
# the status and mode vocabulary, taken from the .lcm constants (batch_reply_t STATUS_*,
# step_request_t MODE_*), which is how base/vocab/status.h and action_mode.h number and name
# them (scripts/tests/test_vocabulary.py checks the three agree): number => name
STATUS_NAMES = {v: k[len("STATUS_"):] for k, v in sorted(vars(m.batch_reply_t).items())
                if k.startswith("STATUS_")}
MODE_NAMES = {v: k[len("MODE_"):].lower() for k, v in sorted(vars(m.step_request_t).items())
              if k.startswith("MODE_")}
STATUS_ABORTED = m.batch_reply_t.STATUS_ABORTED


def load_auth_key(path):
    """(path) => the key bytes in the file, trailing whitespace removed (as the C++ side)."""
    st = os.stat(path)
    if not stat.S_ISREG(st.st_mode):
        raise ValueError("auth key file %r is not a regular file" % path)
    if st.st_mode & (stat.S_IROTH | stat.S_IWOTH):
        warnings.warn("auth key file %r is accessible by others (mode %04o): anyone who reads it "
                      "can act on the server; chmod 600 it" % (path, st.st_mode & 0o7777),
                      stacklevel=2)
    if st.st_size > MAX_AUTH_KEY_FILE_BYTES:
        raise ValueError("auth key file %r is larger than %d bytes" % (path,
                                                                      MAX_AUTH_KEY_FILE_BYTES))
    with open(path, "rb") as f:
        key = f.read().rstrip(b" \t\r\n")
    if len(key) < MIN_AUTH_KEY_BYTES:
        raise ValueError("auth key file %r: the key has %d bytes; at least %d are needed"
                         % (path, len(key), MIN_AUTH_KEY_BYTES))
    return key


def check_auth_key(auth_key=None, auth_key_file=None):
    """(key bytes or None, key file or None) => the key bytes or None; ValueError when short."""
    if auth_key_file is not None:
        auth_key = load_auth_key(auth_key_file)
    if auth_key is not None:
        auth_key = bytes(auth_key)
        if len(auth_key) < MIN_AUTH_KEY_BYTES:
            raise ValueError("the auth key has %d bytes; at least %d are needed"
                             % (len(auth_key), MIN_AUTH_KEY_BYTES))
    return auth_key


def verify_signed(auth_key, data):
    """(key or None, bytes) => the bytes without their HMAC trailer when it is valid (the bytes
    as they are without a key), None when it is missing or wrong."""
    if auth_key is None:
        return data
    if len(data) < AUTH_TAG_BYTES:
        return None
    body, tag = data[:-AUTH_TAG_BYTES], data[-AUTH_TAG_BYTES:]
    if not hmac.compare_digest(hmac.new(auth_key, body, hashlib.sha256).digest(), tag):
        return None
    return body


def no_reply_hint(auth_key, answered_before=False):
    """(the client's key or None, whether the server answered this client before) => why a
    running server may stay silent ("" once it answered: then the key was right)."""
    if answered_before:
        return ""
    if auth_key is not None:
        return " (is it running? it may require another key than this client's, or none)"
    return (" (is it running? it may require a key: give the client the server's "
            "--auth-key-file, auth_key_file=)")


def derive_env_seed(seed, index):
    """(seed, env index) => the seed of env `index` of a vector env seeded `seed`: seed + index
    modulo 2^64 (C++ armenv::sim::DeriveEnvSeed, Gymnasium's SyncVectorEnv)."""
    return (int(seed) + int(index)) % (1 << 64)


def check_actions(actions, n):
    """(actions, envs of the request) => them as a float64 (n, action_dim) array; ValueError
    for another shape (both backends' clients check this before sending)."""
    a = np.asarray(actions, dtype=np.float64)
    if a.ndim != 2 or a.shape[0] != n:
        raise ValueError("actions must be (%d, action_dim), got %s" % (n, a.shape))
    return a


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


class ProtocolError(RuntimeError):
    """A reply that contradicts its request or the spec, or one from another server
    incarnation or spec."""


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


# at most this many values (numbers and texts, table rows included) in one spec document, as
# the C++ client (net::kMaxSpecValues): a forged document with YAML aliases costs no more
MAX_SPEC_VALUES = 65536
# and at most this deep (the spec itself is 3 deep: the document, a table, a row's list)
MAX_SPEC_DEPTH = 16
_YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def parse_spec_document(text):
    """(spec_reply_t.spec) => the env's declared entries as a dict (YAML, docs/protocol.md "Spec
    encoding"); ValueError "spec document: ..." when it is not YAML, not a map, or holds more
    than MAX_SPEC_VALUES values."""
    try:
        doc = yaml.load(text, Loader=_YAML_LOADER)
    except (yaml.YAMLError, RecursionError, ValueError, TypeError) as e:
        raise ValueError("spec document: not YAML: %s" % str(e).replace("\n", " ")) from None
    if not isinstance(doc, dict):
        raise ValueError("spec document: not a map of entries")
    # count every value once per place it appears (aliases included), iteratively, and bound
    # the nesting (so that nothing recursive walks a forged document too deep)
    budget, stack = MAX_SPEC_VALUES, [(doc, 1)]
    while stack:
        node, depth = stack.pop()
        if depth > MAX_SPEC_DEPTH:
            raise ValueError("spec document: nested deeper than %d" % MAX_SPEC_DEPTH)
        items = list(node.values()) if isinstance(node, dict) else node
        budget -= 1 + len(items)
        if budget < 0:
            raise ValueError("spec document: more than %d values" % MAX_SPEC_VALUES)
        stack.extend((x, depth + 1) for x in items if isinstance(x, (dict, list)))
    return doc


def _entry(node, key, kind, path=""):
    """(parsed map, key, kind) => its value, checked: "text", "number" (int or float), "int",
    "flag" (bool), "numbers", "texts", "flags" (0 or 1 each), "table" (a list of maps).
    ValueError "spec document: PATH: what" otherwise."""
    name = path + key
    if key not in node or node[key] is None:
        raise ValueError("spec document: %s: missing" % name)
    v = node[key]

    def number(x):
        return isinstance(x, (int, float)) and not isinstance(x, bool)
    ok = {"text": lambda: isinstance(v, str),
          "number": lambda: number(v),
          "int": lambda: isinstance(v, int) and not isinstance(v, bool) and
          -2 ** 31 <= v < 2 ** 31,
          "flag": lambda: isinstance(v, bool),
          "numbers": lambda: isinstance(v, list) and all(number(x) for x in v),
          "texts": lambda: isinstance(v, list) and all(isinstance(x, str) for x in v),
          "flags": lambda: isinstance(v, list) and all(type(x) is int and x in (0, 1)
                                                       for x in v),
          "table": lambda: isinstance(v, list) and all(isinstance(x, dict) for x in v)}[kind]()
    if not ok:
        raise ValueError("spec document: %s: is not %s" % (name, {
            "text": "a text", "number": "a number", "int": "a 32-bit integer",
            "flag": "true or false", "numbers": "a list of numbers", "texts": "a list of texts",
            "flags": "a list of 0 and 1", "table": "a list of maps"}[kind]))
    if kind == "number":
        return float(v)
    if kind == "numbers":
        return [float(x) for x in v]
    return v


def _rows(doc, key, fields):
    """(document, table key, {column: kind}) => its rows as dicts, every column checked (the
    row's other entries kept as they are)."""
    rows = []
    for i, row in enumerate(_entry(doc, key, "table")):
        checked = dict(row)
        for column, kind in fields.items():
            checked[column] = _entry(row, column, kind, "%s[%d]." % (key, i))
        rows.append(checked)
    return rows


class Spec:
    """The server's spec: the reply's header and the env's declared spec (the reply's YAML
    document, parsed), with numpy views: action spaces per mode, observation fields. Every
    entry of the document is an attribute (a new one a server declares too, as it is, and
    `document` holds them all); the derived ones are below. ValueError "spec document: ..."
    for a document that is not a valid spec."""

    def __init__(self, r, doc=None):
        self.raw = r
        self.server_name = r.server_name
        self.protocol_version = r.protocol_version
        self.spec_hash = r.spec_hash
        self.num_envs = r.num_envs
        self.max_envs_per_request = r.max_envs_per_request
        self.incarnation_id = r.incarnation_id
        doc = parse_spec_document(r.spec) if doc is None else doc
        self.document = doc
        self.model_name = _entry(doc, "model_name", "text")
        self.task = _entry(doc, "task", "text")
        self.physics_timestep = _entry(doc, "physics_timestep", "number")
        self.control_timestep = _entry(doc, "control_timestep", "number")
        self.max_episode_steps = _entry(doc, "max_episode_steps", "int")
        self.joint_names = list(_entry(doc, "joint_names", "texts"))
        n = len(self.joint_names)
        for key, kind in (("position_limited", "flags"), ("position_lower", "numbers"),
                          ("position_upper", "numbers"), ("velocity_limit", "numbers"),
                          ("effort_limit", "numbers")):
            values = _entry(doc, key, kind)
            if len(values) != n:
                raise ValueError("spec document: %s has %d entries, joint_names %d"
                                 % (key, len(values), n))
            setattr(self, key, np.array(values, dtype=np.float64 if kind == "numbers"
                                        else np.int8))
        # the joint modes' length (one value per actuated joint); each mode has its own length
        # (mode_dims), the Cartesian ones 3 or 6
        self.action_dim = n
        # name => (wire id, low, high)
        self.modes = {}
        self.mode_dims = {}   # name => length
        self.mode_units = {}  # name => what a value means
        for row in _rows(doc, "modes", {"id": "int", "name": "text", "unit": "text",
                                        "low": "numbers", "high": "numbers"}):
            low, high = np.array(row["low"]), np.array(row["high"])
            name = row["name"]
            if (len(low) < 1 or len(low) != len(high) or name in self.modes or
                    not (np.all(np.isfinite(low)) and np.all(np.isfinite(high)) and
                         np.all(low <= high))):
                raise ValueError("spec document: mode %r: bounds of %d and %d values (>= 1 "
                                 "each, finite, ordered, once per mode)"
                                 % (name, len(low), len(high)))
            self.modes[name] = (row["id"], low, high)
            self.mode_dims[name] = len(low)
            self.mode_units[name] = row["unit"]
        if not self.modes:
            raise ValueError("spec document: no action mode")
        # the Cartesian modes' scales: m and rad per step at |a| = 1, ee_pos's box (m)
        self.ee_step = _entry(doc, "ee_step", "number")
        self.ee_rot_step = _entry(doc, "ee_rot_step", "number")
        self.workspace_low = np.array(_entry(doc, "workspace_low", "numbers"), dtype=np.float64)
        self.workspace_high = np.array(_entry(doc, "workspace_high", "numbers"),
                                       dtype=np.float64)
        if self.workspace_low.shape != (3,) or self.workspace_high.shape != (3,):
            raise ValueError("spec document: the workspace box is not 3 + 3 values")
        # the observation: its fields in order, each one's offset the sizes before it
        self.observation = _rows(doc, "observation", {"name": "text", "unit": "text",
                                                      "low": "numbers", "high": "numbers"})
        self.obs_fields = {}  # name => (offset, size)
        self.obs_units = {}   # name => unit
        offset, low, high = 0, [], []
        for f in self.observation:
            if len(f["low"]) != len(f["high"]) or f["name"] in self.obs_fields:
                raise ValueError("spec document: observation field %r: %d lower and %d upper "
                                 "bounds (or twice)" % (f["name"], len(f["low"]), len(f["high"])))
            self.obs_fields[f["name"]] = (offset, len(f["low"]))
            self.obs_units[f["name"]] = f["unit"]
            offset += len(f["low"])
            low += f["low"]
            high += f["high"]
        self.obs_dim = offset
        if self.obs_dim < 1:
            raise ValueError("spec document: an observation of no values")
        self.obs_low = np.array(low, dtype=np.float64)
        self.obs_high = np.array(high, dtype=np.float64)
        # the reset options, each with its unit and range
        options = _rows(doc, "reset_options", {"name": "text", "unit": "text", "low": "number",
                                               "high": "number"})
        self.reset_options = [o["name"] for o in options]
        self.reset_option_ranges = {o["name"]: (o["low"], o["high"]) for o in options}
        self.reset_option_units = {o["name"]: o["unit"] for o in options}
        # camera images: (height, width, 3) uint8, or None when the server has no camera
        self.camera = _entry(doc, "camera", "text")
        self.image_width = _entry(doc, "image_width", "int")
        self.image_height = _entry(doc, "image_height", "int")
        self.image_shape = ((self.image_height, self.image_width, 3)
                            if self.image_width > 0 and self.image_height > 0 else None)
        # a goal task's goals (protocol 5): the observation fields of the achieved and the
        # desired goal (None for a task that is not a goal task), the reward kind ("task",
        # "sparse", "dense"), the success threshold on their distance (m), whether success ends
        # the episode
        self.goal_achieved_field = _entry(doc, "goal_achieved_field", "text") or None
        self.goal_desired_field = _entry(doc, "goal_desired_field", "text") or None
        self.goal_reward = _entry(doc, "goal_reward", "text")
        self.goal_threshold = _entry(doc, "goal_threshold", "number")
        self.goal_terminates = _entry(doc, "goal_terminates", "flag")
        self.goal_size = (self.obs_fields[self.goal_achieved_field][1]
                          if self.goal_achieved_field in self.obs_fields else 0)
        # every other entry as it is (a new one a server declares reaches the client so)
        for key, value in doc.items():
            if isinstance(key, str) and key.isidentifier() and not key.startswith("_") and \
                    not hasattr(self, key):
                setattr(self, key, value)

    def mode_dim(self, mode):
        """(wire mode id or name) => its action length; ValueError for a mode not served."""
        for name, (ident, low, _) in self.modes.items():
            if mode == name or (not isinstance(mode, str) and int(mode) == ident):
                return len(low)
        raise ValueError("action mode %r is not one the server offers (offers %s)"
                         % (mode, ", ".join(sorted(self.modes))))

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
        # the task's success after the step (protocol 5; 0 for reset, observe, autoreset rows)
        self.success = np.array(r.success, dtype=bool)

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

    def __init__(self, lcm, server_name, timeout_ms=200, attempts=25, client_id=None,
                 auth_key=None, auth_key_file=None):
        self.lcm = lcm
        self.server = server_name
        self.prefix = "ARMENV/%s/" % server_name
        self.timeout_ms = timeout_ms
        self.attempts = attempts
        self.client_id = client_id or random.SystemRandom().randrange(1, 2 ** 63)
        # request ids start at the wall clock (us): a client restarted with the same id
        # continues above the ids of its earlier run
        self.next_id = max(1, int(time.time() * 1e6))
        self.auth_key = check_auth_key(auth_key, auth_key_file)
        self.retries = 0
        self.ignored = 0
        self.unauthenticated = 0
        self.rekeys = 0
        self.last_round_trip_s = 0.0
        self._spec = None
        self._async = None  # the asynchronous request in flight (start / poll / finish)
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
        data = verify_signed(self.auth_key, data)
        if data is None:
            self.unauthenticated += 1
            return
        cls = {"spec": m.spec_reply_t, "batch": m.batch_reply_t, "status": m.status_reply_t,
               "image": m.image_reply_t}[kind]
        try:
            self._got = cls.decode(data)
        except Exception:
            self.ignored += 1

    def _call(self, channel, msg, kind):
        """(channel, request, reply kind) => (reply, sends)."""
        data = msg.encode()
        if self.auth_key is not None:
            data += hmac.new(self.auth_key, data, hashlib.sha256).digest()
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
                    return self._got, attempt + 1
        finally:
            self._want = None
        raise TimeoutError_("no reply from server %r on %s after %d attempts of %d ms%s"
                            % (self.server, channel, self.attempts, self.timeout_ms,
                               no_reply_hint(self.auth_key, self._spec is not None)))

    def _header(self, msg):
        msg.utime = int(time.time() * 1e6)
        msg.client_id = self.client_id
        msg.request_id = self.next_id
        msg.incarnation_id = self._spec.incarnation_id if self._spec is not None else 0
        self.next_id += 1
        return msg

    def _fail(self, what):
        raise ProtocolError("protocol error from server %r: %s" % (self.server, what))

    def _check_identity(self, reply, what):
        s = self._spec
        if s is not None and (reply.incarnation_id != s.incarnation_id or
                              reply.spec_hash != s.spec_hash):
            self._fail("%s comes from server incarnation %016x with spec hash %016x, but this "
                       "client's spec is incarnation %016x with spec hash %016x: the server "
                       "restarted or another server answers under its name; make a new client"
                       % (what, reply.incarnation_id & (2 ** 64 - 1),
                          reply.spec_hash & (2 ** 64 - 1), s.incarnation_id & (2 ** 64 - 1),
                          s.spec_hash & (2 ** 64 - 1)))
        if reply.status not in STATUS_NAMES:
            self._fail("unknown status %d" % reply.status)

    def _check_spec(self, r):
        """(spec reply, OK, this protocol) => Spec, its header and document checked (the C++
        Client::CheckSpec's rules); ProtocolError naming what is wrong."""
        def need(ok, what):
            if not ok:
                self._fail("spec reply: " + what)
        need(r.server_name == self.server, "server name %r" % r.server_name)
        need(r.incarnation_id != 0, "incarnation id 0")
        need(1 <= r.max_envs_per_request <= r.num_envs,
             "max_envs_per_request %d for %d envs" % (r.max_envs_per_request, r.num_envs))
        try:
            s = Spec(r)
        except ValueError as e:
            self._fail("spec reply: %s" % e)
        need(math.isfinite(s.physics_timestep) and s.physics_timestep > 0 and
             math.isfinite(s.control_timestep) and s.control_timestep >= s.physics_timestep,
             "spec document: timesteps")
        need(s.max_episode_steps >= 0, "spec document: negative max_episode_steps")
        need(s.image_width >= 0 and s.image_height >= 0, "spec document: image size")
        for name, (lo, hi) in s.reset_option_ranges.items():
            need(math.isfinite(lo) and math.isfinite(hi) and lo <= hi,
                 "spec document: reset option %r range not finite or not ordered" % name)
        need(bool(np.all(~(s.obs_low > s.obs_high))), "spec document: observation bounds "
             "not ordered")
        # a goal: two observation fields of one size (or none), a known kind, a threshold
        need(s.goal_reward in ("task", "sparse", "dense"),
             "spec document: goal reward %r" % s.goal_reward)
        if s.goal_achieved_field or s.goal_desired_field:
            a = s.obs_fields.get(s.goal_achieved_field, (0, -1))[1]
            need(a >= 1 and s.obs_fields.get(s.goal_desired_field, (0, -2))[1] == a,
                 "spec document: goal fields %r and %r are not two observation fields of one "
                 "size" % (s.goal_achieved_field, s.goal_desired_field))
        else:
            need(s.goal_reward == "task",
                 "spec document: a %s goal reward without goal fields" % s.goal_reward)
        need(math.isfinite(s.goal_threshold) and s.goal_threshold >= 0,
             "spec document: goal threshold")
        return s

    def spec(self):
        """() => Spec (fetched once)."""
        if self._spec is None:
            r = self._header(m.spec_request_t())
            r.protocol_version = PROTOCOL_VERSION
            reply, _ = self._call("SPEC_REQUEST", r, "spec")
            self._check_identity(reply, "the spec reply")
            if reply.status != 0:
                raise RequestError(reply.status, reply.message)
            if reply.protocol_version != PROTOCOL_VERSION:
                raise RuntimeError("server %r speaks protocol version %d, this client %d"
                                   % (self.server, reply.protocol_version, PROTOCOL_VERSION))
            self._spec = self._check_spec(reply)
        return self._spec

    def _acting(self, channel, msg, kind):
        """(channel, acting request, reply kind) => reply; sent again under a fresh client id
        when the only send was ABORTED (another sender advanced this id's session: the request
        cannot have acted)."""
        self.spec()
        self._header(msg)
        reply, sends = self._call(channel, msg, kind)
        if reply.status == STATUS_ABORTED and sends == 1:
            self.client_id = random.SystemRandom().randrange(1, 2 ** 63)
            self.next_id = max(self.next_id, int(time.time() * 1e6))
            self.rekeys += 1
            self._header(msg)
            reply, sends = self._call(channel, msg, kind)
        elif reply.status == STATUS_ABORTED:
            reply.message += (" (after %d sends of this request: it may have acted before; "
                              "another sender uses client_id %d)" % (sends, self.client_id))
        return reply

    def _batch(self, channel, msg, kind):
        env_ids = list(msg.env_ids)
        reply = self._acting(channel, msg, "batch")
        return self._check_batch(reply, env_ids, kind)

    def _check_batch(self, reply, env_ids, kind):
        """(batch reply, the request's env ids, kind) => Batch, checked against both."""
        self._check_identity(reply, "the reply")
        if reply.kind != kind:
            self._fail("reply of kind %d to a request of kind %d" % (reply.kind, kind))
        if reply.status != 0:
            raise RequestError(reply.status, reply.message)
        # an OK reply has one row per requested env, in order, of the spec's size, all finite
        if reply.num_envs != len(env_ids) or list(reply.env_ids) != env_ids:
            self._fail("an OK reply with %d env(s) to a request of %d (or other env ids)"
                       % (reply.num_envs, len(env_ids)))
        if reply.obs_dim != self._spec.obs_dim:
            self._fail("observations of %d values, the spec says %d"
                       % (reply.obs_dim, self._spec.obs_dim))
        b = Batch(reply)
        if not (np.all(np.isfinite(b.observation)) and np.all(np.isfinite(b.reward)) and
                np.all(np.isfinite(b.discount))):
            self._fail("non-finite observation, reward or discount")
        flags = np.concatenate([np.array(reply.terminated), np.array(reply.truncated),
                                np.array(reply.diverged), np.array(reply.success)]) \
            if reply.num_envs else np.zeros(0)
        if np.any((flags != 0) & (flags != 1)) or np.any(b.step_type < 0) or \
                np.any(b.step_type > 2) or np.any(b.episode_step < 0):
            self._fail("flags, step type or episode step out of range")
        return b

    # asynchronous requests (one in flight per client), for a pool of clients on one Lcm: the
    # owner pumps the Lcm (handle_timeout) and calls poll(), which resends the same bytes when an
    # attempt's timeout passed; finish() returns the checked Batch. Same exactly-once rules.
    def start(self, channel, msg, kind):
        """(channel "RESET"/"STEP"/"OBSERVE", request without header, batch kind) => sent."""
        if self._want is not None:
            raise RuntimeError("a request is already in flight")
        self.spec()
        self._header(msg)
        data = msg.encode()
        if self.auth_key is not None:
            data += hmac.new(self.auth_key, data, hashlib.sha256).digest()
        self._async = {"channel": channel, "msg": msg, "kind": kind, "data": data, "sends": 1,
                       "env_ids": list(msg.env_ids), "start": time.monotonic(),
                       "deadline": time.monotonic() + self.timeout_ms / 1000.0,
                       "rekeyed": False}
        self._want = ("batch", msg.request_id)
        self._got = None
        self.lcm.publish(self.prefix + channel, data)

    def in_flight(self):
        return self._want is not None and getattr(self, "_async", None) is not None

    def due_s(self):
        """() => seconds until poll() resends (0 when due or the reply is in)."""
        if self._got is not None:
            return 0.0
        return max(0.0, self._async["deadline"] - time.monotonic())

    def poll(self):
        """() => True when the reply is in (call finish()); resends when due; TimeoutError_
        after every attempt."""
        a = self._async
        if self._got is not None:
            if self._got.status == STATUS_ABORTED and a["sends"] == 1 and not a["rekeyed"]:
                self.client_id = random.SystemRandom().randrange(1, 2 ** 63)
                self.next_id = max(self.next_id, int(time.time() * 1e6))
                self.rekeys += 1
                self._want = None
                msg = a["msg"]
                self.start(a["channel"], msg, a["kind"])
                self._async["rekeyed"] = True
                return False
            return True
        if time.monotonic() < a["deadline"]:
            return False
        if a["sends"] >= self.attempts:
            self._want = None
            self._async = None
            raise TimeoutError_("no reply from server %r on %s after %d attempts of %d ms%s"
                                % (self.server, a["channel"], self.attempts, self.timeout_ms,
                                   no_reply_hint(self.auth_key, self._spec is not None)))
        a["sends"] += 1
        self.retries += 1
        self.lcm.publish(self.prefix + a["channel"], a["data"])
        a["deadline"] = time.monotonic() + self.timeout_ms / 1000.0
        return False

    def finish(self):
        """() => the Batch of the request in flight, checked; the client is free again."""
        a, reply = self._async, self._got
        self._want = None
        self._got = None
        self._async = None
        self.last_round_trip_s = time.monotonic() - a["start"]
        return self._check_batch(reply, a["env_ids"], a["kind"])

    def abandon(self):
        """() => the request in flight forgotten (its server is given up)."""
        self._want = None
        self._got = None
        self._async = None

    def reset(self, env_ids, seeds=None, options=None):
        """(env ids, seeds (one per env) or None, {name: value}) => Batch of first observations."""
        r = m.reset_request_t()
        r.env_ids = [int(i) for i in env_ids]
        r.num_envs = len(r.env_ids)
        r.seeds = [_wire_seed(s) for s in seeds] if seeds is not None else []
        r.num_seeds = len(r.seeds)
        options = options or {}
        r.option_names = list(options.keys())
        r.option_values = [float(v) for v in options.values()]
        r.num_options = len(r.option_names)
        return self._batch("RESET", r, m.batch_reply_t.KIND_RESET)

    def step(self, env_ids, actions, mode=MODE_POSITION):
        """(env ids, actions (n x action_dim), mode) => Batch of results."""
        r = m.step_request_t()
        r.mode = int(mode)
        r.env_ids = [int(i) for i in env_ids]
        r.num_envs = len(r.env_ids)
        a = check_actions(actions, r.num_envs)
        r.action_dim = a.shape[1]
        r.actions = a.tolist()
        return self._batch("STEP", r, m.batch_reply_t.KIND_STEP)

    def observe(self, env_ids):
        """(env ids) => Batch of current observations (nothing stepped)."""
        r = m.observe_request_t()
        r.env_ids = [int(i) for i in env_ids]
        r.num_envs = len(r.env_ids)
        return self._batch("OBSERVE", r, m.batch_reply_t.KIND_OBSERVE)

    def image(self, env_id):
        """(env id) => its camera image now, (height, width, 3) uint8 RGB, row 0 at the top;
        nothing is stepped. RequestError FAILED_PRECONDITION when the server has no camera."""
        r = m.image_request_t()
        r.env_id = int(env_id)
        reply = self._acting("IMAGE", r, "image")
        self._check_identity(reply, "the image reply")
        if reply.status != 0:
            raise RequestError(reply.status, reply.message)
        shape = self._spec.image_shape
        if reply.env_id != r.env_id or shape is None or \
                (reply.height, reply.width, reply.channels) != shape or \
                reply.num_bytes != shape[0] * shape[1] * 3:
            self._fail("image reply for env %d of %dx%dx%d to a request for env %d (spec: %s)"
                       % (reply.env_id, reply.width, reply.height, reply.channels, r.env_id,
                          shape))
        pixels = np.frombuffer(bytes(reply.pixels), dtype=np.uint8)
        return pixels.reshape(reply.height, reply.width, reply.channels)

    def status(self):
        """() => the server's status_reply_t (counters)."""
        reply, _ = self._call("STATUS_REQUEST", self._header(m.status_request_t()), "status")
        self._check_identity(reply, "the status reply")
        return reply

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
