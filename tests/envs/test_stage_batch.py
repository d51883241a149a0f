"""A worker's stages as one batched env: each stage plays as its own env would, and a partial
reset restarts only the stages it names."""

import pytest
import torch
from tensordict import TensorDict

from dexdrummer.envs.keys import CONTACT_SWITCH_KEY

SEEDS = [5, 6]
KEYS = ["observation", ("next", "observation"), ("next", "reward"), ("next", "done")]


@pytest.fixture(scope="module")
def training_setup():
    from dexdrummer.agents.setup import agent_config, planner_for, reward_config, task_configs
    from dexdrummer.config import compose

    # Randomised friction and gains, drawn per stage from its seed; no observation noise, so that
    # a stage and its single twin see the same numbers.
    cfg = compose(["preset=smoke", "task=unimanual_exercise", "song=exercise_120", "randomization=paper",
                   "segment.duration_s=1.0"])
    agent = agent_config(cfg)
    task, _, _ = task_configs(cfg)
    return task, reward_config(cfg, agent), agent, planner_for(cfg, agent, task)


def _env(setup, seed):
    from dexdrummer.agents.setup import make_agent_env

    task, reward, agent, planner = setup
    return make_agent_env(task, reward, agent, planner, 0.0, seed)


def _step(env, td, action):
    td["action"] = action
    td[CONTACT_SWITCH_KEY] = torch.ones(*env.batch_size, 1, dtype=torch.bool)
    return env.step_and_maybe_reset(td)


def test_each_stage_of_a_batch_plays_as_its_own_env_through_episode_ends(training_setup):
    batch = _env(training_setup, SEEDS)
    singles = [_env(training_setup, s) for s in SEEDS]
    assert batch.batch_size == torch.Size([2])
    variations = [s.base_env.task._kept_variation for s in singles]
    assert variations[0] != variations[1]  # the seeds draw different friction and gains
    assert [s.task._kept_variation for s in batch.base_env.stages] == variations
    g = torch.Generator().manual_seed(0)
    tb, ts = batch.reset(), [s.reset() for s in singles]
    ends = 0
    for _ in range(40):  # past the end of a 1 s segment (with its tail) and its reset
        action = torch.rand(2, batch.action_spec.shape[-1], generator=g) * 2 - 1
        out_b, tb = _step(batch, tb, action.clone())
        for i, single in enumerate(singles):
            out_s, ts[i] = _step(single, ts[i], action[i].clone())
            for key in KEYS:
                assert torch.equal(out_b[key][i], out_s[key]), (i, key)
            ends += int(out_s["next", "done"])
    assert ends == 2  # each stage ended an episode and played on into the next


def test_a_partial_reset_restarts_only_the_stages_it_names(training_setup):
    batch = _env(training_setup, SEEDS)
    residual = batch.transform[-1]
    td = batch.reset()
    zero = batch.action_spec.zero()
    for _ in range(5):
        _, td = _step(batch, td, zero.clone())
    stages = batch.base_env.stages
    assert residual._steps.tolist() == [5, 5]
    dt = stages[0].task.control_timestep
    td = batch.reset(TensorDict({"_reset": torch.tensor([[True], [False]])}, batch_size=[2]))
    assert residual._steps.tolist() == [0, 5]
    assert stages[0].physics.data.time == 0.0 and stages[1].physics.data.time == pytest.approx(5 * dt)
    # The restarted stage plays its episode from the start, as a fresh env of its seed does.
    fresh = _env(training_setup, SEEDS[0])
    out_b, _ = _step(batch, batch.reset(TensorDict({"_reset": torch.tensor([[True], [False]])}, batch_size=[2])),
                     zero.clone())
    out_f, _ = _step(fresh, fresh.reset(), zero[0].clone())
    assert torch.equal(out_b["next", "observation"][0], out_f["next", "observation"])
    assert residual._steps.tolist() == [1, 6]


def test_the_stages_share_the_first_stages_settled_grasp():
    from dexdrummer.envs.stage_batch import StageBatch
    from dexdrummer.envs.torchrl_env import DrumEnv, load_task_config

    cfg = load_task_config(["segment.duration_s=1.0"], name="unimanual_exercise")
    batch = StageBatch(cfg, [0, 1])
    first, second = (s.task for s in batch.stages)
    assert second.settled is first.settled and second.plan is first.plan
    alone = DrumEnv(cfg, seed=1).task.settled  # settled afresh: the same grasp
    assert (alone.qpos == first.settled.qpos).all() and (alone.hand_targets == first.settled.hand_targets).all()
    other = load_task_config(["segment.duration_s=2.0"], name="unimanual_exercise")
    with pytest.raises(ValueError, match="same config"):
        DrumEnv(other, seed=0, settled_from=first)


def test_staggered_first_episodes_end_early_then_play_whole():
    from dexdrummer.envs.stage_batch import StageBatch
    from dexdrummer.envs.torchrl_env import load_task_config

    cfg = load_task_config(["segment.duration_s=1.0"], name="unimanual_exercise")
    batch = StageBatch(cfg, [0, 1, 2], first_episode_fractions=[0.0, 0.25, 0.5])
    n = batch.stages[0].task.n_steps
    ends = [[] for _ in range(3)]
    td = batch.reset()
    for t in range(1, 2 * n + 1):
        td["action"] = batch.hold_action()
        out, td = batch.step_and_maybe_reset(td)
        for i in range(3):
            if out["next", "done"][i]:
                ends[i].append((t, bool(out["next", "truncated"][i]), bool(out["next", "terminated"][i])))
    cut = [int(0.25 * n), int(0.5 * n)]
    assert ends[1][0] == (cut[0], True, False) and ends[2][0] == (cut[1], True, False)  # truncated, not terminated
    assert ends[0][0][0] == n and ends[1][1][0] == cut[0] + n and ends[2][1][0] == cut[1] + n  # then whole episodes
    with pytest.raises(ValueError, match="one per seed"):
        StageBatch(cfg, [0, 1], first_episode_fractions=[0.0, 1.0])


def test_finger_strokes_play_on_every_stage_of_a_batch():
    # The stages after the first take its settled grasp and plan; the finger strokes' nominal
    # also reads its hand assignment (a finger-driven sweep on the 32-environment preset failed
    # at every run's first reset without it).
    from dexdrummer.agents.setup import agent_config, make_agent_env, planner_for, reward_config, task_configs
    from dexdrummer.config import compose

    cfg = compose(["preset=smoke", "task=unimanual_exercise", "song=exercise_120", "drive=finger",
                   "planner.stroke=fingers", "segment.duration_s=1.0"])
    agent = agent_config(cfg)
    task, _, _ = task_configs(cfg)
    env = make_agent_env(task, reward_config(cfg, agent), agent, planner_for(cfg, agent, task), 0.0, [0, 1])
    first, second = (s.task for s in env.base_env.stages)
    assert second.hands_of_hits is first.hands_of_hits
    td = env.reset()
    out, _ = _step(env, td, torch.zeros(*env.batch_size, *env.action_spec.shape[len(env.batch_size):]))
    assert torch.isfinite(out["next", "reward"]).all()
