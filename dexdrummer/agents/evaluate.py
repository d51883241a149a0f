"""Evaluation of a policy: one deterministic episode, scored as ``dexdrummer play`` scores one.

``dexdrummer eval checkpoint=PATH [song=...]`` (a run directory: its best evaluation's
``checkpoints/best.pt``) writes what ``play`` writes, through the same ``dexdrummer.performance``
(``metrics.json``, ``played.mid``, ``timeline.png``, ``played.wav``, ``video.mp4``, ``config.yaml``),
so trained and planner-only performances compare file for file.
"""

from __future__ import annotations

import time
from pathlib import Path

import torch


def policy_actor(actor):
    """``perform``'s action function for a policy (its mode: tanh of the Gaussian's mean)."""
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    def act(td, k: int):
        with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
            return actor(td)

    return act


def zero_actor(action_dim: int):
    """The zero action: with residual control, the planner alone with the grasp held."""

    def act(td, k: int):
        td["action"] = torch.zeros(action_dim)
        return td

    return act


def episode(env, actor, video=None):
    """One episode of ``actor``'s deterministic policy on ``env``, with ``video`` (a
    ``VideoRecorder``) recording it: (metrics, record, match). ``actor`` None: the zero action
    (the planner alone, the grasp held)."""
    from dexdrummer.performance import perform, performance_metrics

    act = zero_actor(env.action_spec.shape[-1]) if actor is None else policy_actor(actor)
    record = perform(env, act, video=video, progress=False)
    metrics, match = performance_metrics(env.base_env.task, record)
    return metrics, record, match


def checked_run_overrides(run_cfg, overrides_cfg):
    """The command line's changes to a run's config, refused where they name a key the run does
    not have (a misspelling would otherwise evaluate the run unchanged) or swap its task group
    (``task=NAME`` would put a name where the task's values are; its own name is a no-op)."""
    from dexdrummer.config import ConfigError, unknown_keys

    task = overrides_cfg.get("task")
    if task is not None and not hasattr(task, "keys"):
        trained_on = run_cfg.task.get("name")
        if str(task) != trained_on:
            raise ConfigError(f"the checkpoint was trained on task {trained_on}, not {task}: a policy runs "
                              "on its own task (task.KEY=VALUE changes the task's values)")
        overrides_cfg = overrides_cfg.copy()
        del overrides_cfg["task"]
    unknown = unknown_keys(run_cfg, overrides_cfg)
    if unknown:
        raise ConfigError(f"unknown key{'s' if len(unknown) > 1 else ''} {', '.join(unknown)} (not in the run's "
                          "config.yaml)")
    return overrides_cfg


def policy_on_stage(state: dict, overrides_cfg=None):
    """A checkpoint's policy on its run's deterministic evaluation stage (``overrides_cfg`` on top of
    the run's config): (the run's config, the env, the actor with its weights and normaliser loaded)."""
    from omegaconf import OmegaConf

    from dexdrummer.agents.setup import (agent_config, make_eval_env, make_policy, planner_for, reward_config,
                                         task_configs, vecnorm_of)
    from dexdrummer.config import ConfigError

    # The run's own config, with what this command line changes on top (song, segment, ...).
    run_cfg = OmegaConf.create(state["config"])
    overrides_cfg = checked_run_overrides(run_cfg, overrides_cfg or OmegaConf.create({}))
    run_cfg = OmegaConf.merge(run_cfg, overrides_cfg)
    agent = agent_config(run_cfg)
    _, eval_task, _ = task_configs(run_cfg)
    env = make_eval_env(eval_task, reward_config(run_cfg, agent), agent, planner_for(run_cfg, agent, eval_task),
                        int(run_cfg.get("seed", 0)))
    actor = make_policy(agent, eval_task, env.observation_spec["observation"].shape[-1], env.action_spec.shape[-1])
    try:
        actor.load_state_dict(state["actor"])
    except RuntimeError as exc:
        env.close()
        raise ConfigError(f"the checkpoint's policy does not fit this task ({str(exc).splitlines()[0]})") from None
    vecnorm_of(env).load_state_dict(state["vecnorm"])
    return run_cfg, env, actor


def run_eval(cfg, overrides_cfg=None) -> dict:
    """``dexdrummer eval``: the checkpoint's policy on its task (or the overridden song). A run
    directory gives its ``checkpoints/best.pt`` (``last.pt`` if it has none); a file is played as it
    is: a checkpoint (``RUN/checkpoints/last.pt``) or a policy file (``export-policy format=checkpoint``).
    A policy whose fingerprint (``agents.fingerprint``) is not today's for the run's config is played
    with one warning, or refused with ``cfg.strict``."""
    from omegaconf import OmegaConf

    from dexdrummer.agents.checkpoint import checkpoint_file, load_checkpoint
    from dexdrummer.agents.fingerprint import FingerprintMismatch, fingerprint
    from dexdrummer.agents.fingerprint import check as check_fingerprint
    from dexdrummer.config import ConfigError
    from dexdrummer.performance import media_settings, run_dir, write_performance

    if not cfg.get("checkpoint"):
        raise ConfigError("eval needs checkpoint=PATH (a run directory, a checkpoint or a policy file)")
    media = media_settings(cfg)
    # A run directory: its best evaluation's policy (checkpoints/best.pt), as the run reports it.
    path = checkpoint_file(cfg.checkpoint, prefer="best")
    state = load_checkpoint(path)
    t0 = time.perf_counter()
    run_cfg, env, actor = policy_on_stage(state, overrides_cfg)
    # The plan the policy corrects must be the one it was trained on: one warning, or refused with strict.
    try:
        diff = check_fingerprint(state, fingerprint(run_cfg, env), str(cfg.checkpoint),
                                 strict=bool(cfg.get("strict")))
    except FingerprintMismatch:
        env.close()
        raise
    if media.video.enabled:
        media.video.check(env.base_env.task, env.base_env.physics)  # a bad camera fails before anything is written
    out = run_dir(cfg.get("out"), "eval")
    (out / "config.yaml").write_text(OmegaConf.to_yaml(run_cfg, resolve=True))
    metrics, record, match = episode(env, actor, video=media.recorder(Path(out) / "video.mp4"))
    metrics.update({"checkpoint": str(path), "frames": int(state["frames"]), "fingerprint_differs": sorted(diff),
                    "wall_s": time.perf_counter() - t0})
    write_performance(Path(out), env.base_env.task, record, metrics, match, media)
    env.close()
    metrics["out"] = str(out)
    return metrics
