"""Finger strokes: the stick pivoting about the fulcrum with the arm still.

The thumb and index keep the fulcrum; the back fingers (middle, ring, little)
press the butt side of the shaft into the palm for the downstroke and let it out
for the upstroke, while the index finger eases off at the strike and presses
again at the top (the lever's other side). The stroke's shape is a press profile
``s(t)`` in [0, 1]: 1 at a strike, 0 at the top; it reverses sharply at the
strike as the arm's strokes do (``1 - |sin|``), the shape that gave one contact
per strike in the grasp probe. The joint offsets are added to the grasp's
settled finger targets. No composer imports: the stage applies the offsets.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dexdrummer.envs.models.dg5f import FINGERS, JOINT_NAMES

_BACK = tuple(j.name for f in (3, 4, 5) for j in FINGERS[f] if j.kind == "flex")
_INDEX = ("2_2", "2_3")
_THUMB = ("1_3", "1_4")


@dataclass(frozen=True)
class FingerStrokeParams:
    back_rad: float = 0.3  # back-finger flexion added at a strike (the press)
    index_rad: float = 0.1  # index flexion added at the top (the upstroke's lever)
    thumb_rad: float = 0.0  # thumb flexion added at a strike
    max_stroke_s: float = 0.5  # in longer gaps the stick waits at the top
    lead_s: float = 0.03  # the press leads the strike by this much (the finger servos' lag)
    lift: float = 0.02  # m: where the arm holds the settled grasp's tip above the piece

    def __post_init__(self):
        for name in ("back_rad", "index_rad", "thumb_rad"):
            if not abs(getattr(self, name)) <= 1.0:
                raise ValueError(f"finger stroke {name} must be within +-1 rad, not {getattr(self, name)}")
        if not self.max_stroke_s > 0:
            raise ValueError(f"finger stroke max_stroke_s must be positive, not {self.max_stroke_s}")


def joint_weights(params: FingerStrokeParams) -> tuple[np.ndarray, np.ndarray]:
    """(20,) offsets at full press and (20,) at the top, in dg5f.JOINT_NAMES order."""
    press, top = np.zeros(len(JOINT_NAMES)), np.zeros(len(JOINT_NAMES))
    for name in _BACK:
        press[JOINT_NAMES.index(name)] = params.back_rad
    for name in _THUMB:
        press[JOINT_NAMES.index(name)] = params.thumb_rad
    for name in _INDEX:
        top[JOINT_NAMES.index(name)] = params.index_rad
    return press, top


def periodic_profile(t: np.ndarray, rate_hz: float) -> np.ndarray:
    """Press profile for strikes at multiples of 1 / ``rate_hz``: 1 at a strike, 0 half-way."""
    return 1.0 - np.abs(np.sin(np.pi * rate_hz * np.asarray(t, dtype=np.float64)))


def score_profile(t: np.ndarray, hit_times: np.ndarray, max_stroke_s: float) -> np.ndarray:
    """Press profile for strikes at ``hit_times``: a ``1 - |sin|`` stroke between each two, the
    stick held at the top (0) through any gap longer than ``max_stroke_s``."""
    t = np.asarray(t, dtype=np.float64)
    hits = np.unique(np.asarray(hit_times, dtype=np.float64))
    if hits.size == 0:
        return np.zeros_like(t)
    # The previous and next strike of every sample; before the first a virtual one a stroke
    # earlier, so the approach is a full downstroke from the top.
    grid = np.r_[hits[0] - max_stroke_s, hits, np.inf]
    k = np.searchsorted(grid, t, side="right")
    prev, nxt = grid[np.maximum(k - 1, 0)], grid[np.minimum(k, len(grid) - 1)]
    half = np.minimum((nxt - prev) / 2.0, max_stroke_s / 2.0)
    since, until = t - prev, nxt - t
    # Rising for half a stroke after a strike, falling for half a stroke before the next.
    up = np.where(since < half, np.sin(0.5 * np.pi * np.clip(since / half, 0, 1)), 1.0)
    down = np.where(until < half, np.sin(0.5 * np.pi * np.clip(until / half, 0, 1)), 1.0)
    s = 1.0 - np.minimum(up, down)
    return np.where(np.isfinite(nxt) | (since < half), s, 0.0)


def finger_offsets(profile: np.ndarray, params: FingerStrokeParams) -> np.ndarray:
    """(len(profile), 20) finger target offsets for a press profile."""
    press, top = joint_weights(params)
    s = np.asarray(profile, dtype=np.float64)[:, None]
    return s * press + (1.0 - s) * top
