"""Test policies of armenv rollout in the env's Cartesian modes (tests/env/sim/sim_policy_test.cc):
a move of the tool toward the reach target in ee_delta_pos, its length taken from the
handshake's "modes"."""
import numpy as np


def toward_target(spec):
    fields = {f["name"]: (f["offset"], f["size"]) for f in spec["observation_fields"]}
    size = spec["modes"]["ee_delta_pos"]

    def policy(obs, episodes, steps):
        o, n = fields["ee_pos"]
        t, _ = fields["target"]
        e = obs[:, t:t + n] - obs[:, o:o + n]
        return np.clip(5.0 * e, -1.0, 1.0)[:, :size]

    policy.action_mode = "ee_delta_pos"
    policy.name = "toward the target"
    return policy


def unknown_mode(spec):
    def policy(obs, episodes, steps):
        return np.zeros((len(obs), 3))

    policy.action_mode = "ee_delta_pose"  # the five-joint test arm does not offer it
    return policy
