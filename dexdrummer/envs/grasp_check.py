"""Measuring the grasp: hold ratio and drift through scripted strikes.

Each hand strokes the piece nearest its starting point at ``rate_hz`` for
``duration_s`` of simulated time; the hand holds its settled grasp targets
(through the action in reactive mode, frozen in fixed mode). A stick counts as
held while its fulcrum stays within ``held_radius`` of where it settled in the
palm frame and thumb and index touch it (grasp_probe.md, "What counts as held").
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, replace

import numpy as np

from dexdrummer.description.panda import SERVO_LAG_S
from dexdrummer.envs.config import TaskConfig

# The stage (MuJoCo, dm_control) is imported by the checks themselves, so that ``grasp-check``
# refuses a bad option before importing it.

RAMP_S = 1.0  # from the starting pose to the top of the first stroke


@dataclass
class GraspReport:
    task: str
    grasp_mode: str
    duration_s: float
    rate_hz: float
    hold_ratio: list[float]
    max_drift_mm: list[float]
    final_drift_mm: list[float]
    strikes: int
    hits: list[int]
    single_hit_strikes: list[int]
    impact_speed_mean: list[float]
    impact_speed_range: list[list[float]]
    settle_s: float
    settle_move_mm: list[float]
    wall_s: float

    def to_dict(self) -> dict:
        return asdict(self)


DEFAULT_LIFT = 0.06  # m above the strike point at the top of a stroke
DEFAULT_PRESS = 0.02  # m below the surface at the bottom: a sharp, shallow reversal (the probe used 1 cm on a sagging arm)


def check_grasp(cfg: TaskConfig, duration_s: float = 20.0, rate_hz: float = 2.0, lift: float = DEFAULT_LIFT,
                press: float = DEFAULT_PRESS, seed: int = 0, record=None) -> GraspReport:
    """Runs the strike script and measures the grasp (see the module docstring)."""
    from dexdrummer.envs.composer_env import make_composer_env
    from dexdrummer.envs.scripted import plan_stroke, stroke_targets

    # The song only sets the episode's length here: stretch it to cover the strikes.
    cfg = replace(cfg, stroke="arm", terminate_on_drop=False, lead_in_s=0.0, tail_s=0.0)
    cfg = replace(cfg, tail_s=max(duration_s + 0.1 - _song_length(cfg), 0.0))
    env = make_composer_env(cfg, seed=seed)
    env.reset()
    task, physics = env.task, env.physics
    assert task.episode_s >= duration_s, "the episode must outlast the strikes"
    start = task.settled.qpos[task.arm_joint_qadr]
    pieces = [_nearest_piece(task, physics, h) for h in range(task.n_hands)]
    strokes = [plan_stroke(task, physics, h, pieces[h], lift=lift, press=press) for h in range(task.n_hands)]
    hold = task.hold_action().reshape(task.n_hands, -1)
    n_steps = int(round(duration_s / cfg.control_timestep))
    # The ramp to the top of the stroke may pass through a cymbal: the sticks reach the kit only
    # once they are above it (the task's contact switch, as the curriculum uses it).
    task.set_stick_kit_contact(physics, False)
    held = np.zeros((n_steps, task.n_hands), dtype=bool)
    drift = np.zeros((n_steps, task.n_hands))
    t0 = time.perf_counter()
    for k in range(n_steps):
        t = (k + 1) * cfg.control_timestep
        action = hold.copy()
        for h, stroke in enumerate(strokes):
            if t < RAMP_S:
                q = start[h] + (stroke.q_top - start[h]) * t / RAMP_S
            else:  # strokes start at the top (a quarter period in) and strike every 1/rate
                q = stroke_targets(stroke, np.array([t - RAMP_S + 0.5 / rate_hz]), rate_hz, SERVO_LAG_S * 0.8)[0]
            action[h, :7] = task.normalise_arm(q[None])[0] if task.n_hands == 1 else task.normalise_arm(
                np.where(np.arange(task.n_hands)[:, None] == h, q, 0.0))[h]
        if t >= RAMP_S and not task.stick_kit_contact:
            task.set_stick_kit_contact(physics, True)
        env.step(action.reshape(-1))
        held[k] = task.stick_held(physics)
        drift[k] = task.fulcrum_drift(physics)
        if record is not None:
            record(k, env)
    assert physics.data.time <= task.episode_s, "the episode ended (and composer reset) mid-measurement"
    wall = time.perf_counter() - t0
    strike_t = RAMP_S + (np.arange(int((duration_s - RAMP_S) * rate_hz)) + 0.5) / rate_hz
    hits = task.played
    singles, counts, speeds = [], [], []
    for h in range(task.n_hands):
        mine = [x for x in hits if x.hand == h and x.piece == pieces[h]]
        counts.append(len(mine))
        times = np.array([x.time_s for x in mine])
        per = [int(np.sum(np.abs(times - s) < 0.5 / rate_hz)) for s in strike_t]
        singles.append(int(sum(c == 1 for c in per)))
        speeds.append([x.speed for x in mine] or [0.0])
    s = task.settled
    return GraspReport(
        task=cfg.name, grasp_mode=cfg.grasp_mode, duration_s=duration_s, rate_hz=rate_hz,
        hold_ratio=held.mean(axis=0).round(4).tolist(), max_drift_mm=(drift.max(axis=0) * 1000).round(2).tolist(),
        final_drift_mm=(drift[-1] * 1000).round(2).tolist(), strikes=len(strike_t), hits=counts,
        single_hit_strikes=singles, impact_speed_mean=[round(float(np.mean(v)), 3) for v in speeds],
        impact_speed_range=[[round(float(min(v)), 3), round(float(max(v)), 3)] for v in speeds],
        settle_s=round(s.settle_s, 3), settle_move_mm=(s.settle_move_m * 1000).round(1).tolist(), wall_s=round(wall, 2))


@dataclass
class FingerStrokeReport:
    """One rate of ``check_finger_strokes``: the arm still, the fingers striking."""

    rate_hz: float
    cycles: int
    hits: int
    single_hit_cycles: int
    tip_peak_to_peak_mm: float  # the tip's travel along the piece's normal, after the first cycle
    rotation_deg: float  # the stick's turn in the palm frame over a cycle, peak to peak
    impact_speed_mean: float
    hold_ratio: float
    max_drift_mm: float
    finger_contact_fraction: dict[str, float]  # share of PD samples with each finger touching

    def to_dict(self) -> dict:
        return asdict(self)


def check_finger_strokes(cfg: TaskConfig, rates_hz=(2.0, 4.0), duration_s: float = 20.0,
                         lift: float | None = None, stroke=None, hand: int = 0,
                         seed: int = 0, record=None, perturbation=None) -> list[FingerStrokeReport]:
    """Finger strokes with the arm still: hand ``hand``'s arm holds the stick's settled tip ``lift``
    above the piece nearest its start; its fingers strike at each rate for ``duration_s`` with
    ``stroke`` (``planning.finger_stroke``; None: the default planner's), added to the settled
    finger targets. Needs the reactive grasp (the fixed grasp has no finger actions). Any other
    hand holds its starting pose. The hands hold the grip with its finger strokes' settings
    (``GraspSpec.for_stroke``). ``perturbation``: an ``envs.perturbation.Perturbation`` the stage
    carries (None: none)."""
    from dexdrummer.config import ConfigError
    from dexdrummer.planning.finger_stroke import periodic_profile, stroke_offsets

    if cfg.grasp_mode != "reactive":
        raise ValueError("finger strokes need task.grasp_mode=reactive (the fixed grasp has no finger actions)")
    if stroke is None:  # the default planner's (conf/planner/default.yaml: the default grip's stroke)
        from dexdrummer.config import compose
        from dexdrummer.planning.actions import finger_params

        stroke = finger_params(compose([]))
    hand_model = cfg.hand_model
    layout = hand_model.stroke_fingers  # where the hand's fingers sit in its joint order
    try:  # the offsets this hand's fingers can take
        layout.check(stroke)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    lift = stroke.lift if lift is None else lift  # the settled grasp's tip above the head
    reports = []
    run = replace(cfg, stroke="fingers", terminate_on_drop=False, lead_in_s=0.0, tail_s=0.0)
    run = replace(run, tail_s=max(duration_s + RAMP_S + 0.1 - _song_length(run), 0.0))
    # One stage for every rate: each starts from the same settled state after a reset.
    from dexdrummer.envs.composer_env import make_composer_env
    from dexdrummer.envs.scripted import plan_stroke

    if perturbation is None:
        env = make_composer_env(run, seed=seed)
    else:
        from dexdrummer.envs.perturbation import make_perturbed_env

        env = make_perturbed_env(run, perturbation, seed=seed)
    for rate in rates_hz:
        env.reset()
        task, physics = env.task, env.physics
        piece = _nearest_piece(task, physics, hand)
        still = plan_stroke(task, physics, hand, piece, lift=lift, press=0.0, head_pitch_deg=stroke.head_pitch_deg)
        normal = np.asarray(task.layout.pieces[piece].normal)
        start = task.settled.qpos[task.arm_joint_qadr]
        hold = task.hold_action().reshape(task.n_hands, -1)
        n_ramp, n_steps = int(round(RAMP_S / run.control_timestep)), int(round(duration_s / run.control_timestep))
        task.set_stick_kit_contact(physics, False)
        tip_h, held, drift, axis = [], [], [], []
        for k in range(n_ramp + n_steps):
            action = hold.copy()
            q = start.copy()
            q[hand] = start[hand] + (still.q_top - start[hand]) * min((k + 1) / n_ramp, 1.0)
            action[:, :7] = task.normalise_arm(q)
            if k >= n_ramp:
                if not task.stick_kit_contact:
                    task.set_stick_kit_contact(physics, True)
                    task.contact_samples[:] = 0.0
                    task.pd_samples = 0
                # The stroke starts at the top: a quarter period before the first strike.
                t = (k - n_ramp + 1) * run.control_timestep + 0.5 / rate
                fingers = task.settled.hand_targets.copy()
                fingers[hand] += stroke_offsets(lambda tt: periodic_profile(tt, rate), np.array([t]), stroke, 1.0 / rate,
                                                 layout)[0]
                action[:, 7:] = task.normalise_hand(fingers)
            env.step(action.reshape(-1))
            if record is not None:
                record(rate, k, env)
            if k >= n_ramp:
                d = physics.data
                tip_h.append(float(d.site_xpos[task.tip_site[hand]] @ normal))
                held.append(bool(task.stick_held(physics)[hand]))
                drift.append(float(task.fulcrum_drift(physics)[hand]))
                axis.append(task.stick_in_palm(d)[hand, 3:].copy())
        strike_t = RAMP_S + (np.arange(int(duration_s * rate)) + 0.5) / rate
        mine = [x for x in task.played if x.hand == hand and x.piece == piece]
        times = np.array([x.time_s for x in mine])
        per = [int(np.sum(np.abs(times - s) < 0.5 / rate)) for s in strike_t]
        first = int(round(1.0 / rate / run.control_timestep))  # the first cycle sets the stroke in
        ax = np.array(axis[first:])
        turn = np.degrees(np.arccos(np.clip(ax @ ax.mean(axis=0) / np.linalg.norm(ax.mean(axis=0)), -1, 1)))
        fraction = task.finger_contact_fraction()[hand]
        reports.append(FingerStrokeReport(
            rate_hz=rate, cycles=len(strike_t), hits=len(mine), single_hit_cycles=int(sum(c == 1 for c in per)),
            tip_peak_to_peak_mm=round(float(np.ptp(tip_h[first:]) * 1000), 1),
            rotation_deg=round(float(2 * turn.max()), 2) if len(ax) else 0.0,
            impact_speed_mean=round(float(np.mean([x.speed for x in mine])), 3) if mine else 0.0,
            hold_ratio=round(float(np.mean(held)), 4), max_drift_mm=round(float(np.max(drift) * 1000), 2),
            finger_contact_fraction={name: round(float(fraction[f]), 3)
                                     for f, name in enumerate(hand_model.finger_names)}))
    return reports


def _song_length(cfg: TaskConfig) -> float:
    from dexdrummer.envs.stage_plan import build_score
    from dexdrummer.kit import load_kit_layout

    return build_score(cfg, load_kit_layout(cfg.kit).piece_names)[0].end_s + cfg.tail_s


def _nearest_piece(task, physics, hand: int) -> str:
    tip = physics.data.site_xpos[task.tip_site[hand]]
    return min(task.layout.piece_names,
               key=lambda p: np.linalg.norm(np.asarray(task.layout.pieces[p].strike_point)[:2] - tip[:2]))
