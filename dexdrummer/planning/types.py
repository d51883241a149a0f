"""The planner's outputs: arrays over control steps, not lists of objects."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class StickPlan:
    """Stick tip and tail positions per control step and hand.

    Attributes:
        tip, tail: ``(n_hands, T, 3)`` world positions.
        dt: control step in seconds; step ``k`` is at time ``k * dt``.
        hand_of_hit: for each hit of the score, the hand that plays it (-1: dropped).
    """

    tip: np.ndarray
    tail: np.ndarray
    dt: float
    hand_of_hit: np.ndarray

    def __post_init__(self) -> None:
        if self.tip.shape != self.tail.shape or self.tip.ndim != 3 or self.tip.shape[-1] != 3:
            raise ValueError(f"tip {self.tip.shape} and tail {self.tail.shape} must both be (n_hands, T, 3)")

    @property
    def n_hands(self) -> int:
        return self.tip.shape[0]

    @property
    def n_steps(self) -> int:
        return self.tip.shape[1]

    def window(self, step: int, lookahead: int) -> tuple[np.ndarray, np.ndarray]:
        """Tip and tail for steps ``step+1 .. step+lookahead`` (the last step repeats past the end)."""
        start = step + 1
        if 0 <= start and start + lookahead <= self.n_steps:  # the common case: a slice (copied, as below)
            return self.tip[:, start:start + lookahead].copy(), self.tail[:, start:start + lookahead].copy()
        idx = np.clip(np.arange(start, start + lookahead), 0, self.n_steps - 1)
        return self.tip[:, idx], self.tail[:, idx]


@dataclass(frozen=True)
class ArmPlan:
    """Nominal arm joint targets per control step: ``q`` is ``(n_hands, T, 7)``."""

    q: np.ndarray
    dt: float
