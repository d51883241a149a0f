"""``dexdrummer play``: a song performed by the planner alone, scored against the score.

Plan (hands, stick primitives, the CasADi arm optimiser), perform open loop in the
simulation with the hands holding their grasp, and write to a run directory:
``metrics.json``, ``played.mid``, ``timeline.png``, ``video.mp4`` and the resolved
``config.yaml``.
"""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)

# A performance longer than this gets a warning before anything is built: planning and playing take
# about its own length on two cores (the arm optimiser ~0.05 of it, the simulation the rest).
LONG_PERFORMANCE_S = 120.0
PROGRESS_LOG_FRACTION = 0.1  # long performances also log their progress at every tenth
VIDEO_CAMERA = "front"
VIDEO_SIZE = (360, 480)  # height, width


def run_path(out: str | None, job: str) -> Path:
    """Where a job writes: ``out``, or ``runs/<job>/<timestamp>``; not created."""
    return Path(out) if out else Path("runs") / job / time.strftime("%Y%m%d-%H%M%S")


def run_dir(out: str | None, job: str) -> Path:
    path = run_path(out, job)
    path.mkdir(parents=True, exist_ok=True)
    return path


def _pose(pos, mat) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = np.asarray(mat).reshape(3, 3)
    T[:3, 3] = pos
    return T


def arm_frames(task, physics, hand: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For one arm at the episode's start: its base pose, the stick's pose in its flange frame
    (the settled grasp) and its joint angles."""
    d = physics.data.ptr
    arm = task.arms[hand]
    base_id = physics.bind(arm.mjcf_model.find("body", "link0")).element_id
    flange = physics.bind(arm.flange).element_id
    stick = task._stick_body[hand]
    grasp = np.linalg.inv(_pose(d.site_xpos[flange], d.site_xmat[flange])) @ _pose(d.xpos[stick], d.xmat[stick])
    return _pose(d.xpos[base_id], d.xmat[base_id]), grasp, d.qpos[task._arm_joint_qadr[hand]].copy()


def arm_plan_for(task, physics, costs=None):
    """The ``ArmPlan`` that carries each settled stick along the task's stick plan (``costs``: an
    ``ArmCosts``, by default ``conf/planner``'s defaults)."""
    from dexdrummer.envs.models.drumstick import BUTT_X, TIP_X
    from dexdrummer.planning.arm import ArmCosts, plan_arm
    from dexdrummer.planning.types import ArmPlan

    costs = costs or ArmCosts()

    q = []
    for h in range(task.n_hands):
        base, grasp, q0 = arm_frames(task, physics, h)
        q.append(plan_arm(task.plan, h, base, grasp, np.array([TIP_X, 0, 0]), np.array([BUTT_X, 0, 0]), q0,
                          costs))
    return ArmPlan(np.stack(q), task.plan.dt)


def servo_commands(q: np.ndarray, dt: float, lag_s: float | None = None) -> np.ndarray:
    """Joint commands ``(..., T, 7)`` under which servos with a first-order lag follow ``q``:
    ``u = q + lag * dq/dt``. The Panda's servos are overdamped (kv/kp = 0.1 s); without the lead
    the arm tracks a rounded, smaller, later stroke. (A one-sided difference, which drives a
    stroke's bottom sample through the head, hit harder but shook the stick in the hand.)"""
    from dexdrummer.envs.scripted import SERVO_LAG_S

    lag = SERVO_LAG_S if lag_s is None else lag_s
    return q + lag * np.gradient(q, dt, axis=-2)


def open_loop(task, arm_plan):
    """The action function of the planner alone: the plan's arm commands, the grasp held."""
    import torch

    commands = servo_commands(arm_plan.q, arm_plan.dt)
    hold = task.hold_action().reshape(task.n_hands, -1)
    last = commands.shape[1] - 1

    def act(td, k: int):
        action = hold.copy()
        action[:, :7] = task.normalise_arm(commands[:, min(k, last)])
        td["action"] = torch.as_tensor(action.reshape(-1), dtype=torch.float32)
        return td

    return act


def finger_loop(task, physics, params):
    """The action function of finger strokes alone (``planner.stroke=fingers``): each arm holds
    its stick's settled tip ``params.lift`` above the one piece its hand plays, and the fingers
    strike at the hand's hit times (``planning.finger_stroke``) around the settled grasp."""
    import torch

    from dexdrummer.config import ConfigError
    from dexdrummer.envs.scripted import plan_stroke
    from dexdrummer.planning.finger_stroke import finger_offsets, score_profile

    if task.cfg.grasp_mode != "reactive":
        raise ConfigError("planner.stroke=fingers needs the reactive grasp (grasp=reactive)")
    hand_of = np.asarray(task.hands_of_hits.hand_of_hit)
    hold = task.hold_action().reshape(task.n_hands, -1)
    dt, n = task.cfg.control_timestep, task.n_steps
    t = np.arange(1, n + 1) * dt + params.lead_s
    arm = np.zeros((task.n_hands, 7))
    fingers = np.repeat(task.settled.hand_targets[:, None], n, axis=1)
    start = task.settled.qpos[task._arm_joint_qadr]
    for h in range(task.n_hands):
        mine = [hit for hit, owner in zip(task.score.hits, hand_of) if owner == h]
        pieces = sorted({hit.piece for hit in mine})
        if len(pieces) > 1:
            raise ConfigError(f"planner.stroke=fingers plays one piece per hand; the {('right', 'left')[h]} hand "
                              f"has {', '.join(pieces)}")
        if not pieces:
            arm[h] = start[h]
            continue
        arm[h] = plan_stroke(task, physics, h, pieces[0], lift=params.lift, press=0.0).q_top
        profile = score_profile(t, np.array([hit.time_s for hit in mine]), params.max_stroke_s)
        fingers[h] += finger_offsets(profile, params)
    ramp = max(int(round(0.3 / dt)), 1)  # the lead-in brings the arm over the piece

    def act(td, k: int):
        action = hold.copy()
        a = min(k / ramp, 1.0)
        action[:, :7] = task.normalise_arm(start + a * (arm - start))
        action[:, 7:] = task.normalise_hand(fingers[:, min(k, n) - 1])
        td["action"] = torch.as_tensor(action.reshape(-1), dtype=torch.float32)
        return td

    return act


def finger_params(cfg):
    """``FingerStrokeParams`` from a composed config's ``planner.fingers``."""
    from dexdrummer.config import ConfigError
    from dexdrummer.planning.finger_stroke import params_from_config

    try:
        return params_from_config(cfg.planner.get("fingers"))
    except ValueError as exc:
        raise ConfigError(str(exc)) from None


def perform(env, act, video: bool = False, progress: bool = True) -> dict:
    """One episode with ``act(td, k)`` setting the action of step ``k`` (from 1); returns what
    was recorded: tip errors, arm energy, held flags, reward terms and (``video``) frames."""
    from tqdm import tqdm

    base = env.base_env if hasattr(env, "base_env") else env
    task = base.task
    td = env.reset()
    tips, energy, held, speed, frames, terms = [], [], [], [], [], {}
    # tqdm draws on a terminal; a long run also logs a line at every tenth (for logs and pipes).
    every = max(int(task.n_steps * PROGRESS_LOG_FRACTION), 1) if progress and task.n_steps * task.cfg.control_timestep \
        >= LONG_PERFORMANCE_S else 0
    t0 = time.perf_counter()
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
        speed.append(float(info["arm_speed_ratio"].max()))
        if "reward_terms" in td.keys():
            for name, value in td["reward_terms"].items():
                terms[name] = terms.get(name, 0.0) + float(value)
        if video:
            frames.append(base.physics.render(*VIDEO_SIZE, camera_id=VIDEO_CAMERA))
        if td["done"].item():
            break
    return {"tip_error": np.array(tips), "energy": np.array(energy), "held": np.array(held),
            "arm_speed_ratio": np.array(speed), "frames": frames, "reward_terms": terms}


def performance_metrics(task, record: dict) -> tuple[dict, object]:
    """Scores a recorded performance against the task's score: the metrics and the match."""
    from dexdrummer.music.metrics import match_hits

    match = match_hits(task.score, task.played_score(), task.cfg.hit_window_s)
    mean = lambda key: float(record[key].mean()) if len(record[key]) else 0.0  # noqa: E731
    mean_over = lambda key, limit: float((record[key] > limit).mean()) if len(record[key]) else 0.0  # noqa: E731
    return {
        "song": task.score.name, "task": task.cfg.name, "n_hands": task.n_hands, **match.to_dict(),
        "stick_hold_ratio": mean("held"), "stick_tip_trajectory_error_m": mean("tip_error"),
        "arm_energy": mean("energy"), "n_matched": len(match.matches),
        # the arms' peak joint speed over the Panda's velocity limits, and the share of control steps above 1
        "max_arm_speed_ratio": float(record["arm_speed_ratio"].max()) if len(record["arm_speed_ratio"]) else 0.0,
        "arm_speed_over_limit": mean_over("arm_speed_ratio", 1.0),
        "reward_terms_sum": record["reward_terms"],  # each term, unweighted, summed over the performance
    }, match


def write_performance(out: Path, task, record: dict, metrics: dict, match) -> None:
    """``metrics.json``, ``played.mid``, ``timeline.png`` and (with frames) ``video.mp4`` in ``out``."""
    from dexdrummer.music.midi import save_midi

    played = task.played_score()
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2))
    save_midi(played, out / "played.mid")
    timeline_png(task.score, played, match, out / "timeline.png", task.score.name)
    if record["frames"]:
        import imageio.v2 as imageio

        imageio.mimwrite(out / "video.mp4", record["frames"], fps=round(1 / task.cfg.control_timestep),
                         macro_block_size=8)


def timeline_png(reference, played, match, path: Path, title: str) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from dexdrummer.kit import PIECES

    fig, ax = plt.subplots(figsize=(11, 3.6))
    rows = {p: i for i, p in enumerate(PIECES)}
    matched_ref = {a for a, _ in match.matches}
    matched_est = {b for _, b in match.matches}
    for i, h in enumerate(reference):
        ax.scatter(h.time_s, rows[h.piece], s=70, facecolors="none",
                   edgecolors="tab:green" if i in matched_ref else "tab:red", linewidths=1.5)
    for j, h in enumerate(played):
        ax.scatter(h.time_s, rows[h.piece], s=18, color="tab:green" if j in matched_est else "tab:orange")
    ax.set_yticks(range(len(PIECES)), PIECES)
    ax.set_xlabel("time (s)")
    ax.set_title(f"{title}: F1 {match.f1:.2f}  (rings: score, green matched, red missed; dots: played, "
                 f"orange extra)", fontsize=9)
    ax.grid(axis="x", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def arm_costs(cfg):
    """The arm optimiser's ``ArmCosts`` from a composed config's ``planner.arm``."""
    from omegaconf import OmegaConf

    from dexdrummer.config import typed
    from dexdrummer.planning.arm import ArmCosts

    if cfg.get("planner") is None or cfg.planner.get("arm") is None:
        return ArmCosts()
    return typed(ArmCosts, OmegaConf.to_container(cfg.planner.arm, resolve=True), "planner.arm")


def _best_f1(n_hits: int, n_dropped: int) -> float:
    """The F1 of a performance that plays every planned hit and nothing else."""
    played = n_hits - n_dropped
    return 2 * played / (n_hits + played) if n_hits else 1.0


def warn_if_long(task_cfg) -> None:
    """A warning before a long performance is planned: how long, how many hits, and how to play a part."""
    from dexdrummer.envs.task import build_score
    from dexdrummer.kit import load_kit_layout

    score, _ = build_score(task_cfg, load_kit_layout(task_cfg.kit).piece_names)
    seconds = score.end_s + task_cfg.tail_s
    if seconds >= LONG_PERFORMANCE_S:
        log.warning("%s: %d hits over %.0f s (%.2f hits/s); planning and playing take about that long or longer "
                    "here, with progress logged every tenth (segment.duration_s=S plays a part)", score.name,
                    len(score), seconds, len(score) / max(score.end_s, 1e-9))


def play(cfg) -> dict:
    """The whole job for a composed config; returns the metrics."""
    from omegaconf import OmegaConf

    from dexdrummer.envs.torchrl_env import make_env, task_config_from

    task_cfg = task_config_from(cfg)
    costs = arm_costs(cfg)  # a bad planner config fails here, before anything is written
    stroke = cfg.planner.get("stroke", "arm") if cfg.get("planner") is not None else "arm"
    if stroke not in ("arm", "fingers"):
        from dexdrummer.config import ConfigError

        raise ConfigError(f"planner.stroke must be 'arm' or 'fingers', not {stroke!r}")
    fingers = finger_params(cfg) if stroke == "fingers" else None
    warn_if_long(task_cfg)
    t0 = time.perf_counter()
    reward = OmegaConf.to_container(cfg.reward, resolve=True) if cfg.get("reward") is not None else None
    env = make_env(task_cfg, seed=int(cfg.get("seed", 0)), reward=reward)  # a bad song or config fails here
    env.reset()
    out = run_dir(cfg.get("out"), "play")
    (out / "config.yaml").write_text(OmegaConf.to_yaml(cfg, resolve=True))
    task = env.base_env.task
    log.info("planning %s: %d hits over %.1f s, %d hands", task.score.name, len(task.score), task.episode_s,
             task.n_hands)
    if task.hands_of_hits.n_dropped:
        log.warning("the planner leaves out %d of the %d hits (%.0f%%): F1 can reach at most %.2f",
                    task.hands_of_hits.n_dropped, len(task.score), 100 * task.hands_of_hits.n_dropped / len(task.score),
                    _best_f1(len(task.score), task.hands_of_hits.n_dropped))
    if fingers is not None:
        act = finger_loop(task, env.base_env.physics, fingers)
    else:
        act = open_loop(task, arm_plan_for(task, env.base_env.physics, costs))
    plan_s = time.perf_counter() - t0
    record = perform(env, act, video=bool(cfg.get("video", True)),
                     progress=bool(cfg.get("progress", True)))
    metrics, match = performance_metrics(task, record)
    metrics.update({"dropped_by_planner": task.hands_of_hits.dropped_by_piece, "plan_s": plan_s,
                    "wall_s": time.perf_counter() - t0})
    write_performance(out, task, record, metrics, match)
    metrics["out"] = str(out)
    return metrics
