"""The arm trajectory optimiser: joint targets that carry the stick along its plan.

One problem per arm over the whole segment, solved with IPOPT through CasADi:
the stick's tip and tail, carried by the flange through the grasp's fixed
transform, track the ``StickPlan``; joint velocity and acceleration are
penalised (with a weak pull toward the starting posture, which fixes the stick's
free roll); joint positions and velocities stay within the Panda's limits.
IPOPT is given a Gauss-Newton Hessian (the tracking term's J^T J per step plus
the quadratic terms' exact Hessian), which takes the solve to the same optimum
in about a third of the time of the exact one.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import casadi as ca
import numpy as np

from dexdrummer.description.panda import DQ_MAX, Q_MAX, Q_MIN
from dexdrummer.errors import DexDrummerError
from dexdrummer.planning.kinematics import flange_pose_sx
from dexdrummer.planning.types import StickPlan

log = logging.getLogger(__name__)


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
    # IPOPT's (scaled) optimality tolerance, and a looser one it may stop at after three iterations
    # within it: with the Gauss-Newton Hessian the last digits converge slowly (plans within 1e-4
    # rad of the exact-Hessian optimum).
    tolerance: float = 1e-6
    acceptable_tolerance: float = 1e-4

    def __post_init__(self) -> None:
        from dexdrummer.config import ConfigError

        problems = []
        if not self.tracking > 0:
            problems.append("tracking must be positive")
        if min(self.velocity, self.acceleration, self.posture) < 0:
            problems.append("velocity, acceleration and posture weights must be >= 0")
        if not 0 < self.velocity_margin <= 1:
            problems.append("velocity_margin must be in (0, 1]")
        if self.max_iter < 1:
            problems.append("max_iter must be >= 1")
        if not 0 < self.tolerance <= self.acceptable_tolerance:
            problems.append("tolerance must be positive and at most acceptable_tolerance")
        if problems:
            raise ConfigError("planner.arm: " + "; ".join(problems))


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
    n = T - 1  # the first column is the arm's present posture, a constant
    q = ca.SX.sym("q", 7)
    flange = flange_pose_sx(q, base)
    stick = flange @ ca.SX(np.asarray(stick_in_flange, dtype=np.float64))
    point = lambda p: (stick @ ca.SX(np.r_[p, 1.0]))[:3]  # noqa: E731
    stick_points = ca.vertcat(point(tip_local), point(tail_local))
    J = ca.jacobian(stick_points, q)
    points = ca.Function("stick_points", [q], [stick_points])
    ref = np.vstack([plan.tip[hand].T, plan.tail[hand].T])  # (6, T)
    q0 = np.asarray(q_start, dtype=np.float64)
    if warm_start is None:
        # Start IPOPT on a trajectory that already follows the plan, rather than a constant posture.
        warm_start = ik_seed(points, ca.Function("stick_points_jac", [q], [J]), ref, q0,
                             costs.velocity_margin * DQ_MAX * dt)

    def smoothness(Q_free):
        """Velocity, acceleration and posture costs (quadratic) and the joint velocities."""
        Q = ca.horzcat(q0, Q_free)
        dQ = (Q[:, 1:] - Q[:, :-1]) / dt
        cost = costs.velocity * ca.sumsqr(dQ) + costs.posture * ca.sumsqr(Q_free - q0[:, None])
        if T > 2:
            cost += costs.acceleration * ca.sumsqr((dQ[:, 1:] - dQ[:, :-1]) / dt)
        return cost, dQ

    # The column of each step's joints is contiguous in x (CasADi reshapes column-major).
    x = ca.MX.sym("x", 7 * n)
    Q_free = ca.reshape(x, 7, n)
    tracking = costs.tracking * ca.sumsqr(points.map(n)(Q_free) - ref[:, 1:])
    smooth, dQ = smoothness(Q_free)
    # The Hessian IPOPT gets: Gauss-Newton on the tracking term (2 w J^T J per step, a 7x7 block
    # each) plus the smoothness terms' constant Hessian. The exact Hessian differentiates the
    # forward kinematics twice, which was half of the solve time. Only the steps differ: IPOPT's
    # stopping test uses the exact gradient, so the optimum is the same problem's.
    xs = ca.SX.sym("x", 7 * n)
    H_smooth = ca.evalf(ca.substitute(ca.hessian(smoothness(ca.reshape(xs, 7, n))[0], xs)[0], xs,
                                      ca.DM.zeros(7 * n)))
    blocks = ca.Function("gauss_newton_block", [q], [2 * costs.tracking * (J.T @ J)]).map(n)(Q_free)
    H_tracking = ca.diagcat(*ca.horzsplit(blocks, list(range(0, 7 * n + 1, 7))))
    lam_f, lam_g, p = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", 7 * n), ca.MX.sym("p", 0)
    hessian = ca.Function("nlp_hess_l", [x, p, lam_f, lam_g], [ca.triu(lam_f * (H_tracking + H_smooth))])
    vmax = np.tile(costs.velocity_margin * DQ_MAX, n)
    bounds = {"lbx": np.tile(Q_MIN, n), "ubx": np.tile(Q_MAX, n), "lbg": -vmax, "ubg": vmax}
    nlp = {"x": x, "f": tracking + smooth, "g": ca.vec(dQ)}
    ipopt = {"print_level": 0, "sb": "yes", "max_iter": costs.max_iter, "mu_strategy": "adaptive",
             "tol": costs.tolerance, "acceptable_tol": costs.acceptable_tolerance, "acceptable_iter": 3}
    x0 = np.clip(np.asarray(warm_start, dtype=np.float64)[1:], Q_MIN, Q_MAX).reshape(-1)
    solver = ca.nlpsol(f"arm{hand}", "ipopt", nlp, {"print_time": False, "hess_lag": hessian, "ipopt": ipopt})
    sol = solver(x0=x0, **bounds)
    stats = solver.stats()
    if not stats["success"]:
        # On a few problems the Gauss-Newton iterations stall next to the optimum (the line search
        # gives up: Error_In_Step_Computation); the exact Hessian finishes from where they stopped.
        log.info("arm %d: Gauss-Newton stopped (%s); finishing with the exact Hessian", hand,
                 stats["return_status"])
        solver = ca.nlpsol(f"arm{hand}_exact", "ipopt", nlp, {"print_time": False, "ipopt": ipopt})
        sol = solver(x0=sol["x"], **bounds)
        stats = solver.stats()
    if not stats["success"]:
        raise PlannerError(f"arm {hand}: the trajectory optimiser failed ({stats['return_status']})")
    return np.vstack([q0, np.asarray(sol["x"]).reshape(n, 7)])
