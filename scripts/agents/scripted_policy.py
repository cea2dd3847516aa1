#!/usr/bin/python3
"""A scripted policy for reach, push, pick_place and lift over the wire: are the tasks solvable
as served?

It drives the server through the Python client in ee_delta_pos with the gripper's value (the
fourth action: -1 closed .. 1 open), reads the task from the server's spec and needs no model
of the arm: the env's IK (holding the tool pointing down in the object tasks' recommended
config) does the rest. Each step it asks for the remaining tool move of its phase, clipped to
one step of the mode:

  reach       toward the target;
  push        above a point behind the object (on the far side from the goal), down to the
              object's middle, then along the line to the goal, the gripper closed;
  pick_place  above the object with the gripper open, down to just above its middle, around
  and lift    it, close until the fingers stop, then carry it to the goal (lift's is straight
              above).

The lengths it uses come from the gripper's stroke in the spec (the finger joint's range; the
object tasks' fitted cube is 5/8 of the stroke). An episode succeeds when the server's
success flag of its last step is set (info["is_success"]: reach's tool, or the object, within
the threshold of the goal at the end, Fetch's is_success). Prints `success rate X over N episodes`.

    armenv serve --model mjcf/models/desk_arm6_gripper.xml --task push --envs 8 --name push &
    scripted_policy.py --server push --episodes 100 --seed 7
"""
import os
import sys

import numpy as np

import _common

if os.environ.get("ARMENV_GYMNASIUM_PATH"):
    sys.path.insert(0, os.environ["ARMENV_GYMNASIUM_PATH"])
from armenv_client import VectorArmEnv  # noqa: E402

OPEN, CLOSED = 1.0, -1.0
GRAVITY = 9.81  # m/s^2
# the push moves the tool at most this many cube sizes per step (faster pushes kick the object
# off the table); a tool moving less than SETTLED cube sizes per step has settled
PUSH_SPEED = 0.5
SETTLED = 0.05
TASKS = ("reach", "push", "pick_place", "lift")


class Scripted:
    """Per-env phases of the scripted policy for one task (vectorised over N envs)."""

    def __init__(self, spec, task, n):
        self.spec, self.task, self.n = spec, task, n
        fingers = [j for j in spec.joint_names if "q_" + j in spec.reset_option_ranges
                   and "finger" in j]
        if task != "reach" and not fingers:
            raise SystemExit("scripted_policy: the %s task needs an arm with a gripper" % task)
        if fingers:
            low, high = spec.reset_option_ranges["q_" + fingers[0]]
            self.finger = spec.joint_names.index(fingers[0])
            # the cube the object tasks fit to the gripper: 5/8 of the stroke (both fingers)
            self.size = 0.625 * 2 * (high - low)
        else:
            self.finger, self.size = None, 0.0
        self.phase = np.zeros(n, dtype=int)
        self.wait = np.zeros(n, dtype=int)
        self.hover = np.zeros(n)
        self.last_finger = np.zeros(n)
        self.line = np.zeros((n, 2))
        self.clearance = np.zeros(n)  # push: m added behind the object after a blocked descent
        self.last_tool = np.zeros((n, 3))
        self.settled = False

    def move(self, tool, goal, speed=1.0):
        """(tool, goal, the fraction of ee_step to move at most) => the move's action."""
        return np.clip((goal - tool) / self.spec.ee_step, -speed, speed)

    def act(self, obs):
        """(obs (N, obs_dim)) => actions (N, 4)."""
        spec = self.spec
        tool = spec.field(obs, "ee_pos")
        target = spec.field(obs, "target")
        a = np.zeros((self.n, spec.mode_dims["ee_delta_pos"]))
        if self.task == "reach":
            a[:, :3] = self.move(tool, target)
            return a
        obj = spec.field(obs, "object_pos")
        step = spec.field(obs, "episode_step")[:, 0]
        finger = obs[:, spec.obs_fields["qpos"][0] + self.finger] if self.finger is not None \
            else np.zeros(self.n)
        c = self.size
        for i in range(self.n):
            if step[i] == 0:
                self.phase[i], self.wait[i] = 0, 0
                self.hover[i] = tool[i, 2]  # the start pose's height above the object
                self.clearance[i] = 0.0
                self.last_tool[i] = tool[i]
            # the tool has settled (the heavy paper arm's tool swings after a long move)
            self.settled = np.linalg.norm(tool[i] - self.last_tool[i]) < SETTLED * c
            if self.task == "push":
                a[i] = self.push(i, tool[i], obj[i], target[i], c)
            else:
                a[i] = self.pick(i, tool[i], obj[i], target[i], finger[i], c)
            self.last_finger[i] = finger[i]
            self.last_tool[i] = tool[i]
        return a

    def push(self, i, tool, obj, goal, c):
        d = goal[:2] - obj[:2]
        dist = np.linalg.norm(d)
        # the line to the goal; kept once the object is within a cube of the goal, where a
        # small sideways offset would swing it round
        if self.phase[i] < 2 or dist > c:
            self.line[i] = d / dist if dist > 1e-9 else np.array([1.0, 0.0])
        u = self.line[i]
        # the point to go down at: 1.3 cubes behind the object's middle (farther after a
        # descent the object blocked; from 1.1 the paper arm's heavy tool pressed some cubes into
        # the table and threw them)
        behind = np.array([*(obj[:2] - u * (1.3 * c + self.clearance[i])), obj[2]])
        out = np.zeros(4)
        out[3] = CLOSED
        if self.phase[i] == 0:  # up, then above the point behind the object
            if tool[2] < self.hover[i] - 0.5 * c:
                out[:3] = self.move(tool, np.array([tool[0], tool[1], self.hover[i]]))
                return out
            g = np.array([behind[0], behind[1], self.hover[i]])
            out[:3] = self.move(tool, g)
            if np.linalg.norm((g - tool)[:2]) < 0.15 * c and self.settled:
                self.phase[i], self.wait[i] = 1, 0
        elif self.phase[i] == 1:  # down to the object's middle
            out[:3] = self.move(tool, behind)
            self.wait[i] += 1
            if abs(tool[2] - behind[2]) < 0.15 * c and self.settled:
                self.phase[i] = 2
            elif (tool[2] - behind[2] > 0.5 * c and self.settled and self.wait[i] > 3
                  and np.linalg.norm((tool - obj)[:2]) < 1.2 * c):
                # stopped half a cube up and close: the fingers came down on the object's edge
                # (a line to the goal across the cube's diagonal): up, and down again farther
                # behind
                self.clearance[i] += 0.3 * c
                self.phase[i] = 0
        elif self.phase[i] == 2:  # along the line to the goal, keeping behind the object
            if dist < 0.15 * c or np.dot(d, u) < 0:  # there (or past it): back off
                self.phase[i] = 3
                return out
            n = np.array([-u[1], u[0]])
            rel = tool[:2] - obj[:2]
            if abs(np.dot(rel, n)) > 0.15 * c:
                # off the line: back behind the object along it, then in again
                g = np.array([*(obj[:2] - u * max(1.1 * c, -np.dot(rel, u))), obj[2]])
            else:
                g = np.array([*(obj[:2] - u * 0.9 * c + u * min(dist, c)), obj[2]])
            # no faster than the object can slide to a stop in the distance left (the fitted
            # scene's friction 0.5: a cube at v slides v^2 / g; at sqrt(g d) it stops at d)
            v = np.sqrt(GRAVITY * max(dist, 0.1 * c)) * self.spec.control_timestep
            out[:3] = self.move(tool, g, min(PUSH_SPEED * c, v) / self.spec.ee_step)
            # lost the object (it turned away from the tool's line): back off and round again
            if dist > c and np.linalg.norm((behind - tool)[:2]) > 1.5 * c:
                self.phase[i] = 4
        else:  # back off along the line, slowly (3: and stay; 4: then go round again)
            g = np.array([*(obj[:2] - u * 1.6 * c), tool[2]])
            out[:3] = self.move(tool, g, 0.3 * c / self.spec.ee_step)
            if self.phase[i] == 4 and np.linalg.norm((g - tool)[:2]) < 0.2 * c:
                self.phase[i] = 0
        return out

    def pick(self, i, tool, obj, goal, finger, c):
        out = np.zeros(4)
        above = np.array([obj[0], obj[1], max(self.hover[i], obj[2] + c)])
        if self.phase[i] == 0:  # above the object, open
            out[:3], out[3] = self.move(tool, above), OPEN
            if np.linalg.norm((above - tool)[:2]) < 0.08 * c and self.settled:
                self.phase[i] = 1
        elif self.phase[i] == 1:  # down to just above its middle (the heavy tool settles)
            near = obj + np.array([0.0, 0.0, 0.3 * c])
            out[:3], out[3] = self.move(tool, near), OPEN
            if np.linalg.norm(near - tool) < 0.1 * c and self.settled:
                self.phase[i] = 4
        elif self.phase[i] == 4:  # then around it
            out[:3], out[3] = self.move(tool, obj), OPEN
            if np.linalg.norm(obj - tool) < 0.1 * c:
                self.phase[i], self.wait[i] = 2, 0
        elif self.phase[i] == 2:  # close until the fingers stop on it
            out[:3], out[3] = self.move(tool, obj), CLOSED
            self.wait[i] += 1
            if self.wait[i] >= 3 and abs(finger - self.last_finger[i]) < 1e-4:
                self.phase[i] = 3
        else:  # carry to the goal
            out[:3], out[3] = self.move(tool, goal + (tool - obj)), CLOSED
        return out


def main():
    p = _common.parser(__doc__)
    p.add_argument("--episodes", type=int, default=100)
    args = p.parse_args()
    if args.episodes < 1:
        p.error("--episodes must be >= 1")
    env = VectorArmEnv(args.server, num_envs=args.envs, mode="ee_delta_pos", url=args.url)
    spec = env.server_spec
    if spec.task not in TASKS:
        raise SystemExit("scripted_policy: the server serves the %r task; this policy knows %s"
                         % (spec.task, ", ".join(TASKS)))
    n = env.num_envs
    policy = Scripted(spec, spec.task, n)
    quota = np.array([args.episodes // n + (1 if i < args.episodes % n else 0) for i in range(n)])
    ended = np.zeros(n, dtype=int)
    wins = np.zeros(n, dtype=int)
    obs, _ = env.reset(seed=args.seed)
    while (ended < quota).any():
        obs, _, term, trunc, info = env.step(policy.act(obs))
        for i in np.nonzero(np.logical_or(term, trunc))[0]:
            if ended[i] < quota[i]:
                ended[i] += 1
                # the server's success flag of the episode's last step (protocol 5)
                wins[i] += int(info["is_success"][i] > 0.5)
    env.close()
    print("scripted_policy: %s on %s, ee_delta_pos, %d-step episodes" % (
        spec.task, spec.server_name, spec.max_episode_steps))
    print("success rate %.3f over %d episodes" % (wins.sum() / ended.sum(), ended.sum()))


if __name__ == "__main__":
    main()
