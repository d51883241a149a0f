"""The stick grasp: its design, and the settle sequence that makes it hold.

The sequence is the grasp probe's (shared/reference/grasp_probe.md, round two):
hold the stick fixed with a stiff weld while the fingers close with a bounded
squeeze; release it; wait until it is still in the palm frame; take that pose as
the reference; relock the flexion servos stiffer with the settled squeeze kept.
It runs once per model, and every episode starts from the settled state.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import numpy as np

from dexdrummer.description.hand import FINGERS, HandModel
from dexdrummer.envs.models.hands import default_hand_model, hand_model
from dexdrummer.paths import conf_path
from dexdrummer.planning.actions import STROKES

CONF_DIR = conf_path("grasps")  # not "grasp": that is the root shortcut grasp=reactive/fixed


@dataclass(frozen=True)
class GraspSpec:
    """A right-hand grasp; ``mirrored()`` gives the left hand's. Its joints and per-finger tuples are
    in the order of its hand's ``HandModel`` (``hand``; None: the default hand)."""

    hand_qpos: np.ndarray  # (n_joints,) in the hand model's joint order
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
    # The squeeze, servo gains and back-finger contacts the hand takes for finger strokes (the grip
    # file's ``finger_stroke`` block: (key, value) pairs of ``FINGER_STROKE_KEYS``), where they
    # differ from the arm strokes'. The hand's driver sets gains at run time, as a drummer holds
    # the butt firmly for arm strokes and lets the back fingers follow the stick for finger strokes.
    # A rubber pad is stiffer pressed hard than touched lightly, and MuJoCo's contacts are linear,
    # so each stroke takes the stiffness of its load: the back fingers' contacts yield where they
    # ride the shaft (in arm strokes, held firm, yielding contacts let the stick bounce: scripted
    # strokes hit twice). The grip's joints and stick pose do not change.
    finger_stroke: tuple = ()
    close_s: float = 0.6
    settle_max_s: float = 1.5
    still_speed: float = 0.002
    still_angular: float = 0.05
    still_window_s: float = 0.1
    held_radius: float = 0.02
    name: str = "matched"
    hand: HandModel | None = None

    @property
    def hand_model(self) -> HandModel:
        """The hand this grasp is for."""
        return self.hand if self.hand is not None else default_hand_model()

    def mirrored(self) -> "GraspSpec":
        flip = np.array([1.0, -1.0, 1.0])
        return GraspSpec(**{**self.__dict__, "fulcrum_in_palm": self.fulcrum_in_palm * flip,
                            "axis_in_palm": self.axis_in_palm * flip})

    def for_stroke(self, stroke: str) -> "GraspSpec":
        """The grasp as the hand holds it for ``stroke`` ("arm" or "fingers")."""
        if stroke not in STROKES:
            raise ValueError(f"stroke must be one of {STROKES}, not {stroke!r}")
        if stroke == "fingers" and self.finger_stroke:
            return replace(self, finger_stroke=(), **dict(self.finger_stroke))
        return self

    def stick_rotation_in_palm(self) -> np.ndarray:
        """A rotation whose x axis is the stick axis (the stick is axisymmetric)."""
        x = self.axis_in_palm / np.linalg.norm(self.axis_in_palm)
        ref = np.array([0.0, 0.0, 1.0]) if abs(x[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        z = ref - (ref @ x) * x
        z /= np.linalg.norm(z)
        return np.stack([x, np.cross(z, x), z], axis=1)


def load_grasp(name: str = "five_finger", hand: HandModel | str | None = None) -> GraspSpec:
    """The grip file ``name`` (conf/grasps/NAME.yaml, or a path) for ``hand`` (a ``HandModel``, a
    hand's name, or None: the default hand). Its ``hand_qpos`` must name every joint of the hand
    (a hand without some of the file's joints ignores them); its per-finger lists give one value per
    finger of ``FINGERS`` (thumb .. little), of which the hand takes its own fingers'."""
    import yaml

    from dexdrummer.config import ConfigError

    path = Path(name) if str(name).endswith((".yaml", ".yml")) else CONF_DIR / f"{name}.yaml"
    try:
        data = yaml.safe_load(path.read_text())
        q = data.pop("hand_qpos")
    except (OSError, yaml.YAMLError, AttributeError, KeyError):
        raise ConfigError(f"grasp {name!r}: no readable grasp file at {path} (with a hand_qpos table)") from None
    hand = hand_model(hand) if isinstance(hand, str) else hand or default_hand_model()
    missing = [n for n in hand.joint_names if n not in q]
    if missing:
        raise ConfigError(f"{path}: hand_qpos lacks joints {missing}")
    squeeze = data.pop("squeeze", "relock")
    if squeeze not in ("relock", "torque"):
        raise ConfigError(f"{path}: squeeze must be 'relock' or 'torque', not {squeeze!r}")
    _check_servo_settings(path, data, "", hand)
    for key in ("pad_torsion", "pad_rolling"):
        length = data.get(key, 0.0)
        if not (isinstance(length, (int, float)) and 0.0 <= length <= 0.05):
            raise ConfigError(f"{path}: {key} is a length in metres, within [0, 0.05]")
    block = data.pop("finger_stroke", None) or {}
    if not isinstance(block, dict) or set(block) - set(FINGER_STROKE_KEYS):
        raise ConfigError(f"{path}: finger_stroke is a table of the finger strokes' own {', '.join(FINGER_STROKE_KEYS)}")
    _check_servo_settings(path, block, "finger_stroke.", hand)
    for table in (data, block):  # the hand's own fingers' entries of the per-finger lists
        for key in PER_FINGER_KEYS:
            if isinstance(table.get(key), list):
                try:
                    table[key] = list(hand.per_finger(table[key], f"{path}: {key}"))
                except ValueError as exc:
                    raise ConfigError(str(exc)) from None
    unknown = sorted(set(data) - ({f.name for f in fields(GraspSpec)} - {"hand"}))
    if unknown:
        raise ConfigError(f"{path}: unknown keys {unknown} (a grip file's keys are GraspSpec's fields)")
    try:
        return GraspSpec(squeeze=squeeze, hand_qpos=np.array([float(q[n]) for n in hand.joint_names]), hand=hand,
                         fulcrum_in_palm=np.asarray(data.pop("fulcrum_in_palm"), float),
                         axis_in_palm=np.asarray(data.pop("axis_in_palm"), float), name=path.stem,
                         finger_stroke=tuple((k, _grip_value(v)) for k, v in block.items()),
                         **{k: _grip_value(v) for k, v in data.items()})
    except (TypeError, ValueError, KeyError) as exc:  # a value of the wrong kind
        raise ConfigError(f"{path}: {exc}") from None


def _grip_value(v):
    return tuple(float(x) for x in v) if isinstance(v, list) else None if v is None else float(v)


def _check_servo_settings(path: Path, data: dict, where: str, hand: HandModel) -> None:
    """A grip file's squeeze, servo and back-finger contact settings (``where`` names the block
    they are in) for ``hand`` (its torques)."""
    from dexdrummer.config import ConfigError

    n, fingers = len(FINGERS), ", ".join(FINGERS)
    torque = data.get("squeeze_torque")
    if torque is not None and not (isinstance(torque, list) and len(torque) == n
                                   and all(isinstance(t, (int, float)) and 0.0 < t <= hand.rated_torque for t in torque)):
        raise ConfigError(f"{path}: {where}squeeze_torque must be {n} torques in (0, {hand.rated_torque}] N m, the "
                          f"{hand.title}'s rated torque ({fingers})")
    force = data.get("flex_force", 1.0)
    if not (isinstance(force, (int, float)) and 0.0 < force <= hand.stall_torque):
        raise ConfigError(f"{path}: {where}flex_force is a torque limit in (0, {hand.stall_torque}] N m (the "
                          f"{hand.title}'s stall torque)")
    kp = data.get("flex_kp", 5.0)
    if not (isinstance(kp, (int, float)) and kp > 0 or isinstance(kp, list) and len(kp) == n
            and all(isinstance(k, (int, float)) and k > 0 for k in kp)):
        raise ConfigError(f"{path}: {where}flex_kp must be one positive stiffness or {n} ({fingers})")
    kv = data.get("flex_kv", 0.01)
    if not (isinstance(kv, (int, float)) and kv >= 0):
        raise ConfigError(f"{path}: {where}flex_kv is the servos' damping over stiffness in seconds, at least 0")
    back = data.get("back_timeconst")
    if back is not None and not (isinstance(back, (int, float)) and BACK_TIMECONST_RANGE[0] <= back <= BACK_TIMECONST_RANGE[1]):
        raise ConfigError(f"{path}: {where}back_timeconst is a contact time constant in seconds, within "
                          f"[{BACK_TIMECONST_RANGE[0]}, {BACK_TIMECONST_RANGE[1]}], or null")


FINGER_STROKE_KEYS = ("squeeze_torque", "flex_kp", "flex_kv", "flex_force", "back_timeconst")
BACK_TIMECONST_RANGE = (0.002, 0.05)  # s: MuJoCo's floor at a 1 ms step; beyond 50 ms a finger sinks in
PER_FINGER_KEYS = ("squeeze_torque", "flex_kp")  # a grip file's lists of one value per finger of FINGERS


def flex_mask(spec: GraspSpec) -> np.ndarray:
    """(n_joints,) bool: the grasp's hand's squeezing flexion joints."""
    return np.array(spec.hand_model.flex_mask)


def squeeze_torques(spec: GraspSpec) -> np.ndarray:
    """(n_joints,) the set squeeze torque of each joint: the finger's on its flexions, 0 elsewhere."""
    per_finger = np.asarray(spec.squeeze_torque, float)
    return np.where(flex_mask(spec), per_finger[np.array(spec.hand_model.finger_of_joint)], 0.0)


def flex_stiffness(spec: GraspSpec) -> np.ndarray:
    """(n_joints,) the torque squeeze's flexion servo stiffness per joint (N m/rad)."""
    hand = spec.hand_model
    per_finger = np.broadcast_to(np.asarray(spec.flex_kp, float), (hand.n_fingers,))
    return per_finger[np.array(hand.finger_of_joint)]


def set_torque_squeeze_servos(model, actuators: np.ndarray, spec: GraspSpec) -> None:
    """Gives the flexion servos of one hand (``actuators`` in the hand model's joint order) the torque
    squeeze's gains and force limit, in a MuJoCo model (``mjModel``)."""
    kp = flex_stiffness(spec)
    for k in np.flatnonzero(flex_mask(spec)):
        a = actuators[k]
        model.actuator_gainprm[a, 0] = kp[k]
        model.actuator_biasprm[a, 1:3] = (-kp[k], -kp[k] * spec.flex_kv)
        model.actuator_forcerange[a] = (-spec.flex_force, spec.flex_force)


def torque_squeeze_targets(q: np.ndarray, spec: GraspSpec) -> np.ndarray:
    """(n_joints,) servo targets that press each flexion joint at ``q`` with its set torque."""
    return np.asarray(q) + squeeze_torques(spec) / flex_stiffness(spec)


@dataclass
class SettledGrasp:
    """What settling left behind, per hand: the state every episode starts from."""

    qpos: np.ndarray
    qvel: np.ndarray
    ctrl: np.ndarray
    act: np.ndarray
    hand_targets: np.ndarray  # (n_hands, hand joints): the relocked servo targets (the fixed grasp)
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
    """(n_joints,) the servo targets the fingers close with onto the welded stick."""
    if spec.squeeze == "torque":
        return torque_squeeze_targets(spec.hand_qpos, spec)
    return np.where(flex_mask(spec), spec.hand_qpos + spec.squeeze_rad, spec.hand_qpos)


def settled_targets(model, actuators: np.ndarray, q: np.ndarray, ctrl: np.ndarray, force: np.ndarray,
                    spec: GraspSpec) -> np.ndarray:
    """(n_joints,) the servo targets the settled grasp holds, given one hand's joints ``q``, targets ``ctrl``
    and actuator forces ``force`` once the stick came to rest. A torque squeeze re-references each
    flexion target torque / kp past where its joint came to rest (the squeeze is the set torque, not
    what the closing happened to leave); a relock stiffens the flexion servos in ``model``
    (``mjModel``) with the settled torque kept."""
    if spec.squeeze == "torque":
        return np.where(flex_mask(spec), torque_squeeze_targets(q, spec), ctrl)
    kp = spec.relock_kp
    for a in actuators[flex_mask(spec)]:
        model.actuator_gainprm[a, 0] = kp
        model.actuator_biasprm[a, 1] = -kp
        model.actuator_biasprm[a, 2] = -kp / 100.0  # kv: the closing servos' damping ratio kept
        model.actuator_forcerange[a] *= spec.relock_force_scale
    return np.where(flex_mask(spec), q + force / kp, ctrl)
