#!/usr/bin/python3
"""Runs a Python policy for `armenv rollout --policy python:TARGET` (protocol armenv-policy/2).

armenv starts `/usr/bin/python3 policy_host.py TARGET` with one socket as stdin and stdout.
TARGET is MODULE:NAME (MODULE importable from the working directory or PYTHONPATH) or
FILE.py:NAME. NAME is a factory called once with the handshake (a dict: observation_size,
action_size, observation_fields, action bounds, task, seed, arg, ...); it returns the policy,
a callable

    policy(obs, episodes, steps) -> actions

with obs (n, observation_size) float64, episodes (n,) int64 episode indices, steps (n,) int32
steps into each episode (0 = the reset observation), and actions array-like (n, the mode's
length).
The policy's optional attributes `action_mode` ("torque", the default, "position" or any mode the
arm offers, listed with their lengths in the handshake's "modes", e.g. "ee_delta_cyl") and
`name` go into the dataset. Anything the policy prints goes to stderr, never into the protocol,
and its stdin is /dev/null. After the handshake every message is a frame (env/sim/policy_process.h):
a 16-byte header (magic, sequence number, n, payload bytes), the payload and a CRC-32 of both, so
stray bytes in the socket are an error on either side, never shifted actions. An exception in the
policy goes back to armenv as an error frame (one line). See docs/datasets.md "Policy processes".
"""
import importlib
import importlib.util
import json
import os
import struct
import sys
import traceback
import zlib

PROTOCOL = "armenv-policy/2"
REQUEST, ACTIONS, ERROR = b"APQ2", b"APA2", b"APE2"
HEADER = struct.Struct("<4sIiI")  # magic, sequence number, n, payload bytes
TRAILER = struct.Struct("<I")     # CRC-32 of header and payload
MAX_ERROR_BYTES = 4096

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


class ProtocolError(Exception):
    pass


def read_request(fd, sequence, row_bytes):
    """(socket, the expected sequence number, bytes per row) => (n, payload) of the next request,
    (0, b"") for the end request or end of file; raises ProtocolError on a malformed frame."""
    head = read_exact(fd, HEADER.size)
    if head is None:
        return 0, b""
    magic, seq, n, size = HEADER.unpack(head)
    if magic != REQUEST:
        raise ProtocolError("request %d starts %r, not a frame" % (sequence, magic))
    if seq != sequence:
        raise ProtocolError("request %d arrived numbered %d" % (sequence, seq))
    if n < 0 or size != n * row_bytes:
        raise ProtocolError("request %d holds %d rows in %d bytes" % (sequence, n, size))
    rest = read_exact(fd, size + TRAILER.size)
    if rest is None:
        raise ProtocolError("request %d cut short" % sequence)
    payload = rest[:size]
    if TRAILER.unpack(rest[size:])[0] != zlib.crc32(payload, zlib.crc32(head)):
        raise ProtocolError("request %d: its CRC-32 does not match its bytes" % sequence)
    return n, payload


def frame(magic, sequence, n, payload):
    head = HEADER.pack(magic, sequence, n, len(payload))
    return head + payload + TRAILER.pack(zlib.crc32(payload, zlib.crc32(head)))


def describe(e):
    """(exception) => one line: its type, text and where in the policy it was raised"""
    where = ""
    tb = traceback.extract_tb(e.__traceback__)
    if tb:
        where = " (at %s:%d)" % (os.path.basename(tb[-1].filename), tb[-1].lineno)
    text = ("%s: %s%s" % (type(e).__name__, e, where)).replace("\n", " ")
    return text.encode("utf-8", "replace")[:MAX_ERROR_BYTES]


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
    # the protocol owns the socket (fds 0 and 1): the policy's stdout goes to stderr and its
    # stdin is /dev/null, so nothing it prints or reads touches the protocol
    fd_in, fd_out = os.dup(0), os.dup(1)
    os.dup2(2, 1)
    devnull = os.open(os.devnull, os.O_RDONLY)
    os.dup2(devnull, 0)
    os.close(devnull)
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
        write_all(fd_out, (json.dumps({"error": describe(e).decode("utf-8", "replace")}) +
                           "\n").encode())
        return 1
    write_all(fd_out, (json.dumps({"protocol": PROTOCOL, "action_mode": mode, "name": name}) +
                       "\n").encode())
    # the actions have the declared mode's length (the joints, or 3 / 6 for a Cartesian mode)
    obs_size = int(spec["observation_size"])
    nu = int(spec.get("modes", {}).get(mode, spec["action_size"]))
    sequence = 0
    while True:
        sequence += 1
        try:
            n, body = read_request(fd_in, sequence, 8 + 4 + 8 * obs_size)
        except ProtocolError as e:
            sys.stderr.write("policy_host: malformed %s\n" % e)
            return 1
        if n == 0:
            return 0
        episodes = np.frombuffer(body, dtype="<i8", count=n)
        steps = np.frombuffer(body, dtype="<i4", count=n, offset=8 * n)
        obs = np.frombuffer(body, dtype="<f8", offset=12 * n).reshape(n, obs_size)
        try:
            actions = np.ascontiguousarray(policy(obs, episodes, steps), dtype="<f8")
            if actions.shape != (n, nu):
                raise ValueError("the policy returned shape %s, expected (%d, %d)"
                                 % (actions.shape, n, nu))
        except Exception as e:  # armenv prints it as one line and stops
            write_all(fd_out, frame(ERROR, sequence, 0, describe(e)))
            return 1
        write_all(fd_out, frame(ACTIONS, sequence, n, actions.tobytes()))


if __name__ == "__main__":
    try:
        sys.exit(main())
    except (BrokenPipeError, ConnectionResetError):
        # armenv closed the socket: it has stopped and said why
        sys.exit(1)
