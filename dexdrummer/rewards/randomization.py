"""Domain randomisation of the paper's Appendix, as far as it lives outside the physics.

Gaussian noise N(0, std^2) on the proprioception and stick-position observations at every
step (a transform, appended in training and left out in evaluation). The physical part,
stick friction U(-0.2, 0.2) and control gains scaled by U(0.9, 1.1), drawn once per
environment and kept, is the stage's variation (``task.variation``, ``per: env``).
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl.envs import Transform

NOISY_OBSERVATIONS = ("arm_qpos", "hand_qpos", "stick_head_pos", "stick_tail_pos")


class ObservationNoise(Transform):
    """Adds independent Gaussian noise to ``keys`` at every step (and reset); seeded."""

    def __init__(self, std: float = 0.05, keys=NOISY_OBSERVATIONS, seed: int | None = None):
        super().__init__(in_keys=list(keys), out_keys=list(keys))
        if std < 0:
            raise ValueError(f"noise std must be >= 0, not {std}")
        self.std = float(std)
        self.generator = torch.Generator()
        if seed is not None:
            self.generator.manual_seed(int(seed))

    def _apply_transform(self, obs: torch.Tensor) -> torch.Tensor:
        noise = torch.randn(obs.shape, generator=self.generator, dtype=obs.dtype) * self.std
        return obs + noise.to(obs.device)

    def _reset(self, td: TensorDictBase, td_reset: TensorDictBase) -> TensorDictBase:
        return self._call(td_reset)


def apply_randomization(task_cfg, cfg):
    """The task config with the physical variations of ``cfg`` (a ``conf/randomization`` mapping),
    and the observation transforms to append to its env (none when disabled)."""
    from dataclasses import replace

    from dexdrummer.envs.config import VariationConfig

    if not cfg or not cfg.get("enabled", False):
        return task_cfg, []
    variation = VariationConfig(stick_friction=float(cfg.get("stick_friction", 0.0)),
                                gain_scale=float(cfg.get("gain_scale", 0.0)), per="env")
    transforms = []
    if float(cfg.get("observation_noise_std", 0.0)) > 0:
        transforms.append(ObservationNoise(float(cfg["observation_noise_std"]), seed=cfg.get("seed")))
    return replace(task_cfg, variation=variation), transforms
