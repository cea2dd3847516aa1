"""Policies for `armenv rollout --policy python:scripts/agents/rollout_policies.py:NAME`.

Each NAME is a factory: NAME(spec) -> policy(obs, episodes, steps) -> actions (see
scripts/armenv_client/policy_host.py and docs/datasets.md "Policy processes").

    damped  torque mode: -gain * qvel (gain = float(arg), default 2 N*m*s/rad)
    hold    position mode: hold each episode's reset joint positions
    ppo     a scripts/agents/ppo_reach.py checkpoint (arg = its path; `--policy ppo:CKPT` is
            the shorthand), through ppo_reach.rollout_policy(spec)
"""
import os
import sys

import numpy as np


def _field(spec, name):
    for f in spec["observation_fields"]:
        if f["name"] == name:
            return slice(f["offset"], f["offset"] + f["size"])
    raise ValueError("the observation has no field %r" % name)


def damped(spec):
    qvel = _field(spec, "qvel")
    gain = float(spec["arg"]) if spec.get("arg") else 2.0
    nu = spec["action_size"]

    def policy(obs, episodes, steps):
        return -gain * obs[:, qvel][:, :nu]

    policy.name = "damped gain %g" % gain
    return policy


def hold(spec):
    qpos = _field(spec, "qpos")
    nu = spec["action_size"]
    held = {}

    def policy(obs, episodes, steps):
        out = np.empty((len(obs), nu))
        for r, (e, s) in enumerate(zip(episodes, steps)):
            if s == 0:
                held[int(e)] = obs[r, qpos][:nu].copy()
            out[r] = held[int(e)]
        return out

    policy.action_mode = "position"
    policy.name = "hold"
    return policy


def ppo(spec):
    """A scripts/agents/ppo_reach.py checkpoint (spec["arg"] = its path). The learner owns its
    checkpoint format, so it provides the policy: ppo_reach.rollout_policy(spec) must return a
    policy as above (the deterministic actor, in position mode) for the checkpoint at
    spec["arg"]. This forwards to it."""
    here = os.path.dirname(os.path.abspath(__file__))
    sys.path.insert(0, here)
    if not os.path.isfile(os.path.join(here, "ppo_reach.py")):
        raise ValueError("scripts/agents/ppo_reach.py is missing")
    if not spec.get("arg"):
        raise ValueError("ppo needs the checkpoint path (--policy ppo:CKPT)")
    import ppo_reach  # noqa: E402

    if not hasattr(ppo_reach, "rollout_policy"):
        raise ValueError("scripts/agents/ppo_reach.py has no rollout_policy(spec) "
                         "(docs/datasets.md, \"Policy processes\": the learner maps its "
                         "checkpoint to a policy)")
    return ppo_reach.rollout_policy(spec)
