"""The planner on a settled stage: what it reads of the simulation (each arm's base and joint
angles, the settled grasp, the hits each hand plays) handed to the planner as plain arrays
(``planning.arm``, ``planning.actions``), and the action function that plays the planner's
``Nominal`` open loop (what ``dexdrummer play`` does)."""

from __future__ import annotations

import numpy as np

from dexdrummer.description.drumstick import BUTT_X, TIP_X
from dexdrummer.planning.actions import (Nominal, PlannerSettings, arm_stroke_nominal, finger_stroke_nominal,
                                         servo_commands)

__all__ = ["Nominal", "PlannerSettings", "arm_frames", "arm_plan_for", "arm_nominal", "check_finger_score",
           "finger_nominal", "finger_loop", "nominal_for", "nominal_loop", "open_loop", "servo_commands"]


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
    stick = task.stick_body[hand]
    grasp = np.linalg.inv(_pose(d.site_xpos[flange], d.site_xmat[flange])) @ _pose(d.xpos[stick], d.xmat[stick])
    return _pose(d.xpos[base_id], d.xmat[base_id]), grasp, d.qpos[task.arm_joint_qadr[hand]].copy()


def arm_plan_for(task, physics, costs=None):
    """The ``ArmPlan`` that carries each settled stick along the task's stick plan (``costs``: an
    ``ArmCosts``, by default ``conf/planner``'s defaults)."""
    from dexdrummer.planning.arm import ArmCosts, plan_arm
    from dexdrummer.planning.types import ArmPlan

    costs = costs or ArmCosts()

    q = []
    for h in range(task.n_hands):
        base, grasp, q0 = arm_frames(task, physics, h)
        q.append(plan_arm(task.plan, h, base, grasp, np.array([TIP_X, 0, 0]), np.array([BUTT_X, 0, 0]), q0,
                          costs))
    return ArmPlan(np.stack(q), task.plan.dt)


def open_loop(task, arm_plan):
    """The action function of the planner alone: the plan's arm commands, the grasp held."""
    return nominal_loop(task, arm_nominal(task, arm_plan))


def nominal_for(task, physics, planner: PlannerSettings | None = None) -> Nominal:
    """The planner's ``Nominal`` for a settled task: the arm plan and the grasp held
    (``planner.stroke=arm``), or the finger strokes (``planner.stroke=fingers``)."""
    planner = planner or PlannerSettings()
    if planner.fingers is not None:
        return finger_nominal(task, physics, planner.fingers)
    return arm_nominal(task, arm_plan_for(task, physics, planner.arm))


def arm_nominal(task, arm_plan) -> Nominal:
    """An ``ArmPlan``'s servo commands with the settled grasp held."""
    return arm_stroke_nominal(arm_plan, task.settled.hand_targets)


def check_finger_score(task_cfg, score) -> None:
    """What finger strokes cannot play, refused before the stage is built (``planner.stroke=fingers``;
    ``score``: the episode's, ``envs.episode_score.build_score``). Their profiles were found for an arm
    held still over one drum, and they play only such a score: one piece, a drum. Measured (issue 37),
    F1 and stick held: the snare alone (exercise_120) 1.0 / 1.0 on the single drum, the pad and cymbal
    and the full kit; the high or the floor tom alone on the full kit 1.0 / 1.0; the hi-hat alone 0.0 /
    0.52 on the full kit and 0.84 / 0.99 on the pad and cymbal; rock_easy on the full kit (snare and
    hi-hat, one hand each) 0.15 / 0.50, the hi-hat's stick dropped, and not a word said."""
    from dexdrummer.config import ConfigError

    if task_cfg.stroke != "fingers":
        return
    if task_cfg.grasp_mode != "reactive":
        raise ConfigError("planner.stroke=fingers needs the reactive grasp (grasp=reactive)")
    _check_one_drum(task_cfg, score)


def _check_one_drum(task_cfg, score) -> None:
    from dexdrummer.config import ConfigError
    from dexdrummer.kit import load_kit_layout

    pieces = [piece for piece, n in score.hits_per_piece().items() if n]
    what = f"{len(pieces)} pieces ({', '.join(pieces)})" if len(pieces) > 1 else None
    if len(pieces) == 1 and load_kit_layout(task_cfg.kit).pieces[pieces[0]].kind != "drum":
        what = f"the {pieces[0]}, a {load_kit_layout(task_cfg.kit).pieces[pieces[0]].kind}"
    if what:
        raise ConfigError(f"planner.stroke=fingers strokes with the arm still over one drum; {score.name} on task "
                          f"{task_cfg.name} plays {what}: use planner.stroke=arm")


def finger_nominal(task, physics, params) -> Nominal:
    """Finger strokes alone (``planner.stroke=fingers``): each arm moves over 0.3 s to hold its
    stick's settled tip ``params.lift`` above the one piece its hand plays and stays there; the
    fingers strike at the hand's hit times (``planning.finger_stroke``) around the settled grasp."""
    from dexdrummer.config import ConfigError
    from dexdrummer.envs.scripted import plan_stroke
    from dexdrummer.envs.task import HAND_NAMES

    if task.cfg.grasp_mode != "reactive":
        raise ConfigError("planner.stroke=fingers needs the reactive grasp (grasp=reactive)")
    _check_one_drum(task.cfg, task.score)
    fingers = task.hand_model.stroke_fingers  # where the hand's fingers sit in its joint order
    try:  # the offsets this hand's fingers can take
        fingers.check(params)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    hand_of = np.asarray(task.hands_of_hits.hand_of_hit)
    start = task.settled.qpos[task.arm_joint_qadr]
    top = start.copy()
    hit_times = []
    for h in range(task.n_hands):
        mine = [hit for hit, owner in zip(task.score.hits, hand_of) if owner == h]
        pieces = sorted({hit.piece for hit in mine})
        if len(pieces) > 1:
            raise ConfigError(f"planner.stroke=fingers plays one piece per hand; the {HAND_NAMES[h]} hand "
                              f"has {', '.join(pieces)}")
        hit_times.append(np.array([hit.time_s for hit in mine]))
        if pieces:
            top[h] = plan_stroke(task, physics, h, pieces[0], lift=params.lift, press=0.0,
                                 head_pitch_deg=params.head_pitch_deg).q_top
    return finger_stroke_nominal(start, top, task.settled.hand_targets, hit_times, task.cfg.control_timestep,
                                 task.n_steps, params, fingers)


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
