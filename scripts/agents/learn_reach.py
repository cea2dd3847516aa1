#!/usr/bin/python3
"""Learns the reach task with the cross-entropy method over a linear policy, numpy only.

Policy: joint targets (position mode) a = clip(mid + W [target; 1]), W of shape
(action_dim, 4): a linear map from the episode's target point to joint set points, a crude
learned inverse kinematics. Each CEM iteration evaluates a population of W, one per env of the
server (so one step request steps the whole population), every candidate on the same targets
(all envs reset with the same seeds, the same training seeds every iteration so that returns
are comparable), and refits a Gaussian to the elite. Prints the mean and
best return per iteration: the mean return rises as the policy learns to reach.
"""
import numpy as np

import _common
from armenv_client import VectorArmEnv


def evaluate(env, thetas, seeds, horizon, mid, low, high):
    """(vector env, thetas (P, A, 4), reset seeds, steps) => mean return per candidate (P)."""
    total = np.zeros(len(thetas))
    for s in seeds:
        b = env.client.reset_batch(env.env_ids, [s] * env.num_envs)
        obs = b.observation
        ret = np.zeros(len(thetas))
        for _ in range(horizon):
            target = env.server_spec.field(obs, "target")
            f = np.concatenate([target, np.ones((len(thetas), 1))], axis=1)
            actions = np.clip(mid + np.einsum("pai,pi->pa", thetas, f), low, high)
            obs, reward, terminated, truncated, info = env.step(actions)
            ret += reward  # 0 on the autoreset rows (NEXT_STEP)
        total += ret
    return total / len(seeds)


def main():
    p = _common.parser(__doc__)
    p.add_argument("--iterations", type=int, default=15)
    p.add_argument("--horizon", type=int, default=40, help="steps per episode")
    p.add_argument("--episodes", type=int, default=3, help="training targets (fixed seeds)")
    p.add_argument("--elite", type=float, default=0.25, help="elite fraction")
    args = p.parse_args()
    env = VectorArmEnv(args.server, num_envs=args.envs, mode="position", url=args.url)
    if "target" not in env.server_spec.obs_fields or env.server_spec.obs_fields["target"][1] != 3:
        raise SystemExit("learn_reach: the server's task is %r, not reach (serve --task reach)"
                         % env.server_spec.task)
    pop = env.num_envs
    if pop < 4:
        raise SystemExit("learn_reach: needs at least 4 envs (one candidate per env)")
    low = env.single_action_space.low
    high = env.single_action_space.high
    low = np.where(np.isfinite(low), low, -np.pi)
    high = np.where(np.isfinite(high), high, np.pi)
    mid = 0.5 * (low + high)
    rng = np.random.default_rng(args.seed)
    a = env.server_spec.action_dim
    mean = np.zeros((a, 4))
    std = np.full((a, 4), 1.0)
    n_elite = max(2, int(round(args.elite * pop)))
    history = []
    train_seeds = [int(s) for s in rng.integers(1 << 31, size=args.episodes)]
    for it in range(args.iterations):
        thetas = mean + std * rng.standard_normal((pop, a, 4))
        thetas[0] = mean  # keep the current mean in the population: its return is the curve
        returns = evaluate(env, thetas, train_seeds, args.horizon, mid, low, high)
        elite = thetas[np.argsort(returns)[-n_elite:]]
        mean = elite.mean(axis=0)
        std = elite.std(axis=0) + 0.02
        history.append(returns[0])
        print("iteration %2d: mean-policy return %9.3f  population mean %9.3f  best %9.3f"
              % (it, returns[0], returns.mean(), returns.max()), flush=True)
    print("learn_reach: mean-policy return went from %.3f to %.3f over %d iterations"
          % (history[0], history[-1], len(history)))
    # the learned mean on fresh targets vs the initial (zero) policy on the same targets
    seeds = [int(s) for s in rng.integers(1 << 31, size=4)]
    final = evaluate(env, np.repeat(mean[None], pop, axis=0), seeds, args.horizon, mid, low,
                     high)[0]
    start = evaluate(env, np.zeros((pop, a, 4)), seeds, args.horizon, mid, low, high)[0]
    print("learn_reach: on fresh targets the learned policy returns %.3f, the initial one %.3f "
          "(ratio %.2f)" % (final, start, final / start if start else float("nan")))


if __name__ == "__main__":
    main()
