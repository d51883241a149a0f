"""The arm trajectory optimiser: joint targets that carry the stick along its plan.

One problem per arm over the whole segment, solved with IPOPT through CasADi:
the stick's tip and tail, carried by the flange through the grasp's fixed
transform, track the ``StickPlan``; joint velocity and acceleration are
penalised (with a weak pull toward the starting posture, which fixes the stick's
free roll); joint positions and velocities stay within the Panda's limits.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from dexdrummer.envs.models.panda import DQ_MAX, Q_MAX, Q_MIN
from dexdrummer.errors import DexDrummerError
from dexdrummer.planning.kinematics import flange_pose_sx
from dexdrummer.planning.types import StickPlan


class PlannerError(DexDrummerError):
    """The optimiser found no trajectory."""


@dataclass(frozen=True)
class ArmCosts:
    tracking: float = 100.0  # per m^2 of tip and tail error
    velocity: float = 1e-4  # per (rad/s)^2
    acceleration: float = 1e-6  # per (rad/s^2)^2
    posture: float = 1e-5  # per rad^2 away from the starting posture
    velocity_margin: float = 0.9  # the fraction of the Panda's velocity limits the plan may use
    max_iter: int = 1000


def plan_arm(plan: StickPlan, hand: int, base: np.ndarray, stick_in_flange: np.ndarray, tip_local: np.ndarray,
             tail_local: np.ndarray, q_start: np.ndarray, costs: ArmCosts = ArmCosts(),
             warm_start: np.ndarray | None = None) -> np.ndarray:
    """Joint targets ``(T, 7)`` for one arm.

    Args:
        base: the arm base's 4x4 pose in the world.
        stick_in_flange: the stick frame's 4x4 pose in the flange frame (the grasp, read from the model).
        tip_local, tail_local: the tip and tail points in the stick frame.
        q_start: the arm's joint angles at step 0 (the IK seed and the posture the plan stays near).
    """
    T, dt = plan.n_steps, plan.dt
    q = ca.SX.sym("q", 7)
    flange = flange_pose_sx(q, base)
    stick = flange @ ca.SX(np.asarray(stick_in_flange, dtype=np.float64))
    point = lambda p: (stick @ ca.SX(np.r_[p, 1.0]))[:3]  # noqa: E731
    points = ca.Function("stick_points", [q], [ca.vertcat(point(tip_local), point(tail_local))])
    points_all = points.map(T)

    opti = ca.Opti()
    Q = opti.variable(7, T)
    ref = np.vstack([plan.tip[hand].T, plan.tail[hand].T])  # (6, T)
    err = points_all(Q) - ref
    cost = costs.tracking * ca.sumsqr(err)
    dQ = (Q[:, 1:] - Q[:, :-1]) / dt
    cost += costs.velocity * ca.sumsqr(dQ)
    if T > 2:
        cost += costs.acceleration * ca.sumsqr((dQ[:, 1:] - dQ[:, :-1]) / dt)
    cost += costs.posture * ca.sumsqr(Q - np.asarray(q_start)[:, None])
    opti.minimize(cost)
    opti.subject_to(opti.bounded(Q_MIN[:, None] @ np.ones((1, T)), Q, Q_MAX[:, None] @ np.ones((1, T))))
    vmax = costs.velocity_margin * DQ_MAX[:, None] @ np.ones((1, T - 1))
    opti.subject_to(opti.bounded(-vmax, dQ, vmax))
    opti.subject_to(Q[:, 0] == np.asarray(q_start))
    seed = np.repeat(np.asarray(q_start)[:, None], T, axis=1) if warm_start is None else np.asarray(warm_start).T
    opti.set_initial(Q, seed)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "max_iter": costs.max_iter, "sb": "yes"})
    try:
        sol = opti.solve()
    except RuntimeError as exc:
        status = opti.stats().get("return_status", "unknown")
        raise PlannerError(f"arm {hand}: the trajectory optimiser failed ({status})") from exc
    return np.asarray(sol.value(Q)).T.reshape(T, 7)
