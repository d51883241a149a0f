"""A robot hand as plain data: its joints, fingers, grip links, torques and finger-stroke layout.

``HandModel`` is what everything above the MJCF entity knows of a hand: the stage (joints,
actions, observations, grip sensing, settling), the grip files (``envs.grasp``), the finger
strokes of the planner (``FingerJoints``), training and deployment. Each hand's model is defined
beside its MJCF entity (``envs.models``) and found by name in
``envs.models.hands``; nothing else names a particular hand. No MuJoCo here: the planner reads it.

Fingers are named anatomically (``FINGERS``: thumb, index, middle, ring, little); a hand has some
of them, in that order. The grip files' per-finger lists (squeeze torques, servo stiffness) and the
finger strokes' offsets are in those names too, so a hand with fewer fingers takes its own.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Mapping

FINGERS: tuple[str, ...] = ("thumb", "index", "middle", "ring", "little")
"""The fingers a hand may have, in the order of every per-finger list (grip files, strokes)."""


@dataclass(frozen=True)
class FingerJoints:
    """Where a hand's fingers sit in its joint order (the hand model's joint names): plain data
    the caller passes, so the strokes need no hand model."""

    flexion: Mapping[str, tuple[int, ...]]  # each finger's flexion joints, proximal first
    finger_of_joint: tuple[int, ...]  # each joint's finger, an index into ``FINGERS``

    @property
    def n_joints(self) -> int:
        return len(self.finger_of_joint)

    def check(self, params) -> None:
        """A ValueError unless ``params`` (``planning.finger_stroke.FingerStrokeParams``, and its fast
        form) gives offsets only to fingers of this hand, each one offset or one per flexion joint.
        A finger the hand lacks may be named with offsets of 0 (they ask nothing of it): the default
        stroke names all five fingers."""
        import numpy as np

        forms = [("", params)] + ([("fast.", params.fast_form())] if params.fast else [])
        for prefix, form in forms:
            for side in ("strike", "top"):
                for finger, rad in dict(getattr(form, side)).items():
                    n = len(self.flexion.get(finger, ()))
                    offsets = np.atleast_1d(np.asarray(rad, dtype=np.float64))
                    if n == 0:
                        if np.any(offsets != 0.0):
                            raise ValueError(f"finger stroke {prefix}{side}: this hand has no {finger} finger "
                                             f"(it has {', '.join(self.flexion)})")
                        continue
                    if offsets.size not in (1, n):
                        raise ValueError(f"finger stroke {prefix}{side}.{finger}: one offset or one per flexion "
                                         f"joint ({n}), not {rad}")


@dataclass(frozen=True)
class HandModel:
    """One hand's data (see the module docstring). Joint names are the hand's own (its entity
    names its MJCF joints and actuators after them); lists are in its actuated joint order."""

    name: str  # the registry's name (``task.hand``)
    title: str  # for people: the hand's product name
    joint_names: tuple[str, ...]  # actuated order: the order of actions, observations and grip files
    finger_names: tuple[str, ...]  # a subsequence of ``FINGERS``
    finger_of_joint: tuple[int, ...]  # per joint, an index into ``finger_names``
    flex_mask: tuple[bool, ...]  # per joint: a flexion that squeezes the stick (else a positioning joint)
    # The grip: which fingers pinch the stick at the fulcrum (their touch is what "held" asks for)
    # and which close round the butt; the links whose contact with the stick is sensed (joint names:
    # the link each joint moves), grouped by finger, in finger order.
    pinch_fingers: tuple[str, str]
    back_fingers: tuple[str, ...]
    grip_links: tuple[str, ...]
    rated_torque: float  # N m a joint holds continuously (a held squeeze stays within it)
    stall_torque: float  # N m, its peak (a servo's force limit stays within it)
    default_grip: str  # conf/grasps/: the grip file the hand holds the stick with by default

    def __post_init__(self):
        n = len(self.joint_names)
        if len(self.finger_of_joint) != n or len(self.flex_mask) != n:
            raise ValueError(f"hand {self.name}: finger_of_joint and flex_mask need one entry per joint ({n})")
        if list(self.finger_names) != [f for f in FINGERS if f in self.finger_names]:
            raise ValueError(f"hand {self.name}: fingers {self.finger_names} are not in the order of {FINGERS}")
        if sorted(set(self.finger_of_joint)) != list(range(len(self.finger_names))):
            raise ValueError(f"hand {self.name}: every finger needs joints, and every joint a finger")
        unknown = set(self.pinch_fingers) | set(self.back_fingers)
        if unknown - set(self.finger_names) or set(self.grip_links) - set(self.joint_names):
            raise ValueError(f"hand {self.name}: pinch, back fingers and grip links must be its own")
        fingers = [self.finger_of(link) for link in self.grip_links]
        if fingers != sorted(fingers) or set(fingers) != set(range(len(self.finger_names))):
            raise ValueError(f"hand {self.name}: grip links must cover every finger, grouped in finger order")

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    @property
    def n_fingers(self) -> int:
        return len(self.finger_names)

    def finger_of(self, joint_name: str) -> int:
        """The finger (an index into ``finger_names``) that joint ``joint_name`` belongs to."""
        return self.finger_of_joint[self.joint_names.index(joint_name)]

    @cached_property  # read at every PD update (the grip's contact flags reduce onto fingers)
    def grip_finger_starts(self) -> tuple[int, ...]:
        """Where each finger's links start in ``grip_links`` (per-link flags reduce onto fingers)."""
        fingers = [self.finger_of(link) for link in self.grip_links]
        return tuple(fingers.index(f) for f in range(self.n_fingers))

    @cached_property  # read every control step
    def pinch_index(self) -> tuple[int, int]:
        """The pinch fingers as indices into ``finger_names``."""
        return tuple(self.finger_names.index(f) for f in self.pinch_fingers)

    @property
    def stroke_fingers(self) -> FingerJoints:
        """What the finger strokes need: each finger's flexion joints and each joint's finger (in ``FINGERS``)."""
        return FingerJoints(
            flexion={f: tuple(j for j in range(self.n_joints) if self.finger_of_joint[j] == k and self.flex_mask[j])
                     for k, f in enumerate(self.finger_names)},
            finger_of_joint=tuple(FINGERS.index(self.finger_names[k]) for k in self.finger_of_joint))

    def per_finger(self, values, what: str, fingers: tuple[str, ...] = FINGERS) -> tuple[float, ...]:
        """This hand's entries of a per-finger list given for ``fingers`` (a grip file's, for all
        five); a ValueError naming ``what`` if it lacks one of the hand's fingers."""
        values = tuple(values)
        if len(values) != len(fingers):
            raise ValueError(f"{what}: {len(values)} values for {len(fingers)} fingers ({', '.join(fingers)})")
        missing = [f for f in self.finger_names if f not in fingers]
        if missing:
            raise ValueError(f"{what}: no values for the fingers {missing} of the {self.title}")
        return tuple(values[fingers.index(f)] for f in self.finger_names)
