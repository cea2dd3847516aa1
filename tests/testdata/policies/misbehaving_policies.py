"""Policies that misbehave, for tests/env/sim/sim_policy_test.cc (protocol armenv-policy/2 must
end each of these with one error line, never hang or shift the actions).

    slow_factory  the factory never returns (sleeps an hour)
    slow_call     the policy call never returns
    stray_bytes   the call writes 8 bytes into the protocol socket, then returns zeros
    raises        the call raises ValueError
    zeros         a well-behaved policy: zero torques
"""
import os
import stat
import time

import numpy as np

HOUR = 3600  # seconds: far longer than any test's timeout


def zeros(spec):
    nu = spec["action_size"]

    def policy(obs, episodes, steps):
        return np.zeros((len(obs), nu))

    return policy


def slow_factory(spec):
    time.sleep(HOUR)
    return zeros(spec)


def slow_call(spec):
    def policy(obs, episodes, steps):
        time.sleep(HOUR)

    return policy


def stray_bytes(spec):
    inner = zeros(spec)

    def policy(obs, episodes, steps):
        # every socket this process holds is the protocol's
        for name in os.listdir("/proc/self/fd"):
            try:
                fd = int(name)
                if stat.S_ISSOCK(os.fstat(fd).st_mode):
                    os.write(fd, b"\x00\x00\x00\x00\x00\x00\xa0\x47")  # 2.2e35 as a float64 tail
            except OSError:
                pass
        return inner(obs, episodes, steps)

    return policy


def raises(spec):
    def policy(obs, episodes, steps):
        raise ValueError("no action for you")

    return policy
