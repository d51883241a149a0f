"""The stage as a TorchRL environment.

TorchRL's dm_control wrapper accepts only ``dm_control.rl.control.Environment``
and seeds through ``env.task._random``, which composer tasks lack
(shared/reference/anchors.md), so this is a thin ``EnvBase`` of its own:
float32 observations under their Table II names, the privileged quantities
under ``"info"``, correct specs, seeding through composer's random state.
Rewards are not computed here: they are TorchRL transforms (``dexdrummer.rewards``),
so ``"reward"`` leaves the environment as zeros.
"""

from __future__ import annotations

import time
from typing import Any, Mapping

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Binary, Bounded, Composite, Unbounded
from torchrl.envs import CatTensors, EnvBase, ParallelEnv, TransformedEnv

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


def make_env(cfg: Mapping[str, Any] | TaskConfig, seed: int | None = None, transforms: bool = True,
             reward: Mapping[str, Any] | None = None, observation_transforms=(),
             seeds: list[int] | None = None, first_episode_fractions: list[float] | None = None) -> EnvBase:
    """The whole environment of a task config: the stage with its observations concatenated
    into ``"observation"`` (the named keys stay), and with ``reward`` (a
    ``conf/reward`` mapping) its reward terms. ``observation_transforms`` (e.g. observation
    noise) act on the named observations before they are concatenated. ``seeds`` (instead of
    ``seed``): a ``StageBatch`` of one stage per seed, the transforms acting on the batch
    (``first_episode_fractions``: see ``StageBatch``)."""
    task_cfg = cfg if isinstance(cfg, TaskConfig) else TaskConfig.from_dict(cfg)
    if seeds is not None:
        from dexdrummer.envs.stage_batch import StageBatch

        env = StageBatch(task_cfg, seeds, first_episode_fractions=first_episode_fractions)
    else:
        env = DrumEnv(task_cfg, seed=seed)
    if not transforms:
        return env
    env = TransformedEnv(env)
    for t in observation_transforms:
        env.append_transform(t)
    # CatTensors sorts its keys by name: "observation" holds them in alphabetical order, not in
    # OBSERVATION_KEYS' (Table II's) order. Trained checkpoints depend on it; deploy/export.py reorders.
    env.append_transform(CatTensors(list(OBSERVATION_KEYS), "observation", del_keys=False))
    if reward is not None:
        from dexdrummer.rewards import make_reward

        env.append_transform(make_reward(reward))
    return env


class SleepyParallelEnv(ParallelEnv):
    """A ``ParallelEnv`` whose parent sleeps while the workers step.

    In TorchRL's shared-buffer mode the parent spin-polls shared flags while the workers step, which
    takes a core of its own: on two cores two workers then scale barely past one. (The pipe mode
    blocks instead, but pickles every step's tensordict, which measured slower still.) Here the
    parent checks the workers' done flags and sleeps between checks, then hands over to TorchRL's
    own wait (which clears the flags and raises on a dead worker or a timeout).

    Why a poll: sleeping through most of the recent median wait first (this class's earlier form)
    overslept whenever a step came in faster than the median, and the workers sat idle for it: a
    2 x 4 layout on two cores kept its workers busy 66-71 % of the time (190-245 frames/s of the
    exercise). The poll's period is a tenth of the recent median wait, within 0.5-1 ms: each check
    costs the parent about 30 us of a core the workers need (a 0.2 ms period took 14-19 % of one),
    each period's end up to that long of the workers' time. Measured there: 2 x 4 workers busy
    86-90 %, 270-330 frames/s at 1 ms (230-280 at 0.2-0.5 ms); 2 x 1 250-290 frames/s at 0.5-1 ms.
    """

    _POLL_S = (5e-4, 1e-3)  # the poll period's bounds

    def __init__(self, *args, spec_kwargs: Mapping[str, Any] | None = None, spec_batch: int | None = None, **kwargs):
        # spec_kwargs / spec_batch: the workers' specs read from an env built with spec_kwargs
        # (one stage of a worker's StageBatch), its batch [1] expanded to [spec_batch]; without
        # them TorchRL builds a whole worker's env in this process only to read them (512 stages
        # for preset=paper on two cores).
        self._spec_kwargs, self._spec_batch = spec_kwargs, spec_batch
        super().__init__(*args, **kwargs)

    def _get_metadata(self, create_env_fn, create_env_kwargs):
        if self._spec_kwargs is None or not self._single_task:
            return super()._get_metadata(create_env_fn, create_env_kwargs)
        from torchrl.envs.env_creator import get_env_metadata

        one = get_env_metadata(create_env_fn[0], dict(self._spec_kwargs), env_validator=self._validate_worker_env)
        if tuple(one.batch_size) != (1,):
            raise RuntimeError(f"spec_kwargs must build a batch of one stage, not {tuple(one.batch_size)}")
        self._set_metadata(one.expand(self._spec_batch))
    _POLL_OF_WAIT = 1 / 10
    _HISTORY = 16
    _HEALTH_EVERY_S = 1.0  # how often the wait looks for a dead worker

    def _wait_for_workers(self, workers_range):
        flags = getattr(self, "_shm_done_flags", None)
        if self._use_buffers and flags is not None:
            waits = self.__dict__.setdefault("_recent_waits", [])
            period = float(np.clip(self._POLL_OF_WAIT * np.median(waits), *self._POLL_S)) if waits else self._POLL_S[0]
            index = self._worker_indices
            waiting = list(workers_range)
            start = time.monotonic()
            check_health = start + self._HEALTH_EVERY_S
            while waiting:
                waiting = [i for i in waiting if not flags[index[i]]]
                if not waiting:
                    break
                time.sleep(period)
                now = time.monotonic()
                if now > check_health:
                    if now - start > self.BATCHED_PIPE_TIMEOUT or not all(
                            self._workers[i].is_alive() for i in waiting):
                        break  # TorchRL's wait says which worker died or that time ran out
                    check_health = now + self._HEALTH_EVERY_S
            waits.append(time.monotonic() - start)
            del waits[: -self._HISTORY]
        super()._wait_for_workers(workers_range)


def make_parallel_env(cfg: Mapping[str, Any] | TaskConfig, num_workers: int, transforms: bool = True,
                      use_buffers: bool | None = None) -> EnvBase:
    """``num_workers`` stages in worker processes (forked: each worker settles its own grasp)."""
    import functools

    task_cfg = cfg if isinstance(cfg, TaskConfig) else TaskConfig.from_dict(cfg)
    return SleepyParallelEnv(num_workers, functools.partial(make_env, task_cfg, transforms=transforms),
                             mp_start_method="fork", use_buffers=use_buffers)


def load_task_config(overrides=(), name: str | None = None) -> TaskConfig:
    """The task config composed by hydra from ``conf/`` (``task=NAME`` and ``task.KEY=VALUE``)."""
    from dexdrummer.config import compose

    overrides = list(overrides)
    if name is not None:
        overrides = [f"task={name}"] + overrides
    return task_config_from(compose(overrides))


def task_config_from(cfg) -> TaskConfig:
    """The task config of a composed root config, its shortcuts (``song=``, ``tempo_factor=``...) applied."""
    import typing

    from omegaconf import DictConfig, OmegaConf

    from dexdrummer.config import ConfigError, coerce

    if not isinstance(cfg.get("task"), DictConfig):
        raise ConfigError(f"task must be a task config, not {cfg.get('task')!r} (task=NAME chooses one when a "
                          "config is composed)")
    task = OmegaConf.to_container(cfg.task, resolve=True)
    # (the task's key, the root shortcut a user types for it)
    shortcuts = {"song": "song", "tempo_factor": "tempo_scale", "mapping": "mapping", "n_hands": "hands",
                 "grasp_mode": "grasp", "segment_start_s": "segment.start_s", "segment_duration_s": "segment.duration_s"}
    hints = typing.get_type_hints(TaskConfig)
    for key, short in shortcuts.items():
        value = OmegaConf.select(cfg, short)
        if value is not None:
            task[key] = coerce(value, hints[key], short)  # a wrong value names what the user typed
    if cfg.get("planner") is not None:
        task["primitives"] = OmegaConf.to_container(cfg.planner.primitives, resolve=True)
        task["stroke"] = cfg.planner.get("stroke", "arm")
        if cfg.planner.get("hands") is not None:
            task["hands"] = OmegaConf.to_container(cfg.planner.hands, resolve=True)
    return TaskConfig.from_dict(task)
