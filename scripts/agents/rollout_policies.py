"""Policies for `armenv rollout --policy python:scripts/agents/rollout_policies.py:NAME`.

Each NAME is a factory: NAME(spec) -> policy(obs, episodes, steps) -> actions (see
scripts/armenv_client/policy_host.py and README.md "Policy processes").

    damped  torque mode: -gain * qvel (gain = float(arg), default 2 N*m*s/rad)
    hold    position mode: hold each episode's reset joint positions
    ppo     position mode: the deterministic policy of a scripts/agents/ppo_reach.py
            checkpoint (arg = the checkpoint path; `--policy ppo:CKPT` is the shorthand)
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
    """A ppo_reach.py checkpoint (version 1: the actor's mean on [obs, target - ee_pos],
    normalised as in training, mapped from [-1, 1] onto the joint ranges)."""
    here = os.path.dirname(os.path.abspath(__file__))
    sys.path.insert(0, here)
    import torch
    import ppo_reach  # noqa: E402  (scripts/agents/ppo_reach.py)

    if not spec.get("arg"):
        raise ValueError("ppo needs the checkpoint path (--policy ppo:CKPT)")
    net, norm, c = ppo_reach.load_policy(spec["arg"])
    if c["obs_dim"] != spec["observation_size"] or c["action_dim"] != spec["action_size"]:
        raise ValueError("checkpoint %s is for obs %d, actions %d; this env has obs %d, "
                         "actions %d" % (spec["arg"], c["obs_dim"], c["action_dim"],
                                         spec["observation_size"], spec["action_size"]))
    target, ee = _field(spec, "target"), _field(spec, "ee_pos")
    low, high = np.asarray(c["action_low"]), np.asarray(c["action_high"])
    torch.set_num_threads(1)

    def policy(obs, episodes, steps):
        x = norm(np.concatenate([obs, obs[:, target] - obs[:, ee]], axis=1), update=False)
        with torch.no_grad():
            a = net.actor(torch.as_tensor(x, dtype=torch.float32)).numpy().astype(np.float64)
        return low + 0.5 * (np.clip(a, -1.0, 1.0) + 1.0) * (high - low)

    policy.action_mode = "position"
    policy.name = "ppo %s" % os.path.basename(spec["arg"])
    return policy
