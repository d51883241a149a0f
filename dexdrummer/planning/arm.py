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
    """The optimiser's weights (``conf/planner/default.yaml: arm``). The posture and velocity
    weights also condition the problem: at 1e-5 / 1e-4 IPOPT took ~500 iterations (10 s for a 10 s
    song), at 1e-3 about 30, for 0.3 mm more mean tracking error."""

    tracking: float = 100.0  # per m^2 of tip and tail error
    velocity: float = 1e-3  # per (rad/s)^2
    acceleration: float = 1e-6  # per (rad/s^2)^2
    posture: float = 1e-3  # per rad^2 away from the starting posture
    velocity_margin: float = 0.9  # the fraction of the Panda's velocity limits the plan may use
    max_iter: int = 1000


def ik_seed(points: ca.Function, jacobian: ca.Function, ref: np.ndarray, q_start: np.ndarray,
            max_step: np.ndarray, iterations: int = 4, damping: float = 1e-4) -> np.ndarray:
    """Joint angles ``(T, 7)`` that follow ``ref`` (6, T) step by step: damped Gauss-Newton from
    the previous step's solution, each step's change clipped to what the joints can move in it."""
    T = ref.shape[1]
    out = np.zeros((T, 7))
    q = q_start.copy()
    out[0] = q
    for k in range(1, T):
        prev = q.copy()
        for _ in range(iterations):
            e = np.asarray(points(q)).ravel() - ref[:, k]
            J = np.asarray(jacobian(q))
            q = q - np.linalg.solve(J.T @ J + damping * np.eye(7), J.T @ e)
            q = np.clip(prev + np.clip(q - prev, -max_step, max_step), Q_MIN, Q_MAX)
        out[k] = q
    return out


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
    ref = np.vstack([plan.tip[hand].T, plan.tail[hand].T])  # (6, T)
    if warm_start is None:
        # Start IPOPT on a trajectory that already follows the plan, rather than a constant posture.
        warm_start = ik_seed(points, ca.Function("stick_points_jac", [q], [ca.jacobian(points(q), q)]), ref,
                             np.asarray(q_start, dtype=np.float64), costs.velocity_margin * DQ_MAX * dt)

    opti = ca.Opti()
    # The first column is the arm's present posture: a constant, not a variable held by an equality
    # (an equality on top of the bounds of the same variables made IPOPT's step computation fail).
    q0 = np.asarray(q_start, dtype=np.float64)
    Q_free = opti.variable(7, T - 1)
    Q = ca.horzcat(ca.DM(q0), Q_free)
    err = points_all(Q) - ref
    cost = costs.tracking * ca.sumsqr(err)
    dQ = (Q[:, 1:] - Q[:, :-1]) / dt
    cost += costs.velocity * ca.sumsqr(dQ)
    if T > 2:
        cost += costs.acceleration * ca.sumsqr((dQ[:, 1:] - dQ[:, :-1]) / dt)
    cost += costs.posture * ca.sumsqr(Q_free - q0[:, None])
    opti.minimize(cost)
    ones = np.ones((1, T - 1))
    opti.subject_to(opti.bounded(Q_MIN[:, None] @ ones, Q_free, Q_MAX[:, None] @ ones))
    vmax = costs.velocity_margin * DQ_MAX[:, None] @ ones
    opti.subject_to(opti.bounded(-vmax, dQ, vmax))
    opti.set_initial(Q_free, np.clip(np.asarray(warm_start).T, Q_MIN[:, None], Q_MAX[:, None])[:, 1:])
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "max_iter": costs.max_iter, "sb": "yes"})
    try:
        sol = opti.solve()
    except RuntimeError as exc:
        status = opti.stats().get("return_status", "unknown")
        raise PlannerError(f"arm {hand}: the trajectory optimiser failed ({status})") from exc
    return np.asarray(sol.value(Q)).T.reshape(T, 7)
