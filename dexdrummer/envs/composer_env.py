"""Building the composer environment of a task config."""

from __future__ import annotations

from dm_control import composer

from dexdrummer.envs.config import TaskConfig
from dexdrummer.envs.task import SongTask


def make_composer_env(cfg: TaskConfig, seed: int | None = None, settled_from: SongTask | None = None,
                      task_factory=None) -> composer.Environment:
    """``settled_from``: a task of the same config to take the settled grasp from (``SongTask``);
    ``task_factory``: config -> task, for a ``SongTask`` of another kind (``envs.perturbation``)."""
    if task_factory is not None and settled_from is not None:
        raise ValueError("a task of its own kind settles its own grasp: give task_factory or settled_from, not both")
    task = SongTask(cfg, settled_from=settled_from) if task_factory is None else task_factory(cfg)
    return composer.Environment(task, time_limit=task.episode_s, random_state=seed,
                                strip_singleton_obs_buffer_dim=True, recompile_mjcf_every_episode=False, raise_exception_on_physics_error=True)
