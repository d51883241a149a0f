"""The Python API: what the ``dexdrummer`` subcommands do, as functions that return their results.

Each job takes the same ``key=value`` overrides as its subcommand (a list of strings, or a mapping
of keys to values) and has the same defaults, because the subcommands call these functions and
print what they return. Bad input raises a ``DexDrummerError`` (the CLI prints it as one line).

    import dexdrummer
    metrics = dexdrummer.play(["song=rock_easy", "video=false"])

``dexdrummer/__init__.py`` imports this module only when one of its names is first used, so that
``import dexdrummer`` stays cheap.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Union

from dexdrummer.config import ConfigError, compose, dotlist, split_own

Overrides = Union[Sequence[str], Mapping[str, Any]]

# A performance's video.* and audio.* (conf/config.yaml): eval takes them from the command line,
# everything else from the run's own config.
MEDIA_KEYS = ("video", "audio")
# Training randomises the stage as the paper does unless told otherwise; evaluation never does.
TRAIN_DEFAULTS = ("randomization=paper",)


def override_list(overrides: Overrides) -> list[str]:
    """``overrides`` as ``KEY=VALUE`` strings (a mapping's items written so)."""
    if isinstance(overrides, str):
        raise ConfigError(f"overrides are a list of KEY=VALUE strings, not one string ({overrides!r}): "
                          f"write [{overrides!r}]")
    if isinstance(overrides, Mapping):
        return [f"{key}={_value(value)}" for key, value in overrides.items()]
    items = list(overrides)
    bad = [o for o in items if not isinstance(o, str)]
    if bad:
        raise ConfigError(f"overrides are KEY=VALUE strings, not {bad[0]!r}")
    return items


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(_value(v) for v in value) + "]"
    return "null" if value is None else str(value)


def with_defaults(overrides: Sequence[str], defaults: Sequence[str]) -> list[str]:
    """``defaults`` (``KEY=VALUE`` strings) before ``overrides``, except those whose key the overrides set."""
    chosen = {o.split("=", 1)[0].lstrip("+~") for o in overrides}
    return [d for d in defaults if d.split("=", 1)[0] not in chosen] + list(overrides)


def load_song(name_or_path: str | Path, mapping: str | Path | None = None):
    """A built-in song at its written tempo (``dexdrummer songs`` lists them), or the drum score of a
    MIDI file read with ``mapping`` (``default``, ``two_drum`` or a mapping file): a ``Score``, as
    ``dexdrummer song-info`` reads it. The tasks play built-in songs slowed by ``tempo_scale``."""
    from dexdrummer.music.library import resolve_song

    return resolve_song(str(name_or_path), mapping)


def make_env(overrides: Overrides = (), *, seed: int = 0, transforms: bool = True):
    """The TorchRL environment of a task, as ``dexdrummer env-info`` builds it (``task=NAME``,
    ``song=``, ``task.KEY=VALUE`` ...): the stage with its observations concatenated into
    ``"observation"`` (``transforms=False``: the bare stage)."""
    from dexdrummer.envs.config import load_task_config

    task_cfg = load_task_config(override_list(overrides))  # a bad config is refused before the stage is imported
    from dexdrummer.envs.torchrl_env import make_env as make_task_env

    return make_task_env(task_cfg, seed=seed, transforms=transforms)


def play(overrides: Overrides = ()) -> dict:
    """``dexdrummer play``: the planner performs a song; returns the metrics (``metrics.json``'s,
    with ``out``, the run directory). ``policy=FILE_OR_RUN`` puts a trained policy on top, as
    ``evaluate`` does (``strict=true``: refused when it was trained on another plan)."""
    from dexdrummer.play_song import play as play_config

    own, rest = split_own(override_list(overrides), ("policy", "strict"))
    if own.get("policy"):
        # A trained policy on top of the planner: what ``eval`` plays, with play's command line
        # (``out=``, the media keys, ``song=`` and the rest; ``progress`` is play's own).
        strict = [f"strict={own['strict']}"] if "strict" in own else []
        return evaluate_checkpoint(own["policy"], [o for o in rest if not o.startswith("progress=")] + strict)
    if "strict" in own and strict_flag(own["strict"]):
        raise ConfigError("strict checks a trained policy's fingerprint: it needs policy=FILE_OR_RUN")
    return play_config(compose(rest))


def evaluate(overrides: Overrides = ()) -> dict:
    """``dexdrummer eval``: a trained policy (``checkpoint=RUN_DIR``, a checkpoint or a policy file)
    performs its song, or ``song=``; returns the metrics, with ``out`` (``strict=true``: refused
    when it was trained on another plan, ``agents.fingerprint``)."""
    own, rest = split_own(override_list(overrides), ("checkpoint",))
    return evaluate_checkpoint(own.get("checkpoint"), rest)


def evaluate_checkpoint(checkpoint: str | None, overrides: Sequence[str]) -> dict:
    """The checkpoint's policy on its run's config, ``overrides`` on top: ``out=`` and the media
    keys are this evaluation's, anything else changes the run's config (``song=``, ``segment.*``);
    ``strict=true`` refuses a policy trained on another plan (``agents.fingerprint``)."""
    from omegaconf import OmegaConf

    from dexdrummer.agents.checkpoint import existing_checkpoint
    from dexdrummer.performance import media_settings

    own, rest = split_own(overrides, ("out", "strict"))
    media = [o for o in rest if o.split("=", 1)[0].lstrip("+").split(".", 1)[0] in MEDIA_KEYS]
    composed = compose(media)
    cfg = OmegaConf.create({"checkpoint": checkpoint, "out": own.get("out"), "video": composed.video,
                            "audio": composed.audio, "strict": strict_flag(own.get("strict", "false"))})
    run_overrides = dotlist([o for o in rest if o not in media])
    # What can be checked without the checkpoint's contents is, before torch is imported.
    if not checkpoint:
        raise ConfigError("eval needs checkpoint=PATH (a run directory, a checkpoint or a policy file)")
    media_settings(cfg)
    existing_checkpoint(checkpoint, prefer="best")
    from dexdrummer.agents.evaluate import run_eval

    return run_eval(cfg, run_overrides)


def strict_flag(value: str) -> bool:
    """``strict=``'s value: true or false."""
    if value.lower() not in ("true", "false"):
        raise ConfigError(f"strict= is true or false, not {value!r}")
    return value.lower() == "true"


def train(overrides: Overrides = ()) -> dict:
    """``dexdrummer train``: PPO on a task (``preset=smoke|cpu|paper``, ``control=``, ``resume=DIR``
    ...); returns the final evaluation's metrics (empty when it made none) with ``out``, the run
    directory. An interruption (Ctrl-C, a signal) raises ``TrainingInterrupted`` once the run has
    saved where it stands."""
    metrics, out = train_run(override_list(overrides))
    return {**metrics, "out": str(out)}


def train_run(overrides: Sequence[str]) -> tuple[dict, Path]:
    """The training run of ``overrides``: (its final metrics, its directory)."""
    from omegaconf import OmegaConf

    from dexdrummer.agents.checkpoint import load_checkpoint
    from dexdrummer.agents.runs import resumed_config, run_of
    from dexdrummer.performance import run_path

    cfg = compose(with_defaults(overrides, TRAIN_DEFAULTS))
    if not cfg.get("resume"):
        check_job_config(cfg)  # a resumed run is checked on its own config, which needs the checkpoint
    if cfg.get("resume"):
        # A resumed run continues in its own directory, with its own config.
        run_cfg = OmegaConf.create(load_checkpoint(cfg.resume)["config"])
        out = Path(cfg.out) if cfg.get("out") else run_of(cfg.resume)
        cfg = resumed_config(run_cfg, list(overrides), cfg)
        cfg.out = str(out)
    else:
        out = run_path(cfg.get("out"), "train")  # created once the run is known to start
    from dexdrummer.agents.ppo import train as train_config

    return train_config(cfg, out), out


def check_job_config(cfg) -> None:
    """What a job's composed config can be refused for before torch and the simulator are imported
    (a refusal then takes a second, not the several the imports take): the agent's settings, the
    task's, the planner's, the media's, and the song the task plays. The job checks them again
    where it uses them."""
    from dexdrummer.agents.setup import agent_config
    from dexdrummer.envs.config import task_config_from
    from dexdrummer.envs.episode_score import build_score
    from dexdrummer.envs.nominal import check_finger_score
    from dexdrummer.kit import load_kit_layout
    from dexdrummer.performance import media_settings
    from dexdrummer.planning.actions import planner_settings

    if cfg.get("agent") is not None:
        agent_config(cfg)
    task_cfg = task_config_from(cfg)
    planner_settings(cfg)
    media_settings(cfg)
    score, _ = build_score(task_cfg, load_kit_layout(task_cfg.kit).piece_names)
    check_finger_score(task_cfg, score)
