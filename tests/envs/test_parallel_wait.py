"""The parallel env's wait for its workers: it sleeps between checks, yet gives every step's
result, and a worker that dies mid-step is an error, not a hang."""

import functools
import os
import time

import pytest
import torch
from tensordict import TensorDict
from torchrl.data import Composite, Unbounded
from torchrl.envs import EnvBase

from dexdrummer.envs.torchrl_env import SleepyParallelEnv


class CountingEnv(EnvBase):
    """Counts its steps (after ``step_s`` of work each); exits the process at step ``die_at``."""

    def __init__(self, step_s: float = 0.002, die_at: int | None = None):
        super().__init__(batch_size=torch.Size([]))
        self.step_s, self.die_at, self.count = step_s, die_at, 0
        self.observation_spec = Composite(count=Unbounded(shape=(1,)))
        self.action_spec = Unbounded(shape=(1,))
        self.reward_spec = Unbounded(shape=(1,))

    def _reset(self, td=None, **kwargs):
        self.count = 0
        return TensorDict({"count": torch.zeros(1)}, batch_size=[])

    def _step(self, td):
        self.count += 1
        if self.die_at is not None and self.count >= self.die_at:
            os._exit(1)
        time.sleep(self.step_s)
        return TensorDict({"count": torch.full((1,), float(self.count)), "reward": td["action"].clone(),
                           "done": torch.zeros(1, dtype=torch.bool)}, batch_size=[])

    def _set_seed(self, seed):
        return seed


def test_every_step_reaches_the_parent():
    env = SleepyParallelEnv(2, functools.partial(CountingEnv, 0.003), mp_start_method="fork")
    try:
        td = env.reset()
        for step in range(1, 31):
            td["action"] = torch.full((2, 1), float(step))
            out, td = env.step_and_maybe_reset(td)
            assert out["next", "count"].flatten().tolist() == [step, step]
            assert out["next", "reward"].flatten().tolist() == [step, step]
    finally:
        env.close()


def test_a_worker_that_dies_is_an_error_not_a_hang():
    env = SleepyParallelEnv(2, functools.partial(CountingEnv, 0.001, die_at=3), mp_start_method="fork")
    td = env.reset()
    t0 = time.monotonic()
    with pytest.raises(RuntimeError, match="dead"):
        for _ in range(10):
            td["action"] = torch.zeros(2, 1)
            _, td = env.step_and_maybe_reset(td)
    assert time.monotonic() - t0 < 10  # found within the wait's health checks, not at the 1000 s timeout
    try:
        env.close()
    except RuntimeError:  # TorchRL's close reports the dead worker once more
        pass
