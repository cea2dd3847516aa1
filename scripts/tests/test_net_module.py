"""pytest for the LCM half of the compiled module (armenv.Lcm, armenv.Client, armenv.Pool:
tools/python/net_module.cc) without a network: everything runs in this process over LCM's
memq://, with a stand-in server written here (lcm-gen's classes answering on the client's
channels with a committed spec document). Bad shapes, dtypes and ids raise Python exceptions
with the C++ client's messages; a forged reply is the C++ ProtocolError; no reply is the C++
TimeoutError (a TimeoutError), under armenv_client's names; every call after close() raises;
and the GIL is released while a request waits: a Python thread progresses meanwhile."""
import os
import threading
import time

import numpy as np
import pytest

from conftest import ROOT

import armenv_client  # noqa: E402
from armenv_client import client as pyclient  # noqa: E402
import lcm_msgs as msgs  # noqa: E402

armenv = pyclient.load_module()
DOCUMENT = os.path.join(ROOT, "tests", "fuzz", "seeds", "spec_document", "paper_arm5_reach.yaml")
NAME = "standin"
NUM_ENVS = 2
INCARNATION, SPEC_HASH = 77, 99
# how long a request waits for a reply that never comes: short, the test only needs the wait
TIMEOUT_MS, ATTEMPTS = 60, 3


class StandIn:
    """A server on `lcm` that answers spec requests with the committed document and resets
    with `obs(n)` rows (a NaN observation forges a reply the client must refuse)."""

    def __init__(self, lcm, obs_value=0.0):
        self.lcm = lcm
        self.obs_value = obs_value
        with open(DOCUMENT, encoding="utf-8") as f:
            self.document = f.read()
        self.obs_dim = armenv_client.Spec(self._header()).obs_dim
        self.resets = 0
        self.tokens = [lcm.subscribe("ARMENV/%s/SPEC_REQUEST" % NAME, self.on_spec),
                       lcm.subscribe("ARMENV/%s/RESET" % NAME, self.on_reset)]

    def _header(self):
        import types
        return types.SimpleNamespace(utime=1, server_name=NAME, protocol_version=6,
                                     spec_hash=SPEC_HASH, num_envs=NUM_ENVS,
                                     max_envs_per_request=NUM_ENVS,
                                     incarnation_id=INCARNATION, spec=self.document)

    def on_spec(self, channel, data):
        r = msgs.spec_request_t.decode(data)
        s = msgs.spec_reply_t()
        for k, v in vars(self._header()).items():
            setattr(s, k, v)
        s.utime, s.client_id, s.request_id, s.status, s.message = 1, r.client_id, r.request_id, \
            0, ""
        self.lcm.publish("ARMENV/%s/SPEC_REPLY" % NAME, s.encode())

    def on_reset(self, channel, data):
        r = msgs.reset_request_t.decode(data)
        self.resets += 1
        b = msgs.batch_reply_t()
        b.client_id, b.request_id = r.client_id, r.request_id
        b.kind, b.status, b.num_envs, b.obs_dim = msgs.batch_reply_t.KIND_RESET, 0, r.num_envs, \
            self.obs_dim
        b.incarnation_id, b.spec_hash = INCARNATION, SPEC_HASH
        n = r.num_envs
        b.env_ids = list(r.env_ids)
        b.observation = [[self.obs_value] * self.obs_dim for _ in range(n)]
        b.reward, b.discount, b.episode_step = [0.0] * n, [1.0] * n, [0] * n
        b.terminated, b.truncated, b.diverged, b.step_type = [0] * n, [0] * n, [0] * n, [0] * n
        b.action_clipped, b.success = [0] * n, [0] * n
        self.lcm.publish("ARMENV/%s/REPLY" % NAME, b.encode())

    def close(self):
        for t in self.tokens:
            self.lcm.unsubscribe(t)


@pytest.fixture
def lcm():
    lcm = armenv.Lcm("memq://")
    yield lcm
    lcm.close()


def test_a_request_crosses_the_cpp_client(lcm):
    server = StandIn(lcm)
    c = armenv_client.Client(lcm, NAME, timeout_ms=TIMEOUT_MS, attempts=ATTEMPTS)
    spec = c.spec()
    assert (spec.server_name, spec.incarnation_id, spec.num_envs) == (NAME, INCARNATION, NUM_ENVS)
    assert spec.raw.spec == server.document and spec.obs_dim == server.obs_dim
    b = c.reset([1, 0], seeds=[2 ** 64 - 1, 3])
    assert b.observation.shape == (2, spec.obs_dim) and b.observation.dtype == np.float64
    assert list(b.env_ids) == [1, 0] and b.step_type.dtype == np.int8
    assert c.retries == 0 and c.ignored == 0 and server.resets == 1
    c.close()
    server.close()


def test_bad_input_raises_the_cpp_messages(lcm):
    server = StandIn(lcm)
    c = armenv.Client(lcm, NAME, timeout_ms=TIMEOUT_MS, attempts=ATTEMPTS)
    dim = armenv_client.Spec(type("R", (), c.spec())).action_dim
    # dtype and type: TypeError; shape: ValueError with the module's Batch wording
    with pytest.raises(TypeError, match="actions must be float64, got float32"):
        c.step([0], np.zeros((1, dim), dtype=np.float32), 2)
    with pytest.raises(TypeError, match="actions must be a numpy float64 array"):
        c.step([0], [[0.0] * dim], 2)
    with pytest.raises(ValueError, match=r"actions must be \(2, action_dim\), got \(1, %d\)" % dim):
        c.step([0, 1], np.zeros((1, dim)), 2)
    with pytest.raises(ValueError, match=r"got \(%d,\)" % dim):
        c.step([0], np.zeros(dim), 2)
    with pytest.raises(TypeError, match="env ids must be ints, got float"):
        c.observe([0.5])
    with pytest.raises(ValueError, match="env id 4294967296 is not a 32-bit integer"):
        c.observe([2 ** 32])
    with pytest.raises(ValueError, match="action mode 'fly' is not one server 'standin' offers "
                       r"\(offers torque, position"):
        c.step([0], np.zeros((1, dim)), "fly")
    with pytest.raises(TypeError, match="reset option 'target_x' must be a number"):
        c.reset([0], options={"target_x": "far"})
    # the C++ client's own checks: ValueError (std::invalid_argument) with its message
    with pytest.raises(ValueError, match="server name 'a b' must be 1-32 characters"):
        armenv.Client(lcm, "a b")
    with pytest.raises(ValueError, match="timeout_ms and max_attempts must be >= 1"):
        armenv.Client(lcm, NAME, timeout_ms=0)
    with pytest.raises(ValueError, match="the key has|shorter|at least"):
        armenv.Client(lcm, NAME, auth_key=b"short")
    assert server.resets == 0  # nothing bad was sent
    c.close()
    server.close()


def test_a_forged_reply_is_a_protocol_error_and_no_reply_a_timeout(lcm):
    server = StandIn(lcm, obs_value=float("nan"))
    c = armenv_client.Client(lcm, NAME, timeout_ms=TIMEOUT_MS, attempts=ATTEMPTS)
    with pytest.raises(armenv_client.ProtocolError,
                       match="protocol error from server 'standin': env 0: non-finite "
                       "observation"):
        c.reset([0])
    assert issubclass(armenv_client.ProtocolError, RuntimeError)
    c.close()
    server.close()
    # nobody answers: the C++ TimeoutError, a TimeoutError, named TimeoutError_ here
    silent = armenv_client.Client(lcm, "nobody", timeout_ms=TIMEOUT_MS, attempts=ATTEMPTS)
    with pytest.raises(armenv_client.TimeoutError_) as e:
        silent.spec()
    assert isinstance(e.value, TimeoutError)
    assert str(e.value).startswith("no reply from server 'nobody' on ARMENV/nobody/SPEC_REQUEST "
                                   "after %d attempts of %d ms" % (ATTEMPTS, TIMEOUT_MS))
    assert silent.retries == ATTEMPTS - 1
    silent.close()
    # an error reply keeps the status attribute and the server's message
    err = pyclient.request_error(9, "no camera")
    assert isinstance(err, armenv_client.RequestError) and isinstance(err, armenv.StatusError)
    assert (str(err), err.status, err.message) == ("FAILED_PRECONDITION: no camera", 9,
                                                   "no camera")


def test_calls_after_close_raise(lcm):
    server = StandIn(lcm)
    c = armenv.Client(lcm, NAME, timeout_ms=TIMEOUT_MS, attempts=ATTEMPTS)
    c.spec()
    c.close()
    c.close()  # again: nothing
    assert c.closed
    for call in (c.spec, lambda: c.reset([0]), lambda: c.observe([0]), c.status,
                 lambda: c.retries):
        with pytest.raises(RuntimeError, match="armenv.Client is closed"):
            call()
    other = armenv.Client(lcm, NAME, timeout_ms=TIMEOUT_MS, attempts=ATTEMPTS)
    server.close()
    lcm.close()
    with pytest.raises(RuntimeError, match="armenv.Lcm is closed"):
        lcm.publish("X", b"")
    with pytest.raises(RuntimeError, match="armenv.Lcm of this client is closed"):
        other.spec()
    other.close()
    with pytest.raises(RuntimeError, match="armenv.Lcm is closed"):
        armenv.Client(lcm, NAME)
    with pytest.raises(RuntimeError, match="armenv.Lcm is closed"):
        armenv.Pool(lcm, 1, [NAME])


def test_the_gil_is_released_while_a_request_waits(lcm):
    """A Python thread counts while the main thread's request waits for a reply that never
    comes: with the GIL held it could not count at all until the request gave up."""
    c = armenv.Client(lcm, "nobody", timeout_ms=100, attempts=3)
    counts, stop = [0], threading.Event()

    def count():
        while not stop.is_set():
            counts[0] += 1
            time.sleep(0.001)
    t = threading.Thread(target=count)
    t.start()
    time.sleep(0.05)  # the counter is running
    before = counts[0]
    with pytest.raises(armenv.TimeoutError):
        c.spec()  # waits about 300 ms
    during = counts[0] - before
    stop.set()
    t.join()
    # ~300 ticks of 1 ms if the thread ran throughout; far more than the few it gets otherwise
    assert during >= 20, during
    c.close()


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")  # it is printed
def test_a_handler_that_raises_does_not_stop_lcm(lcm):
    got = []

    def bad(channel, data):
        raise ValueError("handler bug")
    lcm.subscribe("T", bad)
    lcm.subscribe("T", lambda c, d: got.append((c, d)))
    lcm.publish("T", b"abc")
    handled = 0
    for _ in range(10):  # bounded
        handled += max(0, lcm.handle_timeout(10))
        if got:
            break
    assert got == [("T", b"abc")]


def test_a_pool_of_nobody_says_so(lcm):
    with pytest.raises(RuntimeError, match="no armenv server announced itself on "
                       "ARMENV_ANNOUNCE within 50 ms"):
        armenv.Pool(lcm, 2, discover_ms=50)
    with pytest.raises(ValueError, match="a pool needs at least one env"):
        armenv.Pool(lcm, 0, [NAME])
    server = StandIn(lcm)
    # a pool refuses what a server would, before sending: here a step before any reset
    pool = armenv_client.Pool(lcm, NUM_ENVS, [NAME], discover_s=0, timeout_ms=TIMEOUT_MS,
                              attempts=ATTEMPTS)
    dim = pool.spec().action_dim
    with pytest.raises(ValueError, match="pool env 0: stepped before its reset"):
        pool.step_batch([0, 1], np.zeros((NUM_ENVS, dim)), 2)
    pool.reset_all(5)
    with pytest.raises(ValueError, match="pool env 1: non-finite action"):
        pool.step_batch([0, 1], np.array([[0.0] * dim, [np.nan] * dim]), 2)
    with pytest.raises(ValueError, match="action mode 99 is not one the servers offer"):
        pool.step_batch([0, 1], np.zeros((NUM_ENVS, dim)), 99)
    assert pool.seed == 5 and [s.name for s in pool.servers] == [NAME]
    pool.close()
    with pytest.raises(RuntimeError, match="armenv.Pool is closed"):
        pool.reset_all(5)
    server.close()
