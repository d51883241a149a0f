"""PPO on the stage from TorchRL parts: ``Collector``, ``GAE``, ``ClipPPOLoss``, a replay buffer
over each batch, TorchRL loggers.

A run directory holds ``config.yaml``, ``logs/scalars/`` (TorchRL's CSV logger: one CSV per scalar,
whatever other logger is chosen), ``checkpoints/`` (``step_N.pt`` and ``last.pt``: policy,
value, optimiser, normaliser statistics, curriculum and frame count; ``best.pt``: the state at the
best evaluation), ``eval/step_N.json`` (``evaluations.py``: the deterministic episode, the
randomised ones, the planner alone on both; the last one with its video) and ``learning_curve.png``.
"""

from __future__ import annotations

import json
import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch

from dexdrummer.agents.checkpoint import (TRAINING_KEYS, checkpoint_state, load_checkpoint, save_best,
                                          save_checkpoint)
from dexdrummer.agents.evaluations import (Evaluator, eval_scalars, make_randomised_eval_env, read_evaluations,
                                           score)
from dexdrummer.agents.fingerprint import fingerprint as plan_fingerprint
from dexdrummer.agents.models import make_critic
from dexdrummer.agents.runs import StopOnSignal, TrainingInterrupted, run_of, truncate_to
from dexdrummer.agents.setup import (agent_config, make_eval_env, make_policy, make_training_env, planner_for,
                                     reward_config, task_configs, vecnorm_of)
from dexdrummer.config import ConfigError

log = logging.getLogger(__name__)
LOGGERS = ("csv", "wandb", "tensorboard")
# lr_schedule=adaptive: the policy's learning rate is divided (multiplied) by this after a minibatch
# step that leaves its KL above twice (below half) agent.target_kl, as rsl_rl's PPO does.
ADAPTIVE_LR_FACTOR = 1.5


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
    """Evaluation F1 against frames, from ``eval/step_N.json``: the policy's deterministic episode
    and the planner alone on it; with randomised episodes, their mean and min-max band for both."""
    evals = read_evaluations(out)
    if not evals:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    frames = [f for f, _ in evals]
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(frames, [m["f1"] for _, m in evals], "o-", color="C0", label="policy, deterministic episode")
    ax.plot(frames, [m["stick_hold_ratio"] for _, m in evals], "s--", color="C2", alpha=0.5, label="stick held")
    planner = evals[-1][1].get("planner_only_f1")
    if planner is not None:
        ax.axhline(planner, color="grey", ls=":", label=f"planner only ({planner:.2f})")
    spread = [(f, m["randomised"]["f1"]) for f, m in evals if "randomised" in m]
    if spread:
        xs = [f for f, _ in spread]
        n = evals[-1][1]["randomised"]["episodes"]
        ax.plot(xs, [s["mean"] for _, s in spread], "-", color="C1", label=f"policy, {n} randomised (mean, min-max)")
        ax.fill_between(xs, [s["min"] for _, s in spread], [s["max"] for _, s in spread], color="C1", alpha=0.2)
        p = evals[-1][1].get("planner_only_randomised", {}).get("f1")
        if p:
            ax.axhline(p["mean"], color="C3", ls="--", alpha=0.7, label=f"planner only, randomised ({p['mean']:.2f})")
            ax.axhspan(p["min"], p["max"], color="C3", alpha=0.08)
    ax.set_xlabel("frames")
    ax.set_ylabel("hit F1")
    ax.set_ylim(-0.02, 1.02)
    ax.legend(loc="lower right", fontsize=7)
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

        from dexdrummer.agents.models import policy_groups

        self.agent = agent
        self.device = torch.device(agent.learner_device)
        self.actor, self.critic = actor, critic  # the collection's (CPU) networks
        if self.device.type != "cpu":
            actor, critic = copy.deepcopy(actor).to(self.device), copy.deepcopy(critic).to(self.device)
        self.train_actor, self.train_critic = actor, critic
        self.loss = ClipPPOLoss(actor, critic, clip_epsilon=agent.clip_epsilon, entropy_coeff=agent.entropy_coef,
                                critic_coeff=agent.critic_coef, normalize_advantage=True)
        self.advantage = GAE(gamma=agent.gamma, lmbda=agent.gae_lambda, value_network=critic, average_gae=False)
        # A parameter group per policy network (one, or the arm's and the fingers' with
        # agent.finger_policy=separate) and one for the value network: with lr_schedule=adaptive each
        # policy group's learning rate follows the KL of its own action dimensions (the fingers'
        # tiny std would set a shared one: 1e-7-9e-6 on the full kit) while the value network's
        # stays at agent.lr, which a shared rate would have dragged down with it.
        groups = policy_groups(actor)
        self.group_dims = [dims for _, dims in groups.values()]
        self.optim = torch.optim.Adam([{"params": params, "name": name} for name, (params, _) in groups.items()]
                                      + [{"params": list(critic.parameters()), "name": "critic"}], lr=agent.lr, fused=True)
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

    def learn(self, batch, frames: int = 0, total: int = 1) -> dict[str, float]:
        """Updates on one collected batch, the run having trained ``frames`` of ``total`` before it.

        The learning rate follows ``agent.lr_schedule``; with ``adaptive`` each policy network's
        (one, or the arm's and the fingers' with ``agent.finger_policy=separate``) is scaled by
        ``ADAPTIVE_LR_FACTOR`` after each minibatch step whose KL over its action dimensions
        (``policy_kl``: the collecting policy to the current one) leaves [target_kl / 2, 2 target_kl],
        within ``agent.lr_bounds`` (rsl_rl's rule), and the value network's stays at ``agent.lr``. Before
        ``agent.critic_warmup_frames`` only the value network learns (a fresh critic's advantages
        are noise, and the policy starts as the planner). Otherwise, with ``agent.target_kl`` and a
        non-adaptive schedule, the policy stops for the rest of the batch once a minibatch's
        approximate KL exceeds it (the check comes before that minibatch's step); the value network
        takes every minibatch step either way.

        Returns the means over the policy's steps of ``loss_objective``, ``loss_entropy``,
        ``kl_approx`` and ``clip_fraction``, over all steps of ``loss_critic``; the critic's
        ``explained_variance`` on the fresh batch (the first epoch's minibatches, before the critic
        learned from them); ``kl_max``; ``kl_batch``, the KL from the collecting policy to the
        updated one over the whole batch (what the batch moved the policy); the ``steps`` and
        ``policy_steps`` taken, ``kl_stopped`` (1.0 when the KL limit stopped the policy),
        ``policy_updated`` and ``lr`` (the policy's after the batch; split, the arm's, and
        ``lr_fingers`` the fingers')."""
        # Threads: the workers wait while the learner updates (the collection is synchronous), so
        # the learner takes learner_threads (default: every core) for its minibatches and gives the
        # collecting process its collector_threads back afterwards.
        from dexdrummer.agents.setup import cores

        agent = self.agent
        *policy_groups, critic_group = self.optim.param_groups
        adaptive = agent.lr_schedule == "adaptive"
        if not adaptive:
            for group in self.optim.param_groups:
                group["lr"] = agent.lr_at(frames, total)
        update_policy = frames >= agent.critic_warmup_frames
        collecting = torch.get_num_threads()
        torch.set_num_threads(agent.learner_threads or cores())
        try:
            batch = batch.to(self.device)
            with torch.no_grad():
                self.advantage(batch)
            self.buffer.empty()
            self.buffer.extend(batch.reshape(-1))
            policy_terms = ("loss_objective", "loss_entropy", "kl_approx", "clip_fraction")
            policy_rows, critic_losses, fresh_ev, stopped = [], [], [], False
            for epoch in range(agent.epochs):
                for _ in range(self.updates_per_epoch):
                    minibatch = self.buffer.sample()
                    terms = self.loss(minibatch)
                    if epoch == 0 and "explained_variance" in terms.keys():
                        fresh_ev.append(terms["explained_variance"].detach().reshape(()))
                    if (update_policy and not stopped and not adaptive and agent.target_kl is not None
                            and terms["kl_approx"] > agent.target_kl):
                        stopped = True
                    step_policy = update_policy and not stopped
                    total_loss = terms["loss_critic"]
                    if step_policy:
                        total_loss = total_loss + terms["loss_objective"] + terms["loss_entropy"]
                    self.optim.zero_grad()
                    total_loss.backward()
                    if not step_policy:
                        for group in policy_groups:
                            for p in group["params"]:
                                p.grad = None  # Adam skips them: no step, no moment update
                    torch.nn.utils.clip_grad_norm_(self.loss.parameters(), agent.max_grad_norm)
                    self.optim.step()
                    critic_losses.append(terms["loss_critic"].detach().reshape(()).float())
                    if step_policy:
                        policy_rows.append(torch.stack([terms[k].detach().reshape(()).float() for k in policy_terms]))
                        if adaptive:
                            kls = policy_kl(self.train_actor, minibatch, self.group_dims)
                            for group, kl in zip(policy_groups, kls):
                                group["lr"] = self._adapted_lr(group["lr"], kl)
            self._push()
            stats = (dict(zip(policy_terms, torch.stack(policy_rows).mean(0).tolist())) if policy_rows
                     else dict.fromkeys(policy_terms, 0.0))
            stats["loss_critic"] = float(torch.stack(critic_losses).mean())
            stats["kl_max"] = float(torch.stack(policy_rows)[:, 2].max()) if policy_rows else 0.0
            stats["kl_batch"] = policy_kl(self.train_actor, batch.reshape(-1)) if policy_rows else 0.0
            stats["explained_variance"] = float(torch.stack(fresh_ev).mean()) if fresh_ev else float("nan")
            stats.update(steps=float(len(critic_losses)), policy_steps=float(len(policy_rows)),
                         kl_stopped=float(stopped), policy_updated=float(update_policy),
                         lr=float(policy_groups[0]["lr"]))
            for group in policy_groups[1:]:  # lr is the first group's (the arm's, split)
                stats[f"lr_{group['name']}"] = float(group["lr"])
            return stats
        finally:
            torch.set_num_threads(collecting)

    def _adapted_lr(self, lr: float, kl: float) -> float:
        low, high = self.agent.lr_bounds
        if kl > 2.0 * self.agent.target_kl:
            return max(lr / ADAPTIVE_LR_FACTOR, low)
        if kl < 0.5 * self.agent.target_kl:
            return min(lr * ADAPTIVE_LR_FACTOR, high)
        return lr


def policy_kl(actor, td, dims=None):
    """The mean KL from the policy that collected ``td`` (its ``loc`` and ``scale``) to ``actor``:
    the closed form between the Gaussians before the tanh, summed over the action dimensions.
    ``dims``: a list of index tensors (None in it: all dimensions) gives a list, the KL of each."""
    with torch.no_grad():
        new = actor.get_dist_params(td.select("observation").clone())
        loc, scale = new["loc"], new["scale"]
        old_loc, old_scale = td["loc"], td["scale"]
        kl = (torch.log(scale / old_scale) + (old_scale ** 2 + (old_loc - loc) ** 2) / (2 * scale ** 2) - 0.5)
        if dims is None:
            return float(kl.sum(-1).mean())
        return [float((kl if d is None else kl[..., d.to(kl.device)]).sum(-1).mean()) for d in dims]


def train(cfg, out: Path) -> dict:
    """Trains a policy as ``cfg`` says, in ``out``; returns the last evaluation's metrics, with
    ``best`` (frames, f1, stick_hold_ratio, planner_only_f1) the evaluation of ``best.pt``."""
    from omegaconf import OmegaConf
    from tensordict.nn import set_composite_lp_aggregate
    from torchrl.collectors import Collector
    from tqdm import tqdm

    from dexdrummer.performance import media_settings

    set_composite_lp_aggregate(False).set()
    agent = agent_config(cfg)
    if str(cfg.get("logger", "csv")) not in LOGGERS:
        raise ConfigError(f"unknown logger {cfg.get('logger')!r} (loggers: {', '.join(LOGGERS)})")
    train_task, eval_task, noise_std = task_configs(cfg)
    reward = reward_config(cfg, agent)
    planner = planner_for(cfg, agent, train_task)
    media = media_settings(cfg)  # the last evaluation's video and sound
    seed = int(cfg.get("seed", 0))
    torch.manual_seed(seed)
    resume = _resume_path(cfg.get("resume"))
    if resume is None and (out / "checkpoints" / "last.pt").is_file():
        raise ConfigError(f"{out} already holds a run (checkpoints/last.pt): resume={out} continues it, another "
                          "out= starts a new one")
    state = load_checkpoint(resume, keys=TRAINING_KEYS) if resume else None
    total = agent.frames_for(train_task.n_hands)
    if state is not None and int(state["frames"]) >= total:
        raise ConfigError(f"{resume}: already trained for {state['frames']} frames (total_frames {total})")

    # The collecting process's threads (see make_training_env): a ParallelEnv sets them when its
    # workers start; with one stage in this process they are set here.
    torch.set_num_threads(agent.collector_threads)
    env = make_training_env(train_task, reward, agent, planner, noise_std, seed)
    evaluator = Evaluator(make_eval_env(eval_task, reward, agent, planner, seed),
                          make_randomised_eval_env(cfg, eval_task, reward, agent, planner, seed)
                          if agent.eval_episodes else None, agent)
    # What the run trains on (its deterministic evaluation stage's plan), in every checkpoint it writes.
    fingerprint = plan_fingerprint(cfg, evaluator.env)
    obs_dim = env.observation_spec["observation"].shape[-1]
    act_dim = env.action_spec.shape[-1]
    actor = make_policy(agent, train_task, obs_dim, act_dim)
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
            evaluator.close()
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
    run = _Run(collector, learner, env, evaluator, actor, critic, cfg, agent, out, loggers, bar, total, frames,
               best=_best_so_far(out), media=media, fingerprint=fingerprint)
    stop = StopOnSignal()
    try:
        with stop.installed():
            run.loop(stop, frames)
    except StopOnSignal.Stop:
        # The last complete batch's state: the policy, value and optimiser after its update.
        save_checkpoint(out, run.frames, actor, critic, optim, env, cfg, fingerprint)
    finally:
        bar.close()
        collector.shutdown()
        evaluator.close()
    learning_curve_png(out)
    if stop.signum is not None:
        raise TrainingInterrupted(stop.signum, run.frames, out)
    return {**run.last_eval, "best": run.best} if run.last_eval else {}


@dataclass
class _Run:
    """The training loop and what it works with. ``frames`` and ``last_eval`` are its progress,
    kept here so that a signal that ends the loop finds them."""

    collector: Any
    learner: PPOLearner
    env: Any
    evaluator: Evaluator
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
    best: dict | None = None  # the evaluation of checkpoints/best.pt: frames, f1, stick_hold_ratio, planner_only_f1
    media: Any = None  # the last evaluation's video and sound (MediaSettings)
    fingerprint: dict | None = None  # what the run trains on (agents/fingerprint.py), in every checkpoint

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
                stats = self.learner.learn(batch, frames, self.total)
                self.collector.update_policy_weights_()
                learn_s = time.perf_counter() - t_learn
                n = batch.numel()
                frames += n
                done = batch["next", "done"].squeeze(-1)
                if done.any():
                    episode_rewards = batch["next", "episode_reward"][done].reshape(-1).tolist()
                scalars = {"train/reward_per_step": batch["next", "reward"].mean(),
                           **{f"train/{k}": v for k, v in stats.items()},
                           "train/frames_per_s": n / max(collect_s + learn_s, 1e-9),
                           "train/collect_frames_per_s": n / max(collect_s, 1e-9),
                           "train/learn_share": learn_s / max(collect_s + learn_s, 1e-9)}
                if episode_rewards:
                    scalars["train/episode_reward"] = sum(episode_rewards) / len(episode_rewards)
                if done.any():
                    # Episodes that ended by dropping a stick (terminated) rather than at the song's end.
                    scalars["train/drop_share"] = batch["next", "terminated"].squeeze(-1)[done].float().mean()
                _log(loggers, scalars, frames)
                out_of_time = (agent.time_limit_min is not None
                               and time.perf_counter() - t_start >= 60 * agent.time_limit_min)
                if frames >= next_eval or frames >= self.total or out_of_time:
                    self.last_eval = _evaluate(self.evaluator, self.env, self.actor, out, frames, loggers,
                                               video=frames >= self.total or out_of_time, media=self.media)
                    if self.best is None or score(self.last_eval) > score(self.best):
                        # The state that was evaluated: nothing has been collected since the update.
                        self.best = {"frames": frames, **{k: self.last_eval[k] for k in
                                                          ("f1", "stick_hold_ratio", "planner_only_f1")}}
                        save_best(out, checkpoint_state(frames, self.actor, self.critic, self.learner.optim,
                                                        self.env, self.cfg, self.fingerprint), self.best)
                    next_eval += agent.eval_every_frames
                if frames >= next_ckpt or frames >= self.total or out_of_time:
                    save_checkpoint(out, frames, self.actor, self.critic, self.learner.optim, self.env, self.cfg,
                                    self.fingerprint)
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


def _evaluate(evaluator: Evaluator, train_env, actor, out: Path, frames: int, loggers, video: bool = False,
              media=None) -> dict:
    """An evaluation (``evaluations.Evaluator``), written to ``eval/step_N.json``; with ``video``
    (the run's last one) also ``eval/step_N.mp4`` with its sound (``eval/step_N.wav``), as
    ``media`` says (``dexdrummer.performance``, as ``play`` and ``eval`` write theirs), logged to
    wandb when that is the logger and moviepy is there."""
    from dexdrummer.performance import MediaSettings

    media = media or MediaSettings()
    (out / "eval").mkdir(exist_ok=True)
    path = out / "eval" / f"step_{frames}.mp4"
    record_video = video and media.video.enabled
    metrics = evaluator.evaluate(actor, vecnorm_of(train_env).state_dict(), video=path if record_video else None,
                                 media=media)
    (out / "eval" / f"step_{frames}.json").write_text(json.dumps({"frames": frames, **metrics}, indent=2))
    if record_video:
        for lg in loggers:
            if type(lg).__name__ == "WandbLogger":
                try:  # the file, sound and all
                    lg.log_video("eval/rollout", str(path), step=frames, fps=media.video.fps)
                except ImportError as exc:  # wandb needs moviepy to encode video
                    log.warning("rollout video not logged to wandb: %s", str(exc).splitlines()[0])
    _log(loggers, eval_scalars(metrics), frames)
    return metrics


def _best_so_far(out: Path) -> dict | None:
    """The evaluation of the run's ``checkpoints/best.pt`` (a resumed run keeps it unless it does better)."""
    path = out / "checkpoints" / "best.pt"
    return load_checkpoint(path).get("evaluation") if path.is_file() else None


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
