"""Damped least-squares inverse kinematics on the MuJoCo model, with restarts.

Used by the stage to find a starting arm pose that puts the stick above the
kit, and by the scripted strokes; the planner has its own CasADi kinematics for
whole trajectories.

The answer must not depend on the last bit of its inputs: the tests, the
settled grasp and every plan start from it, on machines whose BLAS rounds
differently. Two things used to make it flip. A restart whose iteration had not
settled (it wanders, chaotically, along a valley of the cost) could win with
wherever its 200th step happened to land; and an exact ``<`` between the costs
of restarts that reached the same or equally good postures picked among them
by rounding. So: only settled restarts count, costs within ``TIE_COST`` of the
best are a tie that the posture nearest the starting one wins (continuity), and
the winner is iterated on to convergence, so that restarts in one basin give
one posture rather than each its own unconverged point.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

# A restart has settled when its last SETTLE_WINDOW steps were each under SETTLE_STEP rad. Those
# that converge step by 1e-4 rad or less at the end; the one that wandered, 6e-2.
SETTLE_WINDOW = 10
SETTLE_STEP = 1e-3
# Costs (metres, plus weighted radians) closer than this are the same quality of answer: 0.1 mm.
TIE_COST = 1e-4
# The winner's polish: iterate until a step is under POLISH_STEP rad, at most POLISH_ITERATIONS more.
POLISH_STEP = 1e-10
POLISH_ITERATIONS = 2000


@dataclass(frozen=True)
class AxisTarget:
    """Align a direction of the model with ``target``: either ``to_site - from_site``, or the
    ``axis`` column (0, 1, 2) of ``from_site``'s frame when ``to_site`` is None."""

    from_site: int
    target: np.ndarray
    weight: float = 0.3
    to_site: int | None = None
    axis: int = 0


@dataclass(frozen=True)
class _Problem:
    model: object
    data: object
    qadr: np.ndarray
    dadr: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    site_id: int
    target_pos: np.ndarray
    axes: tuple[AxisTarget, ...]
    rest_q: np.ndarray
    rest_weight: float
    damping: float


@dataclass(frozen=True)
class _Candidate:
    q: np.ndarray
    pos_err: float
    ang_err: float
    cost: float
    settled: bool


def _direction(data, t: AxisTarget) -> np.ndarray:
    if t.to_site is not None:
        a = data.site_xpos[t.to_site] - data.site_xpos[t.from_site]
        return a / np.linalg.norm(a)
    return data.site_xmat[t.from_site].reshape(3, 3)[:, t.axis]


def _iterate(p: _Problem, q: np.ndarray, iterations: int, stop_step: float) -> tuple[np.ndarray, list[float]]:
    """Damped Gauss-Newton steps from ``q``; returns the last ``q`` and every step's norm."""
    model, data = p.model, p.data
    jacp = np.zeros((3, model.nv))
    jacr = np.zeros((3, model.nv))
    steps = []
    for _ in range(iterations):
        data.qpos[p.qadr] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        e_pos = p.target_pos - data.site_xpos[p.site_id]
        mujoco.mj_jacSite(model, data, jacp, None, p.site_id)
        rows, errs = [jacp[:, p.dadr].copy()], [e_pos]
        for t in p.axes:
            mujoco.mj_jacSite(model, data, None, jacr, t.to_site if t.to_site is not None else t.from_site)
            target = t.target / np.linalg.norm(t.target)
            rows.append(t.weight * jacr[:, p.dadr].copy())
            errs.append(t.weight * np.cross(_direction(data, t), target))
        rows.append(p.rest_weight * np.eye(len(q)))
        errs.append(p.rest_weight * (p.rest_q - q))
        J, e = np.vstack(rows), np.concatenate(errs)
        dq = np.linalg.solve(J.T @ J + p.damping * np.eye(len(q)), J.T @ e)
        q_next = np.clip(q + dq, p.lo, p.hi)
        steps.append(float(np.linalg.norm(q_next - q)))
        q = q_next
        if np.linalg.norm(dq) < stop_step:
            break
    return q, steps


def _evaluate(p: _Problem, q: np.ndarray, settled: bool) -> _Candidate:
    data = p.data
    data.qpos[p.qadr] = q
    mujoco.mj_kinematics(p.model, data)
    pos_err = float(np.linalg.norm(p.target_pos - data.site_xpos[p.site_id]))
    ang_err = sum(t.weight * float(np.arccos(np.clip(_direction(data, t) @ (t.target / np.linalg.norm(t.target)),
                                                     -1, 1))) for t in p.axes)
    cost = pos_err + 0.05 * ang_err + 0.001 * float(np.linalg.norm(q - p.rest_q))
    return _Candidate(q, pos_err, ang_err, cost, settled)


def _choose(candidates: list[_Candidate], q0: np.ndarray) -> _Candidate:
    """The settled candidate nearest ``q0`` among those within ``TIE_COST`` of the best settled
    cost (all candidates if none settled)."""
    pool = [c for c in candidates if c.settled] or candidates
    best = min(c.cost for c in pool)
    tied = [c for c in pool if c.cost <= best + TIE_COST]
    return min(tied, key=lambda c: float(np.linalg.norm(c.q - q0)))


def solve_site_ik(model, data, joint_ids, site_id: int, target_pos, axes: tuple[AxisTarget, ...] = (),
                  rest_q=None, rest_weight: float = 0.02, restarts: int = 16, seed: int = 0,
                  iterations: int = 200, damping: float = 1e-3) -> tuple[np.ndarray, float]:
    """Moves ``joint_ids`` so that a site reaches ``target_pos`` and the ``axes`` align.

    Starts from the current joint values, then from random ones within the limits, and keeps
    the best settled solution (position error plus weighted angle errors plus a little distance
    from ``rest_q``); near-equal costs go to the solution nearest the current joint values.
    Joint limits are respected by clipping. Leaves the solution in ``data``; returns it and its
    position error in metres.
    """
    joint_ids = np.asarray(joint_ids)
    qadr = model.jnt_qposadr[joint_ids]
    q0 = data.qpos[qadr].copy()
    p = _Problem(model, data, qadr, model.jnt_dofadr[joint_ids], model.jnt_range[joint_ids, 0],
                 model.jnt_range[joint_ids, 1], site_id, np.asarray(target_pos, float), tuple(axes),
                 q0.copy() if rest_q is None else np.asarray(rest_q, float), rest_weight, damping)
    lo, hi = p.lo, p.hi
    rng = np.random.default_rng(seed)
    starts = [q0] + [rng.uniform(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo)) for _ in range(restarts)]
    candidates = []
    for start in starts:
        q, steps = _iterate(p, start.copy(), iterations, 1e-7)
        c = _evaluate(p, q, settled=max(steps[-SETTLE_WINDOW:]) < SETTLE_STEP)
        candidates.append(c)
        if c.settled and c.pos_err < 1e-3 and c.ang_err < 0.02:
            break
    chosen = _choose(candidates, q0)
    q, _ = _iterate(p, chosen.q.copy(), POLISH_ITERATIONS, POLISH_STEP)
    final = _evaluate(p, q, chosen.settled)
    return final.q, final.pos_err
