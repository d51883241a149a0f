"""Franka Emika Panda, built procedurally (robot_specs.md section 1).

The kinematic chain is the modified-DH chain of the FCI (body offsets as in
MuJoCo Menagerie), with the identified link masses and inertias, the Panda's
joint limits, and position servos with Menagerie's gains and force ranges.
Collision geometry is one capsule per link. ``PANDA_CHAIN`` is shared with the
CasADi kinematics, so the planner's model is this model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from dm_control import composer, mjcf

from dexdrummer.envs.models import contact

N_JOINTS = 7


@dataclass(frozen=True)
class LinkSpec:
    pos: tuple[float, float, float]
    quat: tuple[float, float, float, float]  # w x y z, of the body frame in its parent
    mass: float
    com: tuple[float, float, float]
    fullinertia: tuple[float, float, float, float, float, float]  # Ixx Iyy Izz Ixy Ixz Iyz


_S = float(np.sqrt(0.5))
_RX_M90 = (_S, -_S, 0.0, 0.0)  # alpha = -pi/2
_RX_P90 = (_S, _S, 0.0, 0.0)  # alpha = +pi/2
_I = (1.0, 0.0, 0.0, 0.0)

PANDA_CHAIN: tuple[LinkSpec, ...] = (
    LinkSpec((0, 0, 0.333), _I, 4.970684, (0.003875, 0.002081, -0.04762),
             (0.70337, 0.70661, 0.009117, -1.39e-4, 0.006772, 0.019169)),
    LinkSpec((0, 0, 0), _RX_M90, 0.646926, (-0.003141, -0.02872, 0.003495),
             (0.007962, 0.02811, 0.025995, -0.003925, 0.010254, 7.04e-4)),
    LinkSpec((0, -0.316, 0), _RX_P90, 3.228604, (0.027518, 0.039252, -0.066502),
             (0.037242, 0.036155, 0.01083, -0.004761, -0.011396, -0.012805)),
    LinkSpec((0.0825, 0, 0), _RX_P90, 3.587895, (-0.05317, 0.104419, 0.027454),
             (0.025853, 0.019552, 0.028323, 0.007796, -0.001332, 0.008641)),
    LinkSpec((-0.0825, 0.384, 0), _RX_M90, 1.225946, (-0.011953, 0.041065, -0.038437),
             (0.035549, 0.029474, 0.008627, -0.002117, -0.004037, 2.29e-4)),
    LinkSpec((0, 0, 0), _RX_P90, 1.666555, (0.060149, -0.014117, -0.010517),
             (0.001964, 0.004354, 0.005433, 1.09e-4, -0.001158, 3.41e-4)),
    LinkSpec((0.088, 0, 0), _RX_P90, 0.735522, (0.010517, -0.004252, 0.061597),
             (0.012516, 0.010027, 0.004815, -4.28e-4, -0.001196, -7.41e-4)),
)
FLANGE_OFFSET = (0.0, 0.0, 0.107)  # link8: the flange, where the hand mounts

Q_MIN = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
Q_MAX = np.array([2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
# MuJoCo has no joint velocity limits; these bound the planner's trajectories (the arm optimiser).
DQ_MAX = np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])
TAU_MAX = np.array([87.0, 87, 87, 87, 12, 12, 12])
KP = np.array([4500.0, 4500, 3500, 3500, 2000, 2000, 2000])
KV = np.array([450.0, 450, 350, 350, 200, 200, 200])
HOME = np.array([0.0, 0.0, 0.0, -1.57079, 0.0, 1.57079, -0.7853])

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
