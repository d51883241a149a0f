"""PPO on the stage from TorchRL parts: ``Collector``, ``GAE``, ``ClipPPOLoss``, a replay buffer
over each batch, TorchRL loggers.

A run directory holds ``config.yaml``, ``logs/scalars/`` (TorchRL's CSV logger: one CSV per scalar,
whatever other logger is chosen), ``checkpoints/`` (``step_N.pt`` and ``last.pt``: policy,
value, optimiser, normaliser statistics, curriculum and frame count), ``eval/step_N.json``
(deterministic evaluations; the last one with its video) and ``learning_curve.png``.
"""

from __future__ import annotations

import json
import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch

from dexdrummer.agents.checkpoint import load_checkpoint, save_checkpoint
from dexdrummer.agents.evaluate import evaluate
from dexdrummer.agents.models import make_actor, make_critic
from dexdrummer.agents.runs import StopOnSignal, TrainingInterrupted, run_of, truncate_to
from dexdrummer.agents.setup import (agent_config, make_eval_env, make_training_env, reward_config, task_configs,
                                     vecnorm_of)
from dexdrummer.config import ConfigError

log = logging.getLogger(__name__)
LOGGERS = ("csv", "wandb", "tensorboard")


def make_loggers(kind: str, out: Path, exp_name: str, group: str, config: dict, wandb_args: dict | None = None):
    """A CSV logger always, and the chosen one beside it (wandb offline by default; ``wandb_args``
    go to ``wandb.init``: a sweep's tags, a run id that a resumed run keeps)."""
    from torchrl.record.loggers import CSVLogger

    loggers = [CSVLogger(exp_name="logs", log_dir=str(out))]  # out/logs/scalars/<name>.csv
    if kind == "csv":
        return loggers
    if kind == "wandb":
        import os

        from torchrl.record.loggers import WandbLogger

        os.environ.setdefault("WANDB_MODE", "offline")  # no network unless the user asks for it
        os.environ.setdefault("WANDB_SILENT", "true")
        loggers.append(WandbLogger(exp_name=exp_name, save_dir=str(out), project="dexdrummer", group=group,
                                   offline=os.environ["WANDB_MODE"] == "offline", config=config,
                                   log_env_packages=False, **(wandb_args or {})))
        return loggers
    if kind == "tensorboard":
        try:
            from torchrl.record.loggers import TensorboardLogger

            loggers.append(TensorboardLogger(exp_name="tensorboard", log_dir=str(out)))
        except ImportError:
            raise ConfigError("logger=tensorboard needs the tensorboard package (pip install tensorboard)") from None
        return loggers
    raise ConfigError(f"unknown logger {kind!r} (loggers: csv, wandb, tensorboard)")


def _log(loggers, scalars: dict, step: int) -> None:
    for lg in loggers:
        for name, value in scalars.items():
            lg.log_scalar(name, float(value), step=step)


def learning_curve_png(out: Path) -> Path | None:
    """Evaluation F1 (and hold ratio) against frames, from ``eval/step_N.json``."""
    evals = sorted(((int(p.stem.split("_")[1]), json.loads(p.read_text())) for p in (out / "eval").glob("step_*.json")))
    if not evals:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    frames = [f for f, _ in evals]
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(frames, [m["f1"] for _, m in evals], "o-", label="hit F1")
    ax.plot(frames, [m["stick_hold_ratio"] for _, m in evals], "s--", alpha=0.6, label="stick held")
    planner = [m.get("planner_only_f1") for _, m in evals if m.get("planner_only_f1") is not None]
    if planner:
        ax.axhline(planner[0], color="grey", ls=":", label=f"planner only ({planner[0]:.2f})")
    ax.set_xlabel("frames")
    ax.set_ylim(-0.02, 1.02)
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(alpha=0.3)
    ax.set_title(evals[-1][1].get("song", ""), fontsize=9)
    fig.tight_layout()
    path = out / "learning_curve.png"
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


class PPOLearner:
    """The update: GAE over the batch, then epochs of clipped-PPO minibatch steps on it.

    On ``agent.device`` (cuda when present, with ``device=auto``): there the learner works on its
    own copies of the networks and ``learn`` copies the weights back into ``actor`` and ``critic``,
    which stay on the CPU with the collection. On the CPU they are the same modules.
    """

    def __init__(self, actor, critic, agent):
        import copy

        from torchrl.data import LazyTensorStorage, ReplayBuffer
        from torchrl.data.replay_buffers.samplers import SamplerWithoutReplacement
        from torchrl.objectives import ClipPPOLoss
        from torchrl.objectives.value import GAE

        self.agent = agent
        self.device = torch.device(agent.learner_device)
        self.actor, self.critic = actor, critic  # the collection's (CPU) networks
        if self.device.type != "cpu":
            actor, critic = copy.deepcopy(actor).to(self.device), copy.deepcopy(critic).to(self.device)
        self.train_actor, self.train_critic = actor, critic
        self.loss = ClipPPOLoss(actor, critic, clip_epsilon=agent.clip_epsilon, entropy_coeff=agent.entropy_coef,
                                critic_coeff=agent.critic_coef, normalize_advantage=True)
        self.advantage = GAE(gamma=agent.gamma, lmbda=agent.gae_lambda, value_network=critic, average_gae=False)
        self.optim = torch.optim.Adam(self.loss.parameters(), lr=agent.lr)
        self.buffer = ReplayBuffer(storage=LazyTensorStorage(agent.frames_per_batch, device=self.device),
                                   sampler=SamplerWithoutReplacement(), batch_size=agent.minibatch_size)
        self.updates_per_epoch = max(agent.frames_per_batch // agent.minibatch_size, 1)

    def pull(self) -> None:
        """The collection's weights into the learner's copies (after a resume loaded them)."""
        if self.train_actor is not self.actor:
            self.train_actor.load_state_dict(self.actor.state_dict())
            self.train_critic.load_state_dict(self.critic.state_dict())

    def _push(self) -> None:
        if self.train_actor is not self.actor:
            self.actor.load_state_dict(self.train_actor.state_dict())
            self.critic.load_state_dict(self.train_critic.state_dict())

    def learn(self, batch) -> list[float]:
        """Updates on one collected batch; returns the mean objective, critic and entropy losses."""
        # Threads: the workers wait while the learner updates (the collection is synchronous), so
        # the learner takes learner_threads (default: every core) for its minibatches and gives the
        # collecting process its collector_threads back afterwards.
        from dexdrummer.agents.setup import cores

        collecting = torch.get_num_threads()
        torch.set_num_threads(self.agent.learner_threads or cores())
        try:
            batch = batch.to(self.device)
            with torch.no_grad():
                self.advantage(batch)
            self.buffer.empty()
            self.buffer.extend(batch.reshape(-1))
            losses = []
            for _ in range(self.agent.epochs):
                for _ in range(self.updates_per_epoch):
                    terms = self.loss(self.buffer.sample())
                    total = terms["loss_objective"] + terms["loss_critic"] + terms["loss_entropy"]
                    self.optim.zero_grad()
                    total.backward()
                    torch.nn.utils.clip_grad_norm_(self.loss.parameters(), self.agent.max_grad_norm)
                    self.optim.step()
                    losses.append(torch.stack([terms[k].detach() for k in
                                               ("loss_objective", "loss_critic", "loss_entropy")]))
                self._push()
            return torch.stack(losses).mean(0).tolist()
        finally:
            torch.set_num_threads(collecting)


def train(cfg, out: Path) -> dict:
    """Trains a policy as ``cfg`` says, in ``out``; returns the last evaluation's metrics."""
    from omegaconf import OmegaConf
    from tensordict.nn import set_composite_lp_aggregate
    from torchrl.collectors import Collector
    from tqdm import tqdm

    from dexdrummer.performance import media_settings
    from dexdrummer.planning.actions import arm_costs

    set_composite_lp_aggregate(False).set()
    agent = agent_config(cfg)
    if str(cfg.get("logger", "csv")) not in LOGGERS:
        raise ConfigError(f"unknown logger {cfg.get('logger')!r} (loggers: {', '.join(LOGGERS)})")
    train_task, eval_task, noise_std = task_configs(cfg)
    reward = reward_config(cfg, agent)
    costs = arm_costs(cfg)
    media = media_settings(cfg)  # the last evaluation's video and sound
    seed = int(cfg.get("seed", 0))
    torch.manual_seed(seed)
    resume = _resume_path(cfg.get("resume"))
    if resume is None and (out / "checkpoints" / "last.pt").is_file():
        raise ConfigError(f"{out} already holds a run (checkpoints/last.pt): resume={out} continues it, another "
                          "out= starts a new one")
    state = load_checkpoint(resume) if resume else None
    total = agent.frames_for(train_task.n_hands)
    if state is not None and int(state["frames"]) >= total:
        raise ConfigError(f"{resume}: already trained for {state['frames']} frames (total_frames {total})")

    # The collecting process's threads (see make_training_env): a ParallelEnv sets them when its
    # workers start; with one stage in this process they are set here.
    torch.set_num_threads(agent.collector_threads)
    env = make_training_env(train_task, reward, agent, costs, noise_std, seed)
    eval_env = make_eval_env(eval_task, reward, agent, costs, seed)
    obs_dim = env.observation_spec["observation"].shape[-1]
    act_dim = env.action_spec.shape[-1]
    actor = make_actor(obs_dim, act_dim, agent.cells, agent.init_log_std)
    critic = make_critic(obs_dim, agent.cells)
    learner = PPOLearner(actor, critic, agent)
    optim = learner.optim
    frames = 0
    if state is not None:
        try:
            frames = _restore(state, actor, critic, optim, env)
            learner.pull()
        except ConfigError:
            env.close(raise_if_closed=False)
            eval_env.close(raise_if_closed=False)
            raise
        log.info("resuming %s at %d frames", resume, frames)
    # Only now is the input known good: nothing in ``out`` changes before (a resume that does not
    # fit must leave the run's record as it was).
    out.mkdir(parents=True, exist_ok=True)
    if state is None or out.resolve() == run_of(resume).resolve():
        # Rows after the checkpoint (or, starting afresh, of an attempt that left none) are trained
        # again: drop them rather than log those frames twice.
        truncate_to(out, frames)
    (out / "config.yaml").write_text(OmegaConf.to_yaml(cfg, resolve=True))
    # Every environment's frames count: the collector's batch spans the workers. The collection runs
    # on the CPU whatever agent.device the learner uses; an MLP: no recurrent state to register.
    collector = Collector(env, actor, frames_per_batch=agent.frames_per_batch, total_frames=total - frames,
                          split_trajs=False, auto_register_policy_transforms=False, device="cpu")
    group = cfg.get("experiment") or train_task.name
    loggers = make_loggers(str(cfg.get("logger", "csv")), out, out.name, group,
                           OmegaConf.to_container(cfg, resolve=True),
                           OmegaConf.to_container(cfg.wandb, resolve=True) if cfg.get("wandb") else None)
    bar = tqdm(total=total, initial=frames, unit="frame", desc="training", disable=not cfg.get("progress", True))
    run = _Run(collector, learner, env, eval_env, actor, critic, cfg, agent, out, loggers, bar, total, frames,
               media=media)
    stop = StopOnSignal()
    try:
        with stop.installed():
            run.loop(stop, frames)
    except StopOnSignal.Stop:
        # The last complete batch's state: the policy, value and optimiser after its update.
        save_checkpoint(out, run.frames, actor, critic, optim, env, cfg)
    finally:
        bar.close()
        collector.shutdown()
        if not eval_env.is_closed:
            eval_env.close()
    learning_curve_png(out)
    if stop.signum is not None:
        raise TrainingInterrupted(stop.signum, run.frames, out)
    return run.last_eval


@dataclass
class _Run:
    """The training loop and what it works with. ``frames`` and ``last_eval`` are its progress,
    kept here so that a signal that ends the loop finds them."""

    collector: Any
    learner: PPOLearner
    env: Any
    eval_env: Any
    actor: Any
    critic: Any
    cfg: Any
    agent: Any
    out: Path
    loggers: list
    bar: Any
    total: int
    frames: int = 0
    last_eval: dict = field(default_factory=dict)
    media: Any = None  # the last evaluation's video and sound (MediaSettings)

    def loop(self, stop: StopOnSignal, frames: int) -> None:
        agent, out, loggers = self.agent, self.out, self.loggers
        self.frames = frames
        next_eval = (frames // agent.eval_every_frames + 1) * agent.eval_every_frames
        next_ckpt = (frames // agent.checkpoint_every_frames + 1) * agent.checkpoint_every_frames
        episode_rewards: list[float] = []
        t_batch = t_start = time.perf_counter()
        for batch in self.collector:
            # A signal during the update only marks the stop: a half-applied update is no state to save.
            with stop.updating():
                collect_s = time.perf_counter() - t_batch
                t_learn = time.perf_counter()
                mean = self.learner.learn(batch)
                self.collector.update_policy_weights_()
                learn_s = time.perf_counter() - t_learn
                n = batch.numel()
                frames += n
                done = batch["next", "done"].squeeze(-1)
                if done.any():
                    episode_rewards = batch["next", "episode_reward"][done].reshape(-1).tolist()
                scalars = {"train/reward_per_step": batch["next", "reward"].mean(),
                           "train/loss_objective": mean[0], "train/loss_critic": mean[1],
                           "train/loss_entropy": mean[2],
                           "train/frames_per_s": n / max(collect_s + learn_s, 1e-9),
                           "train/collect_frames_per_s": n / max(collect_s, 1e-9),
                           "train/learn_share": learn_s / max(collect_s + learn_s, 1e-9)}
                if episode_rewards:
                    scalars["train/episode_reward"] = sum(episode_rewards) / len(episode_rewards)
                _log(loggers, scalars, frames)
                out_of_time = (agent.time_limit_min is not None
                               and time.perf_counter() - t_start >= 60 * agent.time_limit_min)
                if frames >= next_eval or frames >= self.total or out_of_time:
                    self.last_eval = _evaluate(self.eval_env, self.env, self.actor, out, frames, loggers,
                                               video=frames >= self.total or out_of_time,
                                               planner_only_f1=self.last_eval.get("planner_only_f1"),
                                               media=self.media)
                    next_eval += agent.eval_every_frames
                if frames >= next_ckpt or frames >= self.total or out_of_time:
                    save_checkpoint(out, frames, self.actor, self.critic, self.learner.optim, self.env, self.cfg)
                    next_ckpt += agent.checkpoint_every_frames
                self.frames = frames
                self.bar.update(n)
                self.bar.set_postfix(fps=f"{scalars['train/frames_per_s']:.0f}",
                                     ep_reward=f"{scalars.get('train/episode_reward', float('nan')):.1f}",
                                     eval_f1=f"{self.last_eval.get('f1', float('nan')):.2f}")
            t_batch = time.perf_counter()
            if out_of_time:
                log.info("time limit of %g min reached at %d frames", agent.time_limit_min, frames)
                break


def _evaluate(eval_env, train_env, actor, out: Path, frames: int, loggers, video: bool = False,
              planner_only_f1: float | None = None, media=None) -> dict:
    """A deterministic evaluation, written to ``eval/step_N.json``; with ``video`` (the run's last
    one) also ``eval/step_N.mp4`` with its sound (``eval/step_N.wav``), as ``media`` says
    (``dexdrummer.performance``, as ``play`` and ``eval`` write theirs), logged to wandb when that
    is the logger and moviepy is there. The planner-only episode is played only when
    ``planner_only_f1`` is not given: the evaluation stage is deterministic and a zero action
    ignores the policy, so it scores the same every time."""
    from dexdrummer.performance import MediaSettings

    media = media or MediaSettings()
    vecnorm_of(eval_env).load_state_dict(vecnorm_of(train_env).state_dict())
    (out / "eval").mkdir(exist_ok=True)
    path = out / "eval" / f"step_{frames}.mp4"
    record_video = video and media.video.enabled
    metrics = evaluate(eval_env, actor, baseline=planner_only_f1 is None, video=path if record_video else None,
                       media=media)
    if planner_only_f1 is not None:
        metrics["planner_only_f1"] = planner_only_f1
    (out / "eval" / f"step_{frames}.json").write_text(json.dumps({"frames": frames, **metrics}, indent=2))
    if record_video:
        for lg in loggers:
            if type(lg).__name__ == "WandbLogger":
                try:  # the file, sound and all
                    lg.log_video("eval/rollout", str(path), step=frames, fps=media.video.fps)
                except ImportError as exc:  # wandb needs moviepy to encode video
                    log.warning("rollout video not logged to wandb: %s", str(exc).splitlines()[0])
    _log(loggers, {f"eval/{k}": metrics[k] for k in ("f1", "precision", "recall", "stick_hold_ratio",
                                                    "stick_tip_trajectory_error_m", "arm_energy")}, frames)
    return metrics


def _resume_path(resume) -> Path | None:
    if not resume:
        return None
    path = Path(resume)
    if path.is_dir():
        path = path / "checkpoints" / "last.pt"
    if not path.is_file():
        raise ConfigError(f"resume: no checkpoint at {path}")
    return path


def _restore(state: dict, actor, critic, optim, env) -> int:
    from dexdrummer.rewards import ContactCurriculum

    try:
        actor.load_state_dict(state["actor"])
        critic.load_state_dict(state["critic"])
        optim.load_state_dict(state["optim"])
    except (RuntimeError, ValueError) as exc:
        raise ConfigError(f"the checkpoint does not fit this config ({str(exc).splitlines()[0]})") from None
    vecnorm_of(env).load_state_dict(state["vecnorm"])
    for t in env.transform:
        if isinstance(t, ContactCurriculum) and "curriculum" in state:
            t.load_state_dict(state["curriculum"])
    return int(state["frames"])
