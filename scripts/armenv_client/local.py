"""The local backend: the compiled module `armenv` (tools/python; docs/python_module.md) in the
place of a server's client, so ArmEnv and VectorArmEnv run in process with backend="local".

LocalClient answers what env.py asks of a Client (spec, reset/step/observe and their _batch
forms, image, close) from an armenv.Batch: the spec is the module's spec document (the YAML a
server sends, net::EncodeSpecDocument) read by
the same Spec class, the rows the module's arrays under client.Batch's names, and the module's
StatusError the same RequestError the server's error reply gives (same status, same message).
"""
import types

import numpy as np

from .client import Spec, check_actions, request_error

# batch_reply_t's STATUS_FAILED_PRECONDITION (base/vocab/status.h)
_FAILED_PRECONDITION = 9


class _Rows:
    """One request's rows under client.Batch's names: the module's arrays (overwritten by the
    next call; env.py copies what it keeps)."""
    __slots__ = ("env_ids", "observation", "reward", "terminated", "truncated", "diverged",
                 "step_type", "discount", "episode_step", "action_clipped", "success", "lost")

    def __init__(self, env_ids, obs, reward, terminated, truncated, info):
        self.env_ids = env_ids
        self.observation = obs
        self.reward = reward
        self.terminated = terminated
        self.truncated = truncated
        self.diverged = info["diverged"]
        self.step_type = info["step_type"]
        self.discount = info["discount"]
        self.episode_step = info["episode_step"]
        self.action_clipped = info["action_clipped"]
        self.success = info["success"]
        self.lost = None


class LocalClient:
    """A Client over an armenv.Batch (same calls, same Batch fields, same errors)."""

    server = "local"

    def __init__(self, batch, module):
        self.batch = batch
        self._module = module
        self._spec = Spec(types.SimpleNamespace(**batch.spec()))
        self._all = list(range(batch.num_envs))
        self._last = (None, None, None)  # (the ids object, its values then, what _ids gave)

    def spec(self):
        return self._spec

    def _ids(self, env_ids):
        """(env ids) => what the module takes: None for all of them in order (no conversion;
        the answer for the list a vector env passes every step is remembered while it is
        unchanged)."""
        if env_ids is None:
            return None
        if env_ids is self._last[0] and env_ids == self._last[1]:
            return self._last[2]
        ids = None if list(env_ids) == self._all else [int(i) for i in env_ids]
        self._last = (env_ids, list(env_ids), ids)
        return ids

    def _call(self, fn, *args):
        try:
            return fn(*args)
        except self._module.StatusError as e:
            raise request_error(e.status, e.message) from None

    def reset(self, env_ids, seeds=None, options=None):
        """(env ids, seeds (one per env) or None, {name: value}) => rows of first observations."""
        ids = self._ids(env_ids)
        obs = self._call(self.batch.reset, ids, None if seeds is None else list(seeds),
                         None if options is None else dict(options))
        n = len(obs)
        return _Rows(env_ids, obs, np.zeros(n), np.zeros(n, dtype=bool), np.zeros(n, dtype=bool),
                     {"diverged": np.zeros(n, dtype=bool), "step_type": np.zeros(n, dtype=np.int8),
                      "discount": np.ones(n), "episode_step": np.zeros(n, dtype=np.int32),
                      "action_clipped": np.zeros(n, dtype=bool),
                      "success": np.zeros(n, dtype=bool)})

    def step(self, env_ids, actions, mode):
        """(env ids, actions (n x the mode's length), wire mode) => rows of results."""
        a = check_actions(actions, len(env_ids))
        return _Rows(env_ids, *self._call(self.batch.step, a, self._ids(env_ids), int(mode)))

    def observe(self, env_ids):
        """(env ids) => rows of current observations (nothing stepped)."""
        obs = self._call(self.batch.observe, self._ids(env_ids))
        n = len(obs)
        zeros = np.zeros(n, dtype=bool)
        return _Rows(env_ids, obs, np.zeros(n), zeros, zeros,
                     {"diverged": zeros, "step_type": np.zeros(n, dtype=np.int8),
                      "discount": np.ones(n), "episode_step": np.zeros(n, dtype=np.int32),
                      "action_clipped": zeros, "success": zeros})

    # the server's clients split requests by message size; the module takes any number
    reset_batch = reset
    step_batch = step
    observe_batch = observe

    # asynchronous stepping (EnvPool's send / recv): the batch steps on its own thread
    def send(self, env_ids, actions, mode):
        a = check_actions(actions, len(env_ids))
        self._call(self.batch.send, a, self._ids(env_ids), int(mode))

    def recv(self, env_ids):
        return _Rows(env_ids, *self._call(self.batch.recv))

    def image(self, env_id):
        raise request_error(_FAILED_PRECONDITION,
                           "the local backend has no camera (serve the env with armenv serve "
                           "--camera-size WxH and use the LCM backend for images)")

    def close(self):
        self.batch.close()
