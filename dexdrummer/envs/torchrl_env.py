"""The stage as a TorchRL environment, with its transforms, in this process or in workers.

``make_env`` builds one stage (``dexdrummer.envs.drum_env.DrumEnv``) or a ``StageBatch`` of
several, with the observations concatenated into ``"observation"`` and, given by the caller,
the reward transform (``dexdrummer.rewards.make_reward``: the rewards are a layer above the
stage, so the stage never imports them); ``make_parallel_env`` runs stages in worker
processes; ``load_task_config`` and ``task_config_from`` compose the task config.
"""

from __future__ import annotations

import time
from typing import Any, Mapping

import numpy as np
from torchrl.envs import CatTensors, EnvBase, ParallelEnv, Transform, TransformedEnv

from dexdrummer.envs.config import TaskConfig
from dexdrummer.envs.drum_env import OBSERVATION_KEYS, DrumEnv  # noqa: F401 (both read from here too)
from dexdrummer.envs.stage_batch import StageBatch

def make_env(cfg: Mapping[str, Any] | TaskConfig, seed: int | None = None, transforms: bool = True,
             reward_transform: Transform | None = None, observation_transforms=(),
             seeds: list[int] | None = None, first_episode_fractions: list[float] | None = None) -> EnvBase:
    """The whole environment of a task config: the stage with its observations concatenated
    into ``"observation"`` (the named keys stay), and with ``reward_transform`` (the reward
    terms: ``dexdrummer.rewards.make_reward`` of a ``conf/reward`` mapping) last. ``observation_transforms`` (e.g. observation
    noise) act on the named observations before they are concatenated. ``seeds`` (instead of
    ``seed``): a ``StageBatch`` of one stage per seed, the transforms acting on the batch
    (``first_episode_fractions``: see ``StageBatch``)."""
    task_cfg = cfg if isinstance(cfg, TaskConfig) else TaskConfig.from_dict(cfg)
    if seeds is not None:
        env = StageBatch(task_cfg, seeds, first_episode_fractions=first_episode_fractions)
    else:
        env = DrumEnv(task_cfg, seed=seed)
    if not transforms:
        return env
    env = TransformedEnv(env)
    for t in observation_transforms:
        env.append_transform(t)
    # CatTensors sorts its keys by name: "observation" holds them in alphabetical order, not in
    # OBSERVATION_KEYS' (Table II's) order. Trained checkpoints depend on it; deploy/export.py reorders.
    env.append_transform(CatTensors(list(OBSERVATION_KEYS), "observation", del_keys=False))
    if reward_transform is not None:
        env.append_transform(reward_transform)
    return env


class SleepyParallelEnv(ParallelEnv):
    """A ``ParallelEnv`` whose parent sleeps while the workers step.

    In TorchRL's shared-buffer mode the parent spin-polls shared flags while the workers step, which
    takes a core of its own: on two cores two workers then scale barely past one. (The pipe mode
    blocks instead, but pickles every step's tensordict, which measured slower still.) Here the
    parent checks the workers' done flags and sleeps between checks, then hands over to TorchRL's
    own wait (which clears the flags and raises on a dead worker or a timeout).

    Why a poll: sleeping through most of the recent median wait first (this class's earlier form)
    overslept whenever a step came in faster than the median, and the workers sat idle for it: a
    2 x 4 layout on two cores kept its workers busy 66-71 % of the time (190-245 frames/s of the
    exercise). The poll's period is a tenth of the recent median wait, within 0.5-1 ms: each check
    costs the parent about 30 us of a core the workers need (a 0.2 ms period took 14-19 % of one),
    each period's end up to that long of the workers' time. Measured there: 2 x 4 workers busy
    86-90 %, 270-330 frames/s at 1 ms (230-280 at 0.2-0.5 ms); 2 x 1 250-290 frames/s at 0.5-1 ms.
    """

    _POLL_S = (5e-4, 1e-3)  # the poll period's bounds

    def __init__(self, *args, spec_kwargs: Mapping[str, Any] | None = None, spec_batch: int | None = None, **kwargs):
        # spec_kwargs / spec_batch: the workers' specs read from an env built with spec_kwargs
        # (one stage of a worker's StageBatch), its batch [1] expanded to [spec_batch]; without
        # them TorchRL builds a whole worker's env in this process only to read them (512 stages
        # for preset=paper on two cores).
        self._spec_kwargs, self._spec_batch = spec_kwargs, spec_batch
        super().__init__(*args, **kwargs)

    def _get_metadata(self, create_env_fn, create_env_kwargs):
        if self._spec_kwargs is None or not self._single_task:
            return super()._get_metadata(create_env_fn, create_env_kwargs)
        from torchrl.envs.env_creator import get_env_metadata

        one = get_env_metadata(create_env_fn[0], dict(self._spec_kwargs), env_validator=self._validate_worker_env)
        if tuple(one.batch_size) != (1,):
            raise RuntimeError(f"spec_kwargs must build a batch of one stage, not {tuple(one.batch_size)}")
        self._set_metadata(one.expand(self._spec_batch))
    _POLL_OF_WAIT = 1 / 10
    _HISTORY = 16
    _HEALTH_EVERY_S = 1.0  # how often the wait looks for a dead worker

    def _wait_for_workers(self, workers_range):
        flags = getattr(self, "_shm_done_flags", None)
        if self._use_buffers and flags is not None:
            waits = self.__dict__.setdefault("_recent_waits", [])
            period = float(np.clip(self._POLL_OF_WAIT * np.median(waits), *self._POLL_S)) if waits else self._POLL_S[0]
            index = self._worker_indices
            waiting = list(workers_range)
            start = time.monotonic()
            check_health = start + self._HEALTH_EVERY_S
            while waiting:
                waiting = [i for i in waiting if not flags[index[i]]]
                if not waiting:
                    break
                time.sleep(period)
                now = time.monotonic()
                if now > check_health:
                    if now - start > self.BATCHED_PIPE_TIMEOUT or not all(
                            self._workers[i].is_alive() for i in waiting):
                        break  # TorchRL's wait says which worker died or that time ran out
                    check_health = now + self._HEALTH_EVERY_S
            waits.append(time.monotonic() - start)
            del waits[: -self._HISTORY]
        super()._wait_for_workers(workers_range)


def make_parallel_env(cfg: Mapping[str, Any] | TaskConfig, num_workers: int, transforms: bool = True,
                      use_buffers: bool | None = None) -> EnvBase:
    """``num_workers`` stages in worker processes (forked: each worker settles its own grasp)."""
    import functools

    task_cfg = cfg if isinstance(cfg, TaskConfig) else TaskConfig.from_dict(cfg)
    return SleepyParallelEnv(num_workers, functools.partial(make_env, task_cfg, transforms=transforms),
                             mp_start_method="fork", use_buffers=use_buffers)


def load_task_config(overrides=(), name: str | None = None) -> TaskConfig:
    """The task config composed by hydra from ``conf/`` (``task=NAME`` and ``task.KEY=VALUE``)."""
    from dexdrummer.config import compose

    overrides = list(overrides)
    if name is not None:
        overrides = [f"task={name}"] + overrides
    return task_config_from(compose(overrides))


def task_config_from(cfg) -> TaskConfig:
    """The task config of a composed root config, its shortcuts (``song=``, ``tempo_factor=``...) applied."""
    import typing

    from omegaconf import DictConfig, OmegaConf

    from dexdrummer.config import ConfigError, coerce

    if not isinstance(cfg.get("task"), DictConfig):
        raise ConfigError(f"task must be a task config, not {cfg.get('task')!r} (task=NAME chooses one when a "
                          "config is composed)")
    task = OmegaConf.to_container(cfg.task, resolve=True)
    # (the task's key, the root shortcut a user types for it)
    shortcuts = {"song": "song", "tempo_factor": "tempo_scale", "repeat": "repeat", "mapping": "mapping",
                 "n_hands": "hands", "grasp_mode": "grasp", "segment_start_s": "segment.start_s",
                 "segment_duration_s": "segment.duration_s"}
    hints = typing.get_type_hints(TaskConfig)
    for key, short in shortcuts.items():
        value = OmegaConf.select(cfg, short)
        if value is not None:
            task[key] = coerce(value, hints[key], short)  # a wrong value names what the user typed
    if cfg.get("planner") is not None:
        task["primitives"] = OmegaConf.to_container(cfg.planner.primitives, resolve=True)
        task["stroke"] = cfg.planner.get("stroke", "arm")
        if cfg.planner.get("hands") is not None:
            task["hands"] = OmegaConf.to_container(cfg.planner.hands, resolve=True)
    return TaskConfig.from_dict(task)
