#!/usr/bin/python3
"""A stand-in for scripts/armenv_client/policy_host.py that breaks the framing of
armenv-policy/2 on purpose (tests/env/sim/sim_policy_test.cc). Its TARGET argument is the fault:

    trailing        each actions frame is followed by 3 stray bytes
    wrong_sequence  the first reply carries the sequence number 7
    bad_crc         the first reply's CRC-32 is off by one
    good            no fault (zero actions)
"""
import json
import os
import struct
import sys
import zlib

HEADER = struct.Struct("<4sIiI")


def read_exact(fd, n):
    out = b""
    while len(out) < n:
        b = os.read(fd, n - len(out))
        if not b:
            return None
        out += b
    return out


def main():
    fault = sys.argv[1]
    fd = os.dup(0)
    line = b""
    while not line.endswith(b"\n"):
        b = os.read(fd, 1)
        if not b:
            return 1
        line += b
    spec = json.loads(line)
    obs, nu = spec["observation_size"], spec["action_size"]
    os.write(fd, (json.dumps({"protocol": "armenv-policy/2", "action_mode": "torque"}) +
                  "\n").encode())
    while True:
        head = read_exact(fd, HEADER.size)
        if head is None:
            return 0
        _, seq, n, size = HEADER.unpack(head)
        if n == 0:
            return 0
        read_exact(fd, size + 4)
        payload = bytes(8 * n * nu)
        reply = HEADER.pack(b"APA2", 7 if fault == "wrong_sequence" else seq, n, len(payload))
        crc = zlib.crc32(payload, zlib.crc32(reply)) + (1 if fault == "bad_crc" else 0)
        out = reply + payload + struct.pack("<I", crc & 0xffffffff)
        if fault == "trailing":
            out += b"xyz"
        os.write(fd, out)


if __name__ == "__main__":
    sys.exit(main())
