"""The paper's reward terms (its Table I) as TorchRL transforms.

Each term reads privileged quantities under ``"info"`` and nothing else, writes
its unweighted value to ``("reward_terms", NAME)`` and adds ``weight * value``
to ``"reward"``. Terms compose with ``torchrl.envs.Compose`` in any order, work
on any batch shape, and can be applied to a bare tensordict (``term(td)``), so
they are testable without an environment.

``g(d)`` is dm_control's ``rewards.tolerance(d, bounds=(0, bound), margin=margin,
sigmoid="gaussian")``: 1 within ``bound``, falling to 0.1 at ``bound + margin``.
"""

from __future__ import annotations

import numpy as np
import torch
from dm_control.utils import rewards as dm_rewards
from tensordict import TensorDictBase
from torchrl.data import Composite, Unbounded
from torchrl.envs import Transform

REWARD_KEY = "reward"
TERMS_KEY = "reward_terms"


_GAUSSIAN_AT_MARGIN = 0.1
_GAUSSIAN_SCALE = float(np.sqrt(-2 * np.log(_GAUSSIAN_AT_MARGIN)))


def tolerance(distance: torch.Tensor, bound: float, margin: float) -> torch.Tensor:
    """dm_control's Gaussian tolerance of a distance, on a tensor of any shape.

    ``dm_rewards.tolerance(d, bounds=(0, bound), margin=margin, sigmoid="gaussian")`` written out
    (in float64, as dm_control computes it): it runs on every step of every training env, on a few
    numbers, where dm_control's checks cost more than the arithmetic. In numpy, not torch: on
    tensors this small each torch op costs several microseconds (measured: 15 us a call here, 23
    through dm_control, 44 in torch).
    """
    d = distance.detach().cpu().numpy().astype(np.float64)
    in_bounds = (d >= 0.0) & (d <= bound)
    if margin == 0:
        value = in_bounds.astype(np.float32)
    else:
        x = np.where(d < 0.0, -d, d - bound) / margin
        value = np.where(in_bounds, 1.0, np.exp(-0.5 * (x * _GAUSSIAN_SCALE) ** 2)).astype(np.float32)
    return torch.from_numpy(np.ascontiguousarray(value)).to(distance.device)


def dm_tolerance(distance: torch.Tensor, bound: float, margin: float) -> torch.Tensor:
    """``tolerance`` through dm_control itself (what the tests hold ``tolerance`` to, bit for bit)."""
    value = dm_rewards.tolerance(distance.detach().cpu().double().numpy(), bounds=(0.0, bound), margin=margin,
                                 sigmoid="gaussian")
    return torch.as_tensor(np.asarray(value), dtype=torch.float32, device=distance.device)


class RewardTerm(Transform):
    """A weighted reward term. Subclasses define ``NAME``, ``IN_KEYS`` and ``value(td)``.

    ``value`` returns the unweighted term with the tensordict's batch shape plus ``(1,)``.
    """

    NAME: str = ""
    IN_KEYS: tuple = ()

    def __init__(self, weight: float = 1.0):
        super().__init__(in_keys=list(self.IN_KEYS), out_keys=[(TERMS_KEY, self.NAME)])
        self.weight = float(weight)

    def value(self, td: TensorDictBase) -> torch.Tensor:
        raise NotImplementedError

    def _call(self, td: TensorDictBase) -> TensorDictBase:
        value = self.value(td).to(torch.float32)
        td.set((TERMS_KEY, self.NAME), value)
        reward = td.get(REWARD_KEY, None)
        if reward is None:
            reward = torch.zeros_like(value)
        td.set(REWARD_KEY, reward + self.weight * value)
        return td

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        return self._call(td)

    def _reset(self, td: TensorDictBase, td_reset: TensorDictBase) -> TensorDictBase:
        # The terms' keys exist from the first observation on, so specs and rollouts stay aligned.
        td_reset.set((TERMS_KEY, self.NAME), torch.zeros(*td_reset.batch_size, 1, device=td_reset.device))
        return td_reset

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        if TERMS_KEY not in observation_spec.keys():
            observation_spec[TERMS_KEY] = Composite(shape=observation_spec.shape, device=observation_spec.device)
        observation_spec[TERMS_KEY, self.NAME] = Unbounded(shape=(*observation_spec.shape, 1), dtype=torch.float32,
                                                           device=observation_spec.device)
        return observation_spec


def _per_hand_mean(x: torch.Tensor) -> torch.Tensor:
    """Mean over the hand dimension (the last), keeping a trailing 1."""
    return x.mean(dim=-1, keepdim=True)


class FingertipContactReward(RewardTerm):
    """``exp(-1 / (n_contacts + eps))``, averaged over hands: make the fingertips touch the stick."""

    NAME = "fingertip"
    IN_KEYS = (("info", "fingertip_contacts"),)

    def __init__(self, weight: float = 1.0, eps: float = 1e-6):
        super().__init__(weight)
        self.eps = float(eps)

    def value(self, td):
        n = td.get(("info", "fingertip_contacts")).to(torch.float32)
        return _per_hand_mean(torch.exp(-1.0 / (n + self.eps)))


class FulcrumReward(RewardTerm):
    """``g((|thumb - fulcrum| + |index - fulcrum|) / 2)``, averaged over hands: pinch the fulcrum."""

    NAME = "fulcrum"
    IN_KEYS = (("info", "thumb_tip_pos"), ("info", "index_tip_pos"), ("info", "fulcrum_pos"))

    def __init__(self, weight: float = 1.0, bound: float = 0.04, margin: float = 0.04):
        super().__init__(weight)
        self.bound, self.margin = float(bound), float(margin)

    def value(self, td):
        fulcrum = td.get(("info", "fulcrum_pos"))
        d = ((td.get(("info", "thumb_tip_pos")) - fulcrum).norm(dim=-1)
             + (td.get(("info", "index_tip_pos")) - fulcrum).norm(dim=-1)) / 2
        return _per_hand_mean(tolerance(d, self.bound, self.margin))


class ArmEnergyPenalty(RewardTerm):
    """``-(|arm torques| + |arm joint velocities|)``, L2 over every arm joint of every hand."""

    NAME = "arm_energy"
    IN_KEYS = (("info", "arm_qfrc"), ("info", "arm_qvel"))

    def __init__(self, weight: float = 0.03):
        super().__init__(weight)

    def value(self, td):
        qfrc = td.get(("info", "arm_qfrc")).flatten(-2)
        qvel = td.get(("info", "arm_qvel")).flatten(-2)
        return -(qfrc.norm(dim=-1, keepdim=True) + qvel.norm(dim=-1, keepdim=True))


class TrajectoryReward(RewardTerm):
    """``grasped * g((|tip - tip_ref| + |tail - tail_ref|) / 2)``, averaged over hands."""

    NAME = "trajectory"
    IN_KEYS = (("info", "stick_grasped"), ("info", "stick_tip_pos"), ("info", "stick_tail_pos"),
               ("info", "stick_tip_ref"), ("info", "stick_tail_ref"))

    def __init__(self, weight: float = 2.0, bound: float = 0.01, margin: float = 0.05):
        super().__init__(weight)
        self.bound, self.margin = float(bound), float(margin)

    def value(self, td):
        d = ((td.get(("info", "stick_tip_pos")) - td.get(("info", "stick_tip_ref"))).norm(dim=-1)
             + (td.get(("info", "stick_tail_pos")) - td.get(("info", "stick_tail_ref"))).norm(dim=-1)) / 2
        grasped = td.get(("info", "stick_grasped")).to(torch.float32)
        return _per_hand_mean(grasped * tolerance(d, self.bound, self.margin))


class DrumHitReward(RewardTerm):
    """The number of hits this step that matched a target hit (on its piece, within the window)."""

    NAME = "drum_hit"
    IN_KEYS = (("info", "correct_hits"),)

    def __init__(self, weight: float = 1.0):
        super().__init__(weight)

    def value(self, td):
        return td.get(("info", "correct_hits")).to(torch.float32)


TERMS: dict[str, type[RewardTerm]] = {cls.NAME: cls for cls in (
    FingertipContactReward, FulcrumReward, ArmEnergyPenalty, TrajectoryReward, DrumHitReward)}
