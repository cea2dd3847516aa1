#!/usr/bin/python3
"""Random torques over every env of a server; prints each finished episode's return."""
import numpy as np

import _common
from armenv_client import VectorArmEnv


def main():
    p = _common.parser(__doc__)
    p.add_argument("--steps", type=int, default=200, help="vector steps")
    p.add_argument("--mode", default="torque", choices=["torque", "position", "normalized_torque",
                                                        "normalized_position"])
    args = p.parse_args()
    env = VectorArmEnv(args.server, num_envs=args.envs, mode=args.mode, url=args.url)
    obs, info = env.reset(seed=args.seed)
    returns = np.zeros(env.num_envs)
    finished = []
    for _ in range(args.steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        returns += reward  # 0 on the autoreset rows (NEXT_STEP)
        for i in np.flatnonzero(terminated | truncated):
            finished.append(returns[i])
            print("episode %d (env %d): return %.4f" % (len(finished), env.env_ids[i], returns[i]))
            returns[i] = 0
    assert np.all(np.isfinite(obs)), "non-finite observation"
    print("random_agent: %d steps x %d envs, %d episodes, mean return %s"
          % (args.steps, env.num_envs, len(finished),
             "%.4f" % np.mean(finished) if finished else "n/a (no episode finished)"))


if __name__ == "__main__":
    main()
