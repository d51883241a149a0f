"""The Franka Emika Panda's kinematics, limits and servo gains (robot_specs.md section 1), as data.

The kinematic chain is the modified-DH chain of the FCI (body offsets as in MuJoCo Menagerie),
with the identified link masses and inertias, the Panda's joint limits, and Menagerie's servo gains
and force ranges. ``envs.models.panda`` builds the MJCF model from these and the CasADi kinematics
(``planning.kinematics``) composes the same ``PANDA_CHAIN``, so the planner's model is this model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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
SERVO_LAG_S = float(np.median(KV / KP))  # 0.1 s: the first-order lag of the arm servos (kv / kp)
