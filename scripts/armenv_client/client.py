"""The LCM client and pool of armenv for Python: thin views over the C++ client and pool of the
compiled module `armenv` (net::Client and net::Pool through tools/python/net_module.cc), so
every check, retry, timeout, signature, identity and failover rule of the protocol exists once,
in C++ (docs/protocol.md; docs/python_module.md, "The LCM client and pool").

Client: blocking requests to one server; retries resend the same bytes (same request_id), so the
server's reply cache makes every step happen exactly once; every reply is checked against its
request and the spec (incarnation id, spec hash, env ids, sizes, finite values, known codes), a
mismatch raising ProtocolError. With a shared key (auth_key / auth_key_file, the server's
--auth-key-file) requests are signed (HMAC-SHA256) and replies without a valid signature
ignored; a signed message is accepted only inside the key's acceptance window, |receiver's
clock - utime| <= 30 s (AUTH_WINDOW_S, armenv serve --auth-window), so clocks of keyed hosts
must agree. Pool: num_envs envs over many servers (net::Pool, env/net/pool.h): placement by
capacity, scatter/gather, EnvPool's send/recv, failover of a lost server's envs.

This file keeps what is Python's own: the Spec view of the spec document (numpy arrays, Box
spaces), the Batch of numpy rows, and the names the module's exceptions keep here."""
import os
import sys
import types

import numpy as np
import yaml


def load_module():
    """() => the compiled module armenv: installed, or from the build tree (build/python, or
    $ARMENV_BUILD_DIR/python); ImportError saying how to build it otherwise."""
    try:
        import armenv
        return armenv
    except ImportError:
        pass
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    build = os.environ.get("ARMENV_BUILD_DIR", os.path.join(root, "build"))
    folder = os.path.join(build, "python")
    if folder not in sys.path:
        sys.path.insert(0, folder)
    try:
        import armenv
        return armenv
    except ImportError as e:
        raise ImportError("armenv_client needs the compiled module armenv (not found installed "
                          "nor in %s: %s); build it with scripts/build.sh (it needs pybind11-dev "
                          "and python3-dev, scripts/install_deps.sh installs them)"
                          % (folder, e)) from None


_armenv = load_module()

PROTOCOL_VERSION = _armenv.PROTOCOL_VERSION
# the default acceptance window of signed messages, seconds either side (C++ kDefaultAuthWindowS)
AUTH_WINDOW_S = 30.0
# the status and mode vocabulary of base/vocab/status.h and action_mode.h, as the module gives
# it (scripts/tests/test_vocabulary.py checks it against the .lcm constants): number => name
STATUS_NAMES = dict(_armenv.STATUS_NAMES)
MODE_NAMES = dict(_armenv.MODE_NAMES)
MODE_POSITION = next(k for k, v in MODE_NAMES.items() if v == "position")
MODE_TORQUE = next(k for k, v in MODE_NAMES.items() if v == "torque")
STEP_FIRST, STEP_LAST = 0, 2  # batch_reply_t's STEP_FIRST, STEP_LAST

# the C++ client's exceptions (net::RequestError, ProtocolError, TimeoutError), by the names
# they have here; their messages are the C++ ones
RequestError = _armenv.RequestError  # an error reply: .status the code, .message the text
ProtocolError = _armenv.ProtocolError  # a reply that contradicts its request or the spec
TimeoutError_ = _armenv.TimeoutError  # no reply after every attempt (a TimeoutError)
Lcm = _armenv.Lcm  # one LCM instance: Lcm(url=None), publish, subscribe, handle_timeout, close


def request_error(status, message):
    """(status code, message) => the RequestError a server's error reply with them raises."""
    e = RequestError("%s: %s" % (STATUS_NAMES.get(status, "UNKNOWN(%d)" % status), message))
    e.status, e.message = status, message
    return e


def load_auth_key(path):
    """(path) => the key bytes in the file, trailing whitespace removed (C++ AuthKey::FromFile:
    ValueError naming the file for a bad one, a UserWarning when others may read it)."""
    return _armenv.load_auth_key(str(path))


def check_auth_key(auth_key=None, auth_key_file=None):
    """(key bytes or None, key file or None) => the key bytes or None; ValueError when short."""
    if auth_key_file is not None:
        auth_key = load_auth_key(auth_key_file)
    if auth_key is not None:
        auth_key = bytes(auth_key)
        _armenv.check_auth_key(auth_key)
    return auth_key


def derive_env_seed(seed, index):
    """(seed, env index) => the seed of env `index` of a vector env seeded `seed`: seed + index
    modulo 2^64 (C++ armenv::sim::DeriveEnvSeed, Gymnasium's SyncVectorEnv)."""
    return (int(seed) + int(index)) % (1 << 64)


def check_actions(actions, n):
    """(actions, envs of the request) => them as a float64 (n, action_dim) array; ValueError
    for another shape (the message the C++ client and the module's Batch give)."""
    a = np.asarray(actions, dtype=np.float64)
    if a.ndim != 2 or a.shape[0] != n:
        raise ValueError("actions must be (%d, action_dim), got %s" % (n, a.shape))
    return a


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
    """One batch reply as numpy arrays (n rows, in the request's env order): env_ids,
    observation (n, obs_dim), reward, terminated, truncated, diverged, step_type, discount,
    episode_step, action_clipped, success; a pool's also `lost` (per row "" or why the env's
    episode was cut: its server was lost)."""
    FIELDS = ("env_ids", "observation", "reward", "terminated", "truncated", "diverged",
              "step_type", "discount", "episode_step", "action_clipped", "success")

    def __init__(self, reply):
        for k in self.FIELDS:
            setattr(self, k, reply[k])
        self.lost = reply.get("lost")


def _spec(reply):
    """(the module's spec dict) => Spec (`raw` holds the header fields and the document)."""
    return Spec(types.SimpleNamespace(**reply))


class Client:
    """Blocking client of one server (net::Client): timeout_ms per attempt, attempts sends per
    request; auth_key (bytes) or auth_key_file for a keyed server."""

    def __init__(self, lcm, server_name, timeout_ms=200, attempts=25, client_id=None,
                 auth_key=None, auth_key_file=None):
        self.lcm = lcm
        self.server = server_name
        self.timeout_ms = timeout_ms
        self.attempts = attempts
        self._c = _armenv.Client(lcm, server_name, timeout_ms=int(timeout_ms),
                                 attempts=int(attempts), client_id=int(client_id or 0),
                                 auth_key=None if auth_key is None else bytes(auth_key),
                                 auth_key_file=None if auth_key_file is None
                                 else str(auth_key_file))
        self._spec = None

    # the C++ client's counters
    client_id = property(lambda self: self._c.client_id)
    retries = property(lambda self: self._c.retries)
    ignored = property(lambda self: self._c.ignored)
    unauthenticated = property(lambda self: self._c.unauthenticated)
    rekeys = property(lambda self: self._c.rekeys)
    last_round_trip_s = property(lambda self: self._c.last_round_trip_s)

    def close(self):
        self._c.close()

    def spec(self):
        """() => Spec (fetched once, checked by the C++ client)."""
        if self._spec is None:
            self._spec = _spec(self._c.spec())
        return self._spec

    def reset(self, env_ids, seeds=None, options=None):
        """(env ids, seeds (one per env) or None, {name: value}) => Batch of first observations."""
        return Batch(self._c.reset(env_ids, seeds, options))

    def step(self, env_ids, actions, mode=MODE_POSITION):
        """(env ids, actions (n x the mode's length), mode id or name) => Batch of results."""
        return Batch(self._c.step(env_ids, np.asarray(actions, dtype=np.float64), mode))

    def observe(self, env_ids):
        """(env ids) => Batch of current observations (nothing stepped)."""
        return Batch(self._c.observe(env_ids))

    def image(self, env_id):
        """(env id) => its camera image now, (height, width, 3) uint8 RGB, row 0 at the top;
        nothing is stepped. RequestError FAILED_PRECONDITION when the server has no camera."""
        return self._c.image(int(env_id))

    def status(self):
        """() => the server's counters (status_reply_t's fields as attributes)."""
        return types.SimpleNamespace(**self._c.status())

    # any number of envs, split into requests the server accepts (max_envs_per_request)
    def reset_batch(self, env_ids, seeds=None, options=None):
        return Batch(self._c.reset(env_ids, seeds, options, split=True))

    def step_batch(self, env_ids, actions, mode=MODE_POSITION):
        return Batch(self._c.step(env_ids, np.asarray(actions, dtype=np.float64), mode,
                                  split=True))

    def observe_batch(self, env_ids):
        return Batch(self._c.observe(env_ids, split=True))


def served_env_differences(a, b):
    """(Spec, Spec) => "" when they serve one env, else their first differing entries, "entry:
    A vs B; ..." (C++ DescribeSpecDifferences of their documents)."""
    return _armenv.served_env_differences(a.raw.spec, b.raw.spec)


class Pool:
    """num_envs envs over servers (names, or None: every server heard within discover_s) on one
    LCM bus (net::Pool; docs/protocol.md, "Pool over many servers"). Offers the Client batch
    API (spec, reset_batch, step_batch, observe_batch, image) with pool env ids, so VectorArmEnv
    drives it like one server, and EnvPool's send / recv. A batch's `lost` says per row why an
    env's episode was cut (its server was lost)."""

    def __init__(self, lcm, num_envs, servers=None, discover_s=2.0, timeout_ms=200, attempts=25,
                 heartbeat_timeout_s=3.0, auth_key=None, auth_key_file=None,
                 auth_window_s=AUTH_WINDOW_S, batch_size=None):
        self.lcm = lcm
        self.server = "pool"
        self._p = _armenv.Pool(lcm, int(num_envs), None if servers is None else list(servers),
                               discover_ms=int(round(discover_s * 1000)),
                               timeout_ms=int(timeout_ms), attempts=int(attempts),
                               heartbeat_timeout_s=float(heartbeat_timeout_s),
                               auth_key=None if auth_key is None else bytes(auth_key),
                               auth_key_file=None if auth_key_file is None
                               else str(auth_key_file),
                               auth_window_s=float(auth_window_s), batch_size=int(batch_size or 0))
        self.num_envs = self._p.num_envs
        self._spec = _spec(self._p.spec())

    def spec(self):
        """() => the served env's Spec (the first server's; num_envs is the pool's)."""
        return self._spec

    # the seed moved envs' resets derive from (ResetAll's; VectorArmEnv sets it on reset(seed))
    seed = property(lambda self: self._p.seed,
                    lambda self, value: setattr(self._p, "seed", int(value)))

    @property
    def servers(self):
        """[server]: name, incarnation_id, capacity, alive, lost_reason, envs, requests,
        env_steps, env_resets, round_trip_s, retries (the pool's own counts)."""
        return [types.SimpleNamespace(**s) for s in self._p.servers]

    @property
    def placement(self):
        """[(server index, the server's env id, moves)] per pool env."""
        return self._p.placement

    def reset_batch(self, env_ids, seeds=None, options=None):
        return Batch(self._p.reset(env_ids, seeds, options))

    def reset_all(self, seed):
        """(seed) => every env reset, env k with seed + k."""
        return Batch(self._p.reset_all(int(seed)))

    def step_batch(self, env_ids, actions, mode):
        return Batch(self._p.step(env_ids, np.asarray(actions, dtype=np.float64), mode))

    def send(self, env_ids, actions, mode, batch_size=None):
        """(pool env ids not in flight, actions (n, action_dim), mode, envs per recv (None: as
        set before, at first all)) => their steps in flight."""
        if batch_size is not None and batch_size != self._p.batch_size:
            self._p.batch_size = int(batch_size)
        self._p.send(env_ids, np.asarray(actions, dtype=np.float64), mode)

    def recv(self):
        """() => a Batch of batch_size envs (fewer when fewer are in flight), those that
        finished first, in the order they finished."""
        return Batch(self._p.recv())

    def in_flight(self):
        """() => how many envs are sent and not yet received."""
        return self._p.in_flight

    def observe_batch(self, env_ids):
        """(pool env ids) => their current observations (nothing stepped)."""
        return Batch(self._p.observe(env_ids))

    def image(self, env_id):
        return self._p.image(int(env_id))

    def status(self, i):
        """(server index) => that server's counters (status_reply_t's fields as attributes)."""
        return types.SimpleNamespace(**self._p.status(int(i)))

    def close(self):
        self._p.close()
