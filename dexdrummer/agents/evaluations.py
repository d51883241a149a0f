"""A training run's evaluations: ``eval/step_N.json`` and the run's best policy, ``checkpoints/best.pt``.

Each evaluation plays, with the policy's deterministic action (the mean):

- the deterministic episode (no randomisation, contact on): the F1 that picks ``best.pt``;
- ``agent.eval_episodes`` randomised episodes: stick friction and servo gains drawn as the run's
  ``randomization`` draws them in training (``randomization=paper``'s half-widths when the run
  trains without), once per episode, episode ``i`` from seed ``agent.eval_seed + i``. No
  observation noise: the spread is the physics', not the sensors'. Every evaluation of a run, and
  ``dexdrummer eval``, therefore plays the same draws;

and beside them the planner alone (the zero action) on the same episodes. The planner-only figures
do not depend on the policy: they are played once per run (per process) and repeated in every file.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np

# What the randomised episodes report, as mean, std, min and max.
SPREAD_METRICS = ("f1", "precision", "recall", "stick_hold_ratio", "stick_tip_trajectory_error_m")
# What the deterministic planner-only episode reports beside the policy's.
PLANNER_METRICS = ("f1", "precision", "recall", "stick_hold_ratio", "stick_tip_trajectory_error_m", "n_played",
                   "n_matched")


def eval_variation(cfg):
    """The randomised episodes' ``VariationConfig`` (drawn per episode) from a run's config."""
    from omegaconf import OmegaConf

    from dexdrummer.envs.config import VariationConfig

    randomization = OmegaConf.to_container(cfg.randomization, resolve=True) if cfg.get("randomization") else {}
    if not randomization.get("enabled"):
        from dexdrummer.config import compose

        randomization = OmegaConf.to_container(compose(["randomization=paper"]).randomization, resolve=True)
    return VariationConfig(stick_friction=float(randomization.get("stick_friction", 0.0)),
                           gain_scale=float(randomization.get("gain_scale", 0.0)), per="episode")


def make_randomised_eval_env(cfg, eval_task, reward: dict, agent, planner, seed: int = 0):
    """The evaluation stage with the friction and gain variations of ``eval_variation``."""
    from dexdrummer.agents.setup import make_eval_env

    return make_eval_env(replace(eval_task, variation=eval_variation(cfg)), reward, agent, planner, seed)


def spread(values) -> dict:
    """Mean, (population) std, min and max of a list of numbers."""
    a = np.asarray(values, dtype=float)
    return {"mean": float(a.mean()), "std": float(a.std()), "min": float(a.min()), "max": float(a.max())}


def randomised_episodes(env, actor, seeds) -> dict:
    """``actor``'s deterministic policy (None: the zero action) on ``env`` (``make_randomised_eval_env``)
    once per seed: the spread of ``SPREAD_METRICS`` and the per-episode F1 and hold ratio."""
    from dexdrummer.agents.evaluate import episode

    rows = []
    for seed in seeds:
        env.set_seed(int(seed))  # the episode's friction and gains are drawn at the reset from this seed
        rows.append(episode(env, actor)[0])
    task = env.base_env.task.cfg.variation
    return {"episodes": len(rows), "seeds": [int(s) for s in seeds],
            "variation": {"stick_friction": task.stick_friction, "gain_scale": task.gain_scale},
            **{k: spread([r[k] for r in rows]) for k in SPREAD_METRICS},
            "f1_per_episode": [r["f1"] for r in rows],
            "stick_hold_ratio_per_episode": [r["stick_hold_ratio"] for r in rows]}


class Evaluator:
    """The evaluations of one run: ``env`` (``make_eval_env``) and, with ``agent.eval_episodes``,
    ``randomised_env`` (``make_randomised_eval_env``); both normalise observations with the training
    statistics, loaded before each evaluation."""

    def __init__(self, env, randomised_env, agent):
        self.env, self.randomised_env, self.agent = env, randomised_env, agent
        self.seeds = [agent.eval_seed + i for i in range(agent.eval_episodes)]
        self._planner: dict | None = None

    def planner_only(self) -> dict:
        """The planner alone on the deterministic episode and on the randomised ones (played once)."""
        if self._planner is None:
            from dexdrummer.agents.evaluate import episode

            m = episode(self.env, None)[0]
            self._planner = {"planner_only_f1": m["f1"], "planner_only": {k: m[k] for k in PLANNER_METRICS}}
            if self.seeds:
                self._planner["planner_only_randomised"] = randomised_episodes(self.randomised_env, None, self.seeds)
        return self._planner

    def evaluate(self, actor, training_vecnorm_state: dict, video: Path | None = None, media=None) -> dict:
        """The metrics of ``actor`` with the normaliser at ``training_vecnorm_state``: the
        deterministic episode's at the top level, ``randomised`` (with ``agent.eval_episodes``) and
        the planner-only figures beside them. With a ``video`` path the deterministic episode is
        recorded there with its sound beside it (``.wav``), as ``media`` (``MediaSettings``) says;
        their figures join the metrics."""
        from dexdrummer.agents.evaluate import episode
        from dexdrummer.agents.setup import vecnorm_of
        from dexdrummer.performance import MediaSettings
        from dexdrummer.performance.outputs import write_media

        for env in (self.env, self.randomised_env):
            if env is not None:
                vecnorm_of(env).load_state_dict(training_vecnorm_state)
        media = media or MediaSettings()
        metrics, record, _ = episode(self.env, actor, video=media.recorder(Path(video)) if video is not None else None)
        if video is not None:
            metrics.update(write_media(self.env.base_env.task, record, media, Path(video).with_suffix(".wav")))
        metrics = {**metrics, **self.planner_only()}
        if self.seeds:
            metrics["randomised"] = randomised_episodes(self.randomised_env, actor, self.seeds)
            # in the order of the file: the policy's spread, then the planner's on the same episodes
            metrics["planner_only_randomised"] = metrics.pop("planner_only_randomised")
        return metrics

    def close(self) -> None:
        for env in (self.env, self.randomised_env):
            if env is not None and not env.is_closed:
                env.close()


def score(metrics: dict) -> tuple[float, float]:
    """What ranks evaluations for ``best.pt``: the deterministic F1, ties broken by the hold ratio."""
    return float(metrics["f1"]), float(metrics["stick_hold_ratio"])


def eval_scalars(metrics: dict) -> dict:
    """The evaluation's scalars for the loggers."""
    scalars = {f"eval/{k}": metrics[k] for k in ("f1", "precision", "recall", "stick_hold_ratio",
                                                 "stick_tip_trajectory_error_m", "arm_energy")}
    scalars["eval/planner_only_f1"] = metrics["planner_only_f1"]
    for name in ("randomised", "planner_only_randomised"):
        if name in metrics:
            for stat, value in metrics[name]["f1"].items():
                scalars[f"eval/{name}_f1_{stat}"] = value
    return scalars


def read_evaluations(out: Path) -> list[tuple[int, dict]]:
    """The run's ``eval/step_N.json`` in frame order."""
    return sorted((int(p.stem.split("_")[1]), json.loads(p.read_text())) for p in (out / "eval").glob("step_*.json"))
