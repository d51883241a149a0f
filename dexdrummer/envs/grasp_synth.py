"""Grasp synthesis: finger joints and the stick's pose in the palm for a drummer's matched grip.

The search is a bounded least-squares problem over the hand's finger joints and the
stick's pose in the palm frame (fulcrum position and shaft direction), on the
hand's own collision geometry, with MuJoCo's signed distances
(``mj_geomDistance``) between the stick's shaft and each hand link:

- the fulcrum: the thumb pad and the index finger's middle phalanx touch the
  shaft from opposite sides (antipodal normals), at the stick's fulcrum (0.32 of
  its length from the butt), the index a little toward the tip of the thumb so
  that the two make a lever the fingers can turn;
- the back fingers: middle, ring and little touch the shaft on the butt side of
  the fulcrum, spread along it;
- nothing interpenetrates: no hand link more than ``max_penetration`` into the
  stick, no two fingers into each other, no fingertip into the palm;
- the shaft runs across the fingers toward the heel of the palm (an angle to the
  finger direction near ``shaft_angle_deg``) and nearly parallel to the palm;
- optionally (``back_sides``), which side of the shaft each back finger pushes from
  in the plane the stick turns in about the pinch: toward the palm (the finger
  under the butt of a palm-down hand, turning the tip down) or away from it (on top
  of the butt, turning the tip up), and (``flex_margin``) the back fingers' flexions
  that far inside their joint limits, so that they can follow the stick both ways.

Every start is drawn from a seeded generator, so a search is deterministic.
Candidates are then ranked by simulated trials (``grasp_trials.rank``, behind
``dexdrummer grasp-synth``): the static search says a grip exists; only the
dynamics say it holds.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np
from dm_control import mjcf

from dexdrummer.envs.grasp import GraspSpec, quat_from_matrix
from dexdrummer.envs.models import contact, drumstick
from dexdrummer.envs.models.hands import DEFAULT_HAND, build_hand, hand_model

# The search is for the default hand's five-finger grip (conf/grasps/five_finger.yaml): its joints
# from the hand model, its links by their MJCF geom names.
HAND = hand_model(DEFAULT_HAND)
# Which hand links count as "the finger touching the stick" for each role.
THUMB_GEOM = "pad_1"
INDEX_GEOM = "geom_2_3"  # the index middle phalanx carries the fulcrum
BACK_FINGERS = {"middle": ("geom_3_3", "geom_3_4"), "ring": ("geom_4_3", "geom_4_4"), "little": ("geom_5_3", "geom_5_4")}


@dataclass(frozen=True)
class SynthesisTargets:
    """What the least-squares search asks for (lengths in metres, along the stick from the fulcrum,
    positive toward the tip)."""

    contact_gap: float = -0.0005  # the touching links press this far into the shaft
    max_penetration: float = 0.001  # no other link deeper than this
    index_offset: float = 0.008  # the index contact this far tip-side of the thumb's
    back_offsets: tuple[float, float, float] = (-0.030, -0.055, -0.080)  # middle, ring, little
    shaft_angle_deg: float = 55.0  # the shaft's angle to the finger direction
    little_weight: float = 0.5  # the little finger is the shortest reach: a softer ask
    # Per back finger, "palm" or "away": the side its push on the shaft comes from, across the plane
    # the stick turns in about the thumb-index line ("palm": toward the palm, under the butt of a
    # palm-down hand). Empty: no ask (the shipped grip's search).
    back_sides: dict = field(default_factory=dict)
    side_weight: float = 10.0
    flex_margin: float = 0.0  # rad: the back fingers' flexions at least this far inside their limits

    def __post_init__(self):
        for finger, side in dict(self.back_sides).items():
            if finger not in ("middle", "ring", "little") or side not in ("palm", "away"):
                raise ValueError(f"back_sides: {finger}={side!r}: a back finger (middle, ring, little) and "
                                 "'palm' or 'away'")
        if not 0.0 <= self.flex_margin < 0.8:
            raise ValueError(f"flex_margin is in radians, within [0, 0.8), not {self.flex_margin}")


@dataclass
class Candidate:
    hand_qpos: np.ndarray  # (n_joints,) in HAND's joint order
    fulcrum_in_palm: np.ndarray  # (3,)
    axis_in_palm: np.ndarray  # (3,) unit, butt to tip
    cost: float
    gaps_mm: dict[str, float] = field(default_factory=dict)  # per finger, the closest link's gap
    positions_mm: dict[str, float] = field(default_factory=dict)  # contact point along the stick
    worst_penetration_mm: float = 0.0
    start: int = 0  # which start of the search found it
    # Per back finger, its push on the shaft across the stroke plane: + away from the palm, - toward it.
    across: dict[str, float] = field(default_factory=dict)

    @property
    def all_touch(self) -> bool:
        return all(g <= 0.1 for g in self.gaps_mm.values())


def _axis(theta: float, phi: float) -> np.ndarray:
    """Butt-to-tip direction in the palm frame: ``theta`` from the finger direction (+z), ``phi``
    out of the palm plane toward the palm normal (+x); at phi = 0 the shaft lies parallel to the
    palm, pointing toward the thumb side (+y)."""
    return np.array([np.sin(theta) * np.sin(phi), np.sin(theta) * np.cos(phi), np.cos(theta)])


class GripModel:
    """A right hand on a one-hinge wrist and a free stick: what the search and the trials read.

    The wrist hinge (about the mount's y axis, at the mount) pitches the palm normal, which moves
    the stick tip up and down as an arm stroke does; gravity points along the palm normal, as it
    does for the palm-down hand of the stage. The physics options and the hand-stick contacts
    are the stage's, so a trial here settles and slips as the stage would; ``pad_torsion`` is the
    grip's torsional friction (``GraspSpec.pad_torsion``; None keeps ``contact.GRIP``'s, and
    ``dexdrummer grasp-synth`` gives the one its grasp file will have), ``pad_rolling`` its rolling one,
    ``back_timeconst`` the back fingers' contact time constant (``GraspSpec.back_timeconst``).
    """

    WRIST_KP, WRIST_KV = 200.0, 4.0

    def __init__(self, timestep: float = contact.PHYSICS_OPTIONS["timestep"], pad_torsion: float | None = None,
                 pad_rolling: float | None = None, back_timeconst: float | None = None):
        root = mjcf.RootElement(model="grip_synthesis")
        root.option.set_attributes(**{**contact.PHYSICS_OPTIONS, "timestep": timestep})
        root.option.gravity = (9.81, 0.0, 0.0)  # palm down: the palm normal (+x) points at the floor
        self.hand = build_hand(HAND.name, "right", name="hand")
        self.stick = drumstick.Drumstick(name="stick")
        wrist = root.worldbody.add("body", name="wrist")
        wrist.add("inertial", pos=(0, 0, 0), mass=1.0, diaginertia=(0.01, 0.01, 0.01))
        self._wrist = wrist.add("joint", name="wrist", type="hinge", axis=(0, 1, 0), range=(-1.0, 1.0))
        wrist_servo = root.actuator.add("position", name="wrist", joint=self._wrist, kp=self.WRIST_KP,
                                        kv=self.WRIST_KV, ctrlrange=(-1.0, 1.0))
        wrist.add("site", name="mount").attach(self.hand.mjcf_model)
        root.attach(self.stick.mjcf_model).add("freejoint")
        self._weld = root.equality.add("weld", name="hold", body1=self.hand.palm, body2=self.stick.body,
                                       solref=(0.002, 1.0), active=False)
        contact.set_grip_contacts([*self.hand.mjcf_model.find_all("geom"), *self.stick.mjcf_model.find_all("geom")],
                                  timestep, pad_torsion, pad_rolling)
        self.physics = mjcf.Physics.from_mjcf_model(root)
        p = self.physics
        m = p.model
        if back_timeconst is not None:
            self.hand.soften_back_fingers(p, back_timeconst)
        self.m, self.d = m.ptr, p.data.ptr
        self.hand_qadr = np.array([m.jnt_qposadr[p.bind(j).element_id] for j in self.hand.joints])
        self.lo = m.jnt_range[[p.bind(j).element_id for j in self.hand.joints], 0].copy()
        self.hi = m.jnt_range[[p.bind(j).element_id for j in self.hand.joints], 1].copy()
        self.hand_act = np.array(p.bind(self.hand.actuators).element_id)
        self.wrist_act = p.bind(wrist_servo).element_id
        self.stick_qadr = int(m.jnt_qposadr[p.bind(mjcf.get_frame_freejoint(self.stick.mjcf_model)).element_id])
        self.palm_body = p.bind(self.hand.palm).element_id
        self.stick_body = p.bind(self.stick.body).element_id
        self.weld_id = p.bind(self._weld).element_id
        self.tip_site = p.bind(self.stick.tip).element_id
        self.fulcrum_site = p.bind(self.stick.fulcrum).element_id
        self.shaft = p.bind(self.stick.geoms[0]).element_id
        self.stick_geoms = [p.bind(g).element_id for g in self.stick.geoms]
        self.geom = {g.name: p.bind(g).element_id for g in self.hand.mjcf_model.find_all("geom") if g.contype != 0}
        # Pairs that must not interpenetrate: links of different fingers, fingertip links and the palm.
        finger_of = {name: int(name.split("_")[1]) for name in self.geom if name.startswith(("geom_", "pad_"))}
        names = sorted(finger_of)
        self.cross_pairs = [(self.geom[a], self.geom[b]) for i, a in enumerate(names) for b in names[i + 1:]
                            if finger_of[a] != finger_of[b]]
        self.cross_pairs += [(self.geom[n], self.geom["palm_geom"]) for n in names
                             if n.endswith(("_3", "_4")) or n.startswith("pad_")]
        self._fromto = np.zeros(6)
        # The hand's compiled servo settings: a trial's squeeze changes them, the next trial restores them.
        self._servo_defaults = (m.actuator_gainprm.copy(), m.actuator_biasprm.copy(), m.actuator_forcerange.copy())

    def reset(self) -> None:
        """Back to the model's initial state and servo settings (before a trial)."""
        m = self.m
        m.actuator_gainprm[:], m.actuator_biasprm[:], m.actuator_forcerange[:] = self._servo_defaults
        mujoco.mj_resetData(m, self.d)

    def set(self, q: np.ndarray, fulcrum: np.ndarray, axis: np.ndarray) -> None:
        d = self.d
        d.qpos[self.hand_qadr] = q
        mujoco.mj_kinematics(self.m, d)
        P, R = d.xpos[self.palm_body].copy(), d.xmat[self.palm_body].reshape(3, 3).copy()
        R_stick = GraspSpec(hand_qpos=q, fulcrum_in_palm=fulcrum, axis_in_palm=axis).stick_rotation_in_palm()
        d.qpos[self.stick_qadr:self.stick_qadr + 3] = P + R @ fulcrum
        d.qpos[self.stick_qadr + 3:self.stick_qadr + 7] = quat_from_matrix(R @ R_stick)
        mujoco.mj_kinematics(self.m, d)
        self._stick_origin = d.qpos[self.stick_qadr:self.stick_qadr + 3].copy()
        self._stick_axis = R @ axis

    def gap(self, geom: int, other: int | None = None, distmax: float = 0.05) -> tuple[float, np.ndarray]:
        """Signed distance from a hand geom to the shaft (or ``other``), and the closest points."""
        g = mujoco.mj_geomDistance(self.m, self.d, geom, self.shaft if other is None else other, distmax,
                                   self._fromto)
        return g, self._fromto.copy()

    def along(self, point_on_stick: np.ndarray) -> float:
        """How far a point lies along the stick from the fulcrum (+ toward the tip)."""
        return float((point_on_stick - self._stick_origin) @ self._stick_axis)

    def push(self, fromto: np.ndarray) -> np.ndarray:
        """Unit push of a hand point (``fromto[:3]``) on the stick: toward the shaft's axis, square to it.
        Unlike ``stick_normal`` it keeps its sign when the link is a hair inside the shaft."""
        r = fromto[:3] - self._stick_origin
        r = r - (r @ self._stick_axis) * self._stick_axis
        n = np.linalg.norm(r)
        return -r / n if n > 1e-9 else r

    def stroke_normal(self, index_fromto: np.ndarray) -> np.ndarray:
        """The normal of the plane the stick turns in about the thumb-index line (the index's push),
        pointing away from the palm (the palm normal's side)."""
        e2 = np.cross(self.push(index_fromto), self._stick_axis)
        e2 /= max(np.linalg.norm(e2), 1e-12)
        palm_normal = self.d.xmat[self.palm_body].reshape(3, 3)[:, 0]
        return e2 if e2 @ palm_normal >= 0 else -e2

    def stick_normal(self, fromto: np.ndarray) -> np.ndarray:
        """Unit direction from the hand's closest point to the stick's (the push on the stick)."""
        v = fromto[3:] - fromto[:3]
        n = np.linalg.norm(v)
        return v / n if n > 1e-9 else v


def _unpack(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    n = HAND.n_joints
    return x[:n], x[n:n + 3], _axis(x[n + 3], x[n + 4])


# The back fingers' flexion joints, in joint order.
BACK_FLEXIONS = [j for j in range(HAND.n_joints)
                 if HAND.flex_mask[j] and HAND.finger_names[HAND.finger_of_joint[j]] in BACK_FINGERS]


def _closest(model: GripModel, geoms) -> tuple[float, np.ndarray]:
    """The gap and closest points of the finger link nearest the shaft."""
    return min((model.gap(model.geom[g]) for g in geoms), key=lambda p: p[0])


def residuals(model: GripModel, x: np.ndarray, t: SynthesisTargets) -> np.ndarray:
    """The search's residuals in millimetres (and millimetre-like scales for angles)."""
    q, fulcrum, axis = _unpack(x)
    model.set(q, fulcrum, axis)
    mm = 1000.0
    r = []
    g_t, ft_t = model.gap(model.geom[THUMB_GEOM])
    g_i, ft_i = model.gap(model.geom[INDEX_GEOM])
    r += [(g_t - t.contact_gap) * mm * 2, (g_i - t.contact_gap) * mm * 2]
    r += [model.along(ft_t[3:]) * mm * 0.5, (model.along(ft_i[3:]) - t.index_offset) * mm * 0.5]
    r += [(1.0 + model.stick_normal(ft_t) @ model.stick_normal(ft_i)) * 20.0]  # antipodal
    back_ft = {}
    for (finger, geoms), offset in zip(BACK_FINGERS.items(), t.back_offsets):
        w = t.little_weight if finger == "little" else 1.0
        g, back_ft[finger] = _closest(model, geoms)
        r += [w * (g - t.contact_gap) * mm, w * 0.2 * (model.along(back_ft[finger][3:]) - offset) * mm]
    touching = {THUMB_GEOM, INDEX_GEOM, *(g for gs in BACK_FINGERS.values() for g in gs)}
    for name, gid in model.geom.items():
        for sg in model.stick_geoms:
            g, _ = model.gap(gid, sg, distmax=0.01)
            limit = -t.max_penetration if name in touching else 0.0
            r.append(3.0 * min(0.0, g - limit) * mm)
    for a, b in model.cross_pairs:
        g, _ = model.gap(a, b, distmax=0.005)
        r.append(3.0 * min(0.0, g) * mm)
    n = HAND.n_joints
    r += [np.degrees(x[n + 3] - np.radians(t.shaft_angle_deg)) / 5.0, np.degrees(x[n + 4]) / 5.0]
    if t.flex_margin > 0:
        inside = np.minimum(q - model.lo, model.hi - q)[BACK_FLEXIONS]
        r += list(100.0 * np.maximum(0.0, t.flex_margin - inside))  # 0.1 rad short: 10, as 10 mm
    if t.back_sides:
        e2 = model.stroke_normal(ft_i)
        for finger, side in dict(t.back_sides).items():
            sign = -1.0 if side == "palm" else 1.0
            r.append(t.side_weight * (1.0 - sign * (model.push(back_ft[finger]) @ e2)))
    return np.asarray(r)


def _bounds(model: GripModel) -> tuple[np.ndarray, np.ndarray]:
    lo = np.r_[model.lo, [-0.01, -0.04, 0.02], np.radians([25.0, -30.0])]
    hi = np.r_[model.hi, [0.09, 0.08, 0.16], np.radians([80.0, 30.0])]
    return lo, hi


def _start(model: GripModel, rng: np.random.Generator) -> np.ndarray:
    """A random start near a curled hand holding a stick in front of the knuckles."""
    lo, hi = _bounds(model)
    q = np.zeros(HAND.n_joints)
    for i, f in enumerate(HAND.finger_of_joint):
        finger, k = HAND.finger_names[f], HAND.finger_of_joint[:i].count(f)  # k: the joint's place in its finger
        if finger == "thumb":
            q[i] = [rng.uniform(0.0, 0.9), rng.uniform(-1.8, -0.6), rng.uniform(0.2, 1.0), rng.uniform(0.2, 0.9)][k]
        elif finger == "little" and k < 2:
            q[i] = [rng.uniform(0.2, 0.9), rng.uniform(0.4, 1.4)][k]
        else:
            q[i] = [rng.uniform(-0.2, 0.1), rng.uniform(0.5, 1.6), rng.uniform(0.6, 1.5), rng.uniform(0.2, 1.2)][k]
    x = np.r_[q, rng.uniform([0.02, 0.0, 0.06], [0.06, 0.05, 0.12]), np.radians([rng.uniform(40, 70), rng.uniform(-10, 10)])]
    return np.clip(x, lo + 1e-6, hi - 1e-6)


def describe(model: GripModel, x: np.ndarray, cost: float, start: int) -> Candidate:
    """The candidate at search variables ``x``: its gaps, contact positions and penetration."""
    q, fulcrum, axis = _unpack(x)
    model.set(q, fulcrum, axis)
    gaps, pos = {}, {}
    g, ft = model.gap(model.geom[THUMB_GEOM])
    gaps["thumb"], pos["thumb"] = g * 1000, model.along(ft[3:]) * 1000
    g, ft_i = model.gap(model.geom[INDEX_GEOM])
    gaps["index"], pos["index"] = g * 1000, model.along(ft_i[3:]) * 1000
    e2 = model.stroke_normal(ft_i)
    across = {}
    for name, geoms in BACK_FINGERS.items():
        g, ft = _closest(model, geoms)
        gaps[name], pos[name] = g * 1000, model.along(ft[3:]) * 1000
        across[name] = round(float(model.push(ft) @ e2), 2)
    worst = 0.0
    for gid in model.geom.values():
        for sg in model.stick_geoms:
            worst = min(worst, model.gap(gid, sg, distmax=0.01)[0])
    return Candidate(hand_qpos=q.copy(), fulcrum_in_palm=fulcrum.copy(), axis_in_palm=axis.copy(), cost=cost,
                     gaps_mm={k: round(v, 2) for k, v in gaps.items()},
                     positions_mm={k: round(v, 1) for k, v in pos.items()},
                     worst_penetration_mm=round(-worst * 1000, 2), start=start, across=across)


def synthesise(n_starts: int = 16, seed: int = 0, targets: SynthesisTargets = SynthesisTargets(),
               max_nfev: int = 300, model: GripModel | None = None, starts=None) -> list[Candidate]:
    """Least squares from ``n_starts`` seeded random starts (or only the start indices ``starts``,
    to redo one search of many); the candidates, best cost first. Start ``k`` of ``seed`` is drawn
    from its own generator, so it is the same start whatever else runs."""
    from scipy.optimize import least_squares

    model = model or GripModel()
    lo, hi = _bounds(model)
    out = []
    for k in (range(n_starts) if starts is None else starts):
        rng = np.random.default_rng([seed, k])
        x0 = _start(model, rng)
        sol = least_squares(lambda x: residuals(model, x, targets), x0, bounds=(lo, hi), max_nfev=max_nfev,
                            diff_step=1e-4, x_scale="jac")
        out.append(describe(model, sol.x, float(sol.cost), start=k))
    # Ranked by cost; costs equal to 1e-6 keep the start order, so last-bit rounding never reorders.
    return sorted(out, key=lambda c: (round(c.cost, 6), c.start))
