"""Training's layout and threads: workers each stepping several environments, the threads each
process takes, the paper's 1024 environments in one process per core, and runs that reproduce."""

import json

import pytest
import torch

from dexdrummer.cli import main

# The paper preset's layout, scaled down: 2 worker processes x 4 environments.
LAYOUT = ["preset=smoke", "agent.num_workers=2", "agent.envs_per_worker=4", "agent.frames_per_batch=64",
          "agent.minibatch_size=32", "agent.total_frames=128", "agent.eval_every_frames=128",
          "agent.checkpoint_every_frames=64", "segment.duration_s=1.0", "progress=false", "seed=3"]


def _agent(*overrides):
    from dexdrummer.agents.setup import agent_config
    from dexdrummer.config import compose

    return agent_config(compose(list(overrides)))


def test_the_layout_resolves_workers_and_environments(monkeypatch):
    from dexdrummer.agents import setup
    from dexdrummer.config import ConfigError

    monkeypatch.setattr(setup, "cores", lambda: 64)
    a = _agent("preset=paper")
    assert (a.num_workers, a.envs_per_worker, a.num_envs) == (64, 16, 1024)  # one process per core
    monkeypatch.setattr(setup, "cores", lambda: 6)
    a = _agent("preset=paper")
    assert (a.num_workers, a.envs_per_worker) == (4, 256)  # the largest divisor of 1024 up to the cores
    a = _agent("agent.num_workers=2", "agent.envs_per_worker=4", "agent.frames_per_batch=64", "agent.minibatch_size=32")
    assert (a.num_workers, a.envs_per_worker, a.num_envs) == (2, 4, 8)
    a = _agent("preset=cpu")
    assert (a.num_workers, a.envs_per_worker) == (4, 8)  # 32 environments, the largest divisor up to the 6 cores
    monkeypatch.setattr(setup, "cores", lambda: 2)
    a = _agent("preset=cpu")
    assert (a.num_workers, a.envs_per_worker) == (2, 16)  # this machine's layout
    with pytest.raises(ConfigError, match="multiple of num_workers"):
        _agent("agent.num_envs=6", "agent.num_workers=4")
    with pytest.raises(ConfigError, match="device must be"):
        _agent("agent.device=tpu")


def test_the_paper_preset_builds_its_1024_environments_in_one_process_per_core():
    from dexdrummer.agents.setup import agent_config, cores, make_training_env, reward_config, task_configs
    from dexdrummer.config import compose

    cfg = compose(["preset=paper", "task=unimanual_exercise", "song=exercise_60"])
    agent = agent_config(cfg)
    train_task, _, noise = task_configs(cfg)
    env = make_training_env(train_task, reward_config(cfg, agent), agent, None, noise, 0)
    try:
        parallel = env.base_env
        assert parallel.num_workers == agent.num_workers <= cores() and 1024 % parallel.num_workers == 0
        assert env.batch_size.numel() == 1024 and parallel.is_closed  # no worker process started
        assert (parallel.num_threads, parallel.num_sub_threads) == (agent.collector_threads, agent.worker_threads)
    finally:
        env.close(raise_if_closed=False)


def test_only_what_training_reads_crosses_the_process_boundary():
    from dexdrummer.agents.setup import agent_config, make_training_env, reward_config, task_configs
    from dexdrummer.config import compose

    cfg = compose(LAYOUT)
    agent = agent_config(cfg)
    train_task, _, noise = task_configs(cfg)
    env = make_training_env(train_task, reward_config(cfg, agent), agent, None, noise, 0)
    try:
        assert env.batch_size == torch.Size([2, 4])
        parallel = env.base_env
        # No named observations, no info, no reward terms: the observation, and the curriculum's switch
        assert set(parallel.full_observation_spec.keys(True, True)) == {"observation"}
        assert set(parallel.full_state_spec.keys(True, True)) == {"stick_kit_contact"}
        assert set(parallel.full_reward_spec.keys(True, True)) == {"reward"}
    finally:
        env.close(raise_if_closed=False)


def test_the_learner_takes_its_threads_and_gives_them_back(monkeypatch):
    from tensordict import TensorDict
    from tensordict.nn import set_composite_lp_aggregate

    from dexdrummer.agents.models import make_actor, make_critic
    from dexdrummer.agents.ppo import PPOLearner
    from dexdrummer.agents.setup import AgentConfig

    set_composite_lp_aggregate(False).set()
    agent = AgentConfig(frames_per_batch=16, minibatch_size=8, epochs=1, cells=(8,), learner_threads=3)
    actor, critic = make_actor(4, 2, agent.cells), make_critic(4, agent.cells)
    learner = PPOLearner(actor, critic, agent)
    assert learner.train_actor is actor  # on the CPU the learner trains the collection's own networks
    td = TensorDict({"observation": torch.randn(2, 8, 4)}, batch_size=[2, 8])
    with torch.no_grad():
        actor(td)
    zeros = torch.zeros(2, 8, 1, dtype=torch.bool)
    td["next"] = TensorDict({"observation": torch.randn(2, 8, 4), "reward": torch.randn(2, 8, 1), "done": zeros,
                             "terminated": zeros.clone()}, batch_size=[2, 8])
    seen = []
    real = torch.set_num_threads
    monkeypatch.setattr(torch, "set_num_threads", lambda n: (seen.append(n), real(n)))
    before = torch.get_num_threads()
    learner.learn(td)
    assert seen == [3, before] and torch.get_num_threads() == before


@pytest.fixture(scope="module")
def layout_runs(tmp_path_factory):
    """The scaled-down paper layout trained twice with the same seed."""
    runs = []
    for name in ("a", "b"):
        out = tmp_path_factory.mktemp("layout") / name
        assert main(["train", *LAYOUT, f"out={out}"]) == 0
        runs.append(out)
    return runs


@pytest.mark.slow
def test_the_scaled_down_paper_layout_trains_checkpoints_and_evaluates(layout_runs, tmp_path):
    from dexdrummer.agents.checkpoint import load_checkpoint

    run = layout_runs[0]
    assert {p.name for p in (run / "checkpoints").iterdir()} >= {"step_64.pt", "step_128.pt", "last.pt"}
    assert load_checkpoint(run)["frames"] == 128
    during = json.loads((run / "eval" / "step_128.json").read_text())
    assert during["frames"] == 128 and during["planner_only_f1"] == 1.0
    out = tmp_path / "eval"
    assert main(["eval", f"checkpoint={run}", f"out={out}", "video=false"]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert (m["frames"], m["f1"], m["n_matched"]) == (128, during["f1"], during["n_matched"])


def _scalars(run):
    folder = run / "logs" / "scalars"
    return {str(p.relative_to(folder)): p.read_text() for p in sorted(folder.rglob("*.csv"))
            if "frames_per_s" not in p.name and "learn_share" not in p.name}  # timings differ


@pytest.mark.slow
def test_a_seed_and_layout_reproduce_a_run_exactly(layout_runs):
    from dexdrummer.agents.checkpoint import load_checkpoint

    a, b = layout_runs
    sa, sb = _scalars(a), _scalars(b)
    assert {"train/reward_per_step.csv", "train/loss_objective.csv", "train/loss_critic.csv",
            "eval/f1.csv"} <= set(sa)
    assert sa == sb  # the same frames, rewards and losses, to the last digit
    ca, cb = load_checkpoint(a), load_checkpoint(b)
    assert ca["frames"] == cb["frames"] == 128
    for part in ("actor", "critic"):
        assert all(torch.equal(ca[part][k], cb[part][k]) for k in ca[part]), part
    assert all(torch.equal(ca["vecnorm"][k], cb["vecnorm"][k]) for k in ca["vecnorm"]
               if isinstance(ca["vecnorm"][k], torch.Tensor))


@pytest.mark.slow
@pytest.mark.skipif(not torch.cuda.is_available(), reason="no CUDA device here")
def test_the_learner_on_cuda_trains_what_the_cpu_collection_plays(tmp_path):
    from dexdrummer.agents.checkpoint import load_checkpoint

    out = tmp_path / "cuda"
    assert main(["train", *LAYOUT, "agent.device=cuda", f"out={out}"]) == 0
    state = load_checkpoint(out)
    assert state["frames"] == 128 and all(v.device.type == "cpu" for v in state["actor"].values())
