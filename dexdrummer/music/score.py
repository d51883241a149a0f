"""Drum scores as frozen dataclasses, with transforms that return new scores.

Times are seconds of performance. A ``Score`` is immutable: ``stretch``,
``segment``, ``repeat``, ``remap``, ``quantise`` and ``merge_flams`` each return a new one,
so a song can be slowed, cut and remapped without touching the original.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field, replace
from typing import Iterable, Mapping

import numpy as np

from dexdrummer.errors import DexDrummerError
from dexdrummer.kit import PIECE_INDEX, PIECES


# A length this close to a whole number of bars is that number: a file that ends on a bar line
# (to float rounding of its ticks) does not get an empty bar added when it repeats.
BAR_ROUNDING = 1e-6


class ScoreError(DexDrummerError):
    """An impossible transform or an inconsistent score."""


@dataclass(frozen=True, order=True)
class Hit:
    """One stroke: when, on which piece, how hard (MIDI velocity 1..127)."""

    time_s: float
    piece: str
    velocity: int = 100

    def __post_init__(self) -> None:
        if self.piece not in PIECE_INDEX:
            raise ScoreError(f"unknown piece {self.piece!r} (pieces: {', '.join(PIECES)})")
        if not 1 <= self.velocity <= 127:
            raise ScoreError(f"velocity {self.velocity} is outside 1..127")
        if not math.isfinite(self.time_s) or self.time_s < 0:
            raise ScoreError(f"hit time {self.time_s} must be finite and >= 0")


@dataclass(frozen=True)
class Score:
    """A drum part: hits in time order on the seven pieces.

    Attributes:
        hits: the hits, sorted by time (then piece).
        name: the song's name or file stem.
        tempo_bpm: the tempo at the start, in beats per minute of this score's time base
            (``stretch`` divides it by the factor).
        end_s: when the performance ends (at least the last hit's time).
        beats_per_bar: the bar's length in beats of ``tempo_bpm`` (a MIDI file's time signature,
            a built-in song's grid); what ``repeat`` rounds the song's length up to.
    """

    hits: tuple[Hit, ...] = ()
    name: str = ""
    tempo_bpm: float = 120.0
    end_s: float = field(default=-1.0)
    beats_per_bar: float = 4.0

    def __post_init__(self) -> None:
        hits = tuple(sorted(self.hits, key=lambda h: (h.time_s, PIECE_INDEX[h.piece])))
        object.__setattr__(self, "hits", hits)
        last = hits[-1].time_s if hits else 0.0
        if self.end_s < 0:
            object.__setattr__(self, "end_s", last)
        elif self.end_s < last - 1e-9:
            raise ScoreError(f"end_s {self.end_s} precedes the last hit at {last}")
        if not self.tempo_bpm > 0:
            raise ScoreError(f"tempo {self.tempo_bpm} must be positive")
        if not (self.beats_per_bar > 0 and math.isfinite(self.beats_per_bar)):
            raise ScoreError(f"beats per bar {self.beats_per_bar} must be a positive number")

    # Views --------------------------------------------------------------------------------------

    def __len__(self) -> int:
        return len(self.hits)

    def __iter__(self):
        return iter(self.hits)

    @property
    def times(self) -> np.ndarray:
        """Hit times in seconds, float64 ``(n,)``."""
        return np.fromiter((h.time_s for h in self.hits), dtype=np.float64, count=len(self.hits))

    @property
    def piece_indices(self) -> np.ndarray:
        """Hit pieces as indices into ``PIECES``, int64 ``(n,)``."""
        return np.fromiter((PIECE_INDEX[h.piece] for h in self.hits), dtype=np.int64, count=len(self.hits))

    @property
    def velocities(self) -> np.ndarray:
        return np.fromiter((h.velocity for h in self.hits), dtype=np.int64, count=len(self.hits))

    @property
    def first_hit_s(self) -> float | None:
        return self.hits[0].time_s if self.hits else None

    @property
    def bar_s(self) -> float:
        """One bar's length in seconds, at the score's tempo."""
        return self.beats_per_bar * 60.0 / self.tempo_bpm

    def hits_per_piece(self) -> dict[str, int]:
        """Counts keyed by all seven pieces, zeros included."""
        counts = Counter(h.piece for h in self.hits)
        return {p: counts.get(p, 0) for p in PIECES}

    def on(self, piece: str) -> "Score":
        """Only the hits on one piece."""
        return replace(self, hits=tuple(h for h in self.hits if h.piece == piece))

    # Transforms ---------------------------------------------------------------------------------

    def stretch(self, factor: float) -> "Score":
        """Slows the score down by ``factor`` (3 plays it three times slower)."""
        if not (factor > 0 and math.isfinite(factor)):
            raise ScoreError(f"tempo factor {factor} must be a positive number")
        return Score(
            tuple(Hit(h.time_s * factor, h.piece, h.velocity) for h in self.hits),
            self.name, self.tempo_bpm / factor, self.end_s * factor, self.beats_per_bar,
        )

    def segment(self, start_s: float, duration_s: float | None = None) -> "Score":
        """The hits in ``[start_s, start_s + duration_s)``, shifted to start at 0."""
        if start_s < 0:
            raise ScoreError(f"segment start {start_s} must be >= 0")
        if start_s > 0 and start_s >= self.end_s:
            raise ScoreError(f"segment start {start_s:g} s is at or past the end of the song ({self.end_s:g} s)")
        if duration_s is None:
            duration_s = max(self.end_s - start_s, 0.0)
        if duration_s <= 0:
            raise ScoreError(f"segment duration {duration_s} must be positive")
        stop = start_s + duration_s
        # A segment that reaches the song's end keeps a hit at the end itself: a file whose last note
        # has no length ends exactly on it.
        to_end = stop >= self.end_s
        hits = tuple(Hit(h.time_s - start_s, h.piece, h.velocity)
                     for h in self.hits if start_s <= h.time_s and (h.time_s < stop or to_end))
        return Score(hits, self.name, self.tempo_bpm, duration_s, self.beats_per_bar)

    def repeat(self, times: int) -> "Score":
        """The score played ``times`` times over, each time whole bars after the last.

        The repeat period is the score's length (``end_s``) rounded up to a whole bar at its tempo
        and time signature, so a song that ends mid-bar keeps the bar's rest and the joins keep the
        groove; every hit keeps its piece and velocity. The result ends where the last pass ends.
        ``times=1`` is the score itself. (A MIDI file whose tempo changes has its bars measured at
        its first tempo.)"""
        if isinstance(times, bool) or not isinstance(times, (int, np.integer)) or times < 1:
            raise ScoreError(f"repeat must be a positive whole number of times, not {times!r}")
        if times == 1:
            return self
        period = self.repeat_period_s
        hits = tuple(Hit(h.time_s + k * period, h.piece, h.velocity) for k in range(int(times)) for h in self.hits)
        return Score(hits, self.name, self.tempo_bpm, (times - 1) * period + self.end_s, self.beats_per_bar)

    @property
    def repeat_period_s(self) -> float:
        """Where ``repeat`` starts each pass: ``end_s`` rounded up to a whole bar (at least one)."""
        bars = max(math.ceil(self.end_s / self.bar_s - BAR_ROUNDING), 1)
        return bars * self.bar_s

    def remap(self, mapping: Mapping[str, str]) -> "Score":
        """Replaces each piece by ``mapping[piece]`` (pieces not in it are kept)."""
        return replace(self, hits=tuple(Hit(h.time_s, mapping.get(h.piece, h.piece), h.velocity)
                                        for h in self.hits))

    def quantise(self, step_s: float) -> "Score":
        """Rounds hit times to the nearest multiple of ``step_s`` (e.g. the 0.05 s control step)."""
        if not step_s > 0:
            raise ScoreError(f"quantisation step {step_s} must be positive")
        hits = tuple(Hit(round(h.time_s / step_s) * step_s, h.piece, h.velocity) for h in self.hits)
        return Score(hits, self.name, self.tempo_bpm, max(self.end_s, hits[-1].time_s if hits else 0.0),
                     self.beats_per_bar)

    def merge_flams(self, window_s: float = 0.03) -> "Score":
        """Merges hits on the same piece closer than ``window_s`` to the previous kept one.

        A flam or a doubled trigger becomes one stroke at the first hit's time with
        the louder velocity; a robot stick cannot play two strokes that close.
        """
        if window_s < 0:
            raise ScoreError(f"flam window {window_s} must be >= 0")
        kept: list[Hit] = []
        last_on: dict[str, int] = {}
        for h in self.hits:
            i = last_on.get(h.piece)
            if i is not None and h.time_s - kept[i].time_s < window_s:
                if h.velocity > kept[i].velocity:
                    kept[i] = Hit(kept[i].time_s, h.piece, h.velocity)
                continue
            last_on[h.piece] = len(kept)
            kept.append(h)
        return replace(self, hits=tuple(kept))

    def with_name(self, name: str) -> "Score":
        return replace(self, name=name)

    @classmethod
    def from_arrays(cls, times: Iterable[float], pieces: Iterable[int | str],
                    velocities: Iterable[int] | None = None, **kwargs) -> "Score":
        """Builds a score from parallel arrays (pieces as names or indices)."""
        times = list(times)
        pieces = [PIECES[p] if not isinstance(p, str) else p for p in pieces]
        vels = [100] * len(times) if velocities is None else [int(v) for v in velocities]
        if not len(times) == len(pieces) == len(vels):
            raise ScoreError("times, pieces and velocities must have the same length")
        return cls(tuple(Hit(float(t), p, v) for t, p, v in zip(times, pieces, vels)), **kwargs)
