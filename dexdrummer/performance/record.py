"""One episode stepped and recorded, and scored against the score."""

from __future__ import annotations

import logging
import time

import numpy as np

log = logging.getLogger(__name__)

# A performance longer than this gets a warning before anything is built: planning and playing take
# about its own length on two cores (the arm optimiser ~0.05 of it, the simulation the rest).
LONG_PERFORMANCE_S = 120.0
PROGRESS_LOG_FRACTION = 0.1  # long performances also log their progress at every tenth


def perform(env, act, video=None, progress: bool = True, stop=None, on_step=None) -> dict:
    """One episode with ``act(td, k)`` setting the action of step ``k`` (from 1); returns what
    was recorded: tip errors, arm energy, held flags, each fulcrum's drift (m, float32: one float
    per hand per control step, small for a long song), reward terms and, with ``video`` (a
    ``VideoRecorder``), the video's figures (``record["video"]``, a ``VideoStats``): its frames are
    rendered from the physics at the video's rate while the episode runs.

    With ``stop`` (an installed ``interrupt.StopSignals``), a signal ends the episode at the end of
    its control step: the video is finalised up to there and ``PerformanceInterrupted`` carries the
    record of the steps played. ``on_step(k, t_s)``, when given, is called after each step ``k``
    (``t_s``: the episode's time then), e.g. to sample the process's memory over a long song."""
    import contextlib

    from tqdm import tqdm

    from dexdrummer.performance.interrupt import PerformanceInterrupted

    base = env.base_env if hasattr(env, "base_env") else env
    task = base.task
    td = env.reset()
    tips, energy, held, drift, speed, terms = [], [], [], [], [], {}
    # tqdm draws on a terminal; a long run also logs a line at every tenth (for logs and pipes).
    every = max(int(task.n_steps * PROGRESS_LOG_FRACTION), 1) if progress and task.n_steps * task.cfg.control_timestep \
        >= LONG_PERFORMANCE_S else 0
    stats = None
    if video is not None:
        video.start(task, base.physics)
    t0 = time.perf_counter()
    dt = task.cfg.control_timestep
    try:
        with stop.deferred() if stop is not None else contextlib.nullcontext():
            for k in tqdm(range(1, task.n_steps + 1), desc="playing", unit="step", disable=not progress, leave=False):
                if every and k % every == 0:
                    spent = time.perf_counter() - t0
                    log.info("played %d of %d steps (%.0f%%) in %.0f s, about %.0f s to go", k, task.n_steps,
                             100 * k / task.n_steps, spent, spent * (task.n_steps - k) / k)
                td = env.step(act(td, k))["next"]
                info = td["info"]
                tips.append(np.linalg.norm(info["stick_tip_pos"].numpy() - info["stick_tip_ref"].numpy(), axis=-1))
                energy.append(float(info["arm_qfrc"].norm() + info["arm_qvel"].norm()))
                held.append(info["stick_grasped"].numpy().copy())
                drift.append(info["fulcrum_drift"].numpy().astype(np.float32))
                speed.append(float(info["arm_speed_ratio"].max()))
                if "reward_terms" in td.keys():
                    for name, value in td["reward_terms"].items():
                        terms[name] = terms.get(name, 0.0) + float(value)
                if on_step is not None:
                    on_step(k, k * dt)
                if td["done"].item() or (stop is not None and stop.signum is not None):
                    break
    finally:
        if video is not None:
            stats = video.stop()  # on any way out: the stream closed, playable up to its last frame
    record = {"tip_error": np.array(tips), "energy": np.array(energy), "held": np.array(held),
              "drift": drift_array(drift, task.n_hands), "arm_speed_ratio": np.array(speed), "reward_terms": terms,
              "video": stats}
    if stop is not None and stop.signum is not None:
        raise PerformanceInterrupted(stop.signum, record)
    return record


def drift_array(drift: list, n_hands: int) -> np.ndarray:
    """The recorded drifts as float32 ``(steps, n_hands)`` (no steps: ``(0, n_hands)``)."""
    return np.asarray(drift, dtype=np.float32).reshape(-1, n_hands)


def hold_ratio(held: np.ndarray, n_steps: int) -> float:
    """The share of the performance's ``n_steps`` x hands with the stick held, from the ``held``
    flags of the steps played. An episode that ended early (a dropped stick, with
    ``task.terminate_on_drop``) counts each hand as it was at the end for the steps not played: a
    stick dropped 2 s into a 60 s song holds about 0.03 of it, not the 1.0 of the steps before."""
    if not len(held):
        return 0.0
    held = np.asarray(held, dtype=bool).reshape(len(held), -1)
    left = max(n_steps - len(held), 0)
    return float((held.sum() + left * held[-1].sum()) / ((len(held) + left) * held.shape[1]))


def first_loss_s(held: np.ndarray, control_timestep: float) -> list:
    """Per hand, the episode time (s) at the end of the first control step its stick was not held
    (the time ``held`` was measured, on the score's clock); ``None`` for a hand that held to the end."""
    held = np.asarray(held, dtype=bool)
    if held.ndim != 2:
        return []
    lost = ~held
    # Rounded to the microsecond: 1056 steps of 0.05 s print as 52.8, not 52.800000000000004.
    return [round(float((np.argmax(lost[:, h]) + 1) * control_timestep), 6) if lost[:, h].any() else None
            for h in range(held.shape[1])]


def drift_metrics(record: dict, control_timestep: float) -> dict:
    """Each hand's fulcrum drift from its settled place in the palm (mm: mean and max over the
    steps played, and at the last one) and the time of its first stick loss (s, or ``None``)."""
    drift = record.get("drift")
    if drift is None:  # a record made without drift (an older caller): nothing to say
        return {}
    drift = np.asarray(drift, dtype=np.float64) * 1000.0
    n = drift.shape[1] if drift.ndim == 2 else 0
    empty = not len(drift)
    return {"fulcrum_drift_mean_mm": [None] * n if empty else drift.mean(axis=0).tolist(),
            "fulcrum_drift_max_mm": [None] * n if empty else drift.max(axis=0).tolist(),
            "fulcrum_drift_end_mm": [None] * n if empty else drift[-1].tolist(),
            "first_stick_loss_s": first_loss_s(record["held"], control_timestep)}


def performance_metrics(task, record: dict) -> tuple[dict, object]:
    """Scores a recorded performance against the task's score: the metrics and the match."""
    from dexdrummer.music.metrics import match_hits

    match = match_hits(task.score, task.played_score(), task.cfg.hit_window_s)
    mean = lambda key: float(record[key].mean()) if len(record[key]) else 0.0  # noqa: E731
    mean_over = lambda key, limit: float((record[key] > limit).mean()) if len(record[key]) else 0.0  # noqa: E731
    return {
        "song": task.score.name, "task": task.cfg.name, "n_hands": task.n_hands, **match.to_dict(),
        "stick_hold_ratio": hold_ratio(record["held"], task.n_steps),
        "played_fraction": len(record["held"]) / max(task.n_steps, 1),
        "stick_tip_trajectory_error_m": mean("tip_error"),
        "arm_energy": mean("energy"), "n_matched": len(match.matches),
        # the arms' peak joint speed over the Panda's velocity limits, and the share of control steps above 1
        "max_arm_speed_ratio": float(record["arm_speed_ratio"].max()) if len(record["arm_speed_ratio"]) else 0.0,
        "arm_speed_over_limit": mean_over("arm_speed_ratio", 1.0),
        "reward_terms_sum": record["reward_terms"],  # each term, unweighted, summed over the performance
        **drift_metrics(record, task.cfg.control_timestep),  # per hand, in HAND_NAMES order (right first)
    }, match
