"""Stick motion primitives: tip and tail positions per control step from the score.

Each hand's tip moves between the strike points of its hits. Between two strokes
the tip follows the straight line from one strike point to the next while its
height above that line is a half sine, ``lift * sin(pi * phase)`` (held at the top
through long gaps: ``stroke_shape``), so the tip leaves and meets the surface with a
sharp reversal; the lift grows with the
time between the strokes (and with the velocity of the coming one). The tail
follows a stick pointing away from the arm's base, pitched down by a natural
angle that flattens a little at the top of a lift.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from dexdrummer.description.drumstick import BUTT_X, TIP_X  # fulcrum at 0, the bead's centre at TIP_X
from dexdrummer.kit import PIECES
from dexdrummer.music.score import Score
from dexdrummer.planning.types import StickPlan

STICK_TIP_TO_TAIL = TIP_X - BUTT_X  # m, bead centre to butt


@dataclass(frozen=True)
class PrimitiveParams:
    lift_per_s: float = 0.25
    min_lift: float = 0.03
    max_lift: float = 0.12
    velocity_gain: float = 0.5
    rest_lift: float = 0.10
    pitch_deg: float = 25.0
    pitch_lift_deg: float = 10.0
    clearance: float = 0.03
    max_clearance_lift: float = 0.30
    max_stroke_s: float = 0.5
    strike_lead_s: float = 0.02
    shared_grip_gap: float = 0.12


def stroke_shape(t: np.ndarray, span: np.ndarray, max_stroke_s: float) -> np.ndarray:
    """Height of a stroke (0 at the strikes, 1 at the top) ``t`` into a gap of ``span`` seconds.

    A half sine over the gap, up to ``max_stroke_s``; in a longer gap the stick rises over the
    first half stroke, waits at the top and comes down over the last half stroke, so it always
    meets the head at a stroke's speed (a slow half sine over a long gap met it so slowly that a
    few millimetres of height moved the hit by tens of milliseconds).
    """
    stroke = np.minimum(span, max_stroke_s)
    rise = np.sin(np.pi * np.clip(t / stroke, 0.0, 0.5))
    fall = np.sin(np.pi * np.clip((span - t) / stroke, 0.0, 0.5))
    return np.minimum(rise, fall)


@dataclass(frozen=True)
class Surface:
    """A playing surface the tip must pass over, not through: a disc."""

    centre: tuple[float, float, float]
    normal: tuple[float, float, float]
    radius: float


def kit_surfaces(layout) -> list[Surface]:
    """The playing surfaces of a ``KitLayout``."""
    return [Surface(p.position, p.normal, p.radius) for p in layout.pieces.values()]


def clearance_lift(a: np.ndarray, b: np.ndarray, surfaces: Sequence[Surface], clearance: float,
                   margin: float = 0.02, endpoint_zone: float = 0.05, samples: int = 64) -> float:
    """The least lift of the half-sine bump from ``a`` to ``b`` that keeps the tip ``clearance``
    above every surface it passes over (the rim plus ``margin``), away from the two strike points
    themselves (within ``endpoint_zone`` of them the stroke lands, so it may be low). The stroke
    actually flown (``stroke_shape``) is nowhere below this half sine, so the clearance holds."""
    phase = (np.arange(samples) + 0.5) / samples
    line = a + phase[:, None] * (b - a)
    bump = np.sin(np.pi * phase)
    near = ((np.linalg.norm((line - a)[:, :2], axis=1) < endpoint_zone)
            | (np.linalg.norm((line - b)[:, :2], axis=1) < endpoint_zone))
    need = 0.0
    for s in surfaces:
        c, n = np.asarray(s.centre), np.asarray(s.normal)
        rel = line - c
        height = rel @ n
        # Over the surface seen from above: the lift is vertical, so whether the lifted path is over
        # the disc does not depend on the lift (projected along a tilted cymbal's normal, a stretch of
        # the unlifted line far below the cymbal lands centimetres outside the rim it passes under).
        inside = np.linalg.norm(rel[:, :2], axis=1) < s.radius + margin
        mask = inside & ~near & (height < clearance)
        if mask.any():
            need = max(need, float(np.max((clearance - height[mask]) / (bump[mask] * max(n[2], 1e-3)))))
    return need


def move_climb(surfaces: Sequence[Surface], params: PrimitiveParams = PrimitiveParams()):
    """``climb(a, b)``: the lift the plan's move from strike point ``a`` to ``b`` takes to clear
    ``surfaces`` (``clearance_lift``, at most ``max_clearance_lift``), for the hand assignment's
    travel limit."""
    def climb(a: np.ndarray, b: np.ndarray) -> float:
        return min(clearance_lift(a, b, surfaces, params.clearance), params.max_clearance_lift)
    return climb


def stick_direction(tip: np.ndarray, bases_xy: np.ndarray, pitch: np.ndarray | float) -> np.ndarray:
    """Unit butt-to-tip directions of sticks whose tips are at ``tip`` (..., 3), each pointing away
    from its arm's base ``bases_xy`` (broadcast against ``tip[..., :2]``), pitched down by ``pitch``
    (rad, broadcast against the leading dimensions)."""
    forward = np.asarray(tip, dtype=np.float64)[..., :2] - np.asarray(bases_xy, dtype=np.float64)
    forward /= np.maximum(np.linalg.norm(forward, axis=-1, keepdims=True), 1e-9)
    pitch = np.broadcast_to(pitch, forward.shape[:-1])
    return np.concatenate([np.cos(pitch)[..., None] * forward, -np.sin(pitch)[..., None]], axis=-1)


def grip_points(tip: np.ndarray, bases_xy: np.ndarray, params: PrimitiveParams = PrimitiveParams()) -> np.ndarray:
    """(n_hands, 3): where each hand holds its stick (the fulcrum) with the tip on ``tip`` at a
    strike, the stick pointing away from the hand's arm base at the strike pitch (``stick_plan``)."""
    tip = np.asarray(tip, dtype=np.float64)
    return tip - TIP_X * stick_direction(tip, bases_xy, np.radians(params.pitch_deg))


def unshared_pieces(strike_points: Mapping[str, tuple], bases_xy: np.ndarray,
                    params: PrimitiveParams = PrimitiveParams()) -> list[str]:
    """The pieces two hands may not take turns on (``hands.assign_hands``'s ``unshared``): those
    where both sticks on the strike point hold their grips less than ``shared_grip_gap`` apart.
    The farther a piece lies to one side, the more nearly the two sticks point the same way and the
    closer the hands come: on the full kit the snare gives 17 cm, the toms and the hi-hat 13 cm,
    the crash 10.5 and the ride 9.5, and a Groove file whose ride ostinato the two hands shared lost
    both sticks 1.8 s in, each palm knocking the other's stick (the hi-hat, shared 190 times in
    another, kept both)."""
    if len(bases_xy) < 2:
        return []
    return sorted(p for p, point in strike_points.items()
                  if np.linalg.norm(np.subtract(*grip_points(point, bases_xy[:2], params)[:2])) < params.shared_grip_gap)


def _lift(gap_s: float, velocity: int, p: PrimitiveParams) -> float:
    lift = float(np.clip(p.lift_per_s * gap_s, p.min_lift, p.max_lift))
    return lift * (1.0 + p.velocity_gain * (velocity / 127.0 - 0.5))


def stick_plan(score: Score, hand_of_hit: np.ndarray, strike_points: Mapping[str, tuple],
               start_tips: np.ndarray, bases_xy: np.ndarray, n_steps: int, dt: float,
               params: PrimitiveParams = PrimitiveParams(), surfaces: Sequence[Surface] = ()) -> StickPlan:
    """The ``StickPlan`` for ``n_steps`` control steps of ``dt`` seconds.

    Args:
        hand_of_hit: from ``assign_hands`` (-1: dropped, not planned).
        start_tips: (n_hands, 3) where each tip is at time 0.
        bases_xy: (n_hands, 2) each arm's base in the horizontal plane (the stick points away from it).
        surfaces: the kit's playing surfaces; a move between strikes lifts over those in its way.
    """
    n_hands = len(start_tips)
    t = np.arange(n_steps) * dt
    tip = np.zeros((n_hands, n_steps, 3))
    height = np.zeros((n_hands, n_steps))  # above the line between strike points, for the pitch
    times, velocities = score.times, score.velocities
    pieces = [PIECES[k] for k in score.piece_indices]
    for h in range(n_hands):
        mine = np.flatnonzero(hand_of_hit == h)
        start = np.asarray(start_tips[h], dtype=np.float64)
        if len(mine) == 0:
            tip[h] = start
            continue
        pts = np.array([strike_points[pieces[i]] for i in mine], dtype=np.float64)
        # Strikes land on control steps: the arm's command is sampled every dt, so a bottom between
        # two samples would be cut off (the tip then stops short of the head). Rounding costs at most
        # dt/2 of timing; a hand never plays two hits within one step (hand assignment). The bottom
        # is planned through the surface (the task's strike press), so the tip meets the head about
        # ``strike_lead_s`` before it: the step nearest the note plus that lead is the bottom.
        ht = np.round((times[mine] + params.strike_lead_s) / dt) * dt
        for i in range(1, len(ht)):
            ht[i] = max(ht[i], ht[i - 1] + dt)
        # Waypoints: the start, every strike, then a rest above the last strike point.
        wp_t = np.concatenate([[0.0], ht, [ht[-1] + 0.5]])  # then hold the rest
        rest = pts[-1] + np.array([0.0, 0.0, params.rest_lift])
        wp_p = np.vstack([start, pts, rest])
        # The approach from the start is a stroke too: a tip that glides into the first head
        # presses on it and lands early.
        gaps = np.diff(np.concatenate([[0.0], ht]))
        lifts = np.array([_lift(gaps[k], int(velocities[mine[k]]), params) for k in range(len(ht))] + [0.0])
        for k in range(len(ht)):
            need = clearance_lift(wp_p[k], wp_p[k + 1], surfaces, params.clearance)
            lifts[k] = max(lifts[k], min(need, params.max_clearance_lift))
        k = np.clip(np.searchsorted(wp_t, t, side="right") - 1, 0, len(wp_t) - 2)
        span = np.maximum(wp_t[k + 1] - wp_t[k], 1e-9)
        phase = np.clip((t - wp_t[k]) / span, 0.0, 1.0)
        tip[h] = wp_p[k] + phase[:, None] * (wp_p[k + 1] - wp_p[k])
        bump = lifts[k] * stroke_shape(t - wp_t[k], span, params.max_stroke_s)
        tip[h, :, 2] += bump
        height[h] = bump
    # The tail: the stick points away from its arm's base, pitched down, flatter when lifted.
    rel = np.clip(height / max(params.max_lift, 1e-9), 0.0, 1.0)
    pitch = np.radians(params.pitch_deg - params.pitch_lift_deg * rel)
    tail = tip - STICK_TIP_TO_TAIL * stick_direction(tip, np.asarray(bases_xy, dtype=np.float64)[:, None, :], pitch)
    return StickPlan(tip, tail, dt, np.asarray(hand_of_hit))
