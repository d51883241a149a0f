"""``DrumEnv``: one stage as a TorchRL environment.

TorchRL's dm_control wrapper accepts only ``dm_control.rl.control.Environment``
and seeds through its task's ``_random`` attribute, which composer tasks lack
(shared/reference/anchors.md), so this is a thin ``EnvBase`` of its own:
float32 observations under their Table II names, the privileged quantities
under ``"info"``, correct specs, seeding through composer's random state.
Rewards are not computed here: they are TorchRL transforms (``dexdrummer.rewards``),
so ``"reward"`` leaves the environment as zeros. ``dexdrummer.envs.torchrl_env``
builds it (or a ``StageBatch`` of several) with its transforms.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Binary, Bounded, Composite, Unbounded
from torchrl.envs import EnvBase

from dexdrummer.envs.composer_env import make_composer_env
from dexdrummer.envs.config import TaskConfig
from dexdrummer.envs.keys import CONTACT_SWITCH_KEY

OBSERVATION_KEYS: tuple[str, ...] = ("arm_qpos", "hand_qpos", "stick_head_pos", "stick_tail_pos", "plan_stick_head",
                                     "plan_stick_tail", "stick_grasped", "prev_drum", "next_drum",
                                     "time_to_next_hit")
_TORCH_DTYPE = {np.float32: torch.float32, np.int64: torch.int64, bool: torch.bool}


class DrumEnv(EnvBase):
    """One composer ``SongTask`` episode after another, as tensordicts."""

    def __init__(self, cfg: TaskConfig, seed: int | None = None, device: str = "cpu", settled_from=None):
        super().__init__(device=device, batch_size=torch.Size([]))
        self.cfg = cfg
        self._env = make_composer_env(cfg, seed=seed, settled_from=settled_from)
        self.task = self._env.task
        dims = self.task.observation_dims()
        obs = {k: Unbounded(shape=(dims[k],), dtype=torch.float32, device=device) for k in OBSERVATION_KEYS}
        info = {}
        for name, (shape, dtype) in self.task.info_shapes().items():
            if dtype is bool:
                info[name] = Binary(n=shape[-1], shape=shape, dtype=torch.bool, device=device)
            else:
                info[name] = Unbounded(shape=shape, dtype=_TORCH_DTYPE[dtype], device=device)
        obs["info"] = Composite(info, device=device)
        if self.task.observation_names != OBSERVATION_KEYS:
            raise RuntimeError(f"the task's observations {self.task.observation_names} are not {OBSERVATION_KEYS}")
        self._info_shapes = self.task.info_shapes()
        self._info_float_keys = [k for k, (_, t) in self._info_shapes.items() if t is np.float32]
        self._info_other_keys = [k for k, (_, t) in self._info_shapes.items() if t is not np.float32]
        # Observations and float infos share one buffer per step; each is a view of a slice of it.
        sizes = [dims[k] for k in OBSERVATION_KEYS] + [int(np.prod(self._info_shapes[k][0]))
                                                       for k in self._info_float_keys]
        ends = np.cumsum([0] + sizes).tolist()
        self._float_slices = [slice(a, b) for a, b in zip(ends[:-1], ends[1:])]
        self.observation_spec = Composite(obs, device=device)
        self.action_spec = Bounded(-1.0, 1.0, shape=(self.task.action_dim,), dtype=torch.float32, device=device)
        self.reward_spec = Unbounded(shape=(1,), dtype=torch.float32, device=device)
        # The contact switch is an input every worker of a ParallelEnv carries (its buffers follow
        # the workers' specs); the env reports its current value with every step.
        self.state_spec = Composite({CONTACT_SWITCH_KEY: Binary(1, shape=(1,), dtype=torch.bool, device=device)},
                                    device=device)
        self.done_spec = Composite(
            done=Binary(1, shape=(1,), dtype=torch.bool, device=device),
            terminated=Binary(1, shape=(1,), dtype=torch.bool, device=device),
            truncated=Binary(1, shape=(1,), dtype=torch.bool, device=device), device=device)

    @property
    def composer_env(self):
        return self._env

    @property
    def physics(self):
        return self._env.physics

    def observation_arrays(self) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """This step's observations and float infos as one new float32 vector (``tensors_of`` cuts it
        into keys; a new one each step: the last step's tensordict may still be held), and
        the other infos as arrays of their own dtypes and shapes."""
        physics = self._env.physics
        info = self.task.info(physics)
        floats = np.concatenate([*self.task.observation_parts(physics),
                                 *(np.ravel(info[k]) for k in self._info_float_keys)], dtype=np.float32)
        others = {k: np.asarray(info[k], dtype=self._info_shapes[k][1]).reshape(self._info_shapes[k][0])
                  for k in self._info_other_keys}
        return floats, others

    def tensors_of(self, floats: np.ndarray, others: Mapping[str, np.ndarray]) -> dict[str, Any]:
        """The observations and ``"info"`` as tensors: views of ``floats`` (one stage's vector, or
        a (stages, n) stack of them) and ``others`` (each with the same leading stage axis or none)."""
        # (numpy slices made tensors cost half of torch.split and view on this hot path)
        lead = floats.shape[:-1]
        n = len(OBSERVATION_KEYS)
        out = {k: torch.from_numpy(floats[..., s]) for k, s in zip(OBSERVATION_KEYS, self._float_slices)}
        out["info"] = {k: torch.from_numpy(floats[..., s].reshape(*lead, *self._info_shapes[k][0]))
                       for k, s in zip(self._info_float_keys, self._float_slices[n:])}
        for k in self._info_other_keys:
            out["info"][k] = torch.from_numpy(others[k])
        return out

    def _observation(self) -> dict[str, Any]:
        """The observations and ``"info"`` now, as tensors."""
        return self.tensors_of(*self.observation_arrays())

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        self._env.reset()
        false = torch.zeros(1, dtype=torch.bool)
        return TensorDict({**self._observation(), "done": false, "terminated": false.clone(),
                           "truncated": false.clone(),
                           CONTACT_SWITCH_KEY: torch.tensor([self.task.stick_kit_contact])},
                          batch_size=self.batch_size, device=self.device)

    def advance(self, action: np.ndarray, contact: bool | None) -> tuple[bool, bool, bool]:
        """One control step of the stage on a stage action in [-1, 1] (float64), the contact
        curriculum's switch first if given: (done, terminated, truncated)."""
        physics = self._env.physics
        if contact is not None and contact != self.task.stick_kit_contact:
            self.task.set_stick_kit_contact(physics, contact)
        # The task's own control step (its composer hooks, MuJoCo stepped directly): see
        # SongTask.control_step for why composer's step loop is bypassed here.
        done = self.task.control_step(physics, action, self._env.random_state)
        terminated = bool(done and self.task.should_terminate_episode(physics))
        return done, terminated, bool(done and not terminated)

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = tensordict.get("action").detach().cpu().numpy().astype(np.float64)
        contact = tensordict.get(CONTACT_SWITCH_KEY, None)  # the contact curriculum's switch, if any
        done, terminated, truncated = self.advance(action, None if contact is None else bool(contact.reshape(-1)[0]))
        return TensorDict({**self._observation(),
                           "reward": torch.zeros(1, dtype=torch.float32),
                           "done": torch.tensor([done]), "terminated": torch.tensor([terminated]),
                           "truncated": torch.tensor([truncated]),
                           CONTACT_SWITCH_KEY: torch.tensor([self.task.stick_kit_contact])},
                          batch_size=self.batch_size, device=self.device)

    def _set_seed(self, seed: int | None) -> int | None:
        self._env.random_state.seed(seed)
        return seed

    def hold_action(self) -> torch.Tensor:
        """The action that holds the starting pose and the settled grasp."""
        return torch.as_tensor(self.task.hold_action(), dtype=torch.float32)
