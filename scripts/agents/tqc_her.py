#!/usr/bin/python3
"""TQC with hindsight experience replay on a goal env (armenv/Reach-v1 served by `armenv serve
--task reach --reward sparse`): Truncated Quantile Critics (Kuznetsov et al. 2020, "Controlling
Overestimation Bias with Truncated Mixture of Continuous Distributional Quantile Critics",
arXiv:2005.04269), written from the paper, on SAC's actor and temperature; the buffer,
normalisation, loop, evaluation and checkpoints are offpolicy.py's.

N critics each give M quantiles of the return Z(s, a). The target pools the N*M quantiles of
the target critics at (s', a' ~ pi(s')), sorts them and drops the d*N largest (d per net); each
kept atom is r + gamma (z - alpha log pi(a'|s')). Every critic fits its M quantiles, at
fractions (2m-1)/(2M), to all kept atoms with the quantile Huber loss (kappa 1). The policy
minimises alpha log pi(a|s) - mean of all N*M quantiles. Defaults: N 2 critics (the zoo's
choice for HER tasks), M 25, d 2 (the paper's).

    armenv serve --model mjcf/models/paper_arm5.xml --task reach --reward sparse --envs 2 \\
        --name reach &
    tqc_her.py --server reach --total-steps 20000 --out runs/tqc1 --seed 1
    tqc_her.py --server reach --eval runs/tqc1/tqc_her.npz --episodes 100 --seed 1001
"""
import sys

import torch
from torch.nn import functional as F

import demos
import offpolicy as op

CRITICS, QUANTILES, DROP_PER_NET = 2, 25, 2
KAPPA = 1.0


def quantile_huber_loss(z, y):
    """(quantiles (N, B, M), target atoms (B, K)) => the quantile Huber loss (kappa KAPPA),
    summed over critics, averaged over the batch, atoms and quantiles:
    |tau_m - 1{u < 0}| * Huber(u) / kappa with u = y - z."""
    m = z.shape[-1]
    tau = ((torch.arange(m, dtype=z.dtype) + 0.5) / m)[:, None]  # (M, 1)
    zz, yy = torch.broadcast_tensors(z[..., None], y[None, :, None, :])  # (N, B, M, K)
    huber = F.huber_loss(zz, yy, reduction="none", delta=KAPPA)
    weight = torch.where(yy < zz.detach(), 1.0 - tau, tau)
    return (weight * huber).mean(dim=(1, 2, 3)).sum() / KAPPA


class TQC:
    def __init__(self, in_dim, act_dim, cfg):
        hidden = list(cfg["hidden"])
        self.actor = op.SquashedGaussianActor(in_dim, hidden, act_dim)
        self.z = op.Ensemble(CRITICS, in_dim + act_dim, hidden, QUANTILES)
        self.z_target = op.Ensemble(CRITICS, in_dim + act_dim, hidden, QUANTILES)
        self.z_target.load_state_dict(self.z.state_dict())
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=cfg["lr"])
        self.z_opt = torch.optim.Adam(self.z.parameters(), lr=cfg["lr"])
        self.temp = op.EntropyTemperature(act_dim, cfg["lr"], cfg.get("alpha_init", 1.0))
        self.gamma, self.tau = cfg["gamma"], cfg["tau"]
        self.keep = CRITICS * (QUANTILES - DROP_PER_NET)
        self.clip = (-1.0 / (1.0 - self.gamma), 0.0) if cfg.get("clip_target") else None

    def update(self, b):
        x, a, r, x2 = b["x"], b["a"], b["r"], b["x2"]
        alpha = self.temp.alpha
        with torch.no_grad():
            a2, logp2 = self.actor(x2)
            z2 = self.z_target(torch.cat([x2, a2], -1))  # (N, B, M)
            pooled = z2.permute(1, 0, 2).reshape(x.shape[0], -1)
            kept = pooled.sort(dim=1).values[:, :self.keep]
            y = r[:, None] + self.gamma * (kept - alpha * logp2[:, None])
            if self.clip is not None:
                y = y.clamp(*self.clip)
        z = self.z(torch.cat([x, a], -1))
        z_loss = quantile_huber_loss(z, y)
        self.z_opt.zero_grad()
        z_loss.backward()
        self.z_opt.step()
        # the policy step: the critics' weights are constants here (no gradient kept)
        self.z.requires_grad_(False)
        a_new, logp = self.actor(x)
        z_pi = self.z(torch.cat([x, a_new], -1)).mean(dim=(0, 2))
        pi_loss = (alpha * logp - z_pi).mean()
        if "demo" in b:  # Nair et al. 2018's cloning term on the demonstrations
            bc = demos.q_filtered_bc(self.actor, lambda xx, aa: self.z(torch.cat([xx, aa], -1)).mean(dim=(0, 2)), b["demo"],
                                  b["bc_weight"])
            pi_loss = pi_loss + bc
        self.actor_opt.zero_grad()
        pi_loss.backward()
        self.actor_opt.step()
        self.z.requires_grad_(True)
        self.temp.update(logp)
        op.soft_update(self.z_target, self.z, self.tau)
        return {"z_loss": z_loss.item(), "pi_loss": pi_loss.item(), "alpha": alpha.item()}


if __name__ == "__main__":
    sys.exit(op.main("tqc_her", TQC, __doc__.split("\n\n")[0]))
