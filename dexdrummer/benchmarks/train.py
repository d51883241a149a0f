"""How fast training runs on this machine, against collection alone and against the physics.

The limit is the physics: PPO cannot produce frames faster than MuJoCo steps the model, so
``physics_limit_frames_per_s`` is the cores the workers use x the raw ``mj_step`` rate of the same
model / its substeps (over the states the stage visits playing the plan), and
``train_over_physics_limit`` what training reaches of it (goal >= 0.5).
``training_over_collection`` (training frames/s over collection alone, same envs and policy) says
what the learner costs (goal >= 0.8); ``collect_over_bare_env`` (collection over a bare
``ParallelEnv`` of the same layout and workers, each stage playing the plan with no rewards, noise,
curriculum or policy) what the training env's transforms, the policy and the collector cost on top
of stepping (goal >= 0.8).

``parent_us_per_frame_1024`` is the collecting process's cost per frame for a batch of 1024
environments (the policy, the parent-side transforms and the collector's bookkeeping, on stand-in
data: a batch env that returns preallocated tensors), and ``projected_frames_per_s_64_cores`` the
smaller of 64 cores' physics limit x this machine's collection efficiency and 1e6 / that cost.

Runs the ``cpu`` preset (its workers, environments and batches, the paper's 3 x 512 networks) on
the exercise; ``agent.*`` overrides change the layout (``agent.num_workers=2 agent.envs_per_worker=4``).
"""

from __future__ import annotations

import time

# curriculum_frames=0: the sticks meet the kit, as in all but a run's first 10k frames (with contact
# off the steps are cheaper and say nothing about the rest of the run).
DEFAULTS = ["preset=cpu", "task=unimanual_exercise", "song=exercise_120", "randomization=paper",
            "agent.curriculum_frames=0"]
BATCHES = 3
PROJECTED_CORES = 64
PARENT_BATCH = 1024
RAW_FRAMES = 400  # control steps of the plan recorded for the raw replay (20 s of the exercise)


def play_plan_env(task_cfg, planner=None, seed: int | list[int] = 0):
    """One stage (a list of seeds: a ``StageBatch`` of them, as a training worker steps them)
    playing the planner's plan (``control=planner_only``: the policy's zero action is the nominal
    command): what training steps, without its rewards, noise, curriculum or policy."""
    from torchrl.envs import TransformedEnv

    from dexdrummer.agents.residual import residual_for
    from dexdrummer.envs.stage_batch import StageBatch
    from dexdrummer.envs.torchrl_env import DrumEnv

    env = StageBatch(task_cfg, list(seed)) if isinstance(seed, (list, tuple)) else DrumEnv(task_cfg, seed=seed)
    env.reset()  # settles the grasp and plans the stick
    return TransformedEnv(env, residual_for(env, "planner_only", planner=planner))


def _raw_frames_per_s(task_cfg, planner, frames: int) -> float:
    """Control steps per second of raw ``mj_step`` on one core, over the states a stage visits
    playing the plan: the MuJoCo state after each of ``frames`` control steps of a stage (through
    episode ends), then replayed, ``n_substeps`` raw steps from each.

    The states matter: on the five-finger grip a step's cost follows its contacts (measured: 115
    control steps/s held still just after settling, 150-250 a few seconds later), so neither a held
    pose nor a fixed state stands for what training simulates."""
    import mujoco
    import numpy as np

    env = play_plan_env(task_cfg, planner)
    model, data = env.base_env.physics.model.ptr, env.base_env.physics.data.ptr
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    states = np.empty((frames, mujoco.mj_stateSize(model, spec)))
    td = env.reset()
    zero = env.action_spec.zero()
    for i in range(frames):
        td["action"] = zero
        _, td = env.step_and_maybe_reset(td)
        mujoco.mj_getState(model, data, states[i], spec)
    replay, n_sub = mujoco.MjData(model), task_cfg.n_substeps
    best = float("inf")
    for _ in range(2):  # the better of two passes: the machine is shared
        elapsed = 0.0
        for state in states:
            mujoco.mj_setState(model, replay, state, spec)
            t0 = time.perf_counter()
            for _ in range(n_sub):
                mujoco.mj_step(model, replay)
            elapsed += time.perf_counter() - t0
        best = min(best, elapsed)
    env.close()
    return frames / best


def _bare_frames_per_s(task_cfg, agent, planner, frames: int) -> float:
    """Frames/s of a bare ``ParallelEnv`` of the training layout: each stage plays the plan (the
    zero action), with no rewards, noise, curriculum, normaliser or policy."""
    import functools

    import torch

    from dexdrummer.envs.keys import CONTACT_SWITCH_KEY
    from dexdrummer.envs.torchrl_env import SleepyParallelEnv

    w, k = agent.num_workers, agent.envs_per_worker
    seeds = [{"seed": [i * k + j for j in range(k)]} for i in range(w)]  # as training's workers
    env = SleepyParallelEnv(w, functools.partial(play_plan_env, task_cfg, planner), mp_start_method="fork",
                            create_env_kwargs=seeds, num_threads=agent.collector_threads,
                            num_sub_threads=agent.worker_threads, spec_kwargs={"seed": [0]}, spec_batch=k)
    try:
        env.set_seed(0)
        td = env.reset()
        td[CONTACT_SWITCH_KEY] = torch.ones(*env.batch_size, 1, dtype=torch.bool)  # as the collector's
        zero = env.action_spec.zero()
        steps = max(frames // (w * k), 1)
        for _ in range(4):  # warm-up (and the sleepy parent's wait history)
            td["action"] = zero
            _, td = env.step_and_maybe_reset(td)
        t0 = time.perf_counter()
        for _ in range(steps):
            td["action"] = zero
            _, td = env.step_and_maybe_reset(td)
        return steps * w * k / (time.perf_counter() - t0)
    finally:
        env.close()


def _parent_us_per_frame(env, actor, frames_per_batch: int = 8 * PARENT_BATCH) -> float:
    """The collecting process's microseconds per frame at a batch of 1024 environments: the
    training env's parent-side transforms over a stand-in env that steps in no time, the policy,
    the collector's bookkeeping."""
    import torch
    from tensordict import TensorDict
    from torchrl.collectors import Collector
    from torchrl.data import Composite
    from torchrl.envs import EnvBase, TransformedEnv

    base = env.base_env
    batch = torch.Size([PARENT_BATCH])

    class StandIn(EnvBase):
        def __init__(self):
            super().__init__(batch_size=batch)
            one = base.full_observation_spec[(0,) * len(base.batch_size)]
            self.observation_spec = Composite({k: v for k, v in one.items()}, shape=()).expand(batch).clone()
            self.action_spec = base.full_action_spec[(0,) * len(base.batch_size)]["action"].expand(
                *batch, base.action_spec.shape[-1]).clone()
            self.reward_spec = base.full_reward_spec[(0,) * len(base.batch_size)]["reward"].expand(*batch, 1).clone()
            self.full_done_spec = base.full_done_spec[(0,) * len(base.batch_size)].expand(batch).clone()
            state = base.full_state_spec[(0,) * len(base.batch_size)]
            self.state_spec = state.expand(batch).clone()
            gen = torch.Generator().manual_seed(0)
            self._obs = {k: torch.randn(*batch, *v.shape[1:], generator=gen) if v.dtype == torch.float32
                         else v.zero() for k, v in self.observation_spec.items()}
            self._next = TensorDict({**self._obs, "reward": torch.randn(*batch, 1, generator=gen),
                                     **self.full_done_spec.zero()}, batch_size=batch)

        def _reset(self, td=None, **kwargs):
            return self._next.exclude("reward").clone()

        def _step(self, td):
            return self._next.clone()  # what reading the workers' shared buffers hands the parent

        def _set_seed(self, seed):
            return seed

    from dexdrummer.agents.setup import make_training_env  # noqa: F401 - the same transforms, rebuilt
    standin = TransformedEnv(StandIn(), env.transform.clone())
    collector = Collector(standin, actor, frames_per_batch=frames_per_batch, total_frames=6 * frames_per_batch,
                          auto_register_policy_transforms=False, device="cpu")
    it = iter(collector)
    next(it)  # warm-up
    rounds = []
    for _ in range(5):  # the best batch: on a shared machine the others' load only ever adds
        t0 = time.perf_counter()
        next(it)
        rounds.append(time.perf_counter() - t0)
    collector.shutdown()
    return 1e6 * min(rounds) / frames_per_batch


def run(overrides: list[str]) -> dict:
    import torch
    from torchrl.collectors import Collector

    from dexdrummer.agents.models import make_critic
    from dexdrummer.agents.ppo import PPOLearner
    from dexdrummer.agents.setup import (agent_config, cores, make_policy, make_training_env, planner_for,
                                         reward_config, task_configs)
    from dexdrummer.config import compose

    torch.manual_seed(0)
    cfg = compose([*DEFAULTS, *overrides])
    agent = agent_config(cfg)
    train_task, _, noise = task_configs(cfg)
    torch.set_num_threads(agent.collector_threads)  # as ppo.train does
    planner = planner_for(cfg, agent, train_task)
    env = make_training_env(train_task, reward_config(cfg, agent), agent, planner, noise, 0)
    obs_dim, act_dim = env.observation_spec["observation"].shape[-1], env.action_spec.shape[-1]
    actor = make_policy(agent, train_task, obs_dim, act_dim)  # as ppo.train builds it
    critic = make_critic(obs_dim, agent.cells)
    learner = PPOLearner(actor, critic, agent)
    collector = Collector(env, actor, frames_per_batch=agent.frames_per_batch, device="cpu",
                          total_frames=agent.frames_per_batch * (2 * BATCHES + 1), auto_register_policy_transforms=False)
    batches = iter(collector)
    next(batches)  # warm-up: worker start, first episode
    # This machine's speed wanders (and others' simulations share it): a collection-only batch and
    # a batch with its update, interleaved, so that both see the same load.
    collect_s = train_s = learn_s = 0.0
    for _ in range(BATCHES):
        t0 = time.perf_counter()
        next(batches)
        collect_s += time.perf_counter() - t0
        t0 = time.perf_counter()
        batch = next(batches)
        t1 = time.perf_counter()
        learner.learn(batch)
        collector.update_policy_weights_()
        learn_s += time.perf_counter() - t1
        train_s += time.perf_counter() - t0
    collector.shutdown()
    frames = BATCHES * agent.frames_per_batch
    collect_fps, train_fps = frames / collect_s, frames / train_s
    parent_us = _parent_us_per_frame(env, actor)
    bare_fps = _bare_frames_per_s(train_task, agent, planner, agent.frames_per_batch)
    raw = _raw_frames_per_s(train_task, planner, RAW_FRAMES)
    used = min(agent.num_workers, cores())
    limit = used * raw
    projected = min(PROJECTED_CORES * raw * collect_fps / limit, 1e6 / parent_us)
    return {"task": train_task.name, "num_envs": agent.num_envs, "num_workers": agent.num_workers,
            "envs_per_worker": agent.envs_per_worker, "frames_per_batch": agent.frames_per_batch,
            "epochs": agent.epochs, "cells": list(agent.cells), "learner_device": agent.learner_device,
            "collect_frames_per_s": collect_fps, "train_frames_per_s": train_fps,
            "training_over_collection": train_fps / collect_fps, "learner_share": learn_s / train_s,
            "cores_used": used, "raw_frames_per_s_per_core": raw, "physics_limit_frames_per_s": limit,
            "train_over_physics_limit": train_fps / limit, "bare_env_frames_per_s": bare_fps,
            "collect_over_bare_env": collect_fps / bare_fps, "parent_us_per_frame_1024": parent_us,
            "projected_frames_per_s_64_cores": projected}


def describe(r: dict) -> str:
    return (f"{r['task']}, {r['num_workers']} workers x {r['envs_per_worker']} envs, batches of "
            f"{r['frames_per_batch']} frames, {r['epochs']} epochs, MLP {r['cells']} (learner on "
            f"{r['learner_device']}): training {r['train_frames_per_s']:.0f} frames/s, collection alone "
            f"{r['collect_frames_per_s']:.0f} frames/s: training_over_collection {r['training_over_collection']:.2f} "
            f"(goal >= 0.8; the learner takes {r['learner_share']:.0%} of training time)\n"
            f"physics limit {r['physics_limit_frames_per_s']:.0f} frames/s ({r['cores_used']} cores x "
            f"{r['raw_frames_per_s_per_core']:.0f}): train_over_physics_limit {r['train_over_physics_limit']:.2f} "
            f"(goal >= 0.5); bare ParallelEnv {r['bare_env_frames_per_s']:.0f} frames/s: collect_over_bare_env "
            f"{r['collect_over_bare_env']:.2f} (goal >= 0.8)\n"
            f"collecting process {r['parent_us_per_frame_1024']:.1f} us/frame at 1024 envs (goal <= 60); "
            f"projected on {PROJECTED_CORES} cores: {r['projected_frames_per_s_64_cores']:.0f} frames/s")
