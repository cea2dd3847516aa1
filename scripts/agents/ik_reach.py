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
import xml.etree.ElementTree as ET

import numpy as np

import _common

if os.environ.get("ARMENV_GYMNASIUM_PATH"):
    sys.path.insert(0, os.environ["ARMENV_GYMNASIUM_PATH"])
from armenv_client import VectorArmEnv  # noqa: E402


def _quat_matrix(w, x, y, z):
    n = np.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _axis_angle(axis, angle):
    a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


class Chain:
    """Forward kinematics of the serial chain from the world to one site of an MJCF whose
    bodies use pos/quat frames and whose joints are hinges at the body origin (what urdf2mjcf
    writes; anything else is refused)."""

    def __init__(self, mjcf, site, joint_names):
        root = ET.parse(mjcf).getroot()
        path = self._find(root.find("worldbody"), site, [])
        if path is None:
            raise SystemExit("ik_reach: %s has no site %r" % (mjcf, site))
        self.links = []  # (offset, rotation, joint index or None, axis)
        for body in path[:-1]:
            for attr in ("euler", "axisangle", "xyaxes", "zaxis"):
                if attr in body.attrib:
                    raise SystemExit("ik_reach: body %s uses %s (only pos/quat supported)"
                                     % (body.get("name"), attr))
            pos = np.array([float(v) for v in body.get("pos", "0 0 0").split()])
            rot = _quat_matrix(*[float(v) for v in body.get("quat", "1 0 0 0").split()])
            joint = body.find("joint")
            index, axis = None, None
            if joint is not None:
                if joint.get("type", "hinge") != "hinge" or joint.get("pos") is not None:
                    raise SystemExit("ik_reach: joint %s is not a hinge at its body's origin"
                                     % joint.get("name"))
                index = list(joint_names).index(joint.get("name"))
                axis = [float(v) for v in joint.get("axis", "0 0 1").split()]
            self.links.append((pos, rot, index, axis))
        s = path[-1]
        self.site_pos = np.array([float(v) for v in s.get("pos", "0 0 0").split()])

    def _find(self, elem, site, path):
        for s in elem.findall("site"):
            if s.get("name") == site:
                return path + [s]
        for b in elem.findall("body"):
            r = self._find(b, site, path + [b])
            if r is not None:
                return r
        return None

    def fk(self, q):
        p, r = np.zeros(3), np.eye(3)
        for pos, rot, index, axis in self.links:
            p = p + r @ pos
            r = r @ rot
            if index is not None:
                r = r @ _axis_angle(axis, q[index])
        return p + r @ self.site_pos

    def ik(self, q0, target, low, high, iters=30, damping=0.05, eps=1e-4):
        """Damped least squares from q0 towards target within [low, high]."""
        q = np.array(q0, dtype=float)
        for _ in range(iters):
            e = target - self.fk(q)
            if np.linalg.norm(e) < 1e-4:
                break
            jac = np.zeros((3, len(q)))
            for j in range(len(q)):
                d = np.zeros(len(q))
                d[j] = eps
                jac[:, j] = (self.fk(q + d) - self.fk(q - d)) / (2 * eps)
            dq = jac.T @ np.linalg.solve(jac @ jac.T + damping ** 2 * np.eye(3), e)
            q = np.clip(q + dq, low, high)
        return q

    def plan(self, q_now, target, low, high, starts, tol=1e-3):
        """A goal pose for a new target: the local solution from q_now when it reaches the target,
        else the best of the solutions from every start pose (a local method stalls at a joint
        limit, e.g. the base yaw at +pi for a target the other way round); among reaching
        solutions, the one nearest q_now (largest joint move smallest)."""
        best, best_key = None, None
        for q0 in [q_now] + list(starts):
            q = self.ik(q0, target, low, high, iters=100)
            err = float(np.linalg.norm(self.fk(q) - target))
            key = (max(err, tol), float(np.max(np.abs(q - q_now))))
            if best_key is None or key < best_key:
                best, best_key = q, key
            if q0 is q_now and err < tol:
                break
        return best


def main():
    p = _common.parser(__doc__)
    p.add_argument("--model", required=True, help="the MJCF the server runs")
    p.add_argument("--site", default="tool", help="the end-effector site")
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--starts", type=int, default=16,
                   help="start poses of the global IK for each new target (0: local IK only)")
    args = p.parse_args()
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
            if args.starts == 0:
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
