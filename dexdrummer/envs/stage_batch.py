"""Several stages in one process as one batched TorchRL environment.

A training worker steps ``agent.envs_per_worker`` stages. As a ``SerialEnv`` of single-stage
``TransformedEnv``s, every stage paid TorchRL's per-step machinery and every transform (rewards,
noise, the residual action, key selection) on its own: 5.0-5.3 ms a frame for 4 stages, of which
2.3 ms physics (the exercise in-process, this two-core machine idle). Here the stages are stepped
one after another in one ``EnvBase`` of batch ``[k]`` and the transforms above it run once per step
on the whole batch: 3.8-4.0 ms a frame for 4 stages, 3.2 for 16.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.envs import EnvBase

from dexdrummer.envs.config import TaskConfig
from dexdrummer.envs.keys import CONTACT_SWITCH_KEY
from dexdrummer.envs.drum_env import DrumEnv


class StageBatch(EnvBase):
    """One ``DrumEnv`` stage per seed, stepped in turn, with the batch size ``[len(seeds)]``.

    Each stage keeps its own composer environment, random state (its variation, drawn from its
    seed) and episode; a partial reset (TorchRL's ``"_reset"`` mask) restarts only the stages it
    names. ``stages[i]`` is the i-th stage, for what needs one (its task, its physics).

    ``first_episode_fractions`` (one per stage, in [0, 1)): stage i's first episode is truncated
    after that fraction of the song's control steps (0: played whole), so that stages started
    together do not play the same bar of the song at every step of the run. Without it a batch of
    2048 frames from 32 stages held one 64-step stretch of the song, the same in every stage.
    """

    def __init__(self, cfg: TaskConfig, seeds: list[int], device: str = "cpu",
                 first_episode_fractions: list[float] | None = None):
        if len(seeds) < 1:
            raise ValueError("a stage batch needs at least one seed")
        if first_episode_fractions is not None and (
                len(first_episode_fractions) != len(seeds) or not all(0 <= f < 1 for f in first_episode_fractions)):
            raise ValueError("first_episode_fractions: one per seed, each in [0, 1)")
        first = DrumEnv(cfg, seed=seeds[0], device=device)
        # The others take the first's settled grasp and plan: the same model settles the same way.
        stages = [first] + [DrumEnv(cfg, seed=s, device=device, settled_from=first.task) for s in seeds[1:]]
        super().__init__(device=device, batch_size=torch.Size([len(stages)]))
        self.cfg, self.stages = cfg, stages
        one, n = stages[0], len(stages)
        self.observation_spec = one.observation_spec.expand(n).clone()
        self.action_spec = one.action_spec.expand(n, *one.action_spec.shape).clone()
        self.reward_spec = one.reward_spec.expand(n, *one.reward_spec.shape).clone()
        self.state_spec = one.state_spec.expand(n).clone()
        self.done_spec = one.full_done_spec.expand(n).clone()
        steps = one.task.n_steps
        # The control step at which each stage's first episode is cut short (None: not cut).
        self._first_cut = [None if not f or int(f * steps) < 1 else int(f * steps)
                           for f in (first_episode_fractions or [0.0] * n)]

    @property
    def task(self):
        """The first stage's task (the stages share their config)."""
        return self.stages[0].task

    def _gather(self, done: np.ndarray, terminated: np.ndarray, truncated: np.ndarray) -> TensorDictBase:
        arrays = [s.observation_arrays() for s in self.stages]
        floats = np.stack([a[0] for a in arrays])
        others = {k: np.stack([a[1][k] for a in arrays]) for k in arrays[0][1]}
        contact = np.array([[s.task.stick_kit_contact] for s in self.stages])
        return TensorDict({**self.stages[0].tensors_of(floats, others),
                           "reward": torch.zeros(len(self.stages), 1, dtype=torch.float32),
                           "done": torch.from_numpy(done), "terminated": torch.from_numpy(terminated),
                           "truncated": torch.from_numpy(truncated), CONTACT_SWITCH_KEY: torch.from_numpy(contact)},
                          batch_size=self.batch_size, device=self.device)

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        mask = None if tensordict is None else tensordict.get("_reset", None)
        which = range(len(self.stages)) if mask is None else np.flatnonzero(mask.reshape(len(self.stages)).numpy())
        for i in which:
            self.stages[i].composer_env.reset()
        false = np.zeros((len(self.stages), 1), dtype=bool)
        # The stages not reset report their current observation (TorchRL keeps theirs from the step).
        return self._gather(false, false.copy(), false.copy())

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        actions = tensordict.get("action").detach().cpu().numpy().astype(np.float64)
        contact = tensordict.get(CONTACT_SWITCH_KEY, None)
        contact = None if contact is None else contact.reshape(len(self.stages)).tolist()
        flags = np.array([s.advance(actions[i], None if contact is None else contact[i])
                          for i, s in enumerate(self.stages)], dtype=bool).reshape(len(self.stages), 3, 1)
        for i, cut in enumerate(self._first_cut):
            if cut is None:
                continue
            if not flags[i, 0, 0] and self.stages[i].task.step_index >= cut:
                flags[i, :, 0] = (True, False, True)  # done, not terminated: truncated (GAE bootstraps it)
            if flags[i, 0, 0]:
                self._first_cut[i] = None  # its later episodes are played whole
        return self._gather(flags[:, 0], flags[:, 1], flags[:, 2])

    def _set_seed(self, seed: int | None) -> int | None:
        # Each stage keeps the seed it was built with until this reseeds stage i with seed + i
        # (consecutive seeds, as a SerialEnv gives its environments).
        if seed is not None:
            for i, s in enumerate(self.stages):
                s.set_seed(seed + i)
        return seed

    def hold_action(self) -> torch.Tensor:
        return torch.stack([s.hold_action() for s in self.stages])

    def close(self, *, raise_if_closed: bool = True) -> None:
        for s in self.stages:
            s.close(raise_if_closed=False)
        super().close(raise_if_closed=raise_if_closed)
