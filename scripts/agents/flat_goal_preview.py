#!/usr/bin/python3
"""A stopgap until the goal-env API (protocol 5: `armenv serve --reward sparse`, armenv/Reach-v1)
is in main: the flat reach server of `armenv serve --task reach` (no YAML) seen as a goal env,
so that sac_her.py / tqc_her.py's core can be measured on the real arm now. To be deleted when
the goal API lands; the learners themselves never compute a reward (they call the env's
compute_reward), and this view is the env here.

The view: achieved_goal = ee_pos, desired_goal = target, observation = every other value except
the desired goal's fields (target and target_rel_pos = target - ee_pos, --drop): a copy of the
original goal in the observation would contradict a relabelled one. compute_reward is the
sparse goal reward the server will serve (env/sim/task.h GoalRewardValue: 0 when the distance,
summed in index order, is below the task's 0.05 m, else -1); success is the server's own
terminated (reach ends an episode on success). The server's dense task reward is ignored by the
learner (it only reads compute_reward); the logged return is that dense reward.

    armenv serve --model mjcf/models/paper_arm5.xml --task reach --envs 2 --name lb &
    flat_goal_preview.py --server lb --algo sac --seed 1 --total-steps 20000 --out runs/p1
"""
import argparse
import json
import os
import sys

import numpy as np

import offpolicy as op

THRESHOLD = 0.05  # m: the recommended reach config's success radius


class _Shape:
    def __init__(self, n):
        self.shape = (n,)


class FlatReachGoalView:
    def __init__(self, server, num_envs, mode, url=None, drop=("target", "target_rel_pos")):
        from armenv_client import VectorArmEnv
        self.env = VectorArmEnv(server, num_envs=num_envs, mode=mode, url=url, task="reach")
        sp = self.env.server_spec
        self.server_spec = sp
        self.num_envs = num_envs
        self.mode_name = mode
        self.ach = sp.obs_fields["ee_pos"]
        self.des = sp.obs_fields["target"]
        gone = set()
        for f in drop:
            if f in sp.obs_fields:
                o, n = sp.obs_fields[f]
                gone |= set(range(o, o + n))
        self.keep = np.array([k for k in range(sp.obs_dim) if k not in gone])
        self.single_observation_space = {"observation": _Shape(len(self.keep)),
                                         "achieved_goal": _Shape(3), "desired_goal": _Shape(3)}
        self.single_action_space = self.env.single_action_space

    def _split(self, o):
        a, d = self.ach[0], self.des[0]
        return {"observation": o[:, self.keep], "achieved_goal": o[:, a:a + 3].copy(),
                "desired_goal": o[:, d:d + 3].copy()}

    def compute_reward(self, achieved_goal, desired_goal, info):
        diff = np.asarray(achieved_goal, dtype=np.float64) - desired_goal
        dist = np.sqrt(diff[..., 0] ** 2 + diff[..., 1] ** 2 + diff[..., 2] ** 2)
        return np.where(dist < THRESHOLD, 0.0, -1.0)

    def reset(self, seed=None):
        o, info = self.env.reset(seed=seed)
        return self._split(o), info

    def step(self, a):
        o, r, term, trunc, info = self.env.step(a)
        return self._split(o), r, term, trunc, info

    def close(self):
        self.env.close()


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--server", required=True)
    p.add_argument("--algo", choices=("sac", "tqc"), default="sac")
    p.add_argument("--envs", type=int, default=2)
    p.add_argument("--mode", default="ee_delta_pos")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--total-steps", type=int, default=20000)
    p.add_argument("--out", required=True)
    p.add_argument("--drop", default="target,target_rel_pos",
                   help="observation fields left out of `observation`")
    a = p.parse_args()
    import torch
    torch.set_num_threads(1)
    import sac_her
    import tqc_her
    algo = {"sac": sac_her.SAC, "tqc": tqc_her.TQC}[a.algo]
    env = FlatReachGoalView(a.server, a.envs, a.mode, drop=[f for f in a.drop.split(",") if f])
    cfg = op.default_config()
    cfg.update(total_steps=a.total_steps, seed=a.seed)
    os.makedirs(a.out, exist_ok=True)
    actor, norm, s = op.train(algo, env, cfg, out=a.out, name=a.algo + "_preview",
                              log=lambda x: print(x, flush=True))
    rate, n = op.evaluate(actor.actor, norm, env, 100, a.seed + 1000)
    s["eval_success"], s["eval_episodes"] = rate, n
    with open(os.path.join(a.out, "preview_summary.json"), "w") as f:
        json.dump(s, f, indent=1)
    print("%s seed %d: success rate %.2f over %d episodes (seed %d); %d env steps in %.0f s, "
          "%.0f steps/s, server wait %.1f%%" % (a.algo, a.seed, rate, n, a.seed + 1000,
                                                s["env_steps"], s["wall_s"], s["steps_per_s"],
                                                100 * s["server_wait_share"]), flush=True)
    env.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
