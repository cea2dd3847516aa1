"""One pool of envs over many servers on one LCM bus: the Python twin of C++ net::Pool
(env/net/pool.h; docs/protocol.md, "Pool over many servers").

Placement: pool envs 0..N-1 go to the servers in proportion to the envs each hosts (the
capacity its heartbeat announces, else its spec's num_envs), in contiguous blocks in server
order, each block on the server's env ids from 0 (the C++ pool's rule, so both place alike).
Every server must serve the same env (its spec without name, incarnation, env count and request
limit). Each request is split per server and per max_envs_per_request, every part goes out at
once on a client of its own (one request in flight per client id, as exactly-once needs), and
the replies are gathered in the pool's env order: no server waits for another.

Seeds are explicit per env (VectorArmEnv gives env k derive_env_seed(s, k)), so placement never
changes an episode: a pool over one, two or three servers gives the same observations.

Failover: a server whose request exhausts its retries, that answers as another incarnation (it
restarted), or whose heartbeat (once heard) stops for heartbeat_timeout_s is dropped. Its envs'
episodes end in that call as truncated (reward 0, the last observation seen) with the reason in
Batch.lost; they are placed on live servers with room and reset there (seed
moved_env_seed(seed, k, moves)), and their next step returns that reset's observation (step type
FIRST) without acting, as the server's autoreset does. Surviving servers are never asked twice.

With a key (auth_key / auth_key_file) only heartbeats signed with it count, and only inside the
key's acceptance window (auth_window_s) and newer than what the server's incarnation last sent
(its spec reply, its heartbeats): a forged or replayed heartbeat of a new incarnation never
drops a live server (the C++ pool's rule).
"""
import time

import numpy as np

from . import _msgs as m
from .client import (AUTH_WINDOW_S, Batch, Client, ProtocolError, RequestError, TimeoutError_,
                     _wire_seed, check_auth_key, verify_signed)

STEP_FIRST = m.batch_reply_t.STEP_FIRST
STEP_LAST = m.batch_reply_t.STEP_LAST
STATUS_FAILED_PRECONDITION = m.batch_reply_t.STATUS_FAILED_PRECONDITION
_MASK = (1 << 64) - 1


def _splitmix64(x):
    x = (x + 0x9e3779b97f4a7c15) & _MASK
    x = ((x ^ (x >> 30)) * 0xbf58476d1ce4e5b9) & _MASK
    x = ((x ^ (x >> 27)) * 0x94d049bb133111eb) & _MASK
    return x ^ (x >> 31)


def moved_env_seed(seed, k, moves):
    """(pool seed, pool env k, moves >= 1) => the seed of the env's reset after its moves-th
    move (C++ net::MovedEnvSeed)."""
    return _splitmix64(_splitmix64(_splitmix64(int(seed) & _MASK) ^ int(k)) ^ int(moves))


def served_env_key(spec):
    """(Spec) => bytes naming the env a server serves: its spec document (the spec without
    name, incarnation, env count, request limit and per-request fields; the C++ ServedEnvHash
    hashes the same bytes)."""
    return spec.raw.spec.encode("utf-8")


def _flatten(node, path, out):
    """(parsed document node, its path) => ("path", "value") pairs in document order."""
    if isinstance(node, dict):
        for key, value in node.items():
            _flatten(value, "%s.%s" % (path, key) if path else str(key), out)
    elif isinstance(node, list):
        out.append((path, "%d entries" % len(node)))
        for i, value in enumerate(node):
            _flatten(value, "%s[%d]" % (path, i), out)
    else:
        out.append((path, repr(node)))


def served_env_differences(a, b, max_fields=3):
    """(Spec, Spec) => "" when they serve one env, else their first differing entries in the
    document's order, "entry: A vs B" ("modes[1].low[0]: -1.0 vs -2.0", "observation: 5 entries
    vs 6 entries"; the C++ pool's ServedEnvDifferences)."""
    if served_env_key(a) == served_env_key(b):
        return ""
    fa, fb = [], []
    _flatten(a.document, "", fa)
    _flatten(b.document, "", fb)
    in_a, in_b = dict(fa), dict(fb)
    out, resized = [], []

    def inside_resized(path):
        return any(path.startswith(r + "[") for r in resized)
    for path, value in fa:
        if len(out) >= max_fields or inside_resized(path):
            continue
        if path not in in_b:
            out.append("%s: only in the first" % path)
        elif in_b[path] != value:
            out.append("%s: %s vs %s" % (path, value, in_b[path]))
            if value.endswith(" entries"):
                resized.append(path)
    for path, _ in fb:
        if len(out) < max_fields and not inside_resized(path) and path not in in_a:
            out.append("%s: only in the second" % path)
    return "; ".join(out) or "the documents differ in their text only"


class _Server:
    def __init__(self, name, capacity, incarnation, spec):
        self.name = name
        self.capacity = capacity
        self.incarnation_id = incarnation
        self.spec = spec
        self.alive = True
        self.lost_reason = ""
        self.lanes = []
        self.used = [False] * capacity
        self.envs = 0
        self.last_heartbeat = None
        # the newest utime heard from this incarnation (its spec reply, its heartbeats), us
        self.newest_utime = spec.raw.utime
        # the pool's own counts of what the server acted on
        self.requests = 0
        self.env_steps = 0
        self.env_resets = 0
        self.round_trip_s = 0.0


class Pool:
    """num_envs envs over servers (names, or None: every server heard within discover_s).
    Offers the Client batch API (spec, reset_batch, step_batch, observe_batch, image), with pool
    env ids, so VectorArmEnv drives it like one server."""

    def __init__(self, lcm, num_envs, servers=None, discover_s=2.0, timeout_ms=200, attempts=25,
                 heartbeat_timeout_s=3.0, auth_key=None, auth_key_file=None,
                 auth_window_s=AUTH_WINDOW_S):
        if num_envs < 1:
            raise ValueError("a pool needs at least one env")
        self.lcm = lcm
        self.num_envs = int(num_envs)
        self.timeout_ms = timeout_ms
        self.attempts = attempts
        self.heartbeat_timeout_s = heartbeat_timeout_s
        self.auth_key = check_auth_key(auth_key, auth_key_file)
        self.auth_window_s = float(auth_window_s)
        self.server = "pool"
        self.seed = 0
        self._heard = {}  # name => (incarnation, capacity) not (yet) in the pool
        self._restarted = []
        self.servers = []
        self._token = lcm.subscribe("ARMENV_ANNOUNCE", self._on_announce)
        try:
            self._find(servers, discover_s)
            obs_dim = self._spec.obs_dim
            self._last_obs = np.zeros((self.num_envs, obs_dim))
            self._queued = [[] for _ in range(self.num_envs)]
            self.placement = [None] * self.num_envs  # (server index, local id, moves)
            self._place(list(range(self.num_envs)))
        except BaseException:
            self.close()
            raise

    # ---- servers ----
    def _on_announce(self, channel, data):
        data = verify_signed(self.auth_key, data)
        if data is None:
            return
        try:
            a = m.announce_t.decode(data)
        except Exception:
            return
        keyed = self.auth_key is not None
        # under a key a heartbeat may be a recording: inside the window, newer than the last
        if keyed and abs(time.time() - a.utime * 1e-6) > self.auth_window_s:
            return
        known = False
        for i, s in enumerate(self.servers):
            if s.name != a.server_name:
                continue
            if keyed and a.utime <= s.newest_utime:
                known = True
                continue
            if s.incarnation_id == a.incarnation_id:
                known = True
                s.last_heartbeat = time.monotonic()
                s.newest_utime = max(s.newest_utime, a.utime)
            elif s.alive:
                self._restarted.append(i)
        if not known:
            self._heard[a.server_name] = (a.incarnation_id, a.num_envs)

    def _find(self, names, discover_s):
        deadline = time.monotonic() + discover_s
        while time.monotonic() < deadline and \
                (names is None or any(n not in self._heard for n in names)):
            self.lcm.handle_timeout(50)
        if names is None:
            names = sorted(self._heard)
            if not names:
                raise RuntimeError("no armenv server announced itself on ARMENV_ANNOUNCE within "
                                   "%.1f s" % discover_s)
        names = list(names)
        if len(set(names)) != len(names):
            raise ValueError("a server named twice in %s" % names)
        for name in names:
            incarnation, capacity = self._heard.get(name, (0, 0))
            self._add(name, capacity, incarnation)
        room = sum(s.capacity for s in self.servers)
        if room < self.num_envs:
            raise ValueError("%d pool envs but the %d server(s) host %d"
                             % (self.num_envs, len(self.servers), room))

    def _new_client(self, name):
        return Client(self.lcm, name, timeout_ms=self.timeout_ms, attempts=self.attempts,
                      auth_key=self.auth_key)

    def _add(self, name, capacity, incarnation):
        c = self._new_client(name)
        try:
            spec = c.spec()
        except BaseException:
            c.close()
            raise
        key = served_env_key(spec)
        if not self.servers:
            self._spec = spec
            self._key = key
        elif key != self._key:
            c.close()
            raise ValueError("server %r serves another env than server %r: %s"
                             % (name, self.servers[0].name,
                                served_env_differences(spec, self._spec)))
        announced = incarnation == spec.incarnation_id and capacity > 0
        s = _Server(name, min(capacity, spec.num_envs) if announced else spec.num_envs,
                    spec.incarnation_id, spec)
        if incarnation == spec.incarnation_id:
            s.last_heartbeat = time.monotonic()
        s.lanes.append(c)
        self._heard.pop(name, None)
        self.servers.append(s)

    def _place(self, ids):
        add = [0] * len(self.servers)
        for _ in ids:
            best = None
            for i, s in enumerate(self.servers):
                if not s.alive or s.envs + add[i] >= s.capacity:
                    continue
                if best is None or (s.envs + add[i] + 1) / s.capacity < \
                        (self.servers[best].envs + add[best] + 1) / self.servers[best].capacity:
                    best = i
            if best is None:
                raise RuntimeError("no live server has room for the pool's envs")
            add[best] += 1
        ids = sorted(ids)
        nxt = 0
        for i, s in enumerate(self.servers):
            local = 0
            for _ in range(add[i]):
                while s.used[local]:
                    local += 1
                s.used[local] = True
                k = ids[nxt]
                nxt += 1
                moves = self.placement[k][2] if self.placement[k] is not None else 0
                self.placement[k] = (i, local, moves)
                s.envs += 1

    def _free_lane(self, i):
        s = self.servers[i]
        for c in s.lanes:
            if not c.in_flight():
                return c
        c = self._new_client(s.name)
        s.lanes.append(c)
        if c.spec().incarnation_id != s.incarnation_id:
            raise ProtocolError("server %r restarted (a new incarnation)" % s.name)
        return c

    # ---- scatter / gather ----
    def _scatter(self, op, ids, seeds, options, actions, mode, chunk=None):
        """=> {pool id: row dict} for rows already known (moved envs), lanes in flight."""
        done = {}
        per_server = {}
        for r, k in enumerate(ids):
            if op == "STEP" and self._queued[k]:
                done[k] = self._queued[k].pop(0)
                continue
            self._queued[k] = []
            per_server.setdefault(self.placement[k][0], []).append(r)
        lanes = []
        failed = []
        for i, rows in per_server.items():
            per = self.servers[i].spec.max_envs_per_request
            if chunk is not None:
                per = max(1, min(per, chunk))
            for b in range(0, len(rows), per):
                part = rows[b:b + per]
                pool_ids = [ids[r] for r in part]
                local = [self.placement[k][1] for k in pool_ids]
                if op == "STEP":
                    msg = m.step_request_t()
                    msg.mode = int(mode)
                    msg.env_ids = local
                    msg.num_envs = len(local)
                    msg.action_dim = actions.shape[1]
                    msg.actions = actions[part].tolist()
                    kind = m.batch_reply_t.KIND_STEP
                else:
                    msg = m.reset_request_t()
                    msg.env_ids = local
                    msg.num_envs = len(local)
                    msg.seeds = [] if seeds is None else [_wire_seed(seeds[r]) for r in part]
                    msg.num_seeds = len(msg.seeds)
                    msg.option_names = list((options or {}).keys())
                    msg.option_values = [float(v) for v in (options or {}).values()]
                    msg.num_options = len(msg.option_names)
                    kind = m.batch_reply_t.KIND_RESET
                try:
                    c = self._free_lane(i)
                    c.start(op, msg, kind)
                    lanes.append((i, c, pool_ids))
                except (TimeoutError_, ProtocolError) as e:
                    failed.append((i, str(e)))
                    lanes.append((i, None, pool_ids))
        return done, lanes, failed

    def _gather(self, op, ids, done, lanes, failed):
        error = None
        pending = [x for x in lanes if x[1] is not None]
        dead_lanes = [x for x in lanes if x[1] is None]
        while pending or failed or self._restarted:
            if pending:
                wait = min(0.05, min(c.due_s() for _, c, _ in pending))
                self.lcm.handle_timeout(max(1, int(wait * 1000)))
            still = []
            for i, c, pool_ids in pending:
                if not self.servers[i].alive:
                    dead_lanes.append((i, c, pool_ids))
                    continue
                try:
                    if not c.poll():
                        still.append((i, c, pool_ids))
                        continue
                    b = c.finish()
                except (TimeoutError_, ProtocolError) as e:
                    failed.append((i, str(e)))
                    dead_lanes.append((i, c, pool_ids))
                    continue
                except RequestError as e:
                    if e.status == STATUS_FAILED_PRECONDITION and "incarnation" in str(e):
                        failed.append((i, str(e)))
                        dead_lanes.append((i, c, pool_ids))
                    elif error is None:
                        error = e
                    continue
                s = self.servers[i]
                s.requests += 1
                s.round_trip_s += c.last_round_trip_s
                if op == "STEP":
                    s.env_steps += len(pool_ids)
                else:
                    s.env_resets += len(pool_ids)
                for r, k in enumerate(pool_ids):
                    done[k] = self._row(b, r)
                    self._last_obs[k] = b.observation[r]
            pending = still
            self._check_heartbeats(failed)
            if failed:
                # lanes of a dead server: their envs' results are cut (a step) or come from the
                # move's reset (a reset)
                failed_ids = {i for i, _ in failed}
                dead_lanes += [x for x in pending if x[0] in failed_ids]
                pending = [x for x in pending if x[0] not in failed_ids]
                answer_reset = set()
                for i, c, pool_ids in dead_lanes:
                    if c is not None:
                        c.abandon()
                    for k in pool_ids:
                        if op == "STEP":
                            done[k] = self._cut_row(k, dict(failed).get(i, "server lost"))
                        else:
                            answer_reset.add(k)
                dead_lanes = []
                self._handle_failures(failed, answer_reset, done)
                failed = []
                # lanes of servers dropped while their envs moved: answered from the queue
                for i, c, pool_ids in [x for x in pending if not self.servers[x[0]].alive]:
                    c.abandon()
                    for k in pool_ids:
                        if k not in done and self._queued[k]:
                            done[k] = self._queued[k].pop(0)
                pending = [x for x in pending if self.servers[x[0]].alive]
        if error is not None:
            raise error
        return self._batch([done[k] for k in ids], ids)

    def _drain(self):
        """Handles the messages queued while the caller was busy (heartbeats above all: a
        learner's pause must not look like a silent server), a bounded number, without waiting."""
        for _ in range(10000):
            if self.lcm.handle_timeout(0) <= 0:
                break

    def _check_heartbeats(self, failed):
        for i in self._restarted:
            if self.servers[i].alive:
                failed.append((i, "server %r announces a new incarnation (it restarted)"
                               % self.servers[i].name))
        self._restarted = []
        if not self.heartbeat_timeout_s:
            return
        now = time.monotonic()
        for i, s in enumerate(self.servers):
            if s.alive and s.last_heartbeat is not None and \
                    now - s.last_heartbeat > self.heartbeat_timeout_s:
                failed.append((i, "server %r sent no heartbeat for %.1f s"
                               % (s.name, now - s.last_heartbeat)))

    def _handle_failures(self, failed, answer_reset, done):
        while failed:
            to_move = []
            for i, reason in failed:
                s = self.servers[i]
                if not s.alive:
                    continue
                s.alive = False
                s.lost_reason = reason
                for c in s.lanes:
                    c.abandon()
                    c.close()
                s.lanes = []
                for k in range(self.num_envs):
                    if self.placement[k][0] != i:
                        continue
                    if k not in done and k not in answer_reset and not self._queued[k]:
                        self._queued[k].append(self._cut_row(k, reason))
                    si, local, moves = self.placement[k]
                    self.placement[k] = (-1, -1, moves + 1)
                    to_move.append(k)
                s.envs = 0
                s.used = [False] * s.capacity
            failed = []
            if not to_move:
                break
            # a restarted pool server's new incarnation joins as an empty server
            names = {s.name for s in self.servers}
            for name in [n for n in self._heard if n in names]:
                incarnation, capacity = self._heard[name]
                try:
                    self._add(name, capacity, incarnation)
                except Exception:
                    self._heard.pop(name, None)
            self._place(to_move)
            by_server = {}
            for k in to_move:
                by_server.setdefault(self.placement[k][0], []).append(k)
            for i, ks in by_server.items():
                local = [self.placement[k][1] for k in ks]
                seeds = [moved_env_seed(self.seed, k, self.placement[k][2]) for k in ks]
                try:
                    b = self._free_lane(i).reset_batch(local, seeds)
                except (TimeoutError_, ProtocolError) as e:
                    failed.append((i, str(e)))
                    continue
                self.servers[i].env_resets += len(ks)
                self.servers[i].requests += 1
                for r, k in enumerate(ks):
                    row = self._row(b, r)
                    self._last_obs[k] = b.observation[r]
                    if k in answer_reset:
                        done[k] = row
                    else:
                        self._queued[k].append(row)

    # ---- rows ----
    @staticmethod
    def _row(b, r):
        return {"obs": b.observation[r].copy(), "reward": float(b.reward[r]),
                "terminated": bool(b.terminated[r]), "truncated": bool(b.truncated[r]),
                "diverged": bool(b.diverged[r]), "step_type": int(b.step_type[r]),
                "discount": float(b.discount[r]), "episode_step": int(b.episode_step[r]),
                "action_clipped": bool(b.action_clipped[r])
                if b.action_clipped is not None else False,
                "success": bool(b.success[r]), "lost": ""}

    def _cut_row(self, k, reason):
        return {"obs": self._last_obs[k].copy(), "reward": 0.0, "terminated": False,
                "truncated": True, "diverged": False, "step_type": STEP_LAST, "discount": 1.0,
                "episode_step": 0, "action_clipped": False, "success": False, "lost": reason}

    def _batch(self, rows, ids):
        b = Batch.__new__(Batch)
        n = len(rows)
        b.env_ids = np.array(ids, dtype=np.int32)
        b.observation = np.array([r["obs"] for r in rows], dtype=np.float64).reshape(
            n, self._spec.obs_dim)
        b.reward = np.array([r["reward"] for r in rows], dtype=np.float64)
        b.terminated = np.array([r["terminated"] for r in rows], dtype=bool)
        b.truncated = np.array([r["truncated"] for r in rows], dtype=bool)
        b.diverged = np.array([r["diverged"] for r in rows], dtype=bool)
        b.step_type = np.array([r["step_type"] for r in rows], dtype=np.int8)
        b.discount = np.array([r["discount"] for r in rows], dtype=np.float64)
        b.episode_step = np.array([r["episode_step"] for r in rows], dtype=np.int32)
        b.action_clipped = np.array([r["action_clipped"] for r in rows], dtype=bool)
        b.success = np.array([r["success"] for r in rows], dtype=bool)
        b.lost = [r["lost"] for r in rows]
        return b

    # ---- the Client batch API, over pool env ids ----
    def spec(self):
        """() => the served env's Spec (the first server's; num_envs is the pool's)."""
        self._spec.num_envs = self.num_envs
        return self._spec

    def _check_ids(self, env_ids):
        ids = [int(k) for k in env_ids]
        if len(set(ids)) != len(ids) or any(k < 0 or k >= self.num_envs for k in ids):
            raise ValueError("pool env ids must be distinct, in 0..%d: %s"
                             % (self.num_envs - 1, ids))
        return ids

    def reset_batch(self, env_ids, seeds=None, options=None):
        ids = self._check_ids(env_ids)
        if seeds is not None and len(seeds) != len(ids):
            raise ValueError("%d seeds for %d envs" % (len(seeds), len(ids)))
        failed = []
        self._drain()
        self._check_heartbeats(failed)
        self._handle_failures(failed, set(), {})
        done, lanes, failed = self._scatter("RESET", ids, seeds, options, None, 0)
        return self._gather("RESET", ids, done, lanes, failed)

    def reset_all(self, seed):
        """(seed) => every env reset, env k with seed + k."""
        self.seed = int(seed)
        return self.reset_batch(range(self.num_envs),
                                [(int(seed) + k) % (1 << 64) for k in range(self.num_envs)])

    def step_batch(self, env_ids, actions, mode):
        ids = self._check_ids(env_ids)
        a = np.asarray(actions, dtype=np.float64)
        dim = self._spec.mode_dim(mode)  # refuses a mode the servers do not offer
        if a.ndim != 2 or a.shape != (len(ids), dim):
            raise ValueError("actions must be (%d, %d), got %s" % (len(ids), dim, a.shape))
        if not np.all(np.isfinite(a)):
            raise ValueError("non-finite action")
        failed = []
        self._drain()
        self._check_heartbeats(failed)
        self._handle_failures(failed, set(), {})
        done, lanes, failed = self._scatter("STEP", ids, None, None, a, mode)
        return self._gather("STEP", ids, done, lanes, failed)

    # ---- asynchronous stepping (EnvPool's send / recv, as C++ Pool::Send / Recv) ----
    def send(self, env_ids, actions, mode, batch_size=None):
        """(pool env ids not in flight, actions (n, action_dim), mode, batch size) => their steps
        in flight, split into requests of at most batch_size envs (default: the recv size set
        by the first send, else all)."""
        if not hasattr(self, "_a_lanes"):
            self._a_lanes, self._a_done, self._a_order, self._a_flight = [], {}, [], set()
            self.batch_size = batch_size or self.num_envs
        ids = self._check_ids(env_ids)
        if any(k in self._a_flight for k in ids):
            raise ValueError("pool env(s) %s in flight (recv them)"
                             % sorted(set(ids) & self._a_flight))
        a = np.asarray(actions, dtype=np.float64)
        dim = self._spec.mode_dim(mode)  # refuses a mode the servers do not offer
        if a.ndim != 2 or a.shape != (len(ids), dim):
            raise ValueError("actions must be (%d, %d), got %s" % (len(ids), dim, a.shape))
        if not np.all(np.isfinite(a)):
            raise ValueError("non-finite action")
        self._a_flight |= set(ids)
        done, lanes, failed = self._scatter("STEP", ids, None, None, a, mode, self.batch_size)
        for k, row in done.items():
            self._a_done[k] = row
            self._a_order.append(k)
        self._a_lanes += lanes
        self._a_fail(failed)

    def _a_fail(self, failed):
        """(failed servers) => their in-flight envs cut, their envs moved (async state)."""
        self._check_heartbeats(failed)
        if not failed:
            return
        ids = {i for i, _ in failed}
        reasons = dict(failed)
        for i, c, pool_ids in [x for x in self._a_lanes if x[0] in ids]:
            if c is not None:
                c.abandon()
            for k in pool_ids:
                self._a_done[k] = self._cut_row(k, reasons[i])
                self._a_order.append(k)
        self._a_lanes = [x for x in self._a_lanes if x[0] not in ids]
        self._handle_failures(failed, set(), self._a_done)

    def recv(self):
        """() => a Batch of batch_size envs (fewer when fewer are in flight), those that
        finished first, in the order they finished; per-env results are those of step_batch."""
        want = min(self.batch_size, len(self._a_flight))
        if want == 0:
            raise RuntimeError("recv with no env in flight")
        while len(self._a_order) < want:
            pending = [x for x in self._a_lanes if x[1] is not None]
            if pending:
                wait = min(0.05, min(c.due_s() for _, c, _ in pending))
                self.lcm.handle_timeout(max(1, int(wait * 1000)))
            failed, still = [], []
            for i, c, pool_ids in self._a_lanes:
                try:
                    if c is None or not c.poll():
                        still.append((i, c, pool_ids))
                        continue
                    b = c.finish()
                except (TimeoutError_, ProtocolError) as e:
                    failed.append((i, str(e)))
                    still.append((i, c, pool_ids))
                    continue
                s = self.servers[i]
                s.requests += 1
                s.round_trip_s += c.last_round_trip_s
                s.env_steps += len(pool_ids)
                for r, k in enumerate(pool_ids):
                    self._a_done[k] = self._row(b, r)
                    self._last_obs[k] = b.observation[r]
                    self._a_order.append(k)
            self._a_lanes = still
            self._a_fail(failed)
        ids, self._a_order = self._a_order[:want], self._a_order[want:]
        self._a_flight -= set(ids)
        return self._batch([self._a_done.pop(k) for k in ids], ids)

    def in_flight(self):
        """() => how many envs are sent and not yet received."""
        return len(getattr(self, "_a_flight", ()))

    def observe_batch(self, env_ids):
        """(pool env ids) => their current observations (nothing stepped), one batch request
        per server, rows in the order asked."""
        ids = self._check_ids(env_ids)
        rows = {}
        by_server = {}
        for k in ids:
            by_server.setdefault(self.placement[k][0], []).append(k)
        for i, ks in by_server.items():
            b = self._free_lane(i).observe_batch([self.placement[k][1] for k in ks])
            for r, k in enumerate(ks):
                rows[k] = self._row(b, r)
        return self._batch([rows[k] for k in ids], ids)

    def image(self, env_id):
        i, local, _ = self.placement[int(env_id)]
        return self._free_lane(i).image(local)

    def status(self, i):
        """(server index) => that server's status_reply_t."""
        return self._free_lane(i).status()

    def close(self):
        for s in self.servers:
            for c in s.lanes:
                c.close()
            s.lanes = []
        if self._token is not None:
            self.lcm.unsubscribe(self._token)
            self._token = None
