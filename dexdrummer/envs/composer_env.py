"""Building the composer environment of a task config."""

from __future__ import annotations

from dm_control import composer

from dexdrummer.envs.config import TaskConfig
from dexdrummer.envs.task import SongTask


def make_composer_env(cfg: TaskConfig, seed: int | None = None, settled_from: SongTask | None = None
                      ) -> composer.Environment:
    """``settled_from``: a task of the same config to take the settled grasp from (``SongTask``)."""
    task = SongTask(cfg, settled_from=settled_from)
    return composer.Environment(task, time_limit=task.episode_s, random_state=seed,
                                strip_singleton_obs_buffer_dim=True, recompile_mjcf_every_episode=False, raise_exception_on_physics_error=True)
