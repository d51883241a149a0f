"""What keeps learning from falling below the planner, and the evaluations that show it: best.pt,
the randomised episodes, the KL limit, the critic warm-up, the learning-rate schedule, separate
exploration scales, policy files."""

import json
import math
import subprocess
import sys

import pytest
import torch

from dexdrummer.cli import main

TINY = ["preset=smoke", "agent.frames_per_batch=64", "agent.minibatch_size=32", "segment.duration_s=1.0",
        "progress=false"]
# (F1, hold ratio) the scripted evaluations report, by evaluation: the best is the fourth (the
# second's F1, a better hold), the fifth only ties it.
SCRIPT = [(0.5, 1.0), (0.9, 0.8), (0.7, 1.0), (0.9, 0.9), (0.9, 0.9)]


@pytest.fixture(scope="module")
def scripted_run(tmp_path_factory):
    """A five-evaluation run whose evaluations report SCRIPT's scores (the episodes are played)."""
    from dexdrummer.agents.evaluations import Evaluator

    out = tmp_path_factory.mktemp("best") / "run"
    real = Evaluator.evaluate
    calls = []

    def scripted(self, actor, vecnorm_state, video=None, media=None):
        metrics = real(self, actor, vecnorm_state, video, media)
        metrics["f1"], metrics["stick_hold_ratio"] = SCRIPT[len(calls)]
        calls.append(metrics)
        return metrics

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(Evaluator, "evaluate", scripted)
        assert main(["train", *TINY, "agent.total_frames=320", "agent.eval_every_frames=64",
                     "agent.checkpoint_every_frames=64", f"out={out}"]) == 0
    assert len(calls) == len(SCRIPT)
    return out


@pytest.mark.slow
def test_best_pt_is_the_best_evaluations_state(scripted_run):
    from dexdrummer.agents.checkpoint import load_checkpoint

    best = load_checkpoint(scripted_run / "checkpoints" / "best.pt")
    # By F1, ties by hold ratio: the fourth evaluation (256 frames); the fifth's equal score does not replace it.
    assert best["frames"] == 256
    assert (best["evaluation"]["f1"], best["evaluation"]["stick_hold_ratio"]) == (0.9, 0.9)
    same_time = load_checkpoint(scripted_run / "checkpoints" / "step_256.pt")
    assert all(torch.equal(best["actor"][k], same_time["actor"][k]) for k in same_time["actor"])
    assert load_checkpoint(scripted_run)["frames"] == 320  # a run directory resumes from last.pt


@pytest.mark.slow
def test_eval_plays_best_pt_unless_told_otherwise(scripted_run, tmp_path):
    assert main(["eval", f"checkpoint={scripted_run}", f"out={tmp_path / 'best'}", "video=false"]) == 0
    m = json.loads((tmp_path / "best" / "metrics.json").read_text())
    assert m["frames"] == 256 and m["checkpoint"].endswith("checkpoints/best.pt")
    last = scripted_run / "checkpoints" / "last.pt"
    assert main(["eval", f"checkpoint={last}", f"out={tmp_path / 'last'}", "video=false"]) == 0
    assert json.loads((tmp_path / "last" / "metrics.json").read_text())["frames"] == 320


@pytest.mark.slow
def test_a_policy_file_is_small_and_evaluates_as_its_run(scripted_run, tmp_path):
    policy = tmp_path / "policies" / "tiny.pt"
    assert main(["export-policy", f"checkpoint={scripted_run}", f"out={policy}", "format=checkpoint"]) == 0
    run_size = (scripted_run / "checkpoints" / "best.pt").stat().st_size
    assert policy.stat().st_size < run_size / 2  # no value network, no optimiser
    for name, source in (("run", scripted_run), ("file", policy)):
        assert main(["eval", f"checkpoint={source}", f"out={tmp_path / name}", "video=false"]) == 0
    a, b = (json.loads((tmp_path / n / "metrics.json").read_text()) for n in ("run", "file"))
    assert a["frames"] == b["frames"] == 256
    for key in ("f1", "n_played", "n_matched", "stick_tip_trajectory_error_m", "arm_energy"):
        assert a[key] == b[key], key  # the same policy and normaliser: the same episode exactly
    proc = subprocess.run([sys.executable, "-m", "dexdrummer.cli", "train", f"resume={policy}"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "a policy file" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.slow
def test_the_evaluation_files_carry_the_randomised_spread_and_the_planner_beside_it(tmp_path):
    out = tmp_path / "run"
    assert main(["train", *TINY, "agent.total_frames=64", "agent.eval_every_frames=64", "agent.eval_episodes=2",
                 f"out={out}"]) == 0
    m = json.loads((out / "eval" / "step_64.json").read_text())
    for name in ("randomised", "planner_only_randomised"):
        r = m[name]
        assert r["episodes"] == 2 and r["seeds"] == [0, 1] and r["variation"] == {"stick_friction": 0.2,
                                                                                  "gain_scale": 0.1}
        assert set(r["f1"]) == {"mean", "std", "min", "max"} and r["f1"]["min"] <= r["f1"]["mean"] <= r["f1"]["max"]
        assert len(r["f1_per_episode"]) == 2
    assert m["planner_only"]["f1"] == m["planner_only_f1"]
    assert (out / "logs" / "scalars" / "eval" / "randomised_f1_mean.csv").is_file()


@pytest.fixture(scope="module")
def stage():
    """The smoke stage's evaluation envs and a fresh policy for them."""
    from dexdrummer.agents.evaluations import make_randomised_eval_env
    from dexdrummer.agents.models import make_actor
    from dexdrummer.agents.setup import agent_config, make_eval_env, planner_for, reward_config, task_configs
    from dexdrummer.config import compose

    cfg = compose([*TINY[:1], "segment.duration_s=1.0", "randomization=paper", "agent.eval_episodes=3"])
    agent = agent_config(cfg)
    _, eval_task, _ = task_configs(cfg)
    reward, costs = reward_config(cfg, agent), planner_for(cfg, agent, eval_task)
    env = make_eval_env(eval_task, reward, agent, costs)
    randomised = make_randomised_eval_env(cfg, eval_task, reward, agent, costs)
    torch.manual_seed(0)
    actor = make_actor(env.observation_spec["observation"].shape[-1], env.action_spec.shape[-1], agent.cells)
    yield agent, env, randomised, actor
    env.close()
    randomised.close()


@pytest.mark.slow
def test_the_randomised_evaluation_is_seeded_and_reproducible(stage):
    from dexdrummer.agents.evaluations import Evaluator
    from dexdrummer.agents.setup import vecnorm_of

    agent, env, randomised, actor = stage
    drawn = []
    real_start = type(randomised.base_env.task)._start_episode

    def recording(task, physics, friction_offset, gain_scale):
        if task is randomised.base_env.task:
            drawn.append((round(friction_offset, 12), round(gain_scale, 12)))
        return real_start(task, physics, friction_offset, gain_scale)

    state = vecnorm_of(env).state_dict()
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(type(randomised.base_env.task), "_start_episode", recording)
        first = Evaluator(env, randomised, agent).evaluate(actor, state)
        draws_first = list(drawn)
        drawn.clear()
        second = Evaluator(env, randomised, agent).evaluate(actor, state)
    assert first == second  # every figure, the planner's and the policy's, to the last digit
    # Each episode draws its own friction and gains, the same ones in every evaluation and for the
    # planner as for the policy (the draws of the compile-time reset aside, which are (0, 1)).
    episodes = [d for d in draws_first if d != (0.0, 1.0)]
    assert episodes == [d for d in drawn if d != (0.0, 1.0)]
    assert len(set(episodes)) == 3 and episodes[:3] == episodes[3:]
    assert all(abs(f) <= 0.2 and abs(g - 1) <= 0.1 for f, g in episodes)


@pytest.fixture(scope="module")
def batch():
    """One collected 64-frame batch of the smoke stage and what built it."""
    from tensordict.nn import set_composite_lp_aggregate
    from torchrl.collectors import Collector

    from dexdrummer.agents.models import make_actor
    from dexdrummer.agents.setup import agent_config, make_training_env, reward_config, task_configs
    from dexdrummer.config import compose

    set_composite_lp_aggregate(False).set()
    cfg = compose([*TINY, "agent.num_envs=1", "agent.curriculum_frames=0"])
    train_task, _, noise = task_configs(cfg)
    agent = agent_config(cfg)
    env = make_training_env(train_task, reward_config(cfg, agent), agent, None, noise, 0)
    torch.manual_seed(0)
    obs_dim, act_dim = env.observation_spec["observation"].shape[-1], env.action_spec.shape[-1]
    actor = make_actor(obs_dim, act_dim, agent.cells)
    collector = Collector(env, actor, frames_per_batch=64, total_frames=64, split_trajs=False,
                          auto_register_policy_transforms=False, device="cpu")
    data = next(iter(collector))
    collector.shutdown()
    return cfg, obs_dim, act_dim, actor.state_dict(), data


def _learner(batch, **agent_overrides):
    from dexdrummer.agents.models import make_actor, make_critic
    from dexdrummer.agents.ppo import PPOLearner
    from dexdrummer.agents.setup import agent_config
    from dexdrummer.config import compose

    cfg, obs_dim, act_dim, actor_state, _ = batch
    agent_overrides = {"critic_warmup_frames": 0, **agent_overrides}  # the policy learns unless told otherwise
    agent = agent_config(compose([*TINY, "agent.num_envs=1", "agent.device=cpu",
                                  *(f"agent.{k}={v}" for k, v in agent_overrides.items())]))
    torch.manual_seed(1)
    actor, critic = make_actor(obs_dim, act_dim, agent.cells), make_critic(obs_dim, agent.cells)
    actor.load_state_dict(actor_state)  # the policy that collected the batch
    return PPOLearner(actor, critic, agent), actor, critic


def _kl_to_collecting(actor, data) -> float:
    """The approximate KL (mean of old minus new log-probability) of ``actor`` on the batch."""
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    td = data.reshape(-1).clone()
    with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
        new = actor.get_dist(td).log_prob(td["action"])
    return float((td["action_log_prob"] - new).mean())


def _value_error(critic, data) -> float:
    td = data.reshape(-1).clone()
    with torch.no_grad():
        return float(((critic(td)["state_value"] - td["value_target"]) ** 2).mean())


@pytest.mark.slow
def test_the_kl_limit_stops_the_policy_and_the_critic_keeps_learning(batch):
    data = batch[-1]
    free, free_actor, _ = _learner(batch, lr=0.01, epochs=8, target_kl="null", lr_schedule="constant")
    stats = free.learn(data.clone())
    assert stats["steps"] == stats["policy_steps"] == 16 and stats["kl_stopped"] == 0.0  # 8 epochs x 2 minibatches
    limited, limited_actor, limited_critic = _learner(batch, lr=0.01, epochs=8, target_kl=0.02, lr_schedule="constant")
    fresh = data.clone()
    stats = limited.learn(fresh)
    # The policy stopped at the first minibatch that measured more than the target (its step not
    # taken): every policy step taken started within it. The value network took all 16 steps.
    assert stats["kl_stopped"] == 1.0 and 1 <= stats["policy_steps"] < 16 and stats["steps"] == 16
    assert stats["kl_max"] <= 0.02
    assert _kl_to_collecting(limited_actor, data) < _kl_to_collecting(free_actor, data)
    # kl_batch is what the batch moved the policy, measured after it: past the limit, as the
    # stopping minibatch measured.
    assert stats["kl_batch"] > 0.02
    _, _, untrained_critic = _learner(batch)
    assert _value_error(limited_critic, fresh) < 0.5 * _value_error(untrained_critic, fresh)


@pytest.mark.slow
def test_the_adaptive_learning_rate_follows_the_policys_kl(batch):
    data = batch[-1]
    rates = {}
    for target in (1e-6, 10.0):
        learner, _, _ = _learner(batch, lr=0.0001, lr_schedule="adaptive", target_kl=target)
        stats = learner.learn(data.clone())
        policy, critic = learner.optim.param_groups
        assert stats["policy_steps"] == stats["steps"] and stats["kl_stopped"] == 0.0  # no early stop
        assert stats["lr"] == policy["lr"] and critic["lr"] == 0.0001  # the value network keeps its rate
        rates[target] = stats["lr"]
    # 2 epochs x 2 minibatches, each step's KL far above (below) the target: 1.5x down (up) each time.
    assert rates[1e-6] == pytest.approx(0.0001 / 1.5 ** 4) and rates[10.0] == pytest.approx(0.0001 * 1.5 ** 4)


@pytest.mark.slow
def test_the_critic_warm_up_leaves_the_policy_alone(batch):
    data = batch[-1]
    learner, actor, critic = _learner(batch, critic_warmup_frames=128)
    before_actor = {k: v.clone() for k, v in actor.state_dict().items()}
    before_critic = {k: v.clone() for k, v in critic.state_dict().items()}
    stats = learner.learn(data.clone(), frames=64, total=1024)  # 64 frames trained: still warming up
    assert stats["policy_updated"] == 0.0 and stats["steps"] == 4 and stats["policy_steps"] == 0
    assert all(torch.equal(before_actor[k], v) for k, v in actor.state_dict().items())
    assert not all(torch.equal(before_critic[k], v) for k, v in critic.state_dict().items())
    stats = learner.learn(data.clone(), frames=128, total=1024)  # warm-up over: the policy learns
    assert stats["policy_updated"] == 1.0
    assert not all(torch.equal(before_actor[k], v) for k, v in actor.state_dict().items())


def test_the_learning_rate_schedules():
    from dexdrummer.agents.setup import agent_config
    from dexdrummer.config import compose

    def lr(schedule, frames):
        agent = agent_config(compose(["agent.lr=0.001", "agent.lr_end=0.0001", f"agent.lr_schedule={schedule}"]))
        return agent.lr_at(frames, 1000)

    assert lr("constant", 0) == lr("constant", 999) == 0.001
    assert lr("linear", 0) == pytest.approx(0.001) and lr("linear", 500) == pytest.approx(0.00055)
    assert lr("linear", 1000) == pytest.approx(0.0001) and lr("linear", 5000) == pytest.approx(0.0001)
    assert lr("cosine", 500) == pytest.approx(0.00055) and lr("cosine", 250) == pytest.approx(
        0.0001 + 0.0009 * 0.5 * (1 + math.cos(math.pi / 4)))


@pytest.mark.slow
def test_the_learner_follows_the_schedule(batch):
    learner, _, _ = _learner(batch, lr=0.001, lr_schedule="linear")
    stats = learner.learn(batch[-1].clone(), frames=750, total=1000)
    assert stats["lr"] == pytest.approx(0.00025) and learner.optim.param_groups[0]["lr"] == pytest.approx(0.00025)


def test_arm_and_fingers_start_with_their_own_exploration():
    from tensordict import TensorDict

    from dexdrummer.agents.models import make_actor
    from dexdrummer.agents.setup import agent_config
    from dexdrummer.config import compose

    agent = agent_config(compose(["agent.init_log_std=-2", "agent.finger_init_log_std=-5"]))
    stds = agent.init_log_stds(n_hands=2, reactive=True, hand_joints=20)
    actor = make_actor(10, len(stds), (16,), stds)
    # the last layer starts at 0.01 of its init: the std is its bias to about 1%
    scale = actor.module[0](TensorDict({"observation": torch.zeros(1, 10)}, [1]))["scale"][0]
    for hand in range(2):
        assert torch.allclose(scale[hand * 27: hand * 27 + 7], torch.tensor(math.exp(-2)), rtol=0.02)
        assert torch.allclose(scale[hand * 27 + 7: hand * 27 + 27], torch.tensor(math.exp(-5)), rtol=0.02)
    paper = agent_config(compose(["agent.init_log_std=-1", "agent.finger_init_log_std=null"]))
    assert paper.init_log_stds(1, reactive=True, hand_joints=20) == [-1.0] * 27 and paper.init_log_stds(1, reactive=False, hand_joints=20) == [-1.0] * 7


@pytest.mark.parametrize("args, message", [
    (["train", "agent.target_kl=-1"], "target_kl must be positive"),
    (["train", "agent.lr_schedule=step"], "lr_schedule must be one of constant, linear, cosine, adaptive"),
    (["train", "agent.lr_schedule=adaptive", "agent.target_kl=null"], "adaptive steers the policy's KL to target_kl"),
    (["train", "agent.lr_schedule=adaptive", "agent.lr_bounds=[0.1,1.0]"], "lr_bounds must be"),
    (["train", "agent.lr_end=1"], "lr_end must be in [0, lr]"),
    (["train", "agent.critic_warmup_frames=-5"], "critic_warmup_frames and eval_episodes must be >= 0"),
    (["export-policy", "checkpoint=x", "out=y.pt", "format=zip"], "format must be torchscript or checkpoint"),
    (["eval", "checkpoint=/no/such/policy.pt"], "no checkpoint at /no/such/policy.pt"),
])
def test_bad_input_is_one_line(args, message, tmp_path):
    proc = subprocess.run([sys.executable, "-m", "dexdrummer.cli", *args], capture_output=True, text=True,
                          timeout=120, cwd=tmp_path)
    lines = [ln for ln in proc.stderr.strip().splitlines() if ln.startswith("dexdrummer")]
    assert proc.returncode == 2 and len(lines) == 1 and message in lines[0], proc.stderr[-2000:]


def test_a_separate_finger_policy_is_its_own_network_in_the_actions_order():
    from tensordict import TensorDict

    from dexdrummer.agents.models import make_actor, policy_groups
    from dexdrummer.agents.setup import agent_config
    from dexdrummer.config import compose

    agent = agent_config(compose(["agent.finger_policy=separate"]))
    groups = agent.action_groups(n_hands=2, reactive=True, hand_joints=20)
    stds = agent.init_log_stds(n_hands=2, reactive=True, hand_joints=20)
    actor = make_actor(10, len(stds), (16,), stds, groups)
    obs = TensorDict({"observation": torch.randn(4, 10, generator=torch.Generator().manual_seed(0))}, [4])
    scale = actor.module[0](obs.clone())["scale"][0]
    for hand in range(2):  # each hand's 7 arm then 20 finger dimensions, as ResidualAction reads them
        assert torch.allclose(scale[hand * 27: hand * 27 + 7], torch.tensor(math.exp(-2)), rtol=0.02)
        assert torch.allclose(scale[hand * 27 + 7: hand * 27 + 27], torch.tensor(math.exp(-5)), rtol=0.02)
    parts = policy_groups(actor)
    assert list(parts) == ["arm", "fingers"]
    assert parts["arm"][1].tolist() == [*range(7), *range(27, 34)]
    # Changing the arm's network moves the arm's actions only.
    before = actor.module[0](obs.clone())["loc"]
    with torch.no_grad():
        for p in parts["arm"][0]:
            p.add_(0.1)
    after = actor.module[0](obs.clone())["loc"]
    arm = parts["arm"][1]
    fingers = parts["fingers"][1]
    assert not torch.allclose(before[:, arm], after[:, arm]) and torch.equal(before[:, fingers], after[:, fingers])
    # One network for both (the paper's), and always with the fixed grasp (no finger actions).
    assert agent_config(compose(["agent.finger_policy=shared"])).action_groups(2, reactive=True, hand_joints=20) is None
    assert agent.action_groups(2, reactive=False, hand_joints=20) is None
    assert list(policy_groups(make_actor(10, 54, (16,), stds))) == ["policy"]


@pytest.mark.slow
def test_a_separate_finger_policy_has_its_own_learning_rate(batch):
    """The fingers' tiny std makes their KL per step far larger than the arm's: steered apart,
    the fingers' rate falls where the arm's rises."""
    from dexdrummer.agents.models import make_actor, make_critic
    from dexdrummer.agents.ppo import PPOLearner
    from dexdrummer.agents.setup import agent_config
    from dexdrummer.config import compose

    cfg, obs_dim, act_dim, _, data = batch
    agent = agent_config(compose([*TINY, "agent.num_envs=1", "agent.device=cpu", "agent.critic_warmup_frames=0",
                                  "agent.lr=0.0001", "agent.lr_schedule=adaptive", "agent.target_kl=0.01",
                                  "agent.finger_policy=separate"]))
    torch.manual_seed(1)
    actor = make_actor(obs_dim, act_dim, agent.cells, agent.init_log_stds(1, True, 20), agent.action_groups(1, True, 20))
    learner = PPOLearner(actor, make_critic(obs_dim, agent.cells), agent)
    assert [g["name"] for g in learner.optim.param_groups] == ["arm", "fingers", "critic"]
    # The batch's loc and scale are the collecting policy's: re-collected as this actor would have.
    fresh = data.clone()
    with torch.no_grad():
        params = actor.get_dist_params(fresh.select("observation").clone())
    fresh["loc"], fresh["scale"] = params["loc"], params["scale"]
    stats = learner.learn(fresh)
    arm, fingers, critic = learner.optim.param_groups
    assert stats["lr"] == arm["lr"] and stats["lr_fingers"] == fingers["lr"] and critic["lr"] == 0.0001
    # 2 epochs x 2 minibatch steps, each moving 1.5x: the arm's up, the fingers' down, four times.
    assert arm["lr"] == pytest.approx(0.0001 * 1.5 ** 4) and fingers["lr"] == pytest.approx(0.0001 / 1.5 ** 4)
