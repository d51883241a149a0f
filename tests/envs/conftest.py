import os

os.environ.setdefault("MUJOCO_GL", "egl")

import pytest  # noqa: E402

from dexdrummer.envs.composer_env import make_composer_env  # noqa: E402
from dexdrummer.envs.torchrl_env import load_task_config  # noqa: E402


@pytest.fixture(scope="session")
def bimanual_cfg():
    return load_task_config(name="bimanual_song")


@pytest.fixture(scope="session")
def unimanual_cfg():
    return load_task_config(name="unimanual_exercise")


@pytest.fixture(scope="session")
def bimanual_env(bimanual_cfg):
    """One composer env of the full kit for the session (building one settles two grasps)."""
    from dataclasses import replace

    return make_composer_env(replace(bimanual_cfg, terminate_on_drop=False), seed=0)
