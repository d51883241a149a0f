"""The stick grasp: its design, and the settle sequence that makes it hold.

The sequence is the grasp probe's (shared/reference/grasp_probe.md, round two):
hold the stick fixed with a stiff weld while the fingers close with a bounded
squeeze; release it; wait until it is still in the palm frame; take that pose as
the reference; relock the flexion servos stiffer with the settled squeeze kept.
It runs once per model, and every episode starts from the settled state.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dexdrummer.envs.models import dg5f

CONF_DIR = Path(__file__).resolve().parents[2] / "conf" / "grasps"  # not "grasp": that is the root shortcut grasp=reactive/fixed


@dataclass(frozen=True)
class GraspSpec:
    """A right-hand grasp; ``mirrored()`` gives the left hand's."""

    hand_qpos: np.ndarray  # (20,) in dg5f.JOINT_NAMES order
    fulcrum_in_palm: np.ndarray  # (3,)
    axis_in_palm: np.ndarray  # (3,) unit, butt to tip
    # How the fingers squeeze. "relock" (the grasp probe's recipe): close with flexion targets
    # ``squeeze_rad`` past the grasp under the hand's force limits, then relock the flexion servos
    # stiff (``relock_kp``) with whatever torque the closing left. "torque": a set torque per
    # finger (thumb, index, middle, ring, little; N m on each flexion joint) held by soft flexion
    # servos (``flex_kp``) whose targets sit torque / kp past the settled angles, so the stick
    # can pivot and the fingers follow it with nearly the same force.
    squeeze: str = "relock"
    squeeze_rad: float = 0.6
    relock_kp: float = 50.0
    relock_force_scale: float = 1.5
    squeeze_torque: tuple[float, ...] = (0.3, 0.3, 0.2, 0.2, 0.15)
    flex_kp: float = 5.0
    flex_kv: float = 0.05
    flex_force: float = 1.0
    close_s: float = 0.6
    settle_max_s: float = 1.5
    still_speed: float = 0.002
    still_angular: float = 0.05
    still_window_s: float = 0.1
    held_radius: float = 0.02
    name: str = "matched"

    def mirrored(self) -> "GraspSpec":
        flip = np.array([1.0, -1.0, 1.0])
        return GraspSpec(**{**self.__dict__, "fulcrum_in_palm": self.fulcrum_in_palm * flip,
                            "axis_in_palm": self.axis_in_palm * flip})

    def stick_rotation_in_palm(self) -> np.ndarray:
        """A rotation whose x axis is the stick axis (the stick is axisymmetric)."""
        x = self.axis_in_palm / np.linalg.norm(self.axis_in_palm)
        ref = np.array([0.0, 0.0, 1.0]) if abs(x[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        z = ref - (ref @ x) * x
        z /= np.linalg.norm(z)
        return np.stack([x, np.cross(z, x), z], axis=1)


def load_grasp(name: str = "matched") -> GraspSpec:
    import yaml

    from dexdrummer.config import ConfigError

    path = Path(name) if str(name).endswith((".yaml", ".yml")) else CONF_DIR / f"{name}.yaml"
    try:
        data = yaml.safe_load(path.read_text())
        q = data.pop("hand_qpos")
    except (OSError, yaml.YAMLError, AttributeError, KeyError):
        raise ConfigError(f"grasp {name!r}: no readable grasp file at {path} (with a hand_qpos table)") from None
    missing = [n for n in dg5f.JOINT_NAMES if n not in q]
    if missing:
        raise ConfigError(f"{path}: hand_qpos lacks joints {missing}")
    squeeze = data.pop("squeeze", "relock")
    if squeeze not in ("relock", "torque"):
        raise ConfigError(f"{path}: squeeze must be 'relock' or 'torque', not {squeeze!r}")
    torque = data.get("squeeze_torque")
    if torque is not None and (len(torque) != 5 or not all(0.0 < float(t) <= MAX_SQUEEZE_TORQUE for t in torque)):
        raise ConfigError(f"{path}: squeeze_torque must be five torques in (0, {MAX_SQUEEZE_TORQUE}] N m, the "
                          "DG-5F's rated torque (thumb, index, middle, ring, little)")
    if float(data.get("flex_force", 1.0)) > dg5f.STALL_TORQUE:
        raise ConfigError(f"{path}: flex_force above the DG-5F's stall torque ({dg5f.STALL_TORQUE} N m)")
    return GraspSpec(squeeze=squeeze, hand_qpos=np.array([float(q[n]) for n in dg5f.JOINT_NAMES]),
                     fulcrum_in_palm=np.asarray(data.pop("fulcrum_in_palm"), float),
                     axis_in_palm=np.asarray(data.pop("axis_in_palm"), float), name=path.stem,
                     **{k: (tuple(float(x) for x in v) if isinstance(v, list) else float(v))
                        for k, v in data.items()})


MAX_SQUEEZE_TORQUE = dg5f.RATED_TORQUE  # a held squeeze within the joints' rated torque
FLEX_MASK = np.array([j.kind == "flex" for f in sorted(dg5f.FINGERS) for j in dg5f.FINGERS[f]])
FINGER_OF_JOINT = np.array([f for f in sorted(dg5f.FINGERS) for _ in dg5f.FINGERS[f]])


def squeeze_torques(spec: GraspSpec) -> np.ndarray:
    """(20,) the set squeeze torque of each joint: the finger's on its flexions, 0 elsewhere."""
    per_finger = np.asarray(spec.squeeze_torque, float)
    return np.where(FLEX_MASK, per_finger[FINGER_OF_JOINT - 1], 0.0)


@dataclass
class SettledGrasp:
    """What settling left behind, per hand: the state every episode starts from."""

    qpos: np.ndarray
    qvel: np.ndarray
    ctrl: np.ndarray
    act: np.ndarray
    hand_targets: np.ndarray  # (n_hands, 20): the relocked servo targets (the fixed grasp)
    fulcrum_in_palm: np.ndarray  # (n_hands, 3): the reference for drift and "held"
    tip_in_palm: np.ndarray  # (n_hands, 3)
    settle_s: float
    settle_move_m: np.ndarray = field(default_factory=lambda: np.zeros(1))


def quat_from_matrix(R: np.ndarray) -> np.ndarray:
    import mujoco

    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.asarray(R, dtype=np.float64).reshape(9))
    return q
