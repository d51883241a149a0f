"""A simple stick plan for the stage until the planner replaces it.

Hands are assigned by side (pieces left of the robot's centre line to the left
hand), and each hand's tip travels between the strike points of its hits with
a half-sine lift; the tail keeps the stick's starting offset from the tip. It
only exists so the plan observations carry a sensible signal.
"""

from __future__ import annotations

import numpy as np

from dexdrummer.kit import PIECES, KitLayout
from dexdrummer.music.score import Score
from dexdrummer.planning.types import StickPlan

LIFT_M = 0.08


def placeholder_plan(score: Score, layout: KitLayout, n_hands: int, n_steps: int, dt: float,
                     start_tip: np.ndarray, start_tail: np.ndarray) -> StickPlan:
    """Args: start_tip, start_tail: ``(n_hands, 3)`` where the sticks are at the start."""
    times = score.times
    pieces = [PIECES[i] for i in score.piece_indices]
    if n_hands == 1:
        hand_of_hit = np.zeros(len(times), dtype=np.int64)
    else:  # hand 0 is the right hand (y < 0), hand 1 the left
        hand_of_hit = np.array([1 if layout.pieces[p].position[1] > 0 else 0 for p in pieces], dtype=np.int64)
    t = np.arange(n_steps) * dt
    tip = np.repeat(start_tip[:, None, :], n_steps, axis=1).astype(np.float64)
    for h in range(n_hands):
        mine = np.flatnonzero(hand_of_hit == h)
        if len(mine) == 0:
            continue
        points = np.array([layout.pieces[pieces[i]].strike_point for i in mine])
        ht = times[mine]
        k = np.searchsorted(ht, t, side="right")  # next hit index (hits at ht[k-1] <= t < ht[k])
        prev_t = np.where(k > 0, ht[np.maximum(k - 1, 0)], 0.0)
        next_t = np.where(k < len(ht), ht[np.minimum(k, len(ht) - 1)], t[-1] + 1.0)
        prev_p = np.where((k > 0)[:, None], points[np.maximum(k - 1, 0)], start_tip[h])
        next_p = np.where((k < len(ht))[:, None], points[np.minimum(k, len(ht) - 1)], prev_p)
        phase = np.clip((t - prev_t) / np.maximum(next_t - prev_t, 1e-6), 0.0, 1.0)
        tip[h] = prev_p + phase[:, None] * (next_p - prev_p)
        tip[h, :, 2] += LIFT_M * np.sin(np.pi * phase)
    tail = tip + (start_tail - start_tip)[:, None, :]
    return StickPlan(tip, tail, dt, hand_of_hit)
