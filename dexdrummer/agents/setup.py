"""What a training run is made of, from the composed config: its agent settings and its envs.

``AgentConfig`` is ``conf/agent/ppo.yaml`` checked (an impossible value is a ``ConfigError``
before anything starts). ``make_agent_env`` builds one stage environment with the rewards,
the residual action and (in training) the domain randomisation; ``make_training_env`` runs
``num_envs`` of them in worker processes under the contact curriculum, the observation
normaliser and an episode-reward counter.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

from dexdrummer.config import ConfigError, typed
from dexdrummer.description.panda import N_JOINTS as ARM_JOINTS

DRIVES = ("finger", "arm")
LR_SCHEDULES = ("constant", "linear", "cosine", "adaptive")
FINGER_POLICIES = ("shared", "separate")


@dataclass(frozen=True)
class AgentConfig:
    name: str = "ppo"
    control: str = "residual"
    drive: str = "finger"
    arm_scale: float = 0.1
    scratch_arm_scale: float = 1.0
    hand_scale: float = 0.2
    gamma: float = 0.8
    gae_lambda: float = 0.9
    cells: tuple[int, ...] = (512, 512, 512)
    init_log_std: float = -2.0
    finger_init_log_std: float | None = -5.0
    # shared: one policy network for the arm residual and the fingers (the policies trained before
    # it was a key, whose configs lack it); conf/agent/ppo.yaml's default is separate.
    finger_policy: str = "shared"
    lr: float = 3e-4
    lr_schedule: str = "constant"
    lr_end: float = 0.0
    lr_bounds: tuple[float, float] = (1e-7, 1e-3)
    target_kl: float | None = 0.02
    critic_warmup_frames: int = 4096
    clip_epsilon: float = 0.2
    entropy_coef: float = 1e-3
    critic_coef: float = 0.5
    epochs: int = 4
    minibatch_size: int = 512
    max_grad_norm: float = 1.0
    num_envs: int = 2
    num_workers: int | None = None
    envs_per_worker: int | None = None
    worker_threads: int = 1
    collector_threads: int = 1
    learner_threads: int | None = 1
    stagger_starts: bool = False  # conf/agent/ppo.yaml sets it; configs from before it trained in lockstep
    device: str = "auto"
    frames_per_batch: int = 2048
    total_frames: int | None = 200_000
    curriculum_frames: int = 10_000
    eval_every_frames: int = 20_000
    checkpoint_every_frames: int = 20_000
    time_limit_min: float | None = None
    eval_episodes: int = 4
    eval_seed: int = 0

    def __post_init__(self) -> None:
        from dexdrummer.agents.controls import CONTROLS

        problems = []
        if self.name != "ppo":
            problems.append(f"unknown agent {self.name!r} (agents: ppo)")
        if self.control not in CONTROLS:
            problems.append(f"control must be one of {', '.join(CONTROLS)}, not {self.control!r}")
        if self.drive not in DRIVES:
            problems.append(f"drive must be finger or arm, not {self.drive!r}")
        layout = self._layout(problems)
        if layout is not None:
            # Frozen: the resolved layout is written once, here, and read everywhere else.
            object.__setattr__(self, "num_workers", layout[0])
            object.__setattr__(self, "envs_per_worker", layout[1])
            object.__setattr__(self, "num_envs", layout[0] * layout[1])
        if min(self.worker_threads, self.collector_threads, self.learner_threads or 1) < 1:
            problems.append("worker_threads, collector_threads and learner_threads must be >= 1")
        if self.device not in ("auto", "cpu") and not self.device.startswith("cuda"):
            problems.append(f"device must be auto, cpu or cuda[:N], not {self.device!r}")
        if self.num_envs < 1:
            problems.append(f"num_envs must be >= 1, not {self.num_envs}")
        elif self.frames_per_batch < self.num_envs or self.frames_per_batch % self.num_envs:
            problems.append(f"frames_per_batch ({self.frames_per_batch}) must be a multiple of num_envs "
                            f"({self.num_envs})")
        if not 0 < self.minibatch_size <= self.frames_per_batch:
            problems.append(f"minibatch_size must be in 1..frames_per_batch, not {self.minibatch_size}")
        if self.total_frames is not None and self.total_frames < self.frames_per_batch:
            problems.append(f"total_frames ({self.total_frames}) is less than one batch ({self.frames_per_batch})")
        if not 0 < self.gamma <= 1 or not 0 <= self.gae_lambda <= 1:
            problems.append("gamma must be in (0, 1] and gae_lambda in [0, 1]")
        if self.epochs < 1 or self.lr <= 0 or not self.cells:
            problems.append("epochs >= 1, lr > 0 and at least one hidden layer are needed")
        if min(self.eval_every_frames, self.checkpoint_every_frames) < 1 or self.curriculum_frames < 0:
            problems.append("eval_every_frames and checkpoint_every_frames must be >= 1, curriculum_frames >= 0")
        if self.lr_schedule not in LR_SCHEDULES:
            problems.append(f"lr_schedule must be one of {', '.join(LR_SCHEDULES)}, not {self.lr_schedule!r}")
        if not 0 <= self.lr_end <= self.lr:
            problems.append(f"lr_end must be in [0, lr], not {self.lr_end}")
        low, high = (*self.lr_bounds, None, None)[:2]
        if len(self.lr_bounds) != 2 or not 0 < low <= high or (self.lr_schedule == "adaptive" and not low <= self.lr <= high):
            problems.append(f"lr_bounds must be [low, high] with 0 < low <= high (and lr within them for "
                            f"lr_schedule=adaptive), not {list(self.lr_bounds)}")
        if self.lr_schedule == "adaptive" and self.target_kl is None:
            problems.append("lr_schedule=adaptive steers the policy's KL to target_kl: give one")
        if self.target_kl is not None and self.target_kl <= 0:
            problems.append(f"target_kl must be positive (null: no limit), not {self.target_kl}")
        if self.finger_policy not in FINGER_POLICIES:
            problems.append(f"finger_policy must be one of {', '.join(FINGER_POLICIES)}, not {self.finger_policy!r}")
        if self.critic_warmup_frames < 0 or self.eval_episodes < 0:
            problems.append("critic_warmup_frames and eval_episodes must be >= 0")
        if self.time_limit_min is not None and self.time_limit_min <= 0:
            problems.append(f"time_limit_min must be positive, not {self.time_limit_min}")
        if problems:
            raise ConfigError("agent: " + "; ".join(problems))

    def _layout(self, problems: list) -> tuple[int, int] | None:
        """(worker processes, environments per worker). ``envs_per_worker`` given: ``num_workers``
        (default: the cores) of them, and ``num_envs`` is their product. Otherwise ``num_envs`` split
        over ``num_workers`` (default: the largest divisor of ``num_envs`` that is at most the cores)."""
        w, k, n = self.num_workers, self.envs_per_worker, self.num_envs
        if (w is not None and w < 1) or (k is not None and k < 1) or n < 1:
            problems.append(f"num_envs, num_workers and envs_per_worker must be >= 1, not {n}, {w}, {k}")
            return None
        if k is not None:
            return (w if w is not None else cores()), k
        if w is None:
            w = max(d for d in range(1, min(n, cores()) + 1) if n % d == 0)
        if n % w:
            problems.append(f"num_envs ({n}) must be a multiple of num_workers ({w}), or give envs_per_worker")
            return None
        return w, n // w

    @property
    def learner_device(self) -> str:
        """Where the updates run: ``device``, ``auto`` being cuda when one is present."""
        import torch

        if self.device == "auto":
            return "cuda" if torch.cuda.is_available() else "cpu"
        return self.device

    def lr_at(self, frames: int, total: int) -> float:
        """The learning rate of the batch that starts after ``frames`` of a ``total``-frame run:
        ``lr`` throughout (``constant``; ``adaptive`` starts there), or annealed from ``lr`` to
        ``lr_end`` over the run."""
        import math

        if self.lr_schedule in ("constant", "adaptive"):
            return self.lr
        done = min(max(frames / max(total, 1), 0.0), 1.0)
        left = 1.0 - done if self.lr_schedule == "linear" else 0.5 * (1.0 + math.cos(math.pi * done))
        return self.lr_end + (self.lr - self.lr_end) * left

    def init_log_stds(self, n_hands: int, reactive: bool, hand_joints: int) -> list[float]:
        """The policy's initial log-std per action dimension: per hand the arm's values
        (``init_log_std``) and, with the reactive grasp, one per joint of the hand (``hand_joints``,
        ``HandModel.n_joints``; ``finger_init_log_std``, null: the same as the arm's), in the order
        of ``ResidualAction``."""
        fingers = self.init_log_std if self.finger_init_log_std is None else self.finger_init_log_std
        return n_hands * ([self.init_log_std] * ARM_JOINTS + ([fingers] * hand_joints if reactive else []))

    def action_groups(self, n_hands: int, reactive: bool, hand_joints: int) -> list[str] | None:
        """The policy network of each action dimension (``models.make_actor``'s ``groups``): with
        ``finger_policy=separate`` and the reactive grasp ``"arm"`` for each hand's arm joints and
        ``"fingers"`` for its ``hand_joints``, in the order of ``ResidualAction``; otherwise None
        (one network)."""
        if self.finger_policy != "separate" or not reactive:
            return None
        return n_hands * (["arm"] * ARM_JOINTS + ["fingers"] * hand_joints)

    def frames_for(self, n_hands: int) -> int:
        """The run's length: ``total_frames``, or the paper's 60M bimanual / 40M unimanual."""
        return self.total_frames if self.total_frames is not None else (60_000_000 if n_hands == 2 else 40_000_000)


def cores() -> int:
    """The cores this process may run on."""
    import os

    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def agent_config(cfg) -> AgentConfig:
    """The ``AgentConfig`` of a composed config, with the ``control=`` and ``drive=`` shortcuts."""
    from omegaconf import OmegaConf

    data = OmegaConf.to_container(cfg.agent, resolve=True)
    for key in ("control", "drive"):
        if cfg.get(key) is not None:
            data[key] = cfg.get(key)
    return typed(AgentConfig, data, "agent")


def make_policy(agent: AgentConfig, task_cfg, obs_dim: int, act_dim: int):
    """The run's actor for ``task_cfg``: per-dimension initial stds and, with
    ``finger_policy=separate`` and the reactive grasp, a network for the arm and one for the fingers
    (what training builds, and what a checkpoint's weights load into)."""
    from dexdrummer.agents.models import make_actor

    reactive, hand_joints = task_cfg.grasp_mode == "reactive", task_cfg.hand_model.n_joints
    return make_actor(obs_dim, act_dim, agent.cells, agent.init_log_stds(task_cfg.n_hands, reactive, hand_joints),
                      agent.action_groups(task_cfg.n_hands, reactive, hand_joints))


def reward_config(cfg, agent: AgentConfig) -> dict[str, Any]:
    """The reward terms; the arm-driven baseline drops the arm-energy penalty (the paper's)."""
    from omegaconf import OmegaConf

    reward = OmegaConf.to_container(cfg.reward, resolve=True)
    if agent.drive == "arm":
        reward.setdefault("terms", {})["arm_energy"] = None
    return reward


def task_configs(cfg):
    """(training, evaluation) task configs: training with the randomisation of ``conf/randomization``
    switched on if it is not already, evaluation without it; and the training observation noise."""
    from omegaconf import OmegaConf

    from dexdrummer.envs.torchrl_env import task_config_from
    from dexdrummer.rewards import apply_randomization

    base = task_config_from(cfg)
    randomization = OmegaConf.to_container(cfg.randomization, resolve=True)
    train, noise = apply_randomization(base, randomization)
    return train, base, (float(randomization.get("observation_noise_std", 0.0)) if randomization.get("enabled")
                         else 0.0)


def planner_for(cfg, agent: AgentConfig, task_cfg):
    """The ``PlannerSettings`` a run's residual action takes its nominal from; a stroke that
    ``agent.control`` or the grasp (``task_cfg``'s) cannot take is a ``ConfigError`` before anything
    starts."""
    from dexdrummer.agents.residual import check_nominal
    from dexdrummer.planning.actions import planner_settings

    planner = planner_settings(cfg)
    check_nominal(agent.control, planner, task_cfg.grasp_mode)
    return planner


def make_agent_env(task_cfg, reward: dict, agent: AgentConfig, planner=None, noise_std: float = 0.0,
                   seed: int | list[int] = 0, first_episode_fractions: list[float] | None = None):
    """One stage with its rewards and the residual action (the policy's action space) on the
    planner's nominal (``planner``: ``PlannerSettings``; None: arm strokes, ``conf/planner``'s costs).
    A list of seeds: a ``StageBatch`` of one stage per seed under the same transforms (the noise
    drawn from the first seed; ``first_episode_fractions``: see ``StageBatch``)."""
    from dexdrummer.agents.residual import residual_for
    from dexdrummer.envs.torchrl_env import make_env
    from dexdrummer.rewards import ObservationNoise, make_reward

    seeds = list(seed) if isinstance(seed, (list, tuple)) else None
    first = seeds[0] if seeds else seed
    noise = [ObservationNoise(noise_std, seed=first)] if noise_std > 0 else []
    env = make_env(task_cfg, seed=first, reward_transform=make_reward(reward), observation_transforms=noise, seeds=seeds,
                   first_episode_fractions=first_episode_fractions)
    env.reset()  # settles the grasp and plans the stick
    env.append_transform(residual_for(env, agent.control, agent.arm_scale, agent.scratch_arm_scale,
                                      agent.hand_scale, planner))
    return env


# What leaves a training env each step: the learner reads the observation, reward and done flags,
# the parent-side transforms (curriculum, normaliser, reward counter) these and the contact switch.
# The named observations, the privileged "info" and the reward terms stay in the worker: they were
# most of the ~75 entries the shared buffers moved every step.
TRAINING_KEYS = ("observation", "reward")


def make_worker_env(task_cfg, reward: dict, agent: AgentConfig, planner=None, noise_std: float = 0.0,
                    seed: int | list[int] = 0, first_episode_fractions: list[float] | None = None):
    """A worker's training stages (one seed, or a list: a ``StageBatch``) as the worker steps them:
    ``make_agent_env`` giving out only what training reads."""
    from torchrl.envs import RemoveEmptySpecs, SelectTransform

    from dexdrummer.envs.keys import CONTACT_SWITCH_KEY

    env = make_agent_env(task_cfg, reward, agent, planner, noise_std, seed, first_episode_fractions)
    env.append_transform(SelectTransform(*TRAINING_KEYS, CONTACT_SWITCH_KEY))
    env.append_transform(RemoveEmptySpecs())  # the emptied "info" and "reward_terms"
    return env


def make_training_env(task_cfg, reward: dict, agent: AgentConfig, planner=None, noise_std: float = 0.0,
                      seed: int = 0):
    """``agent.num_envs`` stages, ``agent.envs_per_worker`` in each of ``agent.num_workers`` worker
    processes (in this process when there is one stage), with the contact curriculum (finger drive;
    contact on throughout otherwise),
    the observation normaliser and the episode-reward counter. Environment ``i`` (worker ``i //
    envs_per_worker``) is seeded ``seed + i``."""
    from torchrl.envs import RewardSum, TransformedEnv, VecNormV2

    from dexdrummer.envs.torchrl_env import SleepyParallelEnv
    from dexdrummer.rewards import ContactCurriculum

    factory = functools.partial(make_worker_env, task_cfg, reward, agent, planner, noise_std)
    w, k = agent.num_workers, agent.envs_per_worker
    if w * k == 1:
        env = factory(seed=seed)  # a TransformedEnv already
    else:
        # One factory for all workers, seeds as its keyword arguments: TorchRL then reads the specs
        # from a single instance (a list of distinct factories made it build every one in this
        # process), here a worker's env of one stage (spec_kwargs: the first stage's own arguments).
        # A worker's k stages are one StageBatch, stepped in turn under one chain of transforms
        # (stage_batch.py: a SerialEnv of k transformed stages paid the chain k times), their
        # first episodes cut at i / num_envs of the song with agent.stagger_starts.
        n = w * k
        kwargs = [{"seed": [seed + i * k + j for j in range(k)],
                   "first_episode_fractions": [(i * k + j) / n if agent.stagger_starts else 0.0 for j in range(k)]}
                  for i in range(w)]
        # Threads: a worker only simulates (MuJoCo is single-threaded, torch there does small per-step
        # tensor work, where intra-op threads only contend for the cores the other workers need), so
        # worker_threads (1). The collecting process runs the policy on a batch of num_envs and the
        # parent-side transforms: small batches, where torch's thread pool costs more than it gives
        # and steals cores from the workers (6.5 ms vs 0.1 ms per 512-wide layer at batch 1 under
        # load), so collector_threads (1). The learner takes more while the workers wait (ppo.py).
        env = TransformedEnv(SleepyParallelEnv(w, factory, mp_start_method="fork", create_env_kwargs=kwargs,
                                               num_threads=agent.collector_threads,
                                               num_sub_threads=agent.worker_threads,
                                               spec_kwargs={key: value[:1] for key, value in kwargs[0].items()},
                                               spec_batch=k))
    # The contact switch is part of every stage's input (its state): worker processes receive the
    # parent's buffer of it, False unless something sets it, so a run without a curriculum trained
    # with the sticks passing through the kit throughout (measured: the same rewards as contact off).
    # Without a curriculum (drive=arm, curriculum_frames=0) the switch is set on from the first frame.
    env.append_transform(ContactCurriculum(agent.curriculum_frames if agent.drive == "finger" else 0))
    env.append_transform(VecNormV2(in_keys=["observation"], decay=0.9999, reduce_batch_dims=True))
    env.append_transform(RewardSum())
    return env


def make_eval_env(task_cfg, reward: dict, agent: AgentConfig, planner=None, seed: int = 0):
    """One stage as evaluation wants it: no randomisation, contact on, a normaliser to be loaded
    with (and frozen at) the training statistics."""
    from torchrl.envs import VecNormV2

    env = make_agent_env(task_cfg, reward, agent, planner, 0.0, seed)
    # Frozen: evaluation normalises with the training statistics loaded into it and must not move them.
    env.append_transform(VecNormV2(in_keys=["observation"], decay=0.9999, reduce_batch_dims=True).freeze())
    return env


def vecnorm_of(env):
    from torchrl.envs import VecNormV2

    for t in env.transform:
        if isinstance(t, VecNormV2):
            return t
    raise RuntimeError("no observation normaliser in this env")
