"""The planner's action functions for a task: the arm plan that carries each settled stick along
the stick plan, the servo commands that follow it, and the planner's ``Nominal`` joint targets
(arm strokes, or finger strokes with the arm still), which ``dexdrummer play`` plays open loop and
residual control and deployment correct; with the planner's settings read from a composed config.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

# planner.stroke: the arm strokes with the grasp held, or finger strokes with the arm still.
STROKES = ("arm", "fingers")


def _pose(pos, mat) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = np.asarray(mat).reshape(3, 3)
    T[:3, 3] = pos
    return T


def arm_frames(task, physics, hand: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For one arm at the episode's start: its base pose, the stick's pose in its flange frame
    (the settled grasp) and its joint angles."""
    d = physics.data.ptr
    arm = task.arms[hand]
    base_id = physics.bind(arm.mjcf_model.find("body", "link0")).element_id
    flange = physics.bind(arm.flange).element_id
    stick = task._stick_body[hand]
    grasp = np.linalg.inv(_pose(d.site_xpos[flange], d.site_xmat[flange])) @ _pose(d.xpos[stick], d.xmat[stick])
    return _pose(d.xpos[base_id], d.xmat[base_id]), grasp, d.qpos[task._arm_joint_qadr[hand]].copy()


def arm_plan_for(task, physics, costs=None):
    """The ``ArmPlan`` that carries each settled stick along the task's stick plan (``costs``: an
    ``ArmCosts``, by default ``conf/planner``'s defaults)."""
    from dexdrummer.envs.models.drumstick import BUTT_X, TIP_X
    from dexdrummer.planning.arm import ArmCosts, plan_arm
    from dexdrummer.planning.types import ArmPlan

    costs = costs or ArmCosts()

    q = []
    for h in range(task.n_hands):
        base, grasp, q0 = arm_frames(task, physics, h)
        q.append(plan_arm(task.plan, h, base, grasp, np.array([TIP_X, 0, 0]), np.array([BUTT_X, 0, 0]), q0,
                          costs))
    return ArmPlan(np.stack(q), task.plan.dt)


def servo_commands(q: np.ndarray, dt: float, lag_s: float | None = None) -> np.ndarray:
    """Joint commands ``(..., T, 7)`` under which servos with a first-order lag follow ``q``:
    ``u = q + lag * dq/dt``. The Panda's servos are overdamped (kv/kp = 0.1 s); without the lead
    the arm tracks a rounded, smaller, later stroke. (A one-sided difference, which drives a
    stroke's bottom sample through the head, hit harder but shook the stick in the hand.)"""
    from dexdrummer.envs.scripted import SERVO_LAG_S

    lag = SERVO_LAG_S if lag_s is None else lag_s
    return q + lag * np.gradient(q, dt, axis=-2)


def open_loop(task, arm_plan):
    """The action function of the planner alone: the plan's arm commands, the grasp held."""
    return nominal_loop(task, arm_nominal(task, arm_plan))


@dataclass(frozen=True)
class Nominal:
    """The planner's joint targets per control step, in radians: ``[k]`` is what the stage's
    ``k``-th step plays (``[0]`` the starting posture)."""

    arm: np.ndarray  # (T + 1, n_hands, 7) arm commands, the servo lead included
    hand: np.ndarray  # (T + 1, n_hands, 20) finger targets: the settled grasp, or the finger strokes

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


def nominal_for(task, physics, planner: PlannerSettings | None = None) -> Nominal:
    """The planner's ``Nominal`` for a settled task: the arm plan and the grasp held
    (``planner.stroke=arm``), or the finger strokes (``planner.stroke=fingers``)."""
    planner = planner or PlannerSettings()
    if planner.fingers is not None:
        return finger_nominal(task, physics, planner.fingers)
    return arm_nominal(task, arm_plan_for(task, physics, planner.arm))


def arm_nominal(task, arm_plan) -> Nominal:
    """An ``ArmPlan``'s servo commands with the settled grasp held."""
    arm = np.moveaxis(servo_commands(arm_plan.q, arm_plan.dt), 0, 1)  # (T + 1, n_hands, 7)
    return Nominal(arm, np.repeat(task.settled.hand_targets[None], len(arm), axis=0))


def finger_nominal(task, physics, params) -> Nominal:
    """Finger strokes alone (``planner.stroke=fingers``): each arm moves over 0.3 s to hold its
    stick's settled tip ``params.lift`` above the one piece its hand plays and stays there; the
    fingers strike at the hand's hit times (``planning.finger_stroke``) around the settled grasp."""
    from dexdrummer.config import ConfigError
    from dexdrummer.envs.scripted import plan_stroke
    from dexdrummer.envs.task import HAND_NAMES
    from dexdrummer.planning.finger_stroke import score_profile, stroke_intervals, stroke_offsets

    if task.cfg.grasp_mode != "reactive":
        raise ConfigError("planner.stroke=fingers needs the reactive grasp (grasp=reactive)")
    hand_of = np.asarray(task.hands_of_hits.hand_of_hit)
    dt, n = task.cfg.control_timestep, task.n_steps
    t = np.arange(n + 1) * dt
    start = task.settled.qpos[task._arm_joint_qadr]
    top = start.copy()
    hand = np.repeat(task.settled.hand_targets[None], n + 1, axis=0)
    for h in range(task.n_hands):
        mine = [hit for hit, owner in zip(task.score.hits, hand_of) if owner == h]
        pieces = sorted({hit.piece for hit in mine})
        if len(pieces) > 1:
            raise ConfigError(f"planner.stroke=fingers plays one piece per hand; the {HAND_NAMES[h]} hand "
                              f"has {', '.join(pieces)}")
        if not pieces:
            continue
        top[h] = plan_stroke(task, physics, h, pieces[0], lift=params.lift, press=0.0,
                             head_pitch_deg=params.head_pitch_deg).q_top
        times = np.array([hit.time_s for hit in mine])
        # The stroke's length read where the fingers are in it: ``lead_s`` ahead.
        intervals = stroke_intervals(t + params.lead_s, times, params.max_stroke_s)
        hand[:, h] += stroke_offsets(lambda tt: score_profile(tt, times, params.max_stroke_s), t, params, intervals)
    ramp = max(int(round(0.3 / dt)), 1)  # the lead-in brings the arm over the piece
    a = np.minimum(np.arange(n + 1) / ramp, 1.0)[:, None, None]
    return Nominal(start[None] + a * (top - start)[None], hand)


def nominal_loop(task, nominal: Nominal):
    """The action function that plays a ``Nominal`` open loop (what ``dexdrummer play`` does), its
    actions within the stage's [-1, 1] (a squeeze's target may lie past a joint's range)."""
    import torch

    hold = task.hold_action().reshape(task.n_hands, -1)

    def act(td, k: int):
        arm, hand = nominal.at(k)
        action = hold.copy()
        action[:, :7] = task.normalise_arm(arm)
        if action.shape[1] > 7:  # the reactive grasp's finger targets
            action[:, 7:] = task.normalise_hand(hand)
        td["action"] = torch.as_tensor(np.clip(action, -1.0, 1.0).reshape(-1), dtype=torch.float32)
        return td

    return act


def finger_loop(task, physics, params):
    """The action function of finger strokes alone (``planner.stroke=fingers``, ``finger_nominal``)."""
    return nominal_loop(task, finger_nominal(task, physics, params))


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
