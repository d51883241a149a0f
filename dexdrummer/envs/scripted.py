"""Scripted strokes: arm motions that drive a stick through a strike point.

A stroke runs between two arm poses found by inverse kinematics: the stick tip
``lift`` above a piece's strike point and ``press`` below its surface. The arm
target follows ``bottom + |sin(pi f t)| (top - bottom)``, which reverses sharply at
the surface, the stroke shape that gave exactly one contact per strike in the
grasp probe. Used to measure the grasp and hit detection, and as the simplest
open-loop player.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from dexdrummer.envs.grasp_state import pitch_meeting_head
from dexdrummer.envs.ik import solve_site_ik
from dexdrummer.envs.models.drumstick import BEAD_RADIUS
from dexdrummer.planning.primitives import stick_direction


@dataclass(frozen=True)
class Stroke:
    hand: int
    piece: str
    q_top: np.ndarray  # (7,)
    q_bottom: np.ndarray  # (7,)


def plan_stroke(task, physics, hand: int, piece: str, lift: float = 0.12, press: float = 0.01,
                pitch_deg: float = 25.0, head_pitch_deg: float | None = None) -> Stroke:
    """Arm poses with the real (settled) stick tip above and just below the piece's surface, the
    stick pitched ``pitch_deg`` below the horizontal or, given ``head_pitch_deg``, meeting the
    piece's head at that angle."""
    m = physics.model.ptr
    d = mujoco.MjData(m)
    d.qpos[:] = task.settled.qpos
    mujoco.mj_kinematics(m, d)
    layout = task.layout.pieces[piece]
    joint_ids = physics.bind(task.arms[hand].joints).element_id
    # The grasp sites ride on the palm at the settled stick's tip and fulcrum (the stick itself is
    # a free body, which arm joints do not move kinematically).
    tip_site = int(task.grasp_tip_site[hand])
    point = np.asarray(layout.strike_point)
    normal = np.asarray(layout.normal)
    if head_pitch_deg is not None:
        forward = stick_direction(point, task.arm_base_xy(hand), 0.0)  # horizontal
        pitch_deg = pitch_meeting_head(forward, normal, head_pitch_deg)
    axes = task.stick_pose_targets(hand, point, pitch_deg)
    # The tip site is the bead's centre: the bead's surface touches the head one radius earlier.
    rest = task.settled.qpos[task.arm_joint_qadr[hand]]
    q_top, _ = solve_site_ik(m, d, joint_ids, tip_site, point + normal * (lift + BEAD_RADIUS), axes, rest_q=rest)
    q_bottom, _ = solve_site_ik(m, d, joint_ids, tip_site, point + normal * (BEAD_RADIUS - press), axes,
                                rest_q=q_top, restarts=0)
    return Stroke(hand, piece, q_top, q_bottom)


def stroke_targets(stroke: Stroke, t: np.ndarray, rate_hz: float = 2.0, lead_s: float = 0.0) -> np.ndarray:
    """Arm targets ``(len(t), 7)`` for strokes at ``rate_hz``; the strikes fall at multiples of 1/rate.

    ``lead_s`` adds ``lead_s`` times the stroke's velocity to the target. The Panda's servos are
    overdamped (kv/kp = 0.1 s), so a joint follows its target like a first-order lag with that time
    constant; this lead cancels it, so the arm tracks the stroke instead of a rounded, smaller one.
    """
    phase = np.pi * rate_hz * np.asarray(t, dtype=np.float64)
    s = np.abs(np.sin(phase))
    # At the bottom itself the velocity flips sign. The sample there belongs to the downstroke
    # (it drives the stick into the head); otherwise float rounding of the time would decide
    # whether that sample leads upward, and the strike is skipped.
    sign = np.sign(np.round(np.sin(phase), 9))
    cos = np.cos(phase)
    sign = np.where(sign == 0, -np.sign(np.round(cos, 9)), sign)
    ds = np.pi * rate_hz * sign * cos
    return stroke.q_bottom + (s + lead_s * ds)[:, None] * (stroke.q_top - stroke.q_bottom)


def strike_times(duration_s: float, rate_hz: float = 2.0, start_s: float = 0.0) -> np.ndarray:
    """When the commanded stroke reaches the bottom (after ``start_s``)."""
    k = np.arange(1, int(np.floor((duration_s - start_s) * rate_hz)) + 1)
    return start_s + k / rate_hz
