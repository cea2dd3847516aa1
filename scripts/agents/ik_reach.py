#!/usr/bin/python3
"""A scripted closed-loop reach policy through the learner's action interface: is the task as
served solvable?

Every decision it solves damped least-squares inverse kinematics from the observed joint
positions to the observed target (forward kinematics of the MJCF's body chain, the Jacobian by
central finite differences, the joint ranges as box limits) and sends that pose as a
normalized_position action, the mode ppo_reach.py learns in. Prints `success rate X over N
episodes` like `ppo_reach.py --eval`.

    armenv serve --model mjcf/models/paper_arm5.xml --config scripts/agents/ppo_reach_env.yaml \\
        --controllers scripts/agents/ppo_reach_controllers.yaml --envs 16 --name reach &
    ik_reach.py --server reach --model mjcf/models/paper_arm5.xml --episodes 100 --seed 7
"""
import os
import sys

import numpy as np

import _common
from arm_chain import Chain, cartesian_targets, cylindrical_error, cylindrical_move

if os.environ.get("ARMENV_GYMNASIUM_PATH"):
    sys.path.insert(0, os.environ["ARMENV_GYMNASIUM_PATH"])
from armenv_client import VectorArmEnv  # noqa: E402


def main():
    p = _common.parser(__doc__)
    p.add_argument("--model", required=True, help="the MJCF the server runs")
    p.add_argument("--site", default="tool", help="the end-effector site")
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--starts", type=int, default=16,
                   help="start poses of the global IK for each new target (0: local IK only)")
    p.add_argument("--cartesian", type=float, default=None, metavar="SCALE",
                   help="instead of the IK: the best policy of ppo_reach.py's cartesian action "
                   "space, a tool move toward the target of at most SCALE m per decision (the "
                   "whole error when it is shorter), one damped least-squares step")
    p.add_argument("--cylindrical", type=float, nargs=2, default=None, metavar=("M", "RAD"),
                   help="instead of the IK: the best policy of ppo_reach.py's cylindrical action "
                   "space, at most M m of radius and height and RAD rad of turn per decision")
    p.add_argument("--turn-first", type=float, default=None, metavar="RAD",
                   help="--cylindrical: while the azimuth error exceeds RAD, do not lower the "
                   "tool or pull it in (turn clear of the base first)")
    p.add_argument("--show-misses", action="store_true",
                   help="print each missed episode's target, final tool position and joints")
    args = p.parse_args()
    if args.cartesian is not None and not args.cartesian > 0:
        p.error("--cartesian must be > 0")
    if args.episodes < 1:
        p.error("--episodes must be >= 1")
    env = VectorArmEnv(args.server, num_envs=min(args.envs or 16, args.episodes),
                       mode="normalized_position", url=args.url, task="reach")
    spec = env.server_spec
    _, low, high = spec.modes["position"]
    n_act = spec.action_dim
    chain = Chain(args.model, args.site, spec.joint_names[:n_act])
    n = env.num_envs
    quota = np.array([args.episodes // n + (1 if i < args.episodes % n else 0) for i in range(n)])
    done_eps = np.zeros(n, dtype=int)
    raw, _ = env.reset(seed=args.seed)
    fk_err = np.max([np.linalg.norm(chain.fk(spec.field(o, "qpos")[:n_act]) -
                                    spec.field(o, "ee_pos")) for o in raw])
    print("ik_reach: forward kinematics vs the server's ee_pos: max error %.2e m" % fk_err)
    if fk_err > 1e-3:
        raise SystemExit("ik_reach: the chain of %s is not the server's arm" % args.model)
    successes, finals, steps = 0, [], []
    ep_len = np.zeros(n, dtype=int)
    prev_done = np.zeros(n, dtype=bool)
    # the start poses of the global IK: fixed, drawn within the joint ranges from --seed
    starts = np.random.default_rng(args.seed).uniform(low, high, size=(args.starts, n_act))
    goal = [None] * n  # (target, goal pose) of each env's current episode
    while np.any(done_eps < quota):
        a = np.zeros((n, n_act), dtype=np.float32)
        for i in range(n):
            q = spec.field(raw[i], "qpos")[:n_act]
            target = spec.field(raw[i], "target")
            if args.cylindrical is not None:
                tool = spec.field(raw[i], "ee_pos")[None]
                err = cylindrical_error(tool, target[None])
                act = err / np.array([args.cylindrical[0], args.cylindrical[1],
                                      args.cylindrical[0]])
                if args.turn_first is not None and abs(err[0, 1]) > args.turn_first:
                    act[0, 0], act[0, 2] = max(act[0, 0], 0.0), max(act[0, 2], 0.0)
                move = cylindrical_move(tool, act, args.cylindrical[0], args.cylindrical[1])
                qt = cartesian_targets(chain, q[None], move, low, high)[0]
            elif args.cartesian is not None:
                err = target - spec.field(raw[i], "ee_pos")
                move = err * min(1.0, args.cartesian / max(np.linalg.norm(err), 1e-12))
                qt = cartesian_targets(chain, q[None], move[None], low, high)[0]
            elif args.starts == 0:
                qt = chain.ik(q, target, low, high)
            else:
                # plan once per target, then refine from the plan (not from q: a local step from
                # the current pose would pull back towards the stalled solution)
                if goal[i] is None or not np.array_equal(goal[i][0], target):
                    goal[i] = (np.array(target), chain.plan(q, target, low, high, starts))
                qt = chain.ik(goal[i][1], target, low, high)
            a[i] = np.clip(2 * (qt - low) / (high - low) - 1, -1, 1)
        raw, _, term, trunc, _ = env.step(a)
        valid = ~prev_done
        done = term | trunc
        ep_len[valid] += 1
        for i in np.nonzero(valid & done)[0]:
            if done_eps[i] < quota[i]:
                done_eps[i] += 1
                successes += bool(term[i])
                steps.append(ep_len[i])
                if args.show_misses and not term[i]:
                    print("miss: target %s tool %s q %s" % tuple(
                        np.array2string(spec.field(raw[i], f)[:n_act], precision=2)
                        for f in ("target", "ee_pos", "qpos")))
                finals.append(float(np.linalg.norm(spec.field(raw[i], "target") -
                                                   spec.field(raw[i], "ee_pos"))))
            ep_len[i] = 0
        prev_done = done & valid
    env.close()
    total = int(quota.sum())
    print("ik_reach: final distance median %.4f m, max %.4f m; episode length median %d steps"
          % (float(np.median(finals)), float(np.max(finals)), int(np.median(steps))))
    print("success rate %.3f over %d episodes" % (successes / total, total), flush=True)


if __name__ == "__main__":
    main()
