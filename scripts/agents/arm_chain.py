"""The serial chain of an MJCF arm as the example agents see it: forward kinematics from the
body frames (pos/quat) and hinge axes that urdf2mjcf writes, damped least-squares IK (ik_reach.py,
the scripted policy), and a batched forward kinematics with the geometric Jacobian (ppo_reach.py's
Cartesian actions). Plain numpy; anything the chain cannot express is refused by name."""
import os
import xml.etree.ElementTree as ET

import numpy as np

MAX_MJCF_BYTES = 64 << 20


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
        if not os.path.isfile(mjcf):  # a device or a FIFO would be read forever
            raise SystemExit("arm_chain: %s: no such file, or not a regular file" % mjcf)
        if os.path.getsize(mjcf) > MAX_MJCF_BYTES:
            raise SystemExit("arm_chain: %s: larger than %d bytes: not an arm's MJCF"
                             % (mjcf, MAX_MJCF_BYTES))
        try:
            root = ET.parse(mjcf).getroot()
        except (OSError, ET.ParseError) as e:
            raise SystemExit("arm_chain: %s: %s" % (mjcf, e))
        if root.find("worldbody") is None:
            raise SystemExit("arm_chain: %s has no <worldbody>: not an MJCF model" % mjcf)
        path = self._find(root.find("worldbody"), site, [])
        if path is None:
            raise SystemExit("arm_chain: %s has no site %r" % (mjcf, site))
        self.links = []  # (offset, rotation, joint index or None, axis)
        for body in path[:-1]:
            for attr in ("euler", "axisangle", "xyaxes", "zaxis"):
                if attr in body.attrib:
                    raise SystemExit("arm_chain: body %s uses %s (only pos/quat supported)"
                                     % (body.get("name"), attr))
            pos = np.array([float(v) for v in body.get("pos", "0 0 0").split()])
            rot = _quat_matrix(*[float(v) for v in body.get("quat", "1 0 0 0").split()])
            joint = body.find("joint")
            index, axis = None, None
            if joint is not None:
                if joint.get("type", "hinge") != "hinge" or joint.get("pos") is not None:
                    raise SystemExit("arm_chain: joint %s is not a hinge at its body's origin"
                                     % joint.get("name"))
                if joint.get("name") not in list(joint_names):
                    raise SystemExit("arm_chain: joint %s of %s is not one of the arm's joints "
                                     "(%s)" % (joint.get("name"), mjcf, ", ".join(joint_names)))
                index = list(joint_names).index(joint.get("name"))
                axis = [float(v) for v in joint.get("axis", "0 0 1").split()]
            self.links.append((pos, rot, index, axis))
        s = path[-1]
        self.site_pos = np.array([float(v) for v in s.get("pos", "0 0 0").split()])

    def state(self):
        """The chain as plain data (a checkpoint keeps it, so evaluation needs no MJCF)."""
        return {"links": [(pos.tolist(), rot.tolist(), index, axis)
                          for pos, rot, index, axis in self.links],
                "site_pos": self.site_pos.tolist()}

    @classmethod
    def from_state(cls, state):
        chain = cls.__new__(cls)
        chain.links = [(np.asarray(pos, dtype=float), np.asarray(rot, dtype=float), index, axis)
                       for pos, rot, index, axis in state["links"]]
        chain.site_pos = np.asarray(state["site_pos"], dtype=float)
        return chain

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

    def fk_jacobian(self, q):
        """(q (N, n)) => (tool positions (N, 3), geometric position Jacobians (N, 3, n)): one
        pass down the chain for N poses at once; column j of a hinge is axis_j x (tool - origin_j)
        in the world frame (the joints' columns of the n given; none for a joint the chain does not
        move)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        n_pose, n_joint = q.shape
        p = np.zeros((n_pose, 3))
        r = np.broadcast_to(np.eye(3), (n_pose, 3, 3)).copy()
        origins, axes, columns = [], [], []
        for pos, rot, index, axis in self.links:
            p = p + r @ pos
            r = r @ rot
            if index is not None:
                a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
                k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
                origins.append(p)
                axes.append(r @ a)
                columns.append(index)
                s, c = np.sin(q[:, index]), np.cos(q[:, index])
                turn = np.eye(3) + s[:, None, None] * k + (1 - c)[:, None, None] * (k @ k)
                r = r @ turn
        tool = p + r @ self.site_pos
        jac = np.zeros((n_pose, 3, n_joint))
        for origin, axis, index in zip(origins, axes, columns):
            jac[:, :, index] = np.cross(axis, tool - origin)
        return tool, jac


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


def dls_step(jac, move, damping, free=None):
    """(Jacobians (N, 3, n), wanted tool moves (N, 3), damping, joints allowed to move (N, n) bool
    or None) => joint steps (N, n): damped least squares, J^T (J J^T + damping^2 I)^-1 move, with
    the columns of the joints that may not move zeroed."""
    if free is not None:
        jac = jac * free[:, None, :]
    jjt = jac @ np.swapaxes(jac, 1, 2) + damping ** 2 * np.eye(3)
    return np.einsum("nij,ni->nj", jac, np.linalg.solve(jjt, move[..., None])[..., 0])


def cartesian_targets(chain, q, move, low, high, damping=0.05):
    """(chain, joint positions (N, n), wanted tool moves (N, 3) m, joint ranges) => joint targets
    (N, n) within [low, high] whose linearised tool move is `move`: one damped least-squares step,
    then one more with the joints that step pushed past a limit held at it (so a joint at its limit
    does not swallow the move)."""
    _, jac = chain.fk_jacobian(q)
    target = q + dls_step(jac, move, damping)
    clipped = np.clip(target, low, high)
    stuck = clipped != target
    if np.any(stuck):
        done = np.einsum("nij,nj->ni", jac, clipped - q)
        target = clipped + dls_step(jac, move - done, damping, free=~stuck)
    return np.clip(target, low, high)


def cylindrical_move(tool, action, length, angle):
    """(tool positions (N, 3), actions (N, 3) in [-1, 1], m and rad per unit) => tool moves (N, 3)
    in the cylindrical frame of the world's z axis (the paper arm's base yaw): action 0 changes
    the distance from the axis by length * a0, action 1 turns the tool about the axis by
    angle * a1, action 2 changes the height by length * a2. The turn is the exact chord, so a
    turn never heads through the base as a straight line to a target behind it would."""
    a = np.clip(action, -1.0, 1.0)
    r = np.hypot(tool[:, 0], tool[:, 1])
    safe = np.where(r > 1e-9, r, 1.0)
    radial = np.stack([np.where(r > 1e-9, tool[:, 0] / safe, 1.0),
                       np.where(r > 1e-9, tool[:, 1] / safe, 0.0), np.zeros(len(r))], axis=1)
    turn = angle * a[:, 1]
    c, s = np.cos(turn), np.sin(turn)
    chord = np.stack([c * tool[:, 0] - s * tool[:, 1] - tool[:, 0],
                      s * tool[:, 0] + c * tool[:, 1] - tool[:, 1], np.zeros(len(r))], axis=1)
    return chord + length * a[:, 0:1] * radial + np.stack(
        [np.zeros(len(r)), np.zeros(len(r)), length * a[:, 2]], axis=1)


def cylindrical_error(tool, target):
    """(tool positions (N, 3), targets (N, 3)) => (radial m, azimuth rad in [-pi, pi), height m)
    from the tool to the target: the action a cylindrical policy would take, unscaled."""
    dr = np.hypot(target[:, 0], target[:, 1]) - np.hypot(tool[:, 0], tool[:, 1])
    dphi = np.arctan2(target[:, 1], target[:, 0]) - np.arctan2(tool[:, 1], tool[:, 0])
    dphi = (dphi + np.pi) % (2 * np.pi) - np.pi
    return np.stack([dr, dphi, target[:, 2] - tool[:, 2]], axis=1)
