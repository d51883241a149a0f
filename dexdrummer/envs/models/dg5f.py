"""Tesollo DG-5F, right and left, built procedurally (robot_specs.md section 2).

20 hinge joints in the vendor's layout: the thumb with its swing, opposition
roll and two flexions; index, middle and ring with ab/adduction and three
flexions; the little finger with its palm fold, ab/flexion and two flexions.
Capsule phalanges (radius 10 mm), flat pads on the thumb and index tips (the
grasp probe found plain capsules let the thumb's proximal phalanx carry the
load), touch sensors on every fingertip.

Mount frame: +z from the wrist toward the fingertips, +x the palm normal (the
pads' side), +y toward the thumb and index finger. The left hand mirrors the
right in y: positions flip y, and hinge axes along x and z flip sign, so a
joint angle means the same motion on both hands.

Servos follow the grasp probe's recipe: position servos for the ab/adduction,
thumb swing and roll and little-finger fold (kp 30, kv 0.3, +-3 N m); flexion
servos start as a bounded squeeze (kp 20, kv 0.2, +-0.8 N m for thumb and index,
+-0.15 N m for the others) and are relocked stiffer once the grasp settles.
"""

from __future__ import annotations

import numpy as np
from dm_control import composer, mjcf

from dexdrummer.description.hand import HandModel
from dexdrummer.envs.models import contact
from dexdrummer.envs.models.dg5f_spec import (  # noqa: F401  (the hand's data, read through this module too)
    BACK_FINGERS, DG5F_MODEL, DG5F_NO_LITTLE_MODEL, FINGER_NAMES, FINGER_NUMBER, FINGERS, GRIP_LINKS, JOINT_NAMES,
    N_JOINTS, PALM_Z, PHALANX_RADIUS, RATED_TORQUE, STALL_TORQUE, STROKE_FINGERS, JointSpec, hand_model)

# Servo recipe (grasp_probe.md, round two).
POSE_KP, POSE_KV, POSE_FORCE = 30.0, 0.3, 3.0
FLEX_KP, FLEX_KV = 20.0, 0.2
FLEX_FORCE = {1: 0.8, 2: 0.8, 3: 0.15, 4: 0.15, 5: 0.15}
RELOCK_KP, RELOCK_FORCE_SCALE = 50.0, 1.5

_AXES = {"x": np.array([1.0, 0, 0]), "y": np.array([0, 1.0, 0]), "z": np.array([0, 0, 1.0])}
_MIRROR = np.array([1.0, -1.0, 1.0])


def _pad(finger: int) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Pad box (centre, half sizes) in the distal link's frame, 1 mm proud of the capsule."""
    if finger == 1:  # the thumb flexes about x from +y toward +z: its pad faces +z
        return (0.0, 0.022, PHALANX_RADIUS + 0.001 - 0.004), (0.011, 0.014, 0.004)
    return (PHALANX_RADIUS + 0.001 - 0.004, 0.0, 0.013), (0.004, 0.011, 0.014)


def _finger_number(finger: int | str) -> int:
    return FINGER_NUMBER[finger] if isinstance(finger, str) else int(finger)


class DG5F(composer.Entity):
    """A DG-5F hand. ``side`` is ``"right"`` or ``"left"`` (mirrored); ``model`` says which fingers
    it has (``DG5F_MODEL``: all five; a reduced model builds only its own)."""

    def _build(self, side: str = "right", name: str | None = None, model: HandModel = DG5F_MODEL):
        if side not in ("right", "left"):
            raise ValueError(f"side must be 'right' or 'left', not {side!r}")
        self.side = side
        self.model = model
        self._fingers = tuple(FINGER_NUMBER[f] for f in model.finger_names)
        m = _MIRROR if side == "left" else np.ones(3)
        axis_sign = np.array([-1.0, 1.0, -1.0]) if side == "left" else np.ones(3)
        self._mjcf_root = mjcf.RootElement(model=name or f"dg5f_{side}")
        self._mjcf_root.compiler.angle = "radian"
        root = self._mjcf_root
        root.default.joint.set_attributes(damping=0.05, armature=0.001)
        grey, dark = (0.55, 0.57, 0.6, 1), (0.18, 0.18, 0.2, 1)

        # The wrist-side bodies are the end-effector load the Panda's controller compensates; the fingers
        # carry their own weight, as the real hand's servos do.
        mount = root.worldbody.add("body", name="mount", gravcomp=1)
        mount.add("inertial", pos=(0, 0, 0.006), mass=0.05, diaginertia=(2e-5, 2e-5, 3e-5))
        mount.add("geom", name="mount_geom", type="cylinder", size=(0.031, 0.006), pos=(0, 0, 0.006),
                  rgba=dark, **contact.VISUAL)
        base = mount.add("body", name="base", pos=(0, 0, 0.004), gravcomp=1)
        base.add("inertial", pos=(0, 0, 0.035), mass=0.3529, diaginertia=(3e-4, 3e-4, 2e-4))
        base.add("geom", name="base_geom", type="cylinder", size=(0.035, 0.035), pos=(0, 0, 0.035),
                 rgba=dark, **contact.VISUAL)
        palm = base.add("body", name="palm", pos=(0, 0, PALM_Z - 0.004), gravcomp=1)
        palm.add("inertial", pos=(-0.005, 0, 0.03), mass=0.5578, diaginertia=(8e-4, 6e-4, 5e-4))
        palm.add("geom", name="palm_geom", type="box", size=(0.032, 0.041, 0.038),
                 pos=(-0.0045, 0.00175 * m[1], 0.03), rgba=grey, **contact.HAND, **contact.GRIP)
        self._palm = palm
        self._palm_site = palm.add("site", name="palm_centre", pos=(0.028, 0, 0.04), size=(0.005,), group=3)

        self._joints, self._actuators, self._tips, self._pads, self._touch = [], [], {}, {}, {}
        self._bodies = {}
        for f in self._fingers:
            parent = palm
            for k, spec in enumerate(FINGERS[f]):
                body = parent.add("body", name=f"link_{spec.name}", pos=tuple(np.asarray(spec.pos) * m))
                body.add("inertial", pos=tuple(np.asarray(spec.link_to) * m / 2), mass=spec.mass,
                         diaginertia=(1e-5, 1e-5, 1e-5))
                joint = body.add("joint", name=f"rj_dg_{spec.name}", type="hinge",
                                 axis=tuple(_AXES[spec.axis] * axis_sign), range=spec.range, limited=True)
                body.add("geom", name=f"geom_{spec.name}", type="capsule",
                         fromto=(0, 0, 0, *(np.asarray(spec.link_to) * m)), size=(PHALANX_RADIUS,),
                         rgba=grey if k < 3 else dark, **contact.HAND, **contact.GRIP)
                self._joints.append(joint)
                self._bodies[spec.name] = body
                if spec.kind == "flex":
                    kp, kv, force = FLEX_KP, FLEX_KV, FLEX_FORCE[f]
                else:
                    kp, kv, force = POSE_KP, POSE_KV, POSE_FORCE
                act = contact.add_position_servo(root, f"act_{spec.name}", joint, kp, kv, spec.range, force)
                self._actuators.append(act)
                parent = body
            tip = np.asarray(FINGERS[f][-1].link_to) * m
            self._tips[f] = parent.add("site", name=f"tip_{f}", pos=tuple(tip), size=(0.006,), group=3)
            if f in (1, 2):
                centre, half = _pad(f)
                self._pads[f] = parent.add("geom", name=f"pad_{f}", type="box", size=half,
                                           pos=tuple(np.asarray(centre) * m), rgba=(0.1, 0.1, 0.1, 1),
                                           **contact.HAND, **contact.GRIP)
            # Touch sensing over the distal link (the pad and the capsule's end).
            zone = parent.add("site", name=f"touch_{f}", type="capsule", group=4,
                              fromto=(0, 0, 0, *tuple(tip)), size=(PHALANX_RADIUS + 0.003,))
            self._touch[f] = root.sensor.add("touch", name=f"touch_{f}", site=zone)

    @property
    def mjcf_model(self):
        return self._mjcf_root

    @property
    def joints(self):
        return tuple(self._joints)

    @property
    def actuators(self):
        return tuple(self._actuators)

    @property
    def palm(self):
        return self._palm

    @property
    def palm_site(self):
        return self._palm_site

    def tip_site(self, finger: int | str):
        """The fingertip site of ``finger`` (1 thumb .. 5 little, or its name)."""
        return self._tips[_finger_number(finger)]

    def body(self, joint_name: str):
        """The link moved by ``rj_dg_<joint_name>``, e.g. ``body("2_3")`` (index middle phalanx)."""
        return self._bodies[joint_name]

    def link_geoms(self, finger: int | str) -> list:
        """The collision geoms on finger ``finger``'s links (1 thumb .. 5 little, or its name), its pad included."""
        return [g for spec in FINGERS[_finger_number(finger)] for g in self._bodies[spec.name].find_all("geom", immediate_children_only=True)]

    def soften_back_fingers(self, physics, timeconst: float) -> np.ndarray:
        """Gives the back fingers' links yielding contacts with the stick in ``physics`` (compiled
        from a model holding this hand; ``contact.soften_contacts``); their geom ids."""
        ids = np.array([physics.bind(g).element_id for f in self.model.back_fingers for g in self.link_geoms(f)])
        contact.soften_contacts(physics.model.ptr, ids, timeconst)
        return ids

    @property
    def touch_sensors(self):
        return tuple(self._touch[f] for f in sorted(self._touch))

    @property
    def pads(self):
        return dict(self._pads)
