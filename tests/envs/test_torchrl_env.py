"""The TorchRL environment: specs, dimensions, seeding, batching."""

import json

import pytest
import torch
from torchrl.envs.utils import check_env_specs

from dexdrummer.cli import main
from dexdrummer.envs.torchrl_env import OBSERVATION_KEYS, load_task_config, make_env, make_parallel_env


@pytest.mark.parametrize("task, obs_dim, act_dim", [("bimanual_song", 143, 54), ("unimanual_exercise", 79, 27),
                                                    ("unimanual_two_drum", 79, 27)])
def test_env_info_dimensions(capsys, task, obs_dim, act_dim):
    assert main(["env-info", f"task={task}", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["observation_dim"] == obs_dim and info["action_dim"] == act_dim
    assert list(info["observation"]) == list(OBSERVATION_KEYS)
    n = 2 if task == "bimanual_song" else 1
    assert info["observation"]["plan_stick_head"] == [3 * n * 5] and info["observation"]["prev_drum"] == [7]


def test_lookahead_override_changes_the_plan_observation(capsys):
    assert main(["env-info", "task=bimanual_song", "task.lookahead=3", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["observation"]["plan_stick_tail"] == [18] and info["observation_dim"] == 143 - 2 * 12


@pytest.mark.parametrize("task", ["bimanual_song", "unimanual_exercise", "unimanual_two_drum"])
def test_a_table_of_strike_depths_per_piece_can_be_given_on_every_task(task):
    cfg = load_task_config(["task.piece_strike_press={snare:0.025}"], name=task)
    assert dict(cfg.piece_strike_press)["snare"] == 0.025
    assert task == "bimanual_song" or dict(load_task_config(name=task).piece_strike_press) == {}


def test_fixed_grasp_removes_the_hand_actions(capsys):
    assert main(["env-info", "task=bimanual_song", "task.grasp_mode=fixed", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["action_dim"] == 14


@pytest.mark.parametrize("task", ["bimanual_song", "unimanual_exercise"])
def test_check_env_specs(task):
    env = make_env(load_task_config(name=task), seed=0)
    check_env_specs(env, seed=0)
    td = env.reset()
    assert td["observation"].dtype == torch.float32
    assert td["info", "stick_grasped"].dtype == torch.bool and td["info", "stick_grasped"].all()
    assert td["info", "fingertip_contacts"].dtype == torch.int64


def _rollout(env, seed, steps=12):
    env.set_seed(seed)
    td = env.reset()
    hold = env.base_env.hold_action()
    out = []
    for i in range(steps):
        td["action"] = (hold + 0.2 * torch.sin(torch.arange(hold.numel()) * 0.7 + i)).clamp(-1, 1)
        td = env.step(td)["next"]
        out.append(torch.cat([td["observation"], td["info", "fulcrum_pos"].reshape(-1)]))
    return torch.stack(out)


def test_same_seed_same_rollout():
    cfg = load_task_config(["task.variation.stick_friction=0.2", "task.variation.gain_scale=0.1"],
                           name="unimanual_exercise")
    env = make_env(cfg)
    a, b = _rollout(env, 7), _rollout(env, 7)
    assert torch.equal(a, b)
    c = _rollout(env, 8)  # another seed draws other friction and gains
    assert not torch.equal(a, c)


def test_parallel_env_steps_two_workers_as_two_separate_envs_would():
    cfg = load_task_config(name="unimanual_exercise")
    single = make_env(cfg, seed=0)
    env = make_parallel_env(cfg, 2)
    try:
        env.set_seed(0)
        td = env.reset()
        ref = single.reset()
        assert td["observation"].shape == (2, 79)
        assert torch.equal(td["observation"][0], ref["observation"]) and torch.equal(td["observation"][1],
                                                                                      ref["observation"])
        hold = single.base_env.hold_action()
        # Worker 0 holds; worker 1 moves its first arm joint: each steps its own stage.
        moved = hold.clone()
        moved[0] = (moved[0] + 0.5).clamp(-1, 1)
        for _ in range(3):
            td["action"] = torch.stack([hold, moved])
            td = env.step(td)["next"].clone()
            ref["action"] = hold
            ref = single.step(ref)["next"].clone()
        assert torch.allclose(td["observation"][0], ref["observation"], atol=1e-6)
        assert torch.allclose(td["info", "stick_tip_pos"][0], ref["info", "stick_tip_pos"], atol=1e-9)
        assert (td["observation"][1] - td["observation"][0]).abs().max() > 1e-2
        assert td["info", "stick_tip_pos"].shape == (2, 1, 3)
    finally:
        env.close()
        single.close()


def test_episode_ends_with_the_song():
    cfg = load_task_config(["task.song=exercise_240"], name="unimanual_exercise")
    env = make_env(cfg, seed=0)
    td = env.reset()
    hold = env.base_env.hold_action()
    steps = 0
    while True:
        td["action"] = hold
        td = env.step(td)["next"]
        steps += 1
        if td["done"].item():
            break
    assert steps == env.base_env.task.n_steps
    assert td["truncated"].item() and not td["terminated"].item()


def test_arm_speed_ratio_is_the_peak_joint_speed_over_the_panda_limit():
    from dexdrummer.envs.models.panda import DQ_MAX

    env = make_env(load_task_config(name="unimanual_exercise"), seed=0, transforms=False)
    td = env.reset()
    hold = env.hold_action()
    td["action"] = hold
    td = env.step(td)["next"]
    assert td["info", "arm_speed_ratio"].shape == (1,) and td["info", "arm_speed_ratio"].item() < 0.05
    # The wrist joint's target jumps by about a radian: the ratio is the step's peak, at least the
    # speed at its end (to float32's rounding: the info entries are float32).
    lo, hi = env.task.arm_range[0, 6]
    jump = hold.clone()
    jump[6] = hold[6] - 2.0 / (hi - lo)
    td["action"] = jump
    td = env.step(td)["next"]
    peak = td["info", "arm_speed_ratio"].item()
    at_end = abs(td["info", "arm_qvel"][0, 6].item()) / DQ_MAX[6]
    assert peak >= at_end * (1 - 1e-6) and peak > 0.2
