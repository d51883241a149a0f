"""Building the composer environment of a task config."""

from __future__ import annotations

from dm_control import composer

from dexdrummer.envs.config import TaskConfig
from dexdrummer.envs.task import SongTask


def make_composer_env(cfg: TaskConfig, seed: int | None = None) -> composer.Environment:
    task = SongTask(cfg)
    return composer.Environment(task, time_limit=task.episode_s, random_state=seed,
                                strip_singleton_obs_buffer_dim=True, recompile_mjcf_every_episode=False, raise_exception_on_physics_error=True)
