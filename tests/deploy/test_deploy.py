"""Deployment: the exported policy, the twin robot, the 20 Hz loop and its safe stops, the CLI."""

import csv
import json
import shutil
import subprocess
import sys

import numpy as np
import pytest
import torch

from dexdrummer.cli import main
from dexdrummer.deploy.export import export_policy, load_policy
from dexdrummer.deploy.loop import (
    DeployStage,
    LoopConfig,
    ObservationBuilder,
    ResidualMap,
    exact_observation,
    load_twin_config,
    record_clean_episode,
    run_closed_loop,
    run_open_loop,
)
from dexdrummer.deploy.robot import Robot, RobotState, SimTwinRobot, TwinSettings
from dexdrummer.deploy.tracker import StickTracker, TrackerConfig
from dexdrummer.envs.config import TaskConfig
from dexdrummer.envs.models.panda import Q_MAX
from dexdrummer.envs.torchrl_env import OBSERVATION_KEYS, load_task_config

SMOKE = ["train", "preset=smoke", "task=unimanual_two_drum", "song=ccdd", "segment.duration_s=2.0",
         "agent.total_frames=128", "agent.frames_per_batch=64", "agent.minibatch_size=32",
         "agent.eval_every_frames=128", "agent.checkpoint_every_frames=128", "progress=false"]
# The loop tests share two cores with whatever else runs: a tick of the twin (render, track, step)
# takes ~20 ms of the 50 ms period, and a busy machine may stretch one past it. The overrun stop
# itself is tested with an injected slow tick; elsewhere a stretched tick should not end the test
# (at 4 periods a niced test run beside a two-worker training run stopped the closed loop).
OVERRUN_FACTOR = 40.0
RELAXED = LoopConfig(overrun_factor=OVERRUN_FACTOR)


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    out = tmp_path_factory.mktemp("deploy") / "run"
    assert main([*SMOKE, f"out={out}"]) == 0
    return out / "checkpoints" / "last.pt"


@pytest.fixture(scope="module")
def exported(checkpoint, tmp_path_factory):
    path = export_policy(checkpoint, tmp_path_factory.mktemp("policy") / "policy.pt")
    return load_policy(path)


@pytest.fixture(scope="module")
def twin_cfg():
    return load_twin_config()


@pytest.fixture(scope="module")
def task_cfg(exported):
    return TaskConfig.from_dict(exported[1]["task_config"])


@pytest.fixture(scope="module")
def stage(task_cfg):
    s = DeployStage(task_cfg)
    yield s
    s.close()


def _twin(task_cfg, twin_cfg, **settings):
    return SimTwinRobot(task_cfg, twin_cfg, TwinSettings(**settings))


def _tracker(robot, twin_cfg):
    return StickTracker(robot.camera, TrackerConfig.from_dict(twin_cfg))


# The exported policy ----------------------------------------------------------------------------

@pytest.mark.slow
def test_the_exported_policy_gives_the_actors_actions_on_the_same_observations(checkpoint, exported):
    from omegaconf import OmegaConf
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from dexdrummer.agents.checkpoint import load_checkpoint
    from dexdrummer.agents.models import make_actor
    from dexdrummer.agents.setup import (
        agent_config,
        make_eval_env,
        planner_for,
        reward_config,
        task_configs,
        vecnorm_of,
    )

    state = load_checkpoint(checkpoint)
    cfg = OmegaConf.create(state["config"])
    agent = agent_config(cfg)
    task_cfg = task_configs(cfg)[1]
    env = make_eval_env(task_cfg, reward_config(cfg, agent), agent, planner_for(cfg, agent, task_cfg))
    vecnorm = vecnorm_of(env)
    vecnorm.load_state_dict(state["vecnorm"])
    vecnorm.freeze()
    actor = make_actor(env.observation_spec["observation"].shape[-1], env.action_spec.shape[-1], agent.cells,
                       agent.init_log_std, agent.action_groups(task_cfg.n_hands, task_cfg.grasp_mode == "reactive",
                                                               task_cfg.hand_model.n_joints))
    actor.load_state_dict(state["actor"])
    module, meta = exported
    td = env.reset()
    raw, expected = [], []
    for _ in range(8):
        with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
            td = actor(td)
        # The named observations stay beside the normalised concatenation: the raw vector.
        raw.append(torch.cat([td[k] for k in OBSERVATION_KEYS]))
        expected.append(td["action"].clone())
        td = env.step(td)["next"]
    env.close()
    from torchrl.envs import CatTensors

    # Training's "observation" is CatTensors' concatenation, which sorts its keys: the module takes
    # Table II's order and permutes to the network's.
    cat = next(t for t in env.transform if isinstance(t, CatTensors))
    assert meta["training_order"] == [str(k) for k in cat.in_keys] != list(OBSERVATION_KEYS)
    raw, expected = torch.stack(raw), torch.stack(expected)
    assert raw.shape == (8, meta["obs_dim"]) and raw.dtype == torch.float32
    assert torch.allclose(module(raw), expected, atol=1e-5)
    assert torch.allclose(module(raw[3]), expected[3], atol=1e-5)  # one observation, unbatched
    assert meta["agent"] == {"control": "residual", "arm_scale": agent.arm_scale,
                             "scratch_arm_scale": agent.scratch_arm_scale, "hand_scale": agent.hand_scale,
                             "grasp_mode": "reactive"}
    assert meta["observation_keys"] == list(OBSERVATION_KEYS) and sum(meta["observation_sizes"]) == meta["obs_dim"]
    assert meta["task"] == "unimanual_two_drum" and meta["song"] == "ccdd"


@pytest.mark.slow
def test_loading_an_exported_policy_needs_neither_the_agents_nor_torchrl(exported, tmp_path, checkpoint):
    path = export_policy(checkpoint, tmp_path / "p.pt")
    code = ("import sys, torch; from dexdrummer.deploy.export import load_policy; m, meta = load_policy(sys.argv[1]); "
            "a = m(torch.zeros(meta['obs_dim'])); assert a.shape == (meta['action_dim'],); "
            "bad = [n for n in sys.modules if n.startswith(('dexdrummer.agents', 'torchrl'))]; print(bad)")
    out = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


@pytest.mark.slow
def test_export_policy_command_writes_the_module_and_its_description(checkpoint, tmp_path, capsys):
    assert main(["export-policy", f"checkpoint={checkpoint}", f"out={tmp_path / 'x' / 'policy.pt'}"]) == 0
    assert "policy.json" in capsys.readouterr().out
    module, meta = load_policy(tmp_path / "x" / "policy.pt")
    assert module(torch.zeros(2, meta["obs_dim"])).abs().max() <= 1.0
    assert TaskConfig.from_dict(meta["task_config"]).name == "unimanual_two_drum"


# The twin robot ---------------------------------------------------------------------------------

def test_the_twin_delays_its_commands_by_the_latency():
    cfg, task_cfg = load_twin_config(), load_task_config(name="unimanual_two_drum")
    servo = {}
    for latency in (0.0, 0.02):
        robot = _twin(task_cfg, cfg, latency_s=latency, camera=False)
        assert isinstance(robot, Robot)
        seen = servo[latency] = []
        robot.env.add_extra_hook("before_substep",
                                 lambda physics, a, r, seen=seen: seen.append(physics.data.ctrl[:7].copy()))
        start = robot.read_state()
        for _ in range(2):
            robot.send_targets(start.arm_q + 0.05, robot.task.settled.hand_targets)
        robot.close()
    now, late = np.array(servo[0.0]), np.array(servo[0.02])
    # What the servos see 20 ms late is exactly what they see at once, 20 physics steps earlier;
    # before that they still follow the previous (here the starting) command.
    assert np.array_equal(late[20:], now[:-20])
    assert np.allclose(late[:20], late[0]) and not np.allclose(now[0], late[0])


def test_joint_readings_carry_the_configured_noise():
    cfg, task_cfg = load_twin_config(), load_task_config(name="unimanual_two_drum")
    robot = _twin(task_cfg, cfg, noise_std=0.01, camera=False)
    truth = robot.physics.data.qpos[robot._arm_qadr]
    errors = np.array([robot.read_state().arm_q - truth for _ in range(200)])
    assert 0.008 < errors.std() < 0.012 and abs(errors.mean()) < 0.002
    robot.close()


# The loop ---------------------------------------------------------------------------------------

@pytest.mark.slow
def test_built_observations_match_the_simulators_on_a_clean_twin(exported, task_cfg, twin_cfg, stage):
    robot = _twin(task_cfg, twin_cfg, latency_s=0.0)
    tracker = _tracker(robot, twin_cfg)
    builder, mapping = ObservationBuilder(stage, exported[1]), ResidualMap(stage, exported[1]["agent"])
    sizes = dict(zip(OBSERVATION_KEYS, exported[1]["observation_sizes"]))
    offsets = np.cumsum([0] + list(sizes.values()))
    part = {k: slice(offsets[i], offsets[i + 1]) for i, k in enumerate(OBSERVATION_KEYS)}
    for k in range(25):  # through the first strike
        state = robot.read_state()
        estimate = tracker.update(*robot.camera_frame())
        obs, _ = builder.build(k, state.time_s, state.arm_q, state.hand_q, estimate.position)
        truth = exact_observation(robot.task, robot.physics)
        for key in ("arm_qpos", "hand_qpos", "plan_stick_head", "plan_stick_tail", "prev_drum", "next_drum",
                    "time_to_next_hit", "stick_grasped"):
            assert np.array_equal(obs[part[key]], truth[part[key]]), (k, key)
        assert np.linalg.norm(obs[part["stick_tail_pos"]] - truth[part["stick_tail_pos"]]) < 0.005
        # The head leans on the grasp's axis: the stick turns a few degrees in the pinch on impact.
        assert np.linalg.norm(obs[part["stick_head_pos"]] - truth[part["stick_head_pos"]]) < 0.05
        robot.send_targets(*mapping.targets(k, np.zeros(exported[1]["action_dim"])))
    robot.close()


@pytest.fixture(scope="module")
def deployed(checkpoint, tmp_path_factory):
    out = tmp_path_factory.mktemp("deployed") / "closed"
    assert main(["deploy", f"checkpoint={checkpoint}", "mode=closed", "latency_ms=20", "noise_std=0.005",
                 f"deploy.loop.overrun_factor={OVERRUN_FACTOR}", f"out={out}"]) == 0
    return out


@pytest.mark.slow
def test_the_closed_loop_plays_a_short_song_on_the_twin_and_scores_it(deployed):
    from dexdrummer.music.midi import read_midi

    metrics = json.loads((deployed / "metrics.json").read_text())
    assert metrics["completed"] and metrics["stop_reason"] is None and metrics["mode"] == "closed"
    # A policy 128 frames from the planner (a near-zero residual) plays ccdd's first 2 s as the
    # planner does, latency and noise notwithstanding: both strokes, nothing else.
    assert metrics["n_reference"] == metrics["n_played"] == 2 and metrics["f1"] == 1.0
    assert metrics["latency_ms"] == 20 and metrics["noise_std"] == 0.005
    # The twin's record has the fulcrums' drift as perform's does: per hand, and drift.png beside it.
    assert len(metrics["fulcrum_drift_end_mm"]) == len(metrics["first_stick_loss_s"]) == 1
    assert (deployed / "drift.png").is_file()
    assert len(read_midi(deployed / "played.mid").score) == metrics["n_played"]
    # Written through dexdrummer.performance as play's outputs are: the sound of the hits too.
    assert (deployed / "played.wav").is_file() == (shutil.which("fluidsynth") is not None)
    with open(deployed / "timing.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == metrics["ticks"] == 60  # 0.5 s lead-in, 2 s of song, 0.5 s tail at 20 Hz
    assert {"period_ms", "compute_ms", "policy_ms", "tracker_age_s", "tracker_confident"} <= set(rows[0])
    assert all(r["tracker_confident"] == "1" for r in rows)


@pytest.mark.slow
def test_the_timing_summary_has_period_latency_and_overrun_figures(deployed):
    timing = json.loads((deployed / "timing.json").read_text())
    assert timing["period_target_ms"] == 50  # the figures themselves are measured, never asserted (DEVELOPERS.md, "Testing")
    # ... but they must be the figures of the ticks logged in timing.csv.
    with open(deployed / "timing.csv") as f:
        rows = list(csv.DictReader(f))
    periods = np.array([float(r["period_ms"]) for r in rows[1:]])  # the first tick has no period
    compute = np.array([float(r["compute_ms"]) for r in rows])
    policy = np.array([float(r["policy_ms"]) for r in rows])
    dev = np.abs(periods - 50.0)
    assert timing["period_mean_ms"] == pytest.approx(periods.mean(), abs=1e-3)
    assert timing["period_std_ms"] == pytest.approx(periods.std(), abs=1e-3)
    assert timing["period_max_abs_dev_ms"] == pytest.approx(dev.max(), abs=1e-3)
    assert timing["period_within_tolerance"] == bool(dev.max() <= timing["period_tolerance_ms"])
    assert timing["compute_mean_ms"] == pytest.approx(compute.mean(), abs=1e-3)
    assert timing["compute_p95_ms"] == pytest.approx(np.percentile(compute, 95), abs=1e-2)
    assert timing["policy_latency_mean_ms"] == pytest.approx(policy.mean(), abs=1e-3)
    assert timing["overruns"] == int((compute > 50.0).sum())
    assert timing["completed"] and timing["stop_reason"] is None and timing["n_ticks"] == 60
    assert 0 < timing["policy_latency_mean_ms"] <= timing["compute_mean_ms"]


class _HidingPaint(SimTwinRobot):
    """A twin whose paint turns invisible (alpha 0) during its eleventh control step."""

    def send_targets(self, arm_q, hand_q):
        if self.steps == 10:
            paint = self.physics.model.name2id(f"{self.task.sticks[0].mjcf_model.model}/paint", "geom")
            self.physics.model.geom_rgba[paint, 3] = 0.0
        super().send_targets(arm_q, hand_q)


@pytest.mark.slow
def test_hidden_paint_stops_the_loop_holding_with_tracker_lost(exported, task_cfg, twin_cfg, stage):
    robot = _HidingPaint(task_cfg, twin_cfg, TwinSettings())
    tracker = _tracker(robot, twin_cfg)
    result = run_closed_loop(*exported, stage, robot, tracker, RELAXED)
    assert result.stop_reason.startswith("tracker lost") and "\n" not in result.stop_reason
    # Hidden in the frames of ticks 11 on, held for hold_s (4 frames at 20 Hz), lost at the fifth.
    assert [r["tracker_confident"] for r in result.rows[:11]] == [1] * 11
    assert len(result.rows) == 11 + round(tracker.cfg.hold_s / stage.dt) + 1
    assert robot.holding and robot.steps == len(result.rows) - 1
    robot.idle(0.5)  # the arm comes to rest where it was stopped (it was moving: the servos lag 0.1 s)
    before = robot.physics.data.qpos[robot._arm_qadr].copy()
    robot.idle(0.5)
    assert np.abs(robot.physics.data.qpos[robot._arm_qadr] - before).max() < 1e-3  # and stays there
    robot.close()


class _BadReading(SimTwinRobot):
    """A twin whose fourth arm joint reads past the Panda's limit from the sixth tick on."""

    def read_state(self):
        state = super().read_state()
        if self.steps >= 5:
            arm = state.arm_q.copy()
            arm[0, 3] = Q_MAX[3] + 0.01
            return RobotState(arm, state.hand_q, state.time_s)
        return state


@pytest.mark.slow
def test_an_arm_joint_reading_outside_the_limits_stops_the_loop(exported, task_cfg, twin_cfg, stage):
    robot = _BadReading(task_cfg, twin_cfg, TwinSettings())
    result = run_closed_loop(*exported, stage, robot, _tracker(robot, twin_cfg), RELAXED)
    assert result.stop_reason.startswith("joint limit: arm 0 joint 4") and len(result.rows) == 6
    assert robot.holding and robot.steps == 5  # nothing was sent on the bad reading
    robot.close()


@pytest.mark.slow
def test_a_tick_longer_than_the_period_stops_the_loop(exported, task_cfg, twin_cfg, stage):
    robot = _twin(task_cfg, twin_cfg)
    frame = robot.camera_frame

    def slow_frame():
        if robot.steps == 3:
            import time

            time.sleep(10 * stage.dt)  # a frame that comes very late
        return frame()

    robot.camera_frame = slow_frame
    # The threshold is well above what a busy machine does to an ordinary tick: tick 0 (the first
    # render) took 100 ms under a parallel test run and tripped a 2x threshold before tick 3 came.
    result = run_closed_loop(*exported, stage, robot, _tracker(robot, twin_cfg), LoopConfig(overrun_factor=6.0))
    assert result.stop_reason.startswith("overrun: tick 3") and robot.holding
    robot.close()


@pytest.mark.slow
def test_open_loop_replay_on_a_clean_twin_plays_the_clean_episode_again(exported, task_cfg, twin_cfg, stage):
    clean = record_clean_episode(*exported, stage, task_cfg, twin_cfg)
    assert len(clean.targets) == stage.n_steps
    robot = _twin(task_cfg, twin_cfg, latency_s=0.0, camera=False)
    result = run_open_loop(clean.targets, robot, RELAXED)
    assert result.completed and len(result.rows) == stage.n_steps
    again, first = robot.played_score(), clean.robot.played_score()
    assert len(first) > 0 and [(h.time_s, h.piece) for h in again] == [(h.time_s, h.piece) for h in first]
    clean.robot.close()
    robot.close()


# The command line -------------------------------------------------------------------------------

@pytest.mark.parametrize("args, words", [
    (["deploy", "checkpoint=/no/such/run"], "no checkpoint"),
    (["deploy", "checkpoint=/no/such/run", "robot=ur5"], "unknown robot 'ur5'"),
    (["deploy", "checkpoint=/no/such/run", "mode=halfway"], "mode must be closed or open"),
    (["deploy", "checkpoint=/no/such/run", "latency_ms=soon"], "latency_ms must be a number"),
    (["deploy"], "checkpoint=PATH"),
    (["export-policy", "checkpoint=/no/such/run", "out=x.pt"], "no checkpoint"),
    (["export-policy", "out=x.pt"], "checkpoint=PATH"),
])
def test_bad_deploy_input_is_one_line_and_exit_2(args, words, capsys):
    assert main(args) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1


@pytest.mark.slow
def test_a_policy_that_does_not_fit_the_task_is_one_line(checkpoint, tmp_path, capsys):
    assert main(["deploy", f"checkpoint={checkpoint}", "task.lookahead=3", f"out={tmp_path}"]) == 2
    err = capsys.readouterr().err
    assert "is not its task's" in err and err.count("\n") == 1
