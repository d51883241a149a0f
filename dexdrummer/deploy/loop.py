"""The 20 Hz deployment loop: robot state and the tracked stick in, joint targets out.

Closed loop, per tick (``run_closed_loop``): read the joints, take a camera frame, track the
painted butt, build the policy's observation (``OBSERVATION_KEYS`` in order, float32):

- ``arm_qpos``, ``hand_qpos``: the joint readings;
- ``stick_tail_pos``: the tracked paint centre moved back to the stick's tail point along the
  stick axis (the paint's centre is ``paint_offset`` toward the tip from the tail);
- ``stick_head_pos``: the tracked tail plus the stick's length along the axis that forward
  kinematics of the read joints and the settled grasp predict (``DeployStage.predict_stick``, on
  an ``MjData`` of its own: the kinematics a real deployment runs from the robot's model);
- ``stick_grasped``: 1 when the tracked tail is within the grasp's ``held_radius`` of where
  kinematics and the settled grasp put it;
- ``plan_stick_*``, ``prev_drum``, ``next_drum``, ``time_to_next_hit``: the task's plan and score
  at this tick and the robot clock (``SongTask.schedule_features``);

then run the exported policy, map its action to joint targets as training's ``ResidualAction``
does (``ResidualMap``: the planner's nominal arm command + ``arm_scale`` x action, fingers round
the settled grasp + ``hand_scale`` x action), send them, and sleep to the next 50 ms tick of the
wall clock. It stops safely (``robot.hold()``, and a one-line ``stop_reason``) when the tracker
has lost the stick (no paint for longer than its hold), when an arm joint reads outside the
Panda's limits less a margin, or when a tick's work takes longer than a period (an overrun).

Open loop (``run_open_loop``): the joint targets of a clean simulated episode of the same
policy (``record_clean_episode``: no latency, no noise, the simulator's exact observations)
sent at 20 Hz with no feedback; the same joint-limit and overrun stops.

``deploy`` is the ``dexdrummer deploy`` job: it exports the checkpoint's policy, loads it back
through ``load_policy`` and runs it on the robot.
"""

from __future__ import annotations

import csv
import json
import logging
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dexdrummer.errors import DexDrummerError

log = logging.getLogger(__name__)

ROBOTS = ("sim_twin",)
MODES = ("closed", "open")
CSV_COLUMNS = ("tick", "wall_s", "period_ms", "compute_ms", "read_ms", "camera_ms", "tracker_ms", "policy_ms",
               "send_ms", "tracker_confident", "tracker_age_s", "tracker_pixels", "stick_grasped_est")


class DeployError(DexDrummerError):
    """A deployment that cannot start: an unknown robot or mode, a policy that does not fit its task."""


class SafeStop(Exception):
    """Raised inside a tick to stop the loop with the robot holding; its message is the reason."""


@dataclass(frozen=True)
class LoopConfig:
    """The loop's pace and limits (``conf/deploy/sim_twin.yaml``: ``loop``)."""

    period_s: float = 0.05
    joint_limit_margin_rad: float = 0.02
    overrun_factor: float = 1.0  # a tick whose work takes longer than this many periods stops the loop
    policy_threads: int = 1
    warmup_calls: int = 5

    @classmethod
    def from_dict(cls, cfg: Mapping[str, Any], period_s: float) -> LoopConfig:
        try:
            c = cls(period_s=float(period_s), joint_limit_margin_rad=float(cfg.get("joint_limit_margin_rad", 0.02)),
                    overrun_factor=float(cfg.get("overrun_factor", 1.0)),
                    policy_threads=int(cfg.get("policy_threads", 1)), warmup_calls=int(cfg.get("warmup_calls", 5)))
        except (TypeError, ValueError) as exc:
            raise DeployError(f"deploy.loop: {exc}") from None
        if c.overrun_factor <= 0 or c.joint_limit_margin_rad < 0 or c.policy_threads < 1:
            raise DeployError("deploy.loop: overrun_factor must be positive, joint_limit_margin_rad >= 0, "
                              "policy_threads >= 1")
        return c


# The controller's model of the task -------------------------------------------------------------

class DeployStage:
    """What the controller knows of the task, from its own copy of the twin model: the score and
    the stick plan, the settled grasp, the planner's nominal arm commands, and kinematics.

    Built from the task config alone (the real robot's controller has no simulator state to read).
    """

    def __init__(self, task_cfg, planner=None, seed: int = 0):
        import mujoco

        from dexdrummer.envs.composer_env import make_composer_env
        from dexdrummer.envs.nominal import nominal_for

        self.env = make_composer_env(task_cfg, seed=seed)
        self.env.reset()  # settles the grasp, plans the stick
        task, physics = self.env.task, self.env.physics
        self.task, self.physics = task, physics
        self.n_hands = task.n_hands
        self.n_steps = task.n_steps
        self.dt = task.control_timestep
        m = physics.model
        self._arm_qadr, self._hand_qadr = task.arm_joint_qadr, task.hand_joint_qadr
        self.arm_range, self.hand_range = task.arm_range, task.hand_range
        s = task.settled
        self.start_arm = s.qpos[self._arm_qadr].copy()
        self.hand_targets = s.hand_targets.copy()
        self.nominal = nominal_for(task, physics, planner)  # the planner's joint targets per step
        # Kinematics on an MjData of its own.
        self._model = m.ptr
        self._data = mujoco.MjData(self._model)
        self._data.qpos[:] = s.qpos
        self._palm = np.array([physics.bind(h.palm).element_id for h in task.hands])
        self._fulcrum_in_palm = s.fulcrum_in_palm.copy()
        axis = s.tip_in_palm - s.fulcrum_in_palm
        self._axis_in_palm = axis / np.linalg.norm(axis, axis=1, keepdims=True)
        # The stick's geometry along its axis, from the model: tail and tip sites, the paint's centre.
        stick = task.sticks[0]
        tail_x = m.site_pos[physics.bind(stick.tail).element_id][0]
        tip_x = m.site_pos[physics.bind(stick.tip).element_id][0]
        paint_x = m.geom_pos[m.name2id(f"{stick.mjcf_model.model}/paint", "geom")][0]
        self.tail_x = float(tail_x)
        self.stick_length = float(tip_x - tail_x)  # tail site to tip site
        self.paint_offset = float(paint_x - tail_x)  # the paint's centre, toward the tip from the tail
        self.held_radius = float(task.grasp_spec.held_radius)

    def predict_stick(self, arm_q: np.ndarray, hand_q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(tail (n_hands, 3), unit axis toward the tip (n_hands, 3)) where the joints and the
        settled grasp put the stick, in the robot frame."""
        import mujoco

        d = self._data
        d.qpos[self._arm_qadr] = arm_q
        d.qpos[self._hand_qadr] = hand_q
        mujoco.mj_kinematics(self._model, d)
        R = d.xmat[self._palm].reshape(-1, 3, 3)
        fulcrum = d.xpos[self._palm] + np.einsum("hij,hj->hi", R, self._fulcrum_in_palm)
        axis = np.einsum("hij,hj->hi", R, self._axis_in_palm)
        return fulcrum + self.tail_x * axis, axis

    def close(self) -> None:
        self.env.close()


class ResidualMap:
    """The policy's action in [-1, 1] to joint targets in radians, as ``ResidualAction`` does."""

    def __init__(self, stage: DeployStage, agent: Mapping[str, Any]):
        from dexdrummer.agents.residual import CONTROLS

        control = agent["control"]
        if control not in CONTROLS:
            raise DeployError(f"unknown control {control!r} in the policy's description (controls: "
                              f"{', '.join(CONTROLS)})")
        self.n_hands = stage.n_hands
        self.reactive = agent.get("grasp_mode", stage.task.cfg.grasp_mode) == "reactive"
        steps = len(stage.nominal.arm)
        if control == "scratch":
            self.base = np.repeat(stage.start_arm[None], steps, axis=0)
            self.hand_base = np.repeat(stage.hand_targets[None], steps, axis=0)
            self.arm_scale = float(agent["scratch_arm_scale"])
        else:
            self.base, self.hand_base = stage.nominal.arm, stage.nominal.hand
            self.arm_scale = 0.0 if control == "planner_only" else float(agent["arm_scale"])
        self.hand_scale = float(agent["hand_scale"])
        self.arm_range, self.hand_range = stage.arm_range, stage.hand_range
        self.per_hand = 7 + (self.hand_range.shape[1] if self.reactive else 0)  # the hand model's joints

    def targets(self, sent: int, action) -> tuple[np.ndarray, np.ndarray]:
        """Targets of the command after ``sent`` commands (the plan's command ``sent + 1``)."""
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(self.n_hands, self.per_hand), -1.0, 1.0)
        k = min(sent + 1, len(self.base) - 1)
        arm = np.clip(self.base[k] + self.arm_scale * a[:, :7], self.arm_range[..., 0], self.arm_range[..., 1])
        hand = self.hand_base[k].copy()
        if self.reactive:
            hand = np.clip(hand + self.hand_scale * a[:, 7:], self.hand_range[..., 0], self.hand_range[..., 1])
        return arm, hand


class ObservationBuilder:
    """The policy's observation from joint readings, the tracked paint and the schedule."""

    def __init__(self, stage: DeployStage, meta: Mapping[str, Any]):
        if stage.n_hands != 1:
            raise DeployError("the stick tracker follows one painted stick: deployment is for one-hand tasks")
        check_policy_fits(stage, meta)
        self.stage = stage
        self.keys = list(meta["observation_keys"])
        self.obs_dim = int(meta["obs_dim"])

    def build(self, step: int, t: float, arm_q, hand_q, paint) -> tuple[np.ndarray, dict]:
        s = self.stage
        tail_fk, axis = s.predict_stick(arm_q, hand_q)
        tail = np.asarray(paint, dtype=np.float64)[None] - s.paint_offset * axis
        head = tail + s.stick_length * axis
        grasped = (np.linalg.norm(tail - tail_fk, axis=1) <= s.held_radius).astype(np.float64)
        f = s.task.schedule_features(step, t)
        parts = {"arm_qpos": arm_q, "hand_qpos": hand_q, "stick_head_pos": head, "stick_tail_pos": tail,
                 "plan_stick_head": f["plan_ahead"][0], "plan_stick_tail": f["plan_ahead"][1],
                 "stick_grasped": grasped, "prev_drum": f["prev_drum"], "next_drum": f["next_drum"],
                 "time_to_next_hit": f["time_to_next_hit"]}
        obs = np.concatenate([np.ravel(parts[k]) for k in self.keys]).astype(np.float32)
        return obs, {"tail": tail, "head": head, "tail_fk": tail_fk, "grasped": grasped}


def check_policy_fits(stage: DeployStage, meta: Mapping[str, Any]) -> None:
    """The exported policy's observation and action must be the task's."""
    from dexdrummer.envs.torchrl_env import OBSERVATION_KEYS

    dims = stage.task.observation_dims()
    keys, sizes = list(meta["observation_keys"]), [int(s) for s in meta["observation_sizes"]]
    if keys != list(OBSERVATION_KEYS) or sizes != [dims[k] for k in OBSERVATION_KEYS]:
        raise DeployError(f"the policy's observation ({dict(zip(keys, sizes))}) is not its task's "
                          f"({ {k: dims[k] for k in OBSERVATION_KEYS} })")
    if int(meta["action_dim"]) != stage.task.action_dim:
        raise DeployError(f"the policy gives {meta['action_dim']} actions, its task takes {stage.task.action_dim}")


def exact_observation(task, physics) -> np.ndarray:
    """The simulator's own observation, as ``DrumEnv`` concatenates it."""
    from dexdrummer.envs.torchrl_env import OBSERVATION_KEYS

    obs = task.observation(physics)
    return np.concatenate([np.ravel(obs[k]) for k in OBSERVATION_KEYS]).astype(np.float32)


def policy_fn(module, threads: int | None = None) -> Callable[[np.ndarray], np.ndarray]:
    """A numpy-in, numpy-out call of an exported policy (``load_policy``'s module)."""
    import torch

    if threads is not None:
        torch.set_num_threads(threads)

    def act(obs: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return module(torch.from_numpy(obs)).numpy()

    return act


# The loop -------------------------------------------------------------------------------------

@dataclass
class LoopResult:
    mode: str
    rows: list[dict]
    stop_reason: str | None
    period_s: float
    extra: dict = field(default_factory=dict)

    @property
    def completed(self) -> bool:
        return self.stop_reason is None


def _limits(margin: float) -> tuple[np.ndarray, np.ndarray]:
    from dexdrummer.envs.models.panda import Q_MAX, Q_MIN

    return Q_MIN + margin, Q_MAX - margin


def check_joint_limits(arm_q: np.ndarray, lo: np.ndarray, hi: np.ndarray, margin: float) -> None:
    bad = np.argwhere((arm_q < lo) | (arm_q > hi))
    if len(bad):
        h, j = (int(x) for x in bad[0])
        raise SafeStop(f"joint limit: arm {h} joint {j + 1} reads {arm_q[h, j]:.3f} rad, outside "
                       f"[{lo[j]:.3f}, {hi[j]:.3f}] (the Panda's limits less {margin:g} rad)")


def _read_checked(robot, lo: np.ndarray, hi: np.ndarray, margin: float, row: dict):
    """The robot's state, its read time logged in ``row``, the joint limits checked (a ``SafeStop``
    beyond them); returns the state and the clock after the read."""
    t0 = time.perf_counter()
    state = robot.read_state()
    t1 = time.perf_counter()
    row["read_ms"] = (t1 - t0) * 1000
    check_joint_limits(state.arm_q, lo, hi, margin)
    return state, t1


def _paced(n_ticks: int, tick: Callable[[int, dict], None], robot, cfg: LoopConfig, mode: str) -> LoopResult:
    """Runs ``tick`` ``n_ticks`` times at the wall clock's period; the first stop holds the robot."""
    period = cfg.period_s
    rows: list[dict] = []
    reason = None
    origin = began = time.perf_counter()
    previous = None
    for k in range(n_ticks):
        start = time.perf_counter()
        row = {"tick": k, "wall_s": start - began,
               "period_ms": float("nan") if previous is None else (start - previous) * 1000}
        previous = start
        try:
            tick(k, row)
        except SafeStop as stop:
            reason = str(stop)
        except BaseException:  # anything unforeseen (a robot error, Ctrl-C): hold first, then report it
            robot.hold()
            raise
        took = time.perf_counter() - start
        row["compute_ms"] = took * 1000
        rows.append(row)
        if reason is None and took > cfg.overrun_factor * period:
            reason = (f"overrun: tick {k} took {took * 1000:.1f} ms, more than "
                      f"{cfg.overrun_factor * period * 1000:.0f} ms")
        if reason is not None:
            robot.hold()
            log.warning("stopped at tick %d, the robot holding: %s", k, reason)
            break
        # Sleep to the next tick of a fixed grid (no drift); a late tick starts a new grid.
        wake = origin + (k + 1) * period
        now = time.perf_counter()
        if wake > now:
            time.sleep(wake - now)
        else:
            origin = now - (k + 1) * period
    return LoopResult(mode, rows, reason, period)


def run_closed_loop(policy, meta: Mapping[str, Any], stage: DeployStage, robot, tracker, cfg: LoopConfig) -> LoopResult:
    """The policy on the robot, closed through the joints and the tracker (the module docstring)."""
    builder = ObservationBuilder(stage, meta)
    mapping = ResidualMap(stage, meta["agent"])
    lo, hi = _limits(cfg.joint_limit_margin_rad)
    act = policy_fn(policy, cfg.policy_threads)
    for _ in range(cfg.warmup_calls):  # TorchScript optimises on its first calls
        act(np.zeros(builder.obs_dim, dtype=np.float32))
    first = robot.camera_frame()  # the first render makes the rendering context
    tracker.update(first.rgb, first.depth, first.time_s)
    clock0 = robot.read_state().time_s

    def tick(k: int, row: dict) -> None:
        state, t1 = _read_checked(robot, lo, hi, cfg.joint_limit_margin_rad, row)
        frame = robot.camera_frame()
        t2 = time.perf_counter()
        estimate = tracker.update(frame.rgb, frame.depth, frame.time_s)
        t3 = time.perf_counter()
        row.update(camera_ms=(t2 - t1) * 1000, tracker_ms=(t3 - t2) * 1000, tracker_confident=int(estimate.confident),
                   tracker_age_s=estimate.age_s, tracker_pixels=estimate.n_pixels)
        if estimate.lost:
            raise SafeStop(f"tracker lost: no paint seen for {estimate.age_s:.2f} s (hold "
                           f"{tracker.cfg.hold_s:g} s) at tick {k}")
        obs, extra = builder.build(k, state.time_s - clock0, state.arm_q, state.hand_q, estimate.position)
        row["stick_grasped_est"] = float(extra["grasped"][0])
        t4 = time.perf_counter()
        action = act(obs)
        t5 = time.perf_counter()
        row["policy_ms"] = (t5 - t4) * 1000
        arm, hand = mapping.targets(k, action)
        robot.send_targets(arm, hand)
        row["send_ms"] = (time.perf_counter() - t5) * 1000

    return _paced(stage.n_steps, tick, robot, cfg, "closed")


def run_open_loop(targets: Sequence[tuple[np.ndarray, np.ndarray]], robot, cfg: LoopConfig) -> LoopResult:
    """Recorded joint targets sent at the loop's period, no feedback (joint limits still watched)."""
    lo, hi = _limits(cfg.joint_limit_margin_rad)

    def tick(k: int, row: dict) -> None:
        _, t1 = _read_checked(robot, lo, hi, cfg.joint_limit_margin_rad, row)
        arm, hand = targets[k]
        robot.send_targets(arm, hand)
        row["send_ms"] = (time.perf_counter() - t1) * 1000

    return _paced(len(targets), tick, robot, cfg, "open")


@dataclass
class CleanEpisode:
    targets: list[tuple[np.ndarray, np.ndarray]]
    metrics: dict
    robot: Any


def record_clean_episode(policy, meta: Mapping[str, Any], stage: DeployStage, task_cfg,
                         deploy_cfg: Mapping[str, Any], seed: int = 0) -> CleanEpisode:
    """The policy's joint targets on a clean twin: no latency, no noise, the simulator's exact
    observations (what ``DrumEnv`` gives the policy in training and evaluation), not paced."""
    from dexdrummer.deploy.robot import SimTwinRobot, TwinSettings
    from dexdrummer.performance import performance_metrics

    robot = SimTwinRobot(task_cfg, deploy_cfg, TwinSettings(latency_s=0.0, noise_std=0.0, seed=seed, camera=False))
    mapping = ResidualMap(stage, meta["agent"])
    act = policy_fn(policy)
    targets = []
    for k in range(stage.n_steps):
        arm, hand = mapping.targets(k, act(exact_observation(robot.task, robot.physics)))
        robot.send_targets(arm, hand)
        targets.append((arm, hand))
        if robot.finished:
            break
    metrics, _ = performance_metrics(robot.task, robot.performance_record())
    return CleanEpisode(targets, metrics, robot)


# Timing ---------------------------------------------------------------------------------------

def _stats(values: Sequence[float]) -> dict:
    v = np.array([x for x in values if x is not None and np.isfinite(x)], dtype=np.float64)
    if not len(v):
        return {"mean": None, "p95": None, "max": None}
    return {"mean": float(v.mean()), "p95": float(np.percentile(v, 95)), "max": float(v.max())}


def timing_summary(result: LoopResult, tolerance_ms: float = 5.0) -> dict:
    """Period (against the target), compute and policy latency, overruns, and why the loop stopped."""
    target = result.period_s * 1000
    rows = result.rows
    periods = np.array([r["period_ms"] for r in rows[1:]], dtype=np.float64)
    dev = np.abs(periods - target)
    compute = _stats(r["compute_ms"] for r in rows)
    policy = _stats(r.get("policy_ms") for r in rows)
    twin = _stats(r.get("read_ms", 0.0) + r.get("camera_ms", 0.0) + r.get("send_ms", 0.0) for r in rows)
    confident = [r["tracker_confident"] for r in rows if "tracker_confident" in r]
    ages = [r["tracker_age_s"] for r in rows if "tracker_age_s" in r and np.isfinite(r["tracker_age_s"])]
    return {
        "mode": result.mode, "n_ticks": len(rows), "completed": result.completed,
        "stop_reason": result.stop_reason,
        "period_target_ms": target,
        "period_mean_ms": float(periods.mean()) if len(periods) else None,
        "period_std_ms": float(periods.std()) if len(periods) else None,
        "period_max_abs_dev_ms": float(dev.max()) if len(periods) else None,
        "period_tolerance_ms": tolerance_ms,
        "period_within_tolerance": bool(len(periods) and dev.max() <= tolerance_ms),
        "period_fraction_within_tolerance": float((dev <= tolerance_ms).mean()) if len(periods) else None,
        "compute_mean_ms": compute["mean"], "compute_p95_ms": compute["p95"], "compute_max_ms": compute["max"],
        "policy_latency_mean_ms": policy["mean"], "policy_latency_p95_ms": policy["p95"],
        "policy_latency_max_ms": policy["max"],
        # The twin's own work inside a tick (reading, rendering, stepping the simulation), which a
        # real robot and camera do outside the controller.
        "robot_side_mean_ms": twin["mean"], "robot_side_p95_ms": twin["p95"],
        "overruns": int(sum(r["compute_ms"] > target for r in rows)),
        "tracker_confident_fraction": float(np.mean(confident)) if confident else None,
        "tracker_max_age_s": float(max(ages)) if ages else None,
        **result.extra,
    }


def write_timing(out: Path, result: LoopResult) -> dict:
    """``timing.csv`` (one row per tick) and ``timing.json`` (``timing_summary``) in ``out``."""
    out = Path(out)
    with open(out / "timing.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CSV_COLUMNS, extrasaction="ignore")
        w.writeheader()
        for r in result.rows:
            w.writerow({k: (f"{r[k]:.4f}" if isinstance(r.get(k), float) else r.get(k, "")) for k in CSV_COLUMNS})
    summary = timing_summary(result)
    (out / "timing.json").write_text(json.dumps(summary, indent=2))
    return summary


# The job --------------------------------------------------------------------------------------

def load_twin_config(overrides: Sequence[str] = ()) -> dict:
    """``conf/deploy/sim_twin.yaml`` (the tracker's settings and the twin's) as a plain dict."""
    from omegaconf import OmegaConf

    from dexdrummer.config import compose

    return OmegaConf.to_container(compose(["+deploy=sim_twin", *overrides]).deploy, resolve=True)


def _number(own: Mapping[str, str], key: str, default: float) -> float:
    from dexdrummer.config import ConfigError

    try:
        return float(own.get(key, default))
    except ValueError:
        raise ConfigError(f"{key} must be a number, got {own[key]!r}") from None


def deploy(own: Mapping[str, str], run_overrides=None, deploy_overrides: Sequence[str] = ()) -> dict:
    """``dexdrummer deploy``: the checkpoint's policy on a robot, scored; writes the run directory.

    ``own``: ``checkpoint``, ``robot``, ``mode``, ``latency_ms``, ``noise_std``, ``out``;
    ``run_overrides``: put on the run's own config (``song=...``); ``deploy_overrides``:
    ``deploy.KEY=VALUE`` for ``conf/deploy/sim_twin.yaml``.
    """
    from omegaconf import OmegaConf

    from dexdrummer.agents.checkpoint import existing_checkpoint, load_checkpoint
    from dexdrummer.config import ConfigError

    twin_cfg = load_twin_config(deploy_overrides)
    robot_kind = own.get("robot", twin_cfg.get("robot", "sim_twin"))
    if robot_kind not in ROBOTS:
        raise DeployError(f"unknown robot {robot_kind!r} (robots: {', '.join(ROBOTS)})")
    mode = own.get("mode", twin_cfg.get("mode", "closed"))
    if mode not in MODES:
        raise DeployError(f"mode must be closed or open, not {mode!r}")
    twin_cfg["latency_ms"] = _number(own, "latency_ms", twin_cfg.get("latency_ms", 20.0))
    twin_cfg["noise_std"] = _number(own, "noise_std", twin_cfg.get("noise_std", 0.0))
    if not own.get("checkpoint"):
        raise ConfigError("deploy needs checkpoint=PATH (a run directory or a .pt file)")
    existing_checkpoint(own["checkpoint"], prefer="best")  # a missing one refused before torch is imported
    from dexdrummer.agents.evaluate import checked_run_overrides
    from dexdrummer.agents.setup import agent_config, planner_for, task_configs
    from dexdrummer.deploy.export import export_policy, load_policy
    from dexdrummer.deploy.robot import SimTwinRobot, TwinSettings
    from dexdrummer.deploy.tracker import StickTracker, TrackerConfig
    from dexdrummer.performance import performance_metrics, run_dir, write_performance

    settings = TwinSettings.from_dict(twin_cfg)
    state = load_checkpoint(own["checkpoint"], prefer="best")  # a run directory: the policy eval plays
    t0 = time.perf_counter()
    run_cfg = OmegaConf.create(state["config"])
    run_cfg = OmegaConf.merge(run_cfg, checked_run_overrides(run_cfg, run_overrides or OmegaConf.create({})))
    _, task_cfg, _ = task_configs(run_cfg)
    planner = planner_for(run_cfg, agent_config(run_cfg), task_cfg)
    out = run_dir(own.get("out"), "deploy")
    policy_path = export_policy(state, out / "policy.pt")
    policy, meta = load_policy(policy_path)
    (out / "config.yaml").write_text(OmegaConf.to_yaml(OmegaConf.create(
        {"run": OmegaConf.to_container(run_cfg, resolve=True), "deploy": twin_cfg, "robot": robot_kind, "mode": mode,
         "checkpoint": str(own["checkpoint"])})))
    loop_cfg = LoopConfig.from_dict(twin_cfg.get("loop", {}), task_cfg.control_timestep)
    stage = DeployStage(task_cfg, planner, seed=int(run_cfg.get("seed", 0)))
    check_policy_fits(stage, meta)
    extra: dict = {}
    if mode == "open":
        clean = record_clean_episode(policy, meta, stage, task_cfg, twin_cfg, seed=settings.seed)
        extra["clean_f1"] = clean.metrics["f1"]
        clean.robot.close()
        robot = SimTwinRobot(task_cfg, twin_cfg, TwinSettings.from_dict(twin_cfg, camera=False))
        result = run_open_loop(clean.targets, robot, loop_cfg)
    else:
        robot = SimTwinRobot(task_cfg, twin_cfg, settings)
        tracker = StickTracker(robot.camera, TrackerConfig.from_dict(twin_cfg))
        result = run_closed_loop(policy, meta, stage, robot, tracker, loop_cfg)
    result.extra.update({"latency_ms": twin_cfg["latency_ms"], "noise_std": twin_cfg["noise_std"]})
    timing = write_timing(out, result)
    record = robot.performance_record()
    metrics, match = performance_metrics(robot.task, record)
    metrics.update({"mode": mode, "robot": robot_kind, "latency_ms": twin_cfg["latency_ms"],
                    "noise_std": twin_cfg["noise_std"], "completed": result.completed,
                    "stop_reason": result.stop_reason, "ticks": len(result.rows), "stick_dropped": robot.dropped,
                    "checkpoint": str(own["checkpoint"]), "frames": int(state["frames"]),
                    "period_max_abs_dev_ms": timing["period_max_abs_dev_ms"],
                    "wall_s": time.perf_counter() - t0, **extra})
    write_performance(out, robot.task, record, metrics, match)
    robot.close()
    stage.close()
    metrics["out"] = str(out)
    return metrics
