"""Training: the run directory, checkpoints that reproduce the policy, resume, evaluation, presets."""

import json
import shutil
import subprocess
import sys

import imageio.v2 as imageio
import pytest
import torch

from dexdrummer.cli import main

TINY = ["preset=smoke", "agent.frames_per_batch=64", "agent.minibatch_size=32", "agent.total_frames=128",
        "agent.eval_every_frames=128", "agent.checkpoint_every_frames=64", "segment.duration_s=1.0", "progress=false"]


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    out = tmp_path_factory.mktemp("train") / "run"
    assert main(["train", *TINY, f"out={out}"]) == 0
    return out


@pytest.mark.slow
def test_training_leaves_config_scalars_checkpoints_and_evaluations(trained):
    assert (trained / "config.yaml").is_file()
    scalars = trained / "logs" / "scalars"
    for name in ("train/reward_per_step", "train/loss_objective", "train/frames_per_s", "eval/f1"):
        rows = (scalars / f"{name}.csv").read_text().strip().splitlines()
        assert rows and all(len(r.split(",")) == 2 for r in rows), name
    assert {p.name for p in (trained / "checkpoints").iterdir()} >= {"step_64.pt", "step_128.pt", "last.pt"}
    evaluation = json.loads((trained / "eval" / "step_128.json").read_text())
    # A policy 128 frames old is still the planner with a near-zero residual: it plays the two
    # strokes of the segment as the planner does, and the planner-only episode is exactly `play`'s.
    assert evaluation["frames"] == 128 and evaluation["f1"] == 1.0 and evaluation["n_reference"] == 2
    assert evaluation["planner_only_f1"] == 1.0 and evaluation["stick_hold_ratio"] == 1.0
    assert (trained / "learning_curve.png").stat().st_size > 0


@pytest.mark.slow
def test_a_checkpoint_reloads_into_the_same_policy(trained):
    from tensordict import TensorDict
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from omegaconf import OmegaConf

    from dexdrummer.agents.checkpoint import load_checkpoint
    from dexdrummer.agents.models import make_actor
    from dexdrummer.agents.setup import agent_config

    state = load_checkpoint(trained)
    assert state["frames"] == 128
    # What the run trained on: its plan and song (agents/fingerprint.py), in every checkpoint.
    assert state["fingerprint"]["song"] == load_checkpoint(trained, prefer="best")["fingerprint"]["song"]
    assert state["fingerprint"]["song"]["name"] == "exercise_120" and len(state["fingerprint"]["plan"]["sha256"]) == 64
    groups = agent_config(OmegaConf.create(state["config"])).action_groups(n_hands=1, reactive=True, hand_joints=20)
    # The default: one network for the arm residual, one for the fingers, each ending in loc and scale.
    nets = {g: [v for k, v in state["actor"].items() if f"nets.{g}." in k and k.endswith("weight")]
            for g in ("arm", "fingers")}
    obs_dim = nets["arm"][0].shape[1]
    assert [nets[g][-1].shape[0] // 2 for g in nets] == [7, 20]  # one hand: 7 arm residuals, 20 finger targets
    act_dim = len(groups)
    torch.manual_seed(1)
    obs = TensorDict({"observation": torch.randn(5, obs_dim)}, batch_size=[5])
    actions = []
    for _ in range(2):
        actor = make_actor(obs_dim, act_dim, (64, 64), groups=groups)
        actor.load_state_dict(state["actor"])
        with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
            actions.append(actor(obs.clone())["action"])
    assert torch.equal(actions[0], actions[1]) and actions[0].abs().max() <= 1.0
    fresh = make_actor(obs_dim, act_dim, (64, 64), groups=groups)
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        assert not torch.equal(fresh(obs.clone())["action"], actions[0])  # the weights did travel


@pytest.mark.slow
def test_eval_writes_what_play_writes(trained, tmp_path):
    out = tmp_path / "eval"
    assert main(["eval", f"checkpoint={trained}", f"out={out}", "video.cameras=drummer,hand_right"]) == 0
    sound = ("played.wav",) if shutil.which("fluidsynth") else ()
    for name in ("metrics.json", "played.mid", "timeline.png", "video.mp4", "config.yaml", *sound):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    video = imageio.get_reader(out / "video.mp4").get_meta_data()  # two views from the physics at 60 fps
    assert video["size"] == (1280, 480) and video["fps"] == 60 and (video.get("audio_codec") == "aac") == bool(sound)
    m = json.loads((out / "metrics.json").read_text())
    assert m["frames"] == 128 and m["song"] == "exercise_120" and m["fingerprint_differs"] == []  # today's plan
    # The evaluation is deterministic: eval of the checkpoint scores what training's evaluation did.
    during = json.loads((trained / "eval" / "step_128.json").read_text())
    assert (m["f1"], m["n_played"], m["n_matched"]) == (during["f1"], during["n_played"], during["n_matched"])
    assert m["stick_tip_trajectory_error_m"] == pytest.approx(during["stick_tip_trajectory_error_m"], rel=1e-6)


@pytest.mark.slow
def test_the_zero_residual_is_the_planner_alone(trained, tmp_path):
    played = tmp_path / "play"
    assert main(["play", "preset=smoke", "segment.duration_s=1.0", "video=false", f"out={played}"]) == 0
    planner = json.loads((played / "metrics.json").read_text())
    during = json.loads((trained / "eval" / "step_128.json").read_text())
    assert during["planner_only_f1"] == planner["f1"] == 1.0 and planner["n_reference"] == 2


def test_the_paper_preset_is_the_papers_scale():
    from dexdrummer.agents.setup import agent_config
    from dexdrummer.config import compose

    cfg = compose(["preset=paper"])
    agent = agent_config(cfg)
    assert agent.num_envs == 1024 and agent.frames_per_batch % agent.num_envs == 0
    assert agent.frames_for(2) == 60_000_000 and agent.frames_for(1) == 40_000_000
    assert (agent.gamma, agent.gae_lambda, agent.cells) == (0.8, 0.9, (512, 512, 512))


# (the paper preset's 1024 environments in one process per core: tests/agents/test_layout.py)


@pytest.mark.parametrize("args, message", [
    (["eval", "checkpoint=/no/such/run"], "no checkpoint at /no/such/run"),
    (["train", "agent.num_envs=3", "agent.frames_per_batch=100"], "must be a multiple of num_envs"),
    (["train", "control=wild"], "control must be one of"),
    (["train", "logger=nope", "preset=smoke"], "unknown logger"),
])
def test_bad_training_input_is_one_line(args, message, tmp_path):
    proc = subprocess.run([sys.executable, "-m", "dexdrummer.cli", *args, f"out={tmp_path / 'run'}"],
                          capture_output=True, text=True, timeout=300)
    lines = [ln for ln in proc.stderr.strip().splitlines() if ln.startswith("dexdrummer")]
    assert proc.returncode == 2 and len(lines) == 1 and message in lines[0], proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr


def test_a_corrupt_checkpoint_is_one_line(tmp_path):
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a checkpoint")
    proc = subprocess.run([sys.executable, "-m", "dexdrummer.cli", "eval", f"checkpoint={bad}"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "not a readable checkpoint" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.slow
def test_a_time_limit_ends_the_run_with_an_evaluation_and_a_checkpoint(tmp_path):
    out = tmp_path / "timed"
    args = [a for a in TINY if not a.startswith("agent.total_frames")]
    assert main(["train", *args, "agent.total_frames=100000", "agent.time_limit_min=0.0001", f"out={out}"]) == 0
    assert {p.name for p in (out / "checkpoints").iterdir()} == {"step_64.pt", "last.pt", "best.pt"}
    assert (out / "eval" / "step_64.json").is_file()


@pytest.mark.slow
def test_wandb_logs_offline_into_the_run_directory(tmp_path, monkeypatch):
    monkeypatch.delenv("WANDB_MODE", raising=False)
    out = tmp_path / "wb"
    assert main(["train", *TINY, "logger=wandb", "experiment=smoke_group", f"out={out}"]) == 0
    runs = list((out / "wandb").glob("offline-run-*"))
    assert len(runs) == 1 and list(runs[0].glob("*.wandb"))
    assert (out / "logs" / "scalars" / "eval" / "f1.csv").is_file()  # the CSVs are written whatever the logger
    assert (out / "eval" / "step_128.mp4").stat().st_size > 0  # the last evaluation leaves its video
    if shutil.which("fluidsynth"):  # with its sound, as play's and eval's videos
        assert imageio.get_reader(out / "eval" / "step_128.mp4").get_meta_data()["audio_codec"] == "aac"
        assert (out / "eval" / "step_128.wav").is_file()


def test_the_papers_variants_shape_the_policy_and_its_rewards():
    from dexdrummer.agents.setup import agent_config, make_training_env, reward_config, task_configs
    from dexdrummer.config import compose
    from dexdrummer.rewards import ContactCurriculum

    def built(*overrides):
        cfg = compose(["preset=smoke", "agent.num_envs=1", *overrides])
        agent = agent_config(cfg)
        train_task, _, noise = task_configs(cfg)
        reward = reward_config(cfg, agent)
        env = make_training_env(train_task, reward, agent, None, noise, 0)
        return env, reward

    env, reward = built("grasp=reactive", "drive=finger")
    assert env.action_spec.shape[-1] == 27 and reward["terms"]["arm_energy"] is not None
    assert any(isinstance(t, ContactCurriculum) for t in env.transform)
    env, reward = built("grasp=fixed", "drive=arm")
    assert env.action_spec.shape[-1] == 7  # the fingers hold the settled grasp: no finger actions
    assert reward["terms"]["arm_energy"] is None  # the arm-driven baseline: no arm-energy penalty ...
    # ... and no curriculum: the contact switch on from the first frame
    assert [t.disable_for_frames for t in env.transform if isinstance(t, ContactCurriculum)] == [0]


@pytest.mark.slow
def test_without_a_curriculum_the_workers_sticks_hit_the_kit_from_the_start():
    from dexdrummer.agents.setup import agent_config, make_training_env, reward_config, task_configs
    from dexdrummer.config import compose

    def drum_reward(curriculum_frames: int) -> float:
        # Two worker processes, the planner alone for 2 s (its first strokes land from 0.5 s).
        cfg = compose(["preset=smoke", "randomization=none", "agent.num_envs=2", "agent.num_workers=2",
                       f"agent.curriculum_frames={curriculum_frames}"])
        agent = agent_config(cfg)
        train_task, _, noise = task_configs(cfg)
        env = make_training_env(train_task, reward_config(cfg, agent), agent, None, noise, 0)
        try:
            td, total = env.reset(), 0.0
            for _ in range(40):
                td["action"] = torch.zeros(*env.batch_size, env.action_spec.shape[-1])
                td = env.step(td)["next"]
                total += float(td["reward"].sum())
            return total
        finally:
            env.close()

    # With contact off the strokes pass through the pad: no drum-hit reward. The workers once kept
    # contact off for the whole run when no curriculum set the switch (the same reward as here).
    assert drum_reward(0) > drum_reward(10_000) + 1.0
