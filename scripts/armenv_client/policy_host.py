#!/usr/bin/python3
"""Runs a Python policy for `armenv rollout --policy python:TARGET` (protocol armenv-policy/1).

armenv starts `/usr/bin/python3 policy_host.py TARGET` with one socket as stdin and stdout.
TARGET is MODULE:NAME (MODULE importable from the working directory or PYTHONPATH) or
FILE.py:NAME. NAME is a factory called once with the handshake (a dict: observation_size,
action_size, observation_fields, action bounds, task, seed, arg, ...); it returns the policy,
a callable

    policy(obs, episodes, steps) -> actions

with obs (n, observation_size) float64, episodes (n,) int64 episode indices, steps (n,) int32
steps into each episode (0 = the reset observation), and actions array-like (n, action_size).
The policy's optional attributes `action_mode` ("torque", the default, or "position") and
`name` go into the dataset. Anything the policy prints goes to stderr, never into the protocol.
See README.md "Policy processes".
"""
import importlib
import importlib.util
import json
import os
import sys

PROTOCOL = "armenv-policy/1"

try:
    import numpy as np
except ImportError:
    sys.stderr.write("policy_host: numpy missing: run with /usr/bin/python3 "
                     "(apt-get install python3-numpy)\n")
    sys.exit(2)


def read_exact(fd, n):
    chunks, got = [], 0
    while got < n:
        b = os.read(fd, n - got)
        if not b:
            return None
        chunks.append(b)
        got += len(b)
    return b"".join(chunks)


def read_line(fd):
    out = bytearray()
    while True:
        b = os.read(fd, 1)
        if not b:
            return None
        if b == b"\n":
            return out.decode("utf-8")
        out += b


def write_all(fd, data):
    view = memoryview(data)
    while len(view):
        view = view[os.write(fd, view):]


def load(target):
    module_name, sep, name = target.rpartition(":")
    if not sep or not module_name or not name:
        raise ValueError("target %r is not MODULE:NAME or FILE.py:NAME" % target)
    if module_name.endswith(".py"):
        path = os.path.abspath(module_name)
        if not os.path.isfile(path):
            raise ValueError("no such file %s" % module_name)
        sys.path.insert(0, os.path.dirname(path))
        spec = importlib.util.spec_from_file_location(
            os.path.splitext(os.path.basename(path))[0], path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    else:
        sys.path.insert(0, os.getcwd())
        module = importlib.import_module(module_name)
    if not hasattr(module, name):
        raise ValueError("%s has no %s" % (module_name, name))
    return getattr(module, name)


def main():
    if len(sys.argv) != 2:
        sys.stderr.write("usage: policy_host.py MODULE:NAME|FILE.py:NAME\n")
        return 2
    # the protocol owns fds 0 and 1; Python's stdout goes to stderr
    fd_in, fd_out = os.dup(0), os.dup(1)
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    hello = read_line(fd_in)
    if hello is None:
        return 1
    spec = json.loads(hello)
    try:
        policy = load(sys.argv[1])(spec)
        mode = getattr(policy, "action_mode", "torque")
        name = str(getattr(policy, "name", sys.argv[1]))
    except Exception as e:  # report any failure to armenv, which names it
        write_all(fd_out, (json.dumps({"error": "%s: %s" % (type(e).__name__, e)}) +
                           "\n").encode())
        return 1
    write_all(fd_out, (json.dumps({"protocol": PROTOCOL, "action_mode": mode, "name": name}) +
                       "\n").encode())
    obs_size, nu = int(spec["observation_size"]), int(spec["action_size"])
    while True:
        head = read_exact(fd_in, 4)
        if head is None:
            return 0
        n = int(np.frombuffer(head, dtype="<i4")[0])
        if n <= 0:
            return 0
        body = read_exact(fd_in, n * (8 + 4 + 8 * obs_size))
        if body is None:
            return 1
        episodes = np.frombuffer(body, dtype="<i8", count=n)
        steps = np.frombuffer(body, dtype="<i4", count=n, offset=8 * n)
        obs = np.frombuffer(body, dtype="<f8", offset=12 * n).reshape(n, obs_size)
        actions = np.ascontiguousarray(policy(obs, episodes, steps), dtype="<f8")
        if actions.shape != (n, nu):
            sys.stderr.write("policy_host: the policy returned shape %s, expected (%d, %d)\n"
                             % (actions.shape, n, nu))
            return 1
        write_all(fd_out, actions.tobytes())


if __name__ == "__main__":
    sys.exit(main())
