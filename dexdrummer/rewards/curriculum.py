"""The contact curriculum: sticks pass through the kit for the first frames of training.

The paper disables stick-drum contact for the first 10,000 steps so that the policy
first learns to follow the stick plan in free space. ``ContactCurriculum`` counts the
frames that pass through it (every environment of a batched env counts) and writes
the switch into each step's input, which reaches every worker of a ``ParallelEnv``;
the stage turns stick-kit collisions off or on accordingly.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl.data import Binary, Composite
from torchrl.envs import Transform

from dexdrummer.envs.keys import CONTACT_SWITCH_KEY


class ContactCurriculum(Transform):
    """Stick-kit contact off for the first ``disable_for_frames`` environment frames, then on."""

    def __init__(self, disable_for_frames: int = 10_000):
        super().__init__(in_keys=[], out_keys=[], in_keys_inv=[], out_keys_inv=[CONTACT_SWITCH_KEY])
        if disable_for_frames < 0:
            raise ValueError(f"disable_for_frames must be >= 0, not {disable_for_frames}")
        self.disable_for_frames = int(disable_for_frames)
        self.frames = 0

    @property
    def contact(self) -> bool:
        return self.frames >= self.disable_for_frames

    def _inv_call(self, td: TensorDictBase) -> TensorDictBase:
        # Called on each step's input, before it reaches the environment (or its workers).
        shape = (*td.batch_size, 1)
        td.set(CONTACT_SWITCH_KEY, torch.full(shape, self.contact, dtype=torch.bool, device=td.device))
        self.frames += max(td.batch_size.numel(), 1)
        return td

    def transform_input_spec(self, input_spec: Composite) -> Composite:
        state = input_spec["full_state_spec"]
        if CONTACT_SWITCH_KEY not in state.keys():
            state[CONTACT_SWITCH_KEY] = Binary(1, shape=(*state.shape, 1), dtype=torch.bool, device=state.device)
        return input_spec

    def state_dict(self, *args, **kwargs):
        out = super().state_dict(*args, **kwargs)
        out["frames"] = self.frames
        return out

    def load_state_dict(self, state_dict, strict: bool = True, assign: bool = False):
        state_dict = dict(state_dict)
        self.frames = int(state_dict.pop("frames", 0))
        return super().load_state_dict(state_dict, strict=strict, assign=assign)
