#!/usr/bin/python3
"""A scripted reach policy on the env's own Cartesian modes: is reach solvable as served?

Each step it asks for the whole remaining tool move, clipped to one step of the mode: in
ee_delta_pos the Cartesian error (target - tool) / ee_step, in ee_delta_cyl the same error in
cylindrical coordinates about the base's vertical axis (radius / ee_step, turn / ee_rot_step,
radius, height), which goes round the base instead of through it. It needs no model of the arm:
the env's IK does the rest. Prints `success rate X over N episodes` (an episode succeeds when it
ends terminated: reach ends an episode on success) like the learners' --eval.

    armenv serve --model mjcf/models/paper_arm5.xml --task reach --envs 8 --name reach &
    scripted_reach.py --server reach --mode ee_delta_cyl --episodes 100 --seed 7
"""
import os
import sys

import numpy as np

import _common

if os.environ.get("ARMENV_GYMNASIUM_PATH"):
    sys.path.insert(0, os.environ["ARMENV_GYMNASIUM_PATH"])
from armenv_client import VectorArmEnv  # noqa: E402


def action(spec, mode, tool, target, base):
    """(spec, mode, tool (N, 3), target (N, 3), base (2)) => actions (N, 3) in [-1, 1]."""
    e = target - tool
    if mode == "ee_delta_pos":
        return np.clip(e / spec.ee_step, -1.0, 1.0)
    rel_t, rel_g = tool[:, :2] - base, target[:, :2] - base
    r = np.hypot(rel_t[:, 0], rel_t[:, 1])
    dphi = np.arctan2(rel_g[:, 1], rel_g[:, 0]) - np.arctan2(rel_t[:, 1], rel_t[:, 0])
    dphi = (dphi + np.pi) % (2 * np.pi) - np.pi
    dr = np.hypot(rel_g[:, 0], rel_g[:, 1]) - r
    return np.clip(np.stack([dr / spec.ee_step, dphi / spec.ee_rot_step, e[:, 2] / spec.ee_step],
                            axis=1), -1.0, 1.0)


def main():
    p = _common.parser(__doc__)
    p.add_argument("--mode", default="ee_delta_cyl", choices=("ee_delta_pos", "ee_delta_cyl"))
    p.add_argument("--episodes", type=int, default=100)
    args = p.parse_args()
    if args.episodes < 1:
        p.error("--episodes must be >= 1")
    env = VectorArmEnv(args.server, num_envs=min(args.envs or 8, args.episodes),
                       mode=args.mode, url=args.url, task="reach")
    spec = env.server_spec
    n = env.num_envs
    # the base's vertical axis is the world's z axis for the arms armenv generates (the first
    # joint at the origin); the workspace box is centred on it
    base = 0.5 * (spec.workspace_low[:2] + spec.workspace_high[:2])
    quota = np.array([args.episodes // n + (1 if i < args.episodes % n else 0) for i in range(n)])
    ended = np.zeros(n, dtype=int)
    wins = np.zeros(n, dtype=int)
    obs, _ = env.reset(seed=args.seed)
    steps = []
    while (ended < quota).any():
        a = action(spec, args.mode, spec.field(obs, "ee_pos"), spec.field(obs, "target"), base)
        obs, _, term, trunc, info = env.step(a)
        for i in np.nonzero(np.logical_or(term, trunc))[0]:
            if ended[i] < quota[i]:
                ended[i] += 1
                wins[i] += int(term[i])
                steps.append(int(spec.field(obs[i], "episode_step")[0]))
    env.close()
    print("scripted_reach: %s, median episode %d steps of %d" % (
        args.mode, int(np.median(steps)), spec.max_episode_steps))
    print("success rate %.3f over %d episodes" % (wins.sum() / ended.sum(), ended.sum()))


if __name__ == "__main__":
    main()
