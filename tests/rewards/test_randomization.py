"""Domain randomisation: seeded observation noise; friction and gains drawn once per env."""

import torch
from tensordict import TensorDict

from dexdrummer.envs.torchrl_env import load_task_config, make_env
from dexdrummer.rewards.randomization import ObservationNoise


def test_observation_noise_has_the_papers_scale_and_is_seeded():
    td = TensorDict({"arm_qpos": torch.zeros(20000, 7), "prev_drum": torch.zeros(20000, 7)}, batch_size=[20000])
    a = ObservationNoise(std=0.05, keys=("arm_qpos",), seed=3)(td.clone())
    b = ObservationNoise(std=0.05, keys=("arm_qpos",), seed=3)(td.clone())
    assert torch.equal(a["arm_qpos"], b["arm_qpos"])
    assert abs(a["arm_qpos"].std().item() - 0.05) < 1e-3 and abs(a["arm_qpos"].mean().item()) < 1e-3
    assert torch.equal(a["prev_drum"], td["prev_drum"])  # only the named observations


def test_friction_and_gains_drawn_once_per_env_and_kept():
    cfg = load_task_config(["task.variation.stick_friction=0.2", "task.variation.gain_scale=0.1",
                            "task.variation.per=env"], name="unimanual_exercise")
    env = make_env(cfg, seed=5)
    task = env.base_env.task
    draws = []
    for _ in range(3):
        env.reset()
        m = env.base_env.physics.model
        draws.append((float(m.geom_friction[task._stick_geom_ids[0], 0]), float(m.actuator_gainprm[0, 0])))
    assert draws[0] == draws[1] == draws[2]
    assert draws[0][0] != 1.0 and 0.8 <= draws[0][0] <= 1.2 and 4500 * 0.9 <= draws[0][1] <= 4500 * 1.1
    other = make_env(cfg, seed=6)
    other.reset()
    m = other.base_env.physics.model
    assert float(m.geom_friction[other.base_env.task._stick_geom_ids[0], 0]) != draws[0][0]


def test_randomization_config_switches_everything_on_and_off():
    from omegaconf import OmegaConf

    from dexdrummer.config import compose
    from dexdrummer.rewards.randomization import apply_randomization

    base = load_task_config(name="unimanual_exercise")
    off_cfg, off_transforms = apply_randomization(base, OmegaConf.to_container(compose([]).randomization))
    assert off_cfg == base and off_transforms == []
    on_cfg, on_transforms = apply_randomization(
        base, OmegaConf.to_container(compose(["randomization=paper"]).randomization))
    assert (on_cfg.variation.stick_friction, on_cfg.variation.gain_scale, on_cfg.variation.per) == (0.2, 0.1, "env")
    assert len(on_transforms) == 1 and on_transforms[0].std == 0.05
