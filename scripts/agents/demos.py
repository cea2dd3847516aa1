"""Demonstrations for the off-policy learners (offpolicy.py's --demos and --bc-weight), after
Nair et al. 2018, "Overcoming Exploration in Reinforcement Learning with Demonstrations"
(arXiv:1709.10089): the scripted policy acting on a goal env's Dict observations, and the
Q-filtered behaviour-cloning term of the actor's loss."""
import numpy as np
import torch

from offpolicy import Refused, _unwrap


class DemoPolicy:
    """Demonstrations for the goal env (Nair et al. 2018, "Overcoming Exploration in
    Reinforcement Learning with Demonstrations", arXiv:1709.10089): the scripted policy
    (scripted_policy.Scripted, which reads the task's fields from the spec) acting on the goal
    env's Dict observations, through the flat observation rebuilt from them (the Dict's
    observation is every flat value but the desired goal's, which goes back in its place)."""

    def __init__(self, env, n):
        base = _unwrap(env)
        spec, layout = getattr(base, "server_spec", None), getattr(base, "_goal", None)
        if spec is None or layout is None:
            raise Refused("--demos needs an armenv goal env (its spec and goal layout)")
        from scripted_policy import TASKS, Scripted
        if spec.task not in TASKS:
            raise Refused("--demos: the scripted policy has no demonstrations of the %r task "
                          "(it has %s)" % (spec.task, ", ".join(TASKS)))
        mode = getattr(base, "mode_name", None)
        if mode not in (None, "ee_delta_pos"):
            raise Refused("--demos: the scripted policy acts in ee_delta_pos, not %r "
                          "(--mode ee_delta_pos)" % mode)
        self.scripted = Scripted(spec, spec.task, n)
        self.layout, self.obs_dim, self.n = layout, spec.obs_dim, n

    def act(self, obs):
        """(Dict observations of the N envs) => actions (N, act_dim) in [-1, 1]."""
        flat = np.zeros((self.n, self.obs_dim))
        flat[:, self.layout.observation] = obs["observation"]
        flat[:, self.layout.desired] = obs["desired_goal"]
        return np.clip(self.scripted.act(flat), -1.0, 1.0)


def q_filtered_bc(actor, value, demo, weight):
    """(actor, value(x, a) => (B,), demonstration batch, weight) => the behaviour-cloning
    term of the actor's loss (Nair et al. 2018, eq. 4 and its Q filter): the squared distance
    of the policy's deterministic action from the demonstrated one, on the demonstrations
    whose action the critic values above the policy's, averaged over the demonstration
    batch."""
    x, a = demo["x"], demo["a"]
    pi, _ = actor(x, deterministic=True)
    with torch.no_grad():
        keep = (value(x, a) > value(x, pi)).float()
    return weight * (keep * ((pi - a) ** 2).sum(-1)).mean()
