"""Simulated trials of a candidate grip on ``grasp_synth.GripModel``: settle, arm strokes, finger strokes.

The static search says a grip exists; these say whether it holds. Each trial
settles the grip as the stage does (``SongTask._settle``: welded stick, fingers
closing with the grasp's squeeze, release, wait until still), then strokes the
wrist (the arm's stroke) or the fingers (``planning.finger_stroke``) and records
where the stick sits in the palm frame. A hand and a stick step in about 40 us,
so a few seconds of each trial rank dozens of candidates in a minute.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import mujoco
import numpy as np

from dexdrummer.envs import grasp as grasp_lib
from dexdrummer.envs.grasp_synth import HAND, Candidate, GripModel
from dexdrummer.planning.finger_stroke import FingerStrokeParams, finger_offsets, periodic_profile

@dataclass
class TrialResult:
    settle_move_mm: float
    settled_fingers: list[str]  # the fingers touching the stick once it settled
    arm_hold: float  # share of samples with thumb and index touching and the fulcrum within 2 cm
    arm_drift_mm: float
    finger_hold: float
    finger_drift_mm: float
    finger_tip_p2p_mm: float  # the tip's travel along the palm normal under finger strokes
    finger_contact_fraction: dict[str, float] = field(default_factory=dict)

    @property
    def score(self) -> float:
        """Higher is better: all five fingers, held through both trials, little drift, a long
        finger stroke. The terms are on comparable scales (mm, and 10 per finger)."""
        return (10.0 * len(self.settled_fingers) + 20.0 * (self.arm_hold + self.finger_hold)
                - self.arm_drift_mm - self.finger_drift_mm + 0.5 * min(self.finger_tip_p2p_mm, 60.0)
                + 5.0 * sum(min(v, 0.5) for k, v in self.finger_contact_fraction.items() if k in ("middle", "ring")))

    def to_dict(self) -> dict:
        return {**asdict(self), "score": round(self.score, 2)}


def spec_of(candidate: Candidate, **squeeze) -> grasp_lib.GraspSpec:
    return grasp_lib.GraspSpec(hand_qpos=candidate.hand_qpos, fulcrum_in_palm=candidate.fulcrum_in_palm,
                               axis_in_palm=candidate.axis_in_palm, **squeeze)


def _finger_of_geoms(model: GripModel) -> dict[int, str]:
    out = {}
    for name, gid in model.geom.items():
        if name.startswith(("geom_", "pad_")):
            out[gid] = HAND.finger_names[int(name.split("_")[1]) - 1]  # geom_<finger>_<joint>, fingers from 1
    return out


def touching(model: GripModel) -> set[str]:
    """The fingers whose links touch the stick now."""
    d = model.d
    sticks = set(model.stick_geoms)
    finger_of = _finger_of_geoms(model)
    out = set()
    for i in range(d.ncon):
        g1, g2 = d.contact[i].geom1, d.contact[i].geom2
        other = g2 if g1 in sticks else g1 if g2 in sticks else None
        if other in finger_of:
            out.add(finger_of[other])
    return out


def _in_palm(model: GripModel, point: np.ndarray) -> np.ndarray:
    d = model.d
    return d.xmat[model.palm_body].reshape(3, 3).T @ (point - d.xpos[model.palm_body])


def settle(model: GripModel, spec: grasp_lib.GraspSpec) -> np.ndarray:
    """Settles the grip from the candidate's pose; returns the servo targets it holds after."""
    m, d = model.m, model.d
    model.reset()
    acts = model.hand_act
    if spec.squeeze == "torque":
        grasp_lib.set_torque_squeeze_servos(m, acts, spec)
    d.ctrl[acts] = grasp_lib.closing_targets(spec)
    model.set(spec.hand_qpos, spec.fulcrum_in_palm, spec.axis_in_palm)
    w = model.weld_id
    m.eq_data[w, :] = 0.0
    m.eq_data[w, 3:6] = spec.fulcrum_in_palm
    m.eq_data[w, 6:10] = grasp_lib.quat_from_matrix(spec.stick_rotation_in_palm())
    m.eq_data[w, 10] = 1.0
    d.eq_active[w] = 1
    dt = m.opt.timestep
    for _ in range(int(round(spec.close_s / dt))):
        mujoco.mj_step(m, d)
    d.eq_active[w] = 0
    for _ in range(int(round(0.5 / dt))):
        mujoco.mj_step(m, d)
    d.ctrl[acts] = grasp_lib.settled_targets(m, acts, d.qpos[model.hand_qadr], d.ctrl[acts], d.actuator_force[acts],
                                             spec)
    for _ in range(int(round(0.3 / dt))):
        mujoco.mj_step(m, d)
    return d.ctrl[acts].copy()


def _stroke(model: GripModel, targets: np.ndarray, duration_s: float, wrist=None, fingers=None,
            held_radius: float = grasp_lib.GraspSpec.held_radius):
    """Steps ``duration_s`` with the wrist angle ``wrist(t)`` and finger offsets ``fingers(t)``
    (sampled every 10 ms, as the stage's PD updates); returns per-sample drift, held, tip, touch."""
    m, d = model.m, model.d
    dt = m.opt.timestep
    ref = _in_palm(model, d.site_xpos[model.fulcrum_site].copy())
    n = int(round(duration_s / 0.01))
    drift, held, tip, touch = np.zeros(n), np.zeros(n, bool), np.zeros((n, 3)), []
    for k in range(n):
        t = (k + 1) * 0.01
        if wrist is not None:
            d.ctrl[model.wrist_act] = wrist(t)
        d.ctrl[model.hand_act] = targets + (fingers(t) if fingers is not None else 0.0)
        for _ in range(int(round(0.01 / dt))):
            mujoco.mj_step(m, d)
        drift[k] = np.linalg.norm(_in_palm(model, d.site_xpos[model.fulcrum_site]) - ref)
        now = touching(model)
        touch.append(now)
        held[k] = drift[k] <= held_radius and {"thumb", "index"} <= now
        tip[k] = _in_palm(model, d.site_xpos[model.tip_site].copy())
    return drift, held, tip, touch


def run_trials(model: GripModel, candidate: Candidate, squeeze: dict | None = None, rate_hz: float = 2.0,
               duration_s: float = 4.0, wrist_rad: float = 0.35,
               stroke: FingerStrokeParams = FingerStrokeParams()) -> TrialResult:
    """Settle, then ``duration_s`` of wrist strokes, then (settled again) of finger strokes."""
    spec = spec_of(candidate, **(squeeze or {}))
    targets = settle(model, spec)
    f0 = _in_palm(model, model.d.site_xpos[model.fulcrum_site].copy())
    settle_move = float(np.linalg.norm(f0 - candidate.fulcrum_in_palm) * 1000)
    settled = sorted(touching(model), key=HAND.finger_names.index)
    # Wrist strokes: 1 - |sin| reversing sharply at the bottom, as grasp-check's arm strokes do.
    drift_a, held_a, _, _ = _stroke(model, targets, duration_s,
                                    wrist=lambda t: wrist_rad * (np.abs(np.sin(np.pi * rate_hz * t)) - 0.5))
    targets = settle(model, spec)
    # The stroke's offsets without its leads (lead_s, finger_lead_s): the shipped grip was ranked so.
    drift_f, held_f, tip, touch = _stroke(
        model, targets, duration_s, fingers=lambda t: finger_offsets(periodic_profile(np.array([t]), rate_hz), stroke,
                                                         HAND.stroke_fingers)[0])
    tail = slice(len(tip) // 4, None)  # after the first strokes have set in
    fraction = {name: round(float(np.mean([name in s for s in touch])), 3) for name in HAND.finger_names}
    return TrialResult(settle_move_mm=round(settle_move, 2), settled_fingers=settled,
                       arm_hold=round(float(held_a.mean()), 3), arm_drift_mm=round(float(drift_a.max() * 1000), 2),
                       finger_hold=round(float(held_f.mean()), 3), finger_drift_mm=round(float(drift_f.max() * 1000), 2),
                       finger_tip_p2p_mm=round(float(np.ptp(tip[tail, 0]) * 1000), 1),
                       finger_contact_fraction=fraction)


# The squeeze of a synthesised grip: the GraspSpec's set torques (0.3 N m on thumb and index), servos
# of 20 N m/rad on the pinch and stiff ones on the back fingers (40 N m/rad), which drive the finger
# strokes: with 5 they followed a 2 Hz stroke too slowly to lift the tip off the head (tip 5-24 mm
# peak to peak, no hits). Pads of 2 mm torsional friction (a fingertip's contact patch on the
# shaft), not the 1 cm that holds the two-point pinch of matched.yaml: that much brakes the pivot,
# and the fingers then drag the stick instead of turning it (measured on five_finger.yaml with
# `grasp-check mode=fingers`: at 0.01 the 2 Hz stroke moved the tip 35 mm and the fulcrum 19 mm
# over 20 s; at 0.002 the same stroke 25 mm and 4.4 mm, and the stroke of
# conf/planner/default.yaml 55 mm and 5 mm). A pinch of 5 N m/rad let the stick sink into the palm
# (drift 6-18 mm at 4 Hz); 40 turned it less (tip 24 vs 26 mm at 2 Hz).
# No rolling friction on the pads (GraspSpec.pad_rolling: it spent the friction cone that holds
# the stick from creeping through the grip).
DEFAULT_SQUEEZE = dict(squeeze="torque", flex_kp=(20.0, 20.0, 40.0, 40.0, 40.0), pad_torsion=0.002, pad_rolling=0.0)


def rank(candidates: list[Candidate], model: GripModel, squeeze: dict | None = None, top: int = 8,
         stroke: FingerStrokeParams = FingerStrokeParams(), progress=None) -> list[tuple[Candidate, TrialResult]]:
    """Trials for the ``top`` candidates of the search (best cost first, those with every finger
    touching first); the results, best trial score first (ties keep the search's order)."""
    pool = sorted(candidates, key=lambda c: (not c.all_touch, round(c.cost, 6), c.start))[:top]
    out = []
    for k, c in enumerate(pool):
        out.append((c, run_trials(model, c, squeeze if squeeze is not None else DEFAULT_SQUEEZE, stroke=stroke)))
        if progress is not None:
            progress(k + 1, len(pool))
    return sorted(out, key=lambda p: -round(p[1].score, 6))


def grasp_yaml(candidate: Candidate, trial: TrialResult, squeeze: dict, note: str) -> str:
    """The grasp file of a candidate, its search and trial figures as comments."""
    lines = [f"# {note}",
             f"# Search: cost {candidate.cost:.3f}, start {candidate.start}; gaps to the shaft (mm): {candidate.gaps_mm};",
             f"#   contacts along the stick from the fulcrum (mm, + toward the tip): {candidate.positions_mm};",
             f"#   deepest link into the stick {candidate.worst_penetration_mm} mm; back fingers' push across the stroke "
             f"plane (+ away from the palm): {candidate.across}.",
             f"# Trials (grasp_trials.run_trials): settled fingers {trial.settled_fingers}, settle move "
             f"{trial.settle_move_mm} mm;",
             f"#   wrist strokes hold {trial.arm_hold}, drift {trial.arm_drift_mm} mm; finger strokes hold "
             f"{trial.finger_hold}, drift {trial.finger_drift_mm} mm, tip {trial.finger_tip_p2p_mm} mm;",
             f"#   finger contact fraction {trial.finger_contact_fraction}.",
             f"hand_qpos:            # rad, the {HAND.title} joints {HAND.joint_names[0]} .. {HAND.joint_names[-1]}"]
    lines += [f'  "{n}": {v:.4f}' for n, v in zip(HAND.joint_names, candidate.hand_qpos)]
    lines.append(f"fulcrum_in_palm: [{', '.join(f'{v:.5f}' for v in candidate.fulcrum_in_palm)}]   # m, palm frame")
    lines.append(f"axis_in_palm: [{', '.join(f'{v:.5f}' for v in candidate.axis_in_palm)}]    # butt to tip, palm frame")
    spec = spec_of(candidate, **squeeze)
    lines.append(f"squeeze: {spec.squeeze}")
    if spec.squeeze == "torque":
        lines.append(f"squeeze_torque: [{', '.join(f'{t:g}' for t in spec.squeeze_torque)}]   # N m per flexion joint: "
                     "thumb, index, middle, ring, little")
        kp = np.broadcast_to(np.asarray(spec.flex_kp, float), (HAND.n_fingers,))
        lines.append(f"flex_kp: [{', '.join(f'{k:g}' for k in kp)}]   # N m/rad per finger: the pinch softer than the back "
                     "fingers, which drive the finger strokes")
        lines.append(f"flex_kv: {spec.flex_kv:g}")
        lines.append(f"flex_force: {spec.flex_force:g}        # N m, the flexion servos' limit (stall 2.0)")
    else:
        lines.append(f"squeeze_rad: {spec.squeeze_rad:g}")
    lines.append(f"pad_torsion: {spec.pad_torsion:g}   # m, the pads' torsional friction (GraspSpec.pad_torsion)")
    lines.append(f"pad_rolling: {spec.pad_rolling:g}   # m, their rolling friction (GraspSpec.pad_rolling)")
    if spec.back_timeconst is not None:
        lines.append(f"back_timeconst: {spec.back_timeconst:g}   # s, the back fingers' contact time constant "
                     "(GraspSpec.back_timeconst)")
    return "\n".join(lines) + "\n"
