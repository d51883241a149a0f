"""The seven stick-played pieces of the kit and the MIDI note mapping onto them.

The robot drums with two sticks and no feet, so the kit has seven pieces (the
paper's "7 discrete" drum observation). Notes for the feet are dropped and
counted, so that a loader can say what it left out; see
``shared/reference/midi_drums.md`` for the source of the default mapping.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Mapping

from dexdrummer.errors import DexDrummerError
from dexdrummer.paths import conf_path

PIECES: tuple[str, ...] = ("snare", "tom_high", "tom_mid", "tom_floor", "hihat", "crash", "ride")
"""The seven pieces, in the order of every one-hot and per-piece array."""

PIECE_INDEX: Mapping[str, int] = MappingProxyType({p: i for i, p in enumerate(PIECES)})

DROPPED_CATEGORIES: tuple[str, ...] = ("kick", "hihat_pedal", "unmapped")
"""How notes that map to no piece are counted: the feet, and everything else."""

CYMBALS: frozenset[str] = frozenset({"hihat", "crash", "ride"})
TOMS: frozenset[str] = frozenset({"tom_high", "tom_mid", "tom_floor"})

# General MIDI plus the Roland TD-11 extras (22, 26 hi-hat edge; 58 floor-tom rim).
_DEFAULT_NOTES: dict[str, tuple[int, ...]] = {
    "snare": (37, 38, 39, 40),
    "tom_high": (48, 50),
    "tom_mid": (45, 47),
    "tom_floor": (41, 43, 58),
    "hihat": (22, 26, 42, 46),
    "crash": (49, 52, 55, 57),
    "ride": (51, 53, 59),
}
_DEFAULT_DROPPED: dict[str, tuple[int, ...]] = {"kick": (35, 36), "hihat_pedal": (44,)}

TWO_DRUM_REMAP: Mapping[str, str] = MappingProxyType(
    {"hihat": "hihat", "crash": "hihat", "ride": "hihat", "snare": "snare",
     "tom_high": "snare", "tom_mid": "snare", "tom_floor": "snare"}
)
"""The paper's real-world two-drum setup: cymbals to the hi-hat, toms to the snare."""


class MappingError(DexDrummerError):
    """A note-mapping file or name that cannot be used."""


@dataclass(frozen=True)
class NoteMapping:
    """Maps MIDI drum notes onto the kit's pieces.

    Attributes:
        name: what the mapping is called (``default``, ``two_drum`` or a file stem).
        notes: MIDI note number to piece name, for the notes that are played.
        dropped: MIDI note number to drop category (``kick``, ``hihat_pedal``);
            every note in neither table counts as ``unmapped``.
    """

    name: str
    notes: Mapping[int, str]
    dropped: Mapping[int, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for note, piece in self.notes.items():
            if piece not in PIECE_INDEX:
                raise MappingError(f"mapping {self.name!r}: note {note} maps to unknown piece {piece!r}")
            if not 0 <= note <= 127:
                raise MappingError(f"mapping {self.name!r}: note {note} is outside 0..127")
        for note, category in self.dropped.items():
            if category not in DROPPED_CATEGORIES:
                raise MappingError(f"mapping {self.name!r}: unknown drop category {category!r}")
            if note in self.notes:
                raise MappingError(f"mapping {self.name!r}: note {note} is both played and dropped")
        object.__setattr__(self, "notes", MappingProxyType(dict(self.notes)))
        object.__setattr__(self, "dropped", MappingProxyType(dict(self.dropped)))

    def piece(self, note: int) -> str | None:
        """The piece a note plays, or None when the note is dropped."""
        return self.notes.get(note)

    def drop_category(self, note: int) -> str:
        """Why a note plays no piece: ``kick``, ``hihat_pedal`` or ``unmapped``."""
        return self.dropped.get(note, "unmapped")

    def note_for(self, piece: str) -> int:
        """The note written to MIDI for a piece: the General MIDI one where there is one."""
        preferred = {"snare": 38, "tom_high": 50, "tom_mid": 47, "tom_floor": 43,
                     "hihat": 42, "crash": 49, "ride": 51}
        note = preferred.get(piece)
        if note is not None and self.notes.get(note) == piece:
            return note
        for n, p in sorted(self.notes.items()):
            if p == piece:
                return n
        if note is None:
            raise MappingError(f"unknown piece {piece!r}")
        return note

    def remapped(self, remap: Mapping[str, str], name: str) -> "NoteMapping":
        """This mapping with each played piece replaced by ``remap[piece]``."""
        return NoteMapping(name, {n: remap.get(p, p) for n, p in self.notes.items()}, self.dropped)


def _build(name: str, notes: Mapping[str, tuple[int, ...] | list[int]],
           dropped: Mapping[str, tuple[int, ...] | list[int]]) -> NoteMapping:
    note_to_piece: dict[int, str] = {}
    for piece, numbers in notes.items():
        for n in numbers:
            if n in note_to_piece:
                raise MappingError(f"mapping {name!r}: note {n} is listed for two pieces")
            note_to_piece[int(n)] = piece
    note_to_drop = {int(n): cat for cat, numbers in dropped.items() for n in numbers}
    return NoteMapping(name, note_to_piece, note_to_drop)


DEFAULT_MAPPING: NoteMapping = _build("default", _DEFAULT_NOTES, _DEFAULT_DROPPED)
TWO_DRUM_MAPPING: NoteMapping = DEFAULT_MAPPING.remapped(TWO_DRUM_REMAP, "two_drum")
NAMED_MAPPINGS: Mapping[str, NoteMapping] = MappingProxyType(
    {"default": DEFAULT_MAPPING, "two_drum": TWO_DRUM_MAPPING}
)


def load_mapping(path: str | Path) -> NoteMapping:
    """Reads a user mapping from YAML or JSON.

    The file holds ``pieces`` (piece name to a list of notes) and optionally
    ``dropped`` (``kick`` / ``hihat_pedal`` to a list of notes); see
    ``conf/mappings/default.yaml``.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise MappingError(f"{path}: cannot read mapping file ({exc.strerror or exc})") from None
    try:
        if path.suffix == ".json":
            data = json.loads(text)
        else:
            import yaml  # PyYAML ships with hydra's omegaconf

            data = yaml.safe_load(text)
    except Exception as exc:  # noqa: BLE001 - any parse failure is the user's file
        raise MappingError(f"{path}: not a valid mapping file ({type(exc).__name__})") from None
    if not isinstance(data, dict) or not isinstance(data.get("pieces"), dict):
        raise MappingError(f"{path}: a mapping file needs a 'pieces' table")
    try:
        return _build(path.stem, data["pieces"], data.get("dropped") or {})
    except (TypeError, ValueError) as exc:
        raise MappingError(f"{path}: bad note list ({exc})") from None


def get_mapping(name_or_path: str | Path | NoteMapping | None = None) -> NoteMapping:
    """A named mapping (``default``, ``two_drum``), a mapping file, or the default."""
    if name_or_path is None:
        return DEFAULT_MAPPING
    if isinstance(name_or_path, NoteMapping):
        return name_or_path
    key = str(name_or_path)
    if key in NAMED_MAPPINGS:
        return NAMED_MAPPINGS[key]
    if Path(key).suffix in (".yaml", ".yml", ".json"):
        return load_mapping(key)
    raise MappingError(f"unknown mapping {key!r} (named: {', '.join(NAMED_MAPPINGS)}; or a .yaml/.json file)")


# Kit layouts ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class PieceLayout:
    """Where a piece stands and how big it is (world frame, metres).

    Attributes:
        position: centre of the playing surface.
        normal: unit normal of the playing surface (tilted toward the robot).
        strike_point: where a stick should land, on the surface.
    """

    piece: str
    kind: str  # "drum" or "cymbal"
    position: tuple[float, float, float]
    radius: float
    depth: float
    tilt_deg: float
    normal: tuple[float, float, float]
    strike_point: tuple[float, float, float]


@dataclass(frozen=True)
class KitLayout:
    name: str
    pieces: Mapping[str, PieceLayout]

    @property
    def piece_names(self) -> tuple[str, ...]:
        """The pieces present, in the kit's canonical order."""
        return tuple(p for p in PIECES if p in self.pieces)


def _tilted_normal(position, tilt_deg: float) -> tuple[float, float, float]:
    import math

    toward = [-position[0], -position[1]]
    norm = math.hypot(*toward) or 1.0
    t = math.radians(tilt_deg)
    return (math.sin(t) * toward[0] / norm, math.sin(t) * toward[1] / norm, math.cos(t))


def load_kit_layout(name_or_path: str | Path) -> KitLayout:
    """A kit layout from ``conf/kit/<name>.yaml`` or a YAML file."""
    import yaml

    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        path = conf_path("kit", f"{name_or_path}.yaml")
    try:
        data = yaml.safe_load(path.read_text())
    except OSError:
        raise MappingError(f"unknown kit layout {str(name_or_path)!r} (no {path})") from None
    strike = float(data.get("strike", 0.3))
    pieces = {}
    for piece, spec in (data.get("pieces") or {}).items():
        if piece not in PIECE_INDEX:
            raise MappingError(f"{path}: unknown piece {piece!r}")
        pos = tuple(float(v) for v in spec["position"])
        kind = spec.get("kind", "drum")
        if kind not in ("drum", "cymbal"):
            raise MappingError(f"{path}: {piece} has unknown kind {kind!r}")
        radius = float(spec["radius"])
        tilt = float(spec.get("tilt_deg", 0.0))
        normal = _tilted_normal(pos, tilt)
        # The strike point lies toward the robot from the centre, in the tilted surface.
        import numpy as np

        n = np.asarray(normal)
        toward = -np.asarray([pos[0], pos[1], 0.0])
        toward = toward - (toward @ n) * n
        toward /= np.linalg.norm(toward) or 1.0
        sp = np.asarray(pos) + strike * radius * toward
        pieces[piece] = PieceLayout(piece, kind, pos, radius, float(spec.get("depth", 0.01)), tilt, normal,
                                    tuple(float(v) for v in sp))
    if not pieces:
        raise MappingError(f"{path}: a kit needs at least one piece")
    return KitLayout(str(data.get("name", path.stem)), MappingProxyType(pieces))
