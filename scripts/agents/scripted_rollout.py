"""scripted_policy.py's Scripted policy as an `armenv rollout` policy process, so its episodes can
be recorded (datasets, videos) without a server:

    armenv rollout --model mjcf/models/desk_arm6_gripper.xml --task push --episodes 8 --seed 7 \
      --policy python:scripts/agents/scripted_rollout.py:scripted --format minari --out push \
      --video push.gif --video-episode 0

It acts in ee_delta_pos with the gripper's value, as over the wire. The handshake gives it
what the server's spec gives scripted_policy.py: the observation fields, the joints and their
ranges (the finger's stroke), ee_step and the control period. Each episode gets its own Scripted
instance (one env), so the rows of a batch step may come from any episodes in any order.
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scripted_policy import TASKS, Scripted  # noqa: E402

MODE = "ee_delta_pos"


class HandshakeSpec:
    """The parts of armenv_client's Spec that Scripted reads, from the policy handshake."""

    def __init__(self, hello):
        if "ee_step" not in hello:
            raise ValueError("the handshake has no ee_step (an armenv older than this script)")
        if MODE not in hello.get("modes", {}):
            raise ValueError("the arm offers no %s mode (offers %s)"
                             % (MODE, ", ".join(sorted(hello.get("modes", {})))))
        self.task = hello["task"]
        self.joint_names = list(hello["action_names"])
        self.ee_step = float(hello["ee_step"])
        self.control_timestep = float(hello["control_period"])
        self.mode_dims = dict(hello["modes"])
        self.obs_fields = {f["name"]: (f["offset"], f["size"])
                           for f in hello["observation_fields"]}
        # a joint's reset range is its range (the position mode's bounds); unlimited joints
        # have none here, and Scripted looks only at the finger's
        self.reset_option_ranges = {}
        for name, low, high in zip(self.joint_names, hello["position_low"],
                                   hello["position_high"]):
            if low is not None and high is not None:
                self.reset_option_ranges["q_" + name] = (float(low), float(high))

    def field(self, obs, name):
        """(observation(s) (..., obs_dim), field name) => that field's slice."""
        off, size = self.obs_fields[name]
        return np.asarray(obs)[..., off:off + size]


def scripted(hello):
    """(the handshake) => policy(obs, episodes, steps) -> ee_delta_pos actions (n, 4)."""
    spec = HandshakeSpec(hello)
    if spec.task not in TASKS:
        raise ValueError("the %r task is none of the scripted policy's (%s)"
                         % (spec.task, ", ".join(TASKS)))
    running = {}  # episode index => its Scripted (one env)

    def policy(obs, episodes, steps):
        out = np.empty((len(obs), spec.mode_dims[MODE]))
        for r, e in enumerate(episodes):
            e = int(e)
            if steps[r] == 0 or e not in running:
                running[e] = Scripted(spec, spec.task, 1)
            out[r] = running[e].act(obs[r:r + 1])[0]
            # an episode ends after max_episode_steps at the latest: forget the old ones
            for old in [k for k in running if k < e - 64]:
                del running[old]
        return out

    policy.action_mode = MODE
    policy.name = "scripted_policy %s" % spec.task
    return policy
