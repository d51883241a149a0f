"""How fast training runs on this machine, against collection alone.

The limit is the collector itself: PPO cannot produce frames faster than the
environments step, so ``training_over_collection`` (frames per second with the
learner's updates, over frames per second of collection alone, same envs and
policy) says what the learner costs. Goal: >= 0.8. Runs the ``cpu`` preset (two
environments in worker processes, the paper's 3 x 512 networks) on the exercise.
"""

from __future__ import annotations

import time

DEFAULTS = ["preset=cpu", "task=unimanual_exercise", "song=exercise_120", "randomization=paper",
            "agent.frames_per_batch=1024", "agent.minibatch_size=256"]
BATCHES = 3


def run(overrides: list[str]) -> dict:
    import torch
    from torchrl.collectors import Collector

    from dexdrummer.agents.models import make_actor, make_critic
    from dexdrummer.agents.ppo import PPOLearner
    from dexdrummer.agents.setup import agent_config, make_training_env, reward_config, task_configs
    from dexdrummer.config import compose
    from dexdrummer.play import arm_costs

    torch.manual_seed(0)
    cfg = compose([*DEFAULTS, *overrides])
    agent = agent_config(cfg)
    train_task, _, noise = task_configs(cfg)
    env = make_training_env(train_task, reward_config(cfg, agent), agent, arm_costs(cfg), noise, 0)
    obs_dim, act_dim = env.observation_spec["observation"].shape[-1], env.action_spec.shape[-1]
    actor, critic = make_actor(obs_dim, act_dim, agent.cells), make_critic(obs_dim, agent.cells)
    learner = PPOLearner(actor, critic, agent)
    collector = Collector(env, actor, frames_per_batch=agent.frames_per_batch,
                          total_frames=agent.frames_per_batch * (2 * BATCHES + 1), auto_register_policy_transforms=False)
    batches = iter(collector)
    next(batches)  # warm-up: worker start, first episode
    t0 = time.perf_counter()
    for _ in range(BATCHES):
        next(batches)
    collect_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    learn_s = 0.0
    for _ in range(BATCHES):
        batch = next(batches)
        t1 = time.perf_counter()
        learner.learn(batch)
        collector.update_policy_weights_()
        learn_s += time.perf_counter() - t1
    train_s = time.perf_counter() - t0
    collector.shutdown()
    frames = BATCHES * agent.frames_per_batch
    collect_fps, train_fps = frames / collect_s, frames / train_s
    return {"task": train_task.name, "num_envs": agent.num_envs, "frames_per_batch": agent.frames_per_batch,
            "epochs": agent.epochs, "cells": list(agent.cells), "collect_frames_per_s": collect_fps,
            "train_frames_per_s": train_fps, "training_over_collection": train_fps / collect_fps,
            "learner_share": learn_s / train_s}


def describe(r: dict) -> str:
    return (f"{r['task']}, {r['num_envs']} envs, batches of {r['frames_per_batch']} frames, {r['epochs']} epochs, "
            f"MLP {r['cells']}: training {r['train_frames_per_s']:.0f} frames/s, collection alone "
            f"{r['collect_frames_per_s']:.0f} frames/s: training_over_collection {r['training_over_collection']:.2f} "
            f"(goal >= 0.8; the learner takes {r['learner_share']:.0%} of training time)")
