#!/usr/bin/python3
"""SAC with hindsight experience replay on a goal env (armenv/Reach-v1 served by `armenv serve
--task reach --reward sparse`): Soft Actor-Critic with automatic entropy tuning (Haarnoja et al.
2018, "Soft Actor-Critic Algorithms and Applications", arXiv:1812.05905), written from the
paper; the buffer, normalisation, loop, evaluation and checkpoints are offpolicy.py's.

Two Q networks and their Polyak-averaged targets; the target is r + gamma (min_j Q'_j(s', a') -
alpha log pi(a'|s')), a' ~ pi(s'); the policy minimises alpha log pi(a|s) - min_j Q_j(s, a);
alpha is tuned to a target entropy of -|A|.

    armenv serve --model mjcf/models/paper_arm5.xml --task reach --reward sparse --envs 2 \\
        --name reach &
    sac_her.py --server reach --total-steps 20000 --out runs/sac1 --seed 1
    sac_her.py --server reach --eval runs/sac1/sac_her.npz --episodes 100 --seed 1001
"""
import sys

import torch
from torch.nn import functional as F

import demos
import offpolicy as op


class SAC:
    def __init__(self, in_dim, act_dim, cfg):
        hidden = list(cfg["hidden"])
        self.actor = op.SquashedGaussianActor(in_dim, hidden, act_dim)
        self.q = op.Ensemble(2, in_dim + act_dim, hidden, 1)
        self.q_target = op.Ensemble(2, in_dim + act_dim, hidden, 1)
        self.q_target.load_state_dict(self.q.state_dict())
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=cfg["lr"])
        self.q_opt = torch.optim.Adam(self.q.parameters(), lr=cfg["lr"])
        self.temp = op.EntropyTemperature(act_dim, cfg["lr"], cfg.get("alpha_init", 1.0))
        self.gamma, self.tau = cfg["gamma"], cfg["tau"]
        self.clip = (-1.0 / (1.0 - self.gamma), 0.0) if cfg.get("clip_target") else None

    def update(self, b):
        """(batch x, a, r, x2) => losses; one gradient step of the critics, actor and
        temperature, then the targets' Polyak step."""
        x, a, r, x2 = b["x"], b["a"], b["r"], b["x2"]
        alpha = self.temp.alpha
        with torch.no_grad():
            a2, logp2 = self.actor(x2)
            q2 = self.q_target(torch.cat([x2, a2], -1)).min(0).values.squeeze(-1)
            y = r + self.gamma * (q2 - alpha * logp2)
            if self.clip is not None:
                y = y.clamp(*self.clip)
        q = self.q(torch.cat([x, a], -1)).squeeze(-1)  # (2, B)
        q_loss = F.mse_loss(q, y.expand_as(q), reduction="none").mean(1).sum()
        self.q_opt.zero_grad()
        q_loss.backward()
        self.q_opt.step()
        # the policy step: the critics' weights are constants here (no gradient kept)
        self.q.requires_grad_(False)
        a_new, logp = self.actor(x)
        q_pi = self.q(torch.cat([x, a_new], -1)).min(0).values.squeeze(-1)
        pi_loss = (alpha * logp - q_pi).mean()
        if "demo" in b:  # Nair et al. 2018's cloning term on the demonstrations
            bc = demos.q_filtered_bc(self.actor, lambda xx, aa: self.q(torch.cat([xx, aa], -1)).min(0).values.squeeze(-1), b["demo"],
                                  b["bc_weight"])
            pi_loss = pi_loss + bc
        self.actor_opt.zero_grad()
        pi_loss.backward()
        self.actor_opt.step()
        self.q.requires_grad_(True)
        self.temp.update(logp)
        op.soft_update(self.q_target, self.q, self.tau)
        return {"q_loss": q_loss.item(), "pi_loss": pi_loss.item(), "alpha": alpha.item()}


if __name__ == "__main__":
    sys.exit(op.main("sac_her", SAC, __doc__.split("\n\n")[0]))
