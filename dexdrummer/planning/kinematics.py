"""Panda forward kinematics in CasADi, from the same parameters as the MJCF model.

``PANDA_CHAIN`` (dexdrummer.description.panda) holds each link's offset and fixed
rotation in its parent; every joint turns about its link's z axis. Composing
them symbolically gives the flange pose as a CasADi function of the seven joint
angles, which the trajectory optimiser differentiates exactly.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from dexdrummer.description.panda import FLANGE_OFFSET, PANDA_CHAIN


def _quat_matrix(q) -> np.ndarray:
    w, x, y, z = np.asarray(q, dtype=np.float64) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _homogeneous(R, p):
    T = ca.SX.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def flange_pose_sx(q: ca.SX, base: np.ndarray | None = None) -> ca.SX:
    """The 4x4 flange pose in the world (or the arm's base frame) for joint angles ``q`` (7x1)."""
    T = ca.SX(np.eye(4) if base is None else np.asarray(base, dtype=np.float64))
    for i, link in enumerate(PANDA_CHAIN):
        T = T @ _homogeneous(ca.SX(_quat_matrix(link.quat)), ca.SX(np.asarray(link.pos, dtype=np.float64)))
        c, s = ca.cos(q[i]), ca.sin(q[i])
        Rz = ca.SX.eye(3)
        Rz[0, 0], Rz[0, 1], Rz[1, 0], Rz[1, 1] = c, -s, s, c
        T = T @ _homogeneous(Rz, ca.SX.zeros(3))
    return T @ _homogeneous(ca.SX.eye(3), ca.SX(np.asarray(FLANGE_OFFSET, dtype=np.float64)))


def flange_pose_function(base: np.ndarray | None = None) -> ca.Function:
    """A CasADi function ``q (7) -> T (4x4)``: the flange pose."""
    q = ca.SX.sym("q", 7)
    return ca.Function("panda_flange", [q], [flange_pose_sx(q, base)], ["q"], ["T"])
