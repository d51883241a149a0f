"""The planner's joint targets over plain arrays: the servo commands that follow an arm plan, the
planner's ``Nominal`` (arm strokes with the grasp held, or finger strokes with the arm still),
which ``dexdrummer play`` plays open loop and residual control and deployment correct, and the
planner's settings read from a composed config. What reads them off a settled stage (its arms'
frames, its settled grasp) is ``dexdrummer.envs.nominal``'s.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from dexdrummer.description.panda import SERVO_LAG_S

# planner.stroke: the arm strokes with the grasp held, or finger strokes with the arm still.
STROKES = ("arm", "fingers")
FINGER_LEAD_IN_S = 0.3  # finger strokes: the arm moves over this long to hold its stick above the piece


def servo_commands(q: np.ndarray, dt: float, lag_s: float | None = None) -> np.ndarray:
    """Joint commands ``(..., T, 7)`` under which servos with a first-order lag follow ``q``:
    ``u = q + lag * dq/dt``. The Panda's servos are overdamped (kv/kp = 0.1 s); without the lead
    the arm tracks a rounded, smaller, later stroke. (A one-sided difference, which drives a
    stroke's bottom sample through the head, hit harder but shook the stick in the hand.)"""
    lag = SERVO_LAG_S if lag_s is None else lag_s
    return q + lag * np.gradient(q, dt, axis=-2)


@dataclass(frozen=True)
class Nominal:
    """The planner's joint targets per control step, in radians: ``[k]`` is what the stage's
    ``k``-th step plays (``[0]`` the starting posture)."""

    arm: np.ndarray  # (T + 1, n_hands, 7) arm commands, the servo lead included
    hand: np.ndarray  # (T + 1, n_hands, n_hand_joints) finger targets: the settled grasp, or the finger strokes

    def at(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        k = min(k, len(self.arm) - 1)
        return self.arm[k], self.hand[k]


@dataclass(frozen=True)
class PlannerSettings:
    """What the planner's nominal is made of (``conf/planner``): the arm optimiser's costs (an
    ``ArmCosts``; None: its defaults) and, with ``planner.stroke=fingers``, the finger strokes'
    ``FingerStrokeParams`` (the arm still above the piece, the fingers striking)."""

    arm: Any = None
    fingers: Any = None

    @property
    def stroke(self) -> str:
        return "arm" if self.fingers is None else "fingers"


def arm_stroke_nominal(arm_plan, hand_targets: np.ndarray) -> Nominal:
    """An ``ArmPlan``'s servo commands with the grasp's finger targets ``hand_targets``
    ``(n_hands, n_hand_joints)`` held."""
    arm = np.moveaxis(servo_commands(arm_plan.q, arm_plan.dt), 0, 1)  # (T + 1, n_hands, 7)
    return Nominal(arm, np.repeat(hand_targets[None], len(arm), axis=0))


def finger_stroke_nominal(start: np.ndarray, top: np.ndarray, hand_targets: np.ndarray,
                          hit_times: Sequence[np.ndarray], dt: float, n_steps: int, params,
                          hand) -> Nominal:
    """Finger strokes alone (``planner.stroke=fingers``) over ``n_steps`` control steps of ``dt``:
    each arm moves from ``start`` ``(n_hands, 7)`` over ``FINGER_LEAD_IN_S`` to ``top`` (where it
    holds its stick above the piece its hand plays) and stays there; the fingers strike at each
    hand's ``hit_times`` (``planning.finger_stroke``, ``params``: its ``FingerStrokeParams``, ``hand``:
    the hand's ``FingerJoints``) around the grasp's finger targets ``hand_targets``."""
    from dexdrummer.planning.finger_stroke import score_profile, stroke_intervals, stroke_offsets

    t = np.arange(n_steps + 1) * dt
    fingers = np.repeat(hand_targets[None], n_steps + 1, axis=0)
    for h, times in enumerate(hit_times):
        if len(times) == 0:
            continue
        times = np.asarray(times)
        # The stroke's length read where the fingers are in it: ``lead_s`` ahead.
        intervals = stroke_intervals(t + params.lead_s, times, params.max_stroke_s)
        fingers[:, h] += stroke_offsets(lambda tt: score_profile(tt, times, params.max_stroke_s), t, params,
                                        intervals, hand)
    ramp = max(int(round(FINGER_LEAD_IN_S / dt)), 1)  # the lead-in brings the arm over the piece
    a = np.minimum(np.arange(n_steps + 1) / ramp, 1.0)[:, None, None]
    return Nominal(start[None] + a * (top - start)[None], fingers)


def planner_settings(cfg) -> PlannerSettings:
    """``PlannerSettings`` from a composed config's ``planner`` (a bad one is a ``ConfigError``)."""
    from dexdrummer.config import ConfigError

    planner = cfg.get("planner")
    stroke = planner.get("stroke", "arm") if planner is not None else "arm"
    if stroke not in STROKES:
        raise ConfigError(f"planner.stroke must be one of {STROKES}, not {stroke!r}")
    return PlannerSettings(arm_costs(cfg), finger_params(cfg) if stroke == "fingers" else None)


def finger_params(cfg):
    """``FingerStrokeParams`` from a composed config's ``planner.fingers``."""
    from dexdrummer.config import ConfigError
    from dexdrummer.planning.finger_stroke import params_from_config

    try:
        return params_from_config(cfg.planner.get("fingers"))
    except ValueError as exc:
        raise ConfigError(str(exc)) from None


def arm_costs(cfg):
    """The arm optimiser's ``ArmCosts`` from a composed config's ``planner.arm``."""
    from omegaconf import OmegaConf

    from dexdrummer.config import typed
    from dexdrummer.planning.arm import ArmCosts

    if cfg.get("planner") is None or cfg.planner.get("arm") is None:
        return ArmCosts()
    return typed(ArmCosts, OmegaConf.to_container(cfg.planner.arm, resolve=True), "planner.arm")
