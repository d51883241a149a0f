"""The stick grasp: its design, and the settle sequence that makes it hold.

The sequence is the grasp probe's (shared/reference/grasp_probe.md, round two):
hold the stick fixed with a stiff weld while the fingers close with a bounded
squeeze; release it; wait until it is still in the palm frame; take that pose as
the reference; relock the flexion servos stiffer with the settled squeeze kept.
It runs once per model, and every episode starts from the settled state.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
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
    flex_kp: float | tuple[float, ...] = 5.0  # N m/rad, one for all fingers or one per finger
    flex_kv: float = 0.01  # s: the flexion servos' damping over stiffness
    flex_force: float = 1.0
    # m: the hand-stick contacts' torsional friction (``contact.set_grip_contacts``). 0.01 (a
    # 1 cm patch) holds the two-point pinch of matched.yaml against turning about its axis, but
    # it also brakes the pivot a finger stroke needs; a fingertip pad's patch on a 14 mm stick
    # is a few millimetres across.
    pad_torsion: float = 0.01
    # m: their rolling friction. MuJoCo's elliptic cone holds every friction dimension of a contact
    # in one ellipse, each over its coefficient, so a few millimetres of rolling resistance spend
    # the cone on the stick's roll and leave less for the sliding that keeps it from creeping
    # through the grip: the five-finger grip's arm strokes crept 12.4 mm over 20 s at 0.005 and
    # 9.5 mm at 0 (bimanual 13.4 / 9.9 -> 8.3 / 8.2 mm), and a 60 s Groove funk segment held 0.80
    # -> 0.87. matched.yaml's two-point pinch keeps 0.005 against rolling out of it.
    pad_rolling: float = 0.005
    # s: the time constant of the middle, ring and little fingers' contacts with the stick
    # (``contact.soften_contacts``); None keeps the grip's stiffest (``contact.grip_solref``).
    back_timeconst: float | None = None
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


def load_grasp(name: str = "five_finger") -> GraspSpec:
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
    for key in ("pad_torsion", "pad_rolling"):
        length = data.get(key, 0.0)
        if not (isinstance(length, (int, float)) and 0.0 <= length <= 0.05):
            raise ConfigError(f"{path}: {key} is a length in metres, within [0, 0.05]")
    back = data.get("back_timeconst")
    if back is not None and not (isinstance(back, (int, float)) and BACK_TIMECONST_RANGE[0] <= back <= BACK_TIMECONST_RANGE[1]):
        raise ConfigError(f"{path}: back_timeconst is a contact time constant in seconds, within "
                          f"[{BACK_TIMECONST_RANGE[0]}, {BACK_TIMECONST_RANGE[1]}], or null")
    kp = data.get("flex_kp", 5.0)
    if isinstance(kp, list) and len(kp) != 5:
        raise ConfigError(f"{path}: flex_kp must be one stiffness or five (thumb, index, middle, ring, little)")
    unknown = sorted(set(data) - {f.name for f in fields(GraspSpec)})
    if unknown:
        raise ConfigError(f"{path}: unknown keys {unknown} (a grip file's keys are GraspSpec's fields)")
    try:
        return GraspSpec(squeeze=squeeze, hand_qpos=np.array([float(q[n]) for n in dg5f.JOINT_NAMES]),
                         fulcrum_in_palm=np.asarray(data.pop("fulcrum_in_palm"), float),
                         axis_in_palm=np.asarray(data.pop("axis_in_palm"), float), name=path.stem,
                         **{k: (tuple(float(x) for x in v) if isinstance(v, list) else None if v is None else float(v))
                            for k, v in data.items()})
    except (TypeError, ValueError, KeyError) as exc:  # a value of the wrong kind
        raise ConfigError(f"{path}: {exc}") from None


BACK_TIMECONST_RANGE = (0.002, 0.05)  # s: MuJoCo's floor at a 1 ms step; beyond 50 ms a finger sinks in
MAX_SQUEEZE_TORQUE = dg5f.RATED_TORQUE  # a held squeeze within the joints' rated torque
FLEX_MASK = np.array([j.kind == "flex" for f in sorted(dg5f.FINGERS) for j in dg5f.FINGERS[f]])
FINGER_OF_JOINT = np.array([f for f in sorted(dg5f.FINGERS) for _ in dg5f.FINGERS[f]])


def squeeze_torques(spec: GraspSpec) -> np.ndarray:
    """(20,) the set squeeze torque of each joint: the finger's on its flexions, 0 elsewhere."""
    per_finger = np.asarray(spec.squeeze_torque, float)
    return np.where(FLEX_MASK, per_finger[FINGER_OF_JOINT - 1], 0.0)


def flex_stiffness(spec: GraspSpec) -> np.ndarray:
    """(20,) the torque squeeze's flexion servo stiffness per joint (N m/rad)."""
    per_finger = np.broadcast_to(np.asarray(spec.flex_kp, float), (5,))
    return per_finger[FINGER_OF_JOINT - 1]


def set_torque_squeeze_servos(model, actuators: np.ndarray, spec: GraspSpec) -> None:
    """Gives the flexion servos of one hand (``actuators`` in JOINT_NAMES order) the torque
    squeeze's gains and force limit, in a MuJoCo model (``mjModel``)."""
    kp = flex_stiffness(spec)
    for k in np.flatnonzero(FLEX_MASK):
        a = actuators[k]
        model.actuator_gainprm[a, 0] = kp[k]
        model.actuator_biasprm[a, 1:3] = (-kp[k], -kp[k] * spec.flex_kv)
        model.actuator_forcerange[a] = (-spec.flex_force, spec.flex_force)


def torque_squeeze_targets(q: np.ndarray, spec: GraspSpec) -> np.ndarray:
    """(20,) servo targets that press each flexion joint at ``q`` with its set torque."""
    return np.asarray(q) + squeeze_torques(spec) / flex_stiffness(spec)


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


def closing_targets(spec: GraspSpec) -> np.ndarray:
    """(20,) the servo targets the fingers close with onto the welded stick."""
    if spec.squeeze == "torque":
        return torque_squeeze_targets(spec.hand_qpos, spec)
    return np.where(FLEX_MASK, spec.hand_qpos + spec.squeeze_rad, spec.hand_qpos)


def settled_targets(model, actuators: np.ndarray, q: np.ndarray, ctrl: np.ndarray, force: np.ndarray,
                    spec: GraspSpec) -> np.ndarray:
    """(20,) the servo targets the settled grasp holds, given one hand's joints ``q``, targets ``ctrl``
    and actuator forces ``force`` once the stick came to rest. A torque squeeze re-references each
    flexion target torque / kp past where its joint came to rest (the squeeze is the set torque, not
    what the closing happened to leave); a relock stiffens the flexion servos in ``model``
    (``mjModel``) with the settled torque kept."""
    if spec.squeeze == "torque":
        return np.where(FLEX_MASK, torque_squeeze_targets(q, spec), ctrl)
    kp = spec.relock_kp
    for a in actuators[FLEX_MASK]:
        model.actuator_gainprm[a, 0] = kp
        model.actuator_biasprm[a, 1] = -kp
        model.actuator_biasprm[a, 2] = -kp / 100.0  # kv: the closing servos' damping ratio kept
        model.actuator_forcerange[a] *= spec.relock_force_scale
    return np.where(FLEX_MASK, q + force / kp, ctrl)
