"""Damped least-squares inverse kinematics on the MuJoCo model, with restarts.

Used by the stage to find a starting arm pose that puts the stick above the
kit; the planner has its own CasADi kinematics for whole trajectories.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np


@dataclass(frozen=True)
class AxisTarget:
    """Align a direction of the model with ``target``: either ``to_site - from_site``, or the
    ``axis`` column (0, 1, 2) of ``from_site``'s frame when ``to_site`` is None."""

    from_site: int
    target: np.ndarray
    weight: float = 0.3
    to_site: int | None = None
    axis: int = 0


def _direction(data, t: AxisTarget) -> np.ndarray:
    if t.to_site is not None:
        a = data.site_xpos[t.to_site] - data.site_xpos[t.from_site]
        return a / np.linalg.norm(a)
    return data.site_xmat[t.from_site].reshape(3, 3)[:, t.axis]


def _solve(model, data, qadr, dadr, lo, hi, q, site_id, target_pos, axes, rest_q, rest_weight, iterations,
           damping):
    jacp = np.zeros((3, model.nv))
    jacr = np.zeros((3, model.nv))
    for _ in range(iterations):
        data.qpos[qadr] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        e_pos = target_pos - data.site_xpos[site_id]
        mujoco.mj_jacSite(model, data, jacp, None, site_id)
        rows, errs = [jacp[:, dadr].copy()], [e_pos]
        for t in axes:
            mujoco.mj_jacSite(model, data, None, jacr, t.to_site if t.to_site is not None else t.from_site)
            target = t.target / np.linalg.norm(t.target)
            rows.append(t.weight * jacr[:, dadr].copy())
            errs.append(t.weight * np.cross(_direction(data, t), target))
        rows.append(rest_weight * np.eye(len(q)))
        errs.append(rest_weight * (rest_q - q))
        J, e = np.vstack(rows), np.concatenate(errs)
        dq = np.linalg.solve(J.T @ J + damping * np.eye(len(q)), J.T @ e)
        q = np.clip(q + dq, lo, hi)
        if np.linalg.norm(dq) < 1e-7:
            break
    data.qpos[qadr] = q
    mujoco.mj_kinematics(model, data)
    pos_err = float(np.linalg.norm(target_pos - data.site_xpos[site_id]))
    ang_err = sum(t.weight * float(np.arccos(np.clip(_direction(data, t) @ (t.target / np.linalg.norm(t.target)),
                                                     -1, 1))) for t in axes)
    return q, pos_err, ang_err


def solve_site_ik(model, data, joint_ids, site_id: int, target_pos, axes: tuple[AxisTarget, ...] = (),
                  rest_q=None, rest_weight: float = 0.02, restarts: int = 16, seed: int = 0,
                  iterations: int = 200, damping: float = 1e-3) -> tuple[np.ndarray, float]:
    """Moves ``joint_ids`` so that a site reaches ``target_pos`` and the ``axes`` align.

    Starts from the current joint values, then from random ones within the limits, and keeps
    the best solution (position error plus weighted angle errors). Joint limits are respected by
    clipping. Leaves the solution in ``data``; returns it and its position error in metres.
    """
    joint_ids = np.asarray(joint_ids)
    qadr, dadr = model.jnt_qposadr[joint_ids], model.jnt_dofadr[joint_ids]
    lo, hi = model.jnt_range[joint_ids, 0], model.jnt_range[joint_ids, 1]
    q0 = data.qpos[qadr].copy()
    rest_q = q0.copy() if rest_q is None else np.asarray(rest_q, float)
    target_pos = np.asarray(target_pos, float)
    rng = np.random.default_rng(seed)
    starts = [q0] + [rng.uniform(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo)) for _ in range(restarts)]
    best = None
    for start in starts:
        q, pos_err, ang_err = _solve(model, data, qadr, dadr, lo, hi, start.copy(), site_id, target_pos, axes,
                                     rest_q, rest_weight, iterations, damping)
        cost = pos_err + 0.05 * ang_err + 0.001 * float(np.linalg.norm(q - rest_q))
        if best is None or cost < best[0]:
            best = (cost, q, pos_err)
        if pos_err < 1e-3 and ang_err < 0.02:
            break
    data.qpos[qadr] = best[1]
    mujoco.mj_kinematics(model, data)
    return best[1], best[2]
