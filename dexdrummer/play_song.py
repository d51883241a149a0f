"""``dexdrummer play``: a song performed by the planner alone, scored against the score.

Plan (hands, stick primitives, the CasADi arm optimiser), perform open loop in the
simulation with the hands holding their grasp, and write to a run directory what every
performance writes (``dexdrummer.performance``): ``metrics.json``, ``played.mid``,
``timeline.png``, ``drift.png``, ``played.wav``, ``video.mp4``, and the resolved ``config.yaml``.

(Not ``dexdrummer/play.py``: importing a submodule sets the package's attribute of its name, which
would hide the public ``dexdrummer.play`` function.)
"""

from __future__ import annotations

import logging
import time

from dexdrummer.envs.episode_score import target_score
from dexdrummer.performance.record import LONG_PERFORMANCE_S

log = logging.getLogger("dexdrummer.play")  # the command's name, as its log lines have always said


def _best_f1(n_hits: int, n_dropped: int) -> float:
    """The F1 of a performance that plays every planned hit and nothing else."""
    played = n_hits - n_dropped
    return 2 * played / (n_hits + played) if n_hits else 1.0


def warn_if_long(task_cfg, score=None) -> None:
    """A warning before a long performance is planned: how long, how many hits, and how to play a part
    (``score``: the task's ``target_score``, made here if not given)."""
    score = target_score(task_cfg) if score is None else score
    seconds = score.end_s + task_cfg.tail_s
    if seconds >= LONG_PERFORMANCE_S:
        log.warning("%s: %d hits over %.0f s (%.2f hits/s); planning and playing take about that long or longer "
                    "here, with progress logged every tenth (segment.duration_s=S plays a part)", score.name,
                    len(score), seconds, len(score) / max(score.end_s, 1e-9))


def play(cfg, on_step=None) -> dict:
    """The whole job for a composed config; returns the metrics. ``on_step(k, t_s)`` is called
    after each control step of the performance (``perform``'s). SIGINT or SIGTERM once the run
    directory exists leave it marked partial (``performance.interrupt``): what was played is
    written out and the job ends with ``Interrupted`` (exit status 130 or 143)."""
    from omegaconf import OmegaConf

    from dexdrummer.envs.config import camera_names, task_config_from
    from dexdrummer.envs.nominal import check_finger_score
    from dexdrummer.performance import media_settings
    from dexdrummer.planning.actions import planner_settings

    # The input is checked before the simulator and torch are imported (a refusal in a second).
    task_cfg = task_config_from(cfg)
    planner = planner_settings(cfg)  # a bad planner, video or audio config fails here, before anything is written
    media = media_settings(cfg)
    score = target_score(task_cfg)  # an unknown song, a file without drums, a segment past the end
    check_finger_score(task_cfg, score)
    if media.video.enabled:
        media.video.check_cameras(camera_names(task_cfg.n_hands))
    warn_if_long(task_cfg, score)

    from dexdrummer.envs.nominal import nominal_for, nominal_loop
    from dexdrummer.envs.torchrl_env import make_env
    from dexdrummer.performance import perform, performance_metrics, run_dir, write_partial, write_performance
    from dexdrummer.performance.interrupt import PerformanceInterrupted, StopSignals, partial_run
    from dexdrummer.rewards import make_reward

    t0 = time.perf_counter()
    reward = OmegaConf.to_container(cfg.reward, resolve=True) if cfg.get("reward") is not None else None
    env = make_env(task_cfg, seed=int(cfg.get("seed", 0)),  # a bad song or config fails here
                   reward_transform=make_reward(reward) if reward is not None else None)
    env.reset()
    task = env.base_env.task
    if media.video.enabled:
        media.video.check(task, env.base_env.physics)  # an unknown camera fails before the plan
    out = run_dir(cfg.get("out"), "play")
    stop, progress = StopSignals(), {"stage": "planning", "performance_s": task.n_steps * task.cfg.control_timestep}
    with partial_run(out, stop, progress):
        (out / "config.yaml").write_text(OmegaConf.to_yaml(cfg, resolve=True))
        log.info("planning %s: %d hits over %.1f s, %d hands", task.score.name, len(task.score), task.episode_s,
                 task.n_hands)
        if task.hands_of_hits.n_dropped:
            log.warning("the planner leaves out %d of the %d hits (%.0f%%): F1 can reach at most %.2f",
                        task.hands_of_hits.n_dropped, len(task.score),
                        100 * task.hands_of_hits.n_dropped / len(task.score),
                        _best_f1(len(task.score), task.hands_of_hits.n_dropped))
        act = nominal_loop(task, nominal_for(task, env.base_env.physics, planner))
        plan_s = time.perf_counter() - t0
        progress["stage"] = "playing"
        try:
            record = perform(env, act, video=media.recorder(out / "video.mp4"),
                             progress=bool(cfg.get("progress", True)), stop=stop, on_step=on_step)
        except PerformanceInterrupted as cut:  # what was played, written as a whole performance is
            progress.update(played_s=len(cut.record["held"]) * task.cfg.control_timestep, outputs="cut while written")
            write_partial(out, task, cut.record, media, cut.signum, plan_s=plan_s, wall_s=time.perf_counter() - t0)
            progress["outputs"] = "written up to where it stopped"
            raise
        progress.update(stage="writing", played_s=progress["performance_s"])
        metrics, match = performance_metrics(task, record)
        metrics.update({"dropped_by_planner": task.hands_of_hits.dropped_by_piece, "plan_s": plan_s,
                        "wall_s": time.perf_counter() - t0})
        write_performance(out, task, record, metrics, match, media)
    metrics["out"] = str(out)
    return metrics
