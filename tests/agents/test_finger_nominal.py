"""Residual control on finger strokes (``planner.stroke=fingers``): the nominal the finger-driven
runs of the paper's Fig. 6 start from is the planner's finger strokes with the arm still, not the
arm strokes."""

import json

import numpy as np
import pytest
import torch
from tensordict import TensorDict

from dexdrummer.cli import main

FINGERS = ["task=unimanual_exercise", "song=exercise_240", "segment.duration_s=1.0", "planner.stroke=fingers"]
TINY = ["preset=smoke", "agent.frames_per_batch=64", "agent.minibatch_size=32", "agent.total_frames=64",
        "agent.eval_every_frames=64", "agent.checkpoint_every_frames=64", "agent.eval_episodes=0", "progress=false"]


@pytest.fixture(scope="module")
def finger_env():
    from dexdrummer.agents.setup import agent_config, make_agent_env, planner_for, reward_config, task_configs
    from dexdrummer.config import compose

    cfg = compose(["preset=smoke", *FINGERS])
    agent = agent_config(cfg)
    _, task_cfg, _ = task_configs(cfg)
    planner = planner_for(cfg, agent, task_cfg)
    env = make_agent_env(task_cfg, reward_config(cfg, agent), agent, planner)
    yield env, planner
    env.close()


def test_a_zero_residual_plays_the_finger_strokes_that_play_plays(finger_env):
    from dexdrummer.envs.nominal import finger_loop

    env, planner = finger_env
    residual, task = env.transform[-1], env.base_env.task
    act = finger_loop(task, env.base_env.physics, planner.fingers)
    residual.step = 0
    sent, played = [], []
    for k in range(1, task.n_steps + 1):
        td = TensorDict({"action": torch.zeros(residual.policy_action_dim)}, batch_size=[])
        sent.append(residual._inv_call(td)["action"].numpy())
        played.append(act(TensorDict({}, batch_size=[]), k)["action"].numpy())
    sent, played = np.array(sent), np.array(played)
    np.testing.assert_allclose(sent, played, atol=1e-6)
    arm, fingers = sent[:, :7], sent[:, 7:]
    # After its 0.3 s lead-in the arm holds still over the snare while the fingers strike.
    ramp = int(round(0.3 / task.cfg.control_timestep))
    assert np.ptp(arm[ramp:], axis=0).max() < 1e-6
    assert np.ptp(fingers, axis=0).max() > 0.05


def test_the_residual_moves_the_fingers_about_the_stroke_not_the_grasp(finger_env):
    env, _ = finger_env
    residual = env.transform[-1]
    residual.step = 0
    zero = TensorDict({"action": torch.zeros(residual.policy_action_dim)}, batch_size=[])
    # Each target pushed toward the middle of its range, away from the clamp (the ring's squeeze
    # holds two of its joints' targets at the top of theirs).
    first = residual._inv_call(zero.clone())["action"]
    residual.step = 0
    push = TensorDict({"action": -0.5 * torch.where(first >= 0, 1.0, -1.0)}, batch_size=[])
    steps = []
    for _ in range(12):
        base = residual._inv_call(zero.clone())["action"]
        residual.step -= 1  # the same step again, with a residual on it
        steps.append(residual._inv_call(push.clone())["action"] - base)
    offsets = torch.stack(steps)[:, 7:]
    # The same residual gives the same offset on every step, around a nominal that moves.
    assert torch.allclose(offsets, offsets[0].expand_as(offsets), atol=1e-6) and offsets[0].abs().min() > 0


@pytest.mark.parametrize("args", [["control=scratch"], ["grasp=fixed"]])
def test_finger_strokes_refuse_a_run_that_cannot_take_them(tmp_path, capsys, args):
    out = tmp_path / "run"
    assert main(["train", *TINY, *FINGERS, *args, f"out={out}"]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert not (out / "checkpoints").exists()


@pytest.mark.slow
def test_a_finger_stroke_run_evaluates_its_planner_as_play_plays_it(tmp_path):
    assert main(["play", *FINGERS, "video=false", "progress=false", f"out={tmp_path / 'play'}"]) == 0
    assert main(["train", *TINY, *FINGERS, f"out={tmp_path / 'run'}"]) == 0
    played = json.loads((tmp_path / "play" / "metrics.json").read_text())
    evaluation = json.loads((tmp_path / "run" / "eval" / "step_64.json").read_text())
    planner = evaluation["planner_only"]
    assert played["n_reference"] == 4 and planner["n_played"] == played["n_played"]
    for key in ("f1", "stick_hold_ratio", "stick_tip_trajectory_error_m"):
        assert planner[key] == pytest.approx(played[key], abs=1e-9), key
