#!/usr/bin/python3
"""Scripted PID targets (position mode): a step sequence like the paper's charts, each joint
moved to a quarter of its range and back; prints the tracking error at the end of each step."""
import numpy as np

import _common
from armenv_client import VectorArmEnv


def main():
    p = _common.parser(__doc__)
    p.add_argument("--hold", type=int, default=50, help="steps per set point")
    p.add_argument("--points", type=int, default=4, help="set points")
    args = p.parse_args()
    env = VectorArmEnv(args.server, num_envs=args.envs, mode="position", url=args.url)
    obs, info = env.reset(seed=args.seed)
    low, high = env.single_action_space.low, env.single_action_space.high
    low = np.where(np.isfinite(low), low, -np.pi)
    high = np.where(np.isfinite(high), high, np.pi)
    mid, amp = 0.5 * (low + high), 0.25 * (high - low)
    total = np.zeros(env.num_envs)
    for k in range(args.points):
        target = mid + amp * (1 if k % 2 == 0 else -1) * (np.arange(len(mid)) % 2 * 2 - 1)
        actions = np.tile(target, (env.num_envs, 1))
        for _ in range(args.hold):
            obs, reward, terminated, truncated, info = env.step(actions)
            total += reward  # 0 on the autoreset rows (NEXT_STEP)
        q = env.server_spec.field(obs, "qpos")[:, :len(target)]
        err = np.abs(q - target).max()
        print("set point %d: max |q - target| = %.4f rad after %d steps" % (k, err, args.hold))
    print("pid_agent: return per env %s" % np.array2string(total, precision=3))


if __name__ == "__main__":
    main()
