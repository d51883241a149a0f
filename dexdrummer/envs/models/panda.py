"""Franka Emika Panda, built procedurally (robot_specs.md section 1).

The kinematic chain is the modified-DH chain of the FCI (body offsets as in
MuJoCo Menagerie), with the identified link masses and inertias, the Panda's
joint limits, and position servos with Menagerie's gains and force ranges.
Collision geometry is one capsule per link. The chain, limits and gains are
``dexdrummer.description.panda``'s, shared with the CasADi kinematics, so the
planner's model is this model.
"""

from __future__ import annotations

import numpy as np
from dm_control import composer, mjcf

from dexdrummer.description.panda import (DQ_MAX, FLANGE_OFFSET, HOME, KP, KV, N_JOINTS, PANDA_CHAIN,  # noqa: F401
                                          Q_MAX, Q_MIN, TAU_MAX, LinkSpec)
from dexdrummer.envs.models import contact

# Collision capsules: (from, to, radius) in each link's frame, following the links' shells.
_CAPSULES = (
    ((0, 0, -0.19), (0, 0, -0.02), 0.06),
    ((0, 0, -0.04), (0, -0.25, 0), 0.06),
    ((0, 0, -0.14), (0.08, 0, 0), 0.055),
    ((0, 0, 0), (-0.08, 0.09, 0), 0.055),
    ((0, 0.05, -0.23), (0, 0.07, -0.04), 0.05),
    ((0, 0, -0.02), (0.088, 0, 0), 0.045),
    ((0, 0, 0.02), (0, 0, 0.09), 0.045),
)
_COLOURS = ((0.95, 0.95, 0.95, 1), (0.95, 0.95, 0.95, 1), (0.95, 0.95, 0.95, 1), (0.95, 0.95, 0.95, 1),
            (0.95, 0.95, 0.95, 1), (0.25, 0.25, 0.27, 1), (0.95, 0.95, 0.95, 1))


class Panda(composer.Entity):
    """A Panda arm; ``flange`` is the attachment site for the hand."""

    def _build(self, name: str = "panda"):
        self._mjcf_root = mjcf.RootElement(model=name)
        self._mjcf_root.compiler.angle = "radian"
        root = self._mjcf_root
        root.default.joint.set_attributes(armature=0.1, damping=1.0)
        base = root.worldbody.add("body", name="link0")
        base.add("inertial", pos=(-0.041018, -0.00014, 0.049974), mass=0.629769,
                 fullinertia=(0.00315, 0.00388, 0.004285, 8.29e-7, 0.00015, 8.23e-6))
        base.add("geom", name="link0_geom", type="cylinder", size=(0.07, 0.07), pos=(0, 0, 0.07),
                 rgba=(0.95, 0.95, 0.95, 1), **contact.ARM)
        parent = base
        self._joints = []
        self._actuators = []
        for i, (link, (p0, p1, r), rgba) in enumerate(zip(PANDA_CHAIN, _CAPSULES, _COLOURS), start=1):
            # gravcomp: Franka's joint controller cancels the links' weight from its dynamic model, so a
            # joint target is reached without sag (measured without: 5-7 mrad on joints 2 and 4).
            body = parent.add("body", name=f"link{i}", pos=link.pos, quat=link.quat, gravcomp=1)
            body.add("inertial", pos=link.com, mass=link.mass, fullinertia=link.fullinertia)
            joint = body.add("joint", name=f"joint{i}", type="hinge", axis=(0, 0, 1),
                             range=(Q_MIN[i - 1], Q_MAX[i - 1]), limited=True)
            body.add("geom", name=f"link{i}_geom", type="capsule", fromto=(*p0, *p1), size=(r,),
                     rgba=rgba, **contact.ARM)
            self._joints.append(joint)
            self._actuators.append(contact.add_position_servo(
                root, f"actuator{i}", joint, KP[i - 1], KV[i - 1], (Q_MIN[i - 1], Q_MAX[i - 1]), TAU_MAX[i - 1]))
            parent = body
        self._flange = parent.add("site", name="flange", pos=FLANGE_OFFSET, size=(0.01,), group=3)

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
    def flange(self):
        return self._flange
