"""The stage's configuration: what ``conf/task/*.yaml`` holds, as a typed object."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

from dexdrummer.config import ConfigError, typed
from dexdrummer.envs.models.hands import DEFAULT_HAND, check_hand_name
from dexdrummer.envs.models.hands import hand_model as model_of_hand
from dexdrummer.planning.actions import STROKES
from dexdrummer.planning.hands import HandCosts
from dexdrummer.planning.primitives import PrimitiveParams


# The stage's cameras: its fixed views, then a close-up of each hand (``panda_right/hand_right/closeup``).
VIEWS = ("drummer", "front", "overhead", "side", "behind")
HAND_SIDES = ("right", "left")  # as envs.stage_binding.HAND_NAMES


def camera_names(n_hands: int) -> list[str]:
    """The cameras of a stage with ``n_hands`` arms (``SongTask.camera_names``), known before it is built."""
    return [*VIEWS, *(f"panda_{s}/hand_{s}/closeup" for s in HAND_SIDES[:n_hands])]


@dataclass(frozen=True)
class VariationConfig:
    """Half-widths of per-episode uniform variations (0 turns one off)."""

    stick_friction: float = 0.0  # added to the friction coefficient
    gain_scale: float = 0.0  # relative, on every servo's gains
    per: str = "episode"  # "episode": drawn at every reset; "env": drawn once and kept (the paper)

    def __post_init__(self) -> None:
        if self.per not in ("episode", "env"):
            raise ConfigError(f"task.variation.per must be 'episode' or 'env', not {self.per!r}")
        if self.stick_friction < 0 or not 0 <= self.gain_scale < 1:
            raise ConfigError("task.variation: stick_friction must be >= 0 and gain_scale in [0, 1)")


@dataclass(frozen=True)
class TaskConfig:
    name: str = "bimanual_song"
    n_hands: int = 2
    kit: str = "full"
    song: str = "rock_easy"
    tempo_factor: float = 3.0
    repeat: int = 1  # the song played this many times over (Score.repeat), before the segment is cut
    segment_start_s: float = 0.0
    segment_duration_s: float | None = None
    mapping: str = "default"
    flam_window_s: float = 0.03
    lead_in_s: float = 0.5  # silence before the first beat, so the first hit can be reached
    tail_s: float = 0.5  # time after the segment for the last strokes to land
    lookahead: int = 5
    control_timestep: float = 0.05
    pd_hz: float = 100.0
    pd_interpolate: bool = True
    physics_timestep: float = 0.001
    hit_window_s: float = 0.05
    strike_press: float = 0.03  # the plan drives the bead this far below a drum head at a strike ...
    cymbal_strike_press: float | None = 0.025  # ... and below a cymbal (None: strike_press)
    piece_strike_press: Mapping[str, float] = field(default_factory=dict)  # per piece, over both
    debounce_s: float = 0.03
    hand: str = DEFAULT_HAND  # envs/models/hands.py: HANDS
    # conf/grasps/ (five_finger is the default hand's default grip, HandModel.default_grip)
    grasp: str = "five_finger"
    grasp_mode: str = "reactive"  # or "fixed": finger targets frozen at the settled grasp
    stroke: str = "arm"  # conf/planner: stroke; "fingers" holds the grip with its finger_stroke servo settings
    stick_friction: float = 1.0
    terminate_on_drop: bool = True
    drop_radius: float = 0.05  # the stick counts as dropped beyond this from its settled place
    pedestal_height: float = 0.6
    arm_spacing: float = 0.44
    variation: VariationConfig = field(default_factory=VariationConfig)
    primitives: PrimitiveParams = field(default_factory=PrimitiveParams)  # conf/planner: primitives
    hands: HandCosts = field(default_factory=HandCosts)  # conf/planner: hands

    def __post_init__(self) -> None:
        check_hand_name(self.hand)  # one line of its own, before the rest: an unknown hand builds nothing
        problems = []
        if self.n_hands not in (1, 2):
            problems.append(f"n_hands must be 1 or 2, not {self.n_hands}")
        if self.grasp_mode not in ("reactive", "fixed"):
            problems.append(f"grasp_mode must be 'reactive' or 'fixed', not {self.grasp_mode!r}")
        if self.stroke not in STROKES:
            problems.append(f"planner.stroke must be one of {STROKES}, not {self.stroke!r}")
        if self.lookahead < 1:
            problems.append(f"lookahead must be >= 1, not {self.lookahead}")
        if not self.tempo_factor > 0:
            problems.append(f"tempo_factor must be positive, not {self.tempo_factor}")
        if isinstance(self.repeat, bool) or not isinstance(self.repeat, int) or self.repeat < 1:
            problems.append(f"repeat must be a positive whole number of passes, not {self.repeat!r}")
        if self.physics_timestep <= 0 or self.control_timestep < self.physics_timestep:
            problems.append("control_timestep must be at least physics_timestep, both positive")
        else:
            ratio = self.control_timestep / self.physics_timestep
            if abs(ratio - round(ratio)) > 1e-6:
                problems.append("control_timestep must be a whole number of physics steps")
            pd_steps = 1.0 / (self.pd_hz * self.physics_timestep)
            if abs(pd_steps - round(pd_steps)) > 1e-6 or round(ratio) % round(pd_steps):
                problems.append("a PD update must be a whole number of physics steps within a control step")
        from dexdrummer.kit import PIECES

        unknown_pieces = sorted(set(self.piece_strike_press) - set(PIECES))
        if unknown_pieces:
            problems.append(f"piece_strike_press: unknown pieces {unknown_pieces} (pieces: {', '.join(PIECES)})")
        if not 0.0 <= self.primitives.strike_lead_s <= self.control_timestep:
            # More than a control step would move strikes onto other notes' steps, not their own.
            problems.append(f"planner.primitives.strike_lead_s must be within [0, control_timestep "
                            f"{self.control_timestep:g}] s, not {self.primitives.strike_lead_s:g}")
        if problems:
            raise ConfigError("task: " + "; ".join(problems))

    @property
    def hand_model(self):
        """The ``HandModel`` (``dexdrummer.description.hand``) of the task's hand."""
        return model_of_hand(self.hand)

    @property
    def n_substeps(self) -> int:
        return int(round(self.control_timestep / self.physics_timestep))

    @property
    def pd_substeps(self) -> int:
        return int(round(1.0 / (self.pd_hz * self.physics_timestep)))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "TaskConfig":
        data = dict(data)
        # null in the task files that have no table: hydra then takes a whole one from the command
        # line (task.piece_strike_press={snare:0.03}), where it refuses keys new to an empty one.
        if data.get("piece_strike_press", {}) is None:
            data["piece_strike_press"] = {}
        if isinstance(data.get("primitives"), Mapping):
            # The primitives come from conf/planner, so their errors name planner.primitives.
            data["primitives"] = typed(PrimitiveParams, data["primitives"], "planner.primitives")
        if isinstance(data.get("hands"), Mapping):
            data["hands"] = typed(HandCosts, data["hands"], "planner.hands")
        return typed(cls, data, "task")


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
    shortcuts = {"song": "song", "tempo_factor": "tempo_scale", "repeat": "repeat", "mapping": "mapping",
                 "n_hands": "hands", "grasp_mode": "grasp", "segment_start_s": "segment.start_s",
                 "segment_duration_s": "segment.duration_s"}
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
