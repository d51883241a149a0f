"""The built-in song library, written as drum grids.

Each bar is a small table: one row per piece, one character per grid step.
``X`` is an accent (velocity 120), ``x`` a normal stroke (90), ``o`` a ghost
note (45), ``.`` a rest. A row's length sets the bar's subdivision (16 for
sixteenths, 12 for swung triplets), so a grid reads like a drum chart.

Songs are rendered at their written tempo; ``duration_s`` is the length of the
performance after the song's default tempo factor (3 for the genre tracks, as
in the paper; 1 for the finger exercise and the two-drum sequences, which are
already at robot speed).
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping, Sequence

from dexdrummer.errors import DexDrummerError
from dexdrummer.kit import PIECE_INDEX
from dexdrummer.music.score import Hit, Score

VELOCITY = MappingProxyType({"X": 120, "x": 90, "o": 45})
REST = frozenset(".-")
BEATS_PER_BAR = 4
GENRE_TEMPO_FACTOR = 3.0  # the paper slows every song three times


class UnknownSongError(DexDrummerError):
    """A song name that is neither built in nor a MIDI file."""


Bar = Mapping[str, str]


@dataclass(frozen=True)
class SongSpec:
    """A built-in song: its grid, tempo and the performance it stands for."""

    name: str
    genre: str
    difficulty: str  # "easy", "hard", "exercise" or "sequence"
    tempo_bpm: float
    bars: tuple[Bar, ...]
    duration_s: float  # performance seconds after ``tempo_factor``
    tempo_factor: float = GENRE_TEMPO_FACTOR
    description: str = ""
    beats_per_bar: int = BEATS_PER_BAR

    def render(self) -> Score:
        """The song at its written tempo, looped to fill ``duration_s / tempo_factor``."""
        length = self.duration_s / self.tempo_factor
        bar_s = self.beats_per_bar * 60.0 / self.tempo_bpm
        hits: list[Hit] = []
        start, i = 0.0, 0
        while start < length - 1e-9:
            hits.extend(_render_bar(self.bars[i % len(self.bars)], start, bar_s, self.name))
            start += bar_s
            i += 1
        hits = [h for h in hits if h.time_s < length - 1e-9]
        return Score(tuple(hits), self.name, self.tempo_bpm, length, self.beats_per_bar)

    def performance(self, tempo_factor: float | None = None) -> Score:
        """The song slowed by ``tempo_factor`` (default: the song's own)."""
        return self.render().stretch(self.tempo_factor if tempo_factor is None else tempo_factor)


def _render_bar(bar: Bar, start_s: float, bar_s: float, song: str) -> list[Hit]:
    hits = []
    for piece, row in bar.items():
        if piece not in PIECE_INDEX:
            raise ValueError(f"song {song!r}: unknown piece {piece!r} in a bar")
        row = row.replace(" ", "").replace("|", "")
        step = bar_s / len(row)
        for k, ch in enumerate(row):
            if ch in REST:
                continue
            if ch not in VELOCITY:
                raise ValueError(f"song {song!r}: unknown grid symbol {ch!r} in {piece} row")
            hits.append(Hit(start_s + k * step, piece, VELOCITY[ch]))
    return hits


def _genre(genre: str, easy_bpm: float, easy: Sequence[Bar], hard_bpm: float, hard: Sequence[Bar],
           easy_text: str, hard_text: str) -> list[SongSpec]:
    return [
        SongSpec(f"{genre}_easy", genre, "easy", easy_bpm, tuple(easy), 20.0, description=easy_text),
        SongSpec(f"{genre}_hard", genre, "hard", hard_bpm, tuple(hard), 10.0, description=hard_text),
    ]


_SONGS: list[SongSpec] = []

_SONGS += _genre(
    "rock",
    100, [{"hihat": "x.x.x.x.x.x.x.x.", "snare": "....X.......X..."}],
    100, [
        {"hihat": "x.x.x.x.........", "snare": "....X...XoXo....", "tom_high": "............xx..",
         "tom_mid": "..............xx"},
        {"crash": "X...............", "tom_floor": "xxxx............", "snare": "....X...X.X.X...",
         "hihat": "........x.x.x.x."},
    ],
    "straight eighths on the hi-hat, backbeat on the snare",
    "a backbeat that breaks into a sixteenth fill down the toms, then a crash",
)
_SONGS += _genre(
    "pop",
    96, [{"crash": "X...............", "hihat": "..x.x.x.x.x.x.x.", "snare": "....X.......X..."},
         {"hihat": "x.x.x.x.x.x.x.x.", "snare": "....X.......X..."}],
    104, [
        {"ride": "x.x.x.x.x.x.....", "snare": "....X.......XoX.", "tom_high": "..............x."},
        {"crash": "X.......X.......", "tom_mid": "..x.x...........", "tom_floor": "......xx..xx..x.",
         "snare": "....X.......X.X."},
    ],
    "a crash on the one, eighths on the hi-hat, two-and-four on the snare",
    "ride groove with snare pickups, into crashes over a tom pattern",
)
_SONGS += _genre(
    "funk",
    96, [{"hihat": "xoxoxoxoxoxoxoxo", "snare": "....X..o.o..X..o"}],
    100, [
        {"hihat": "xoxoxoxoxo......", "snare": "....X..o.o.XoXoX", "tom_high": "..........x....."},
        {"crash": "X...............", "hihat": "..x.x.x.x.x.....", "snare": "....X..o.o..X...",
         "tom_mid": "............x.x.", "tom_floor": ".............x.x"},
    ],
    "accented sixteenths on the hi-hat with ghost notes on the snare",
    "ghost-note groove that cuts into a syncopated fill and a tom pickup",
)
_SONGS += _genre(
    "jazz",
    120, [{"ride": "X..x.xX..x.x", "hihat": "...x.....x..", "snare": "........o..."}],
    132, [
        {"ride": "X..x.xX..x.x", "snare": "..o..o..oX.o", "hihat": "...x.....x.."},
        {"crash": "X...........", "snare": "...o..X..o..", "tom_high": "......x.....",
         "tom_floor": ".........X.x", "ride": "...x.x......"},
    ],
    "swung ride pattern with the hi-hat on two and four",
    "swing comping on the snare that kicks up into tom accents",
)
_SONGS += _genre(
    "hiphop",
    90, [{"hihat": "x.x.x.x.x.x.x.x.", "snare": "....X.......X..."},
         {"hihat": "x.x.x.x.x.x.x.xx", "snare": "....X.......X..."}],
    92, [
        {"hihat": "x.xxx.x.x.xxx.x.", "snare": "....X..o....X..o", "tom_mid": "..............x."},
        {"crash": "X...............", "hihat": "..x.x.x.........", "snare": "....X...oXoXX...",
         "tom_high": "............x...", "tom_floor": "..............xx"},
    ],
    "a laid-back boom-bap hi-hat and snare",
    "broken hi-hat rolls and a snare-tom turnaround",
)
_SONGS += _genre(
    "latin",
    108, [{"ride": "x.x.x.x.x.x.x.x.", "snare": "x..x..x...x..x.."}],
    112, [
        {"ride": "x.x.xxx.x.x.xxx.", "snare": "x..x...x..x.x...", "tom_high": "..............x.",
         "tom_mid": "...............x"},
        {"crash": "X...............", "tom_floor": "..x..x..x.......", "snare": "......x.....x.x.",
         "tom_high": "..........x.....", "hihat": "....x...x...x..."},
    ],
    "bossa-style cymbal eighths over a cross-stick clave",
    "a cascara-like cymbal figure with tom answers",
)

EXERCISE_BPMS: tuple[int, ...] = (60, 90, 120, 150, 180, 210, 240)
_SONGS += [
    SongSpec(f"exercise_{bpm}", "exercise", "exercise", float(bpm), ({"snare": "xxxx"},),
             5.0, tempo_factor=1.0,
             description=f"single strokes on one drum, one per beat at {bpm} BPM ({bpm / 60:g} hits/s)")
    for bpm in EXERCISE_BPMS
]

TWO_DRUM_SEQUENCES: tuple[str, ...] = ("ccdd", "ccccdddd", "ccddccdd")
_SEQ_PIECE = {"c": "hihat", "d": "snare"}  # the two-drum kit: a cymbal and a drum pad
_SONGS += [
    SongSpec(seq, "two_drum", "sequence", 60.0,
             ({piece: "".join("x" if _SEQ_PIECE[ch] == piece else "." for ch in seq)
               for piece in _SEQ_PIECE.values()},),
             float(len(seq)), tempo_factor=1.0, beats_per_bar=len(seq),
             description=f"the paper's real-world sequence {seq}: c cymbal, d drum pad, one hit per second")
    for seq in TWO_DRUM_SEQUENCES
]

SONGS: Mapping[str, SongSpec] = MappingProxyType({s.name: s for s in _SONGS})


def get_song(name: str) -> SongSpec:
    """A built-in song by name; an unknown name suggests the closest ones."""
    try:
        return SONGS[name]
    except KeyError:
        close = difflib.get_close_matches(name, SONGS, n=3)
        hint = f"; did you mean {', '.join(close)}?" if close else "; `dexdrummer songs` lists them"
        raise UnknownSongError(f"unknown song {name!r}{hint}") from None


def is_midi_path(name_or_path: str) -> bool:
    """Whether a song argument names a MIDI file rather than a built-in song."""
    from pathlib import Path

    if name_or_path in SONGS or not str(name_or_path).strip():
        return False  # an empty value is Path("."), the working directory: a missing name instead
    path = Path(name_or_path)
    return path.suffix.lower() in (".mid", ".midi") or path.exists()


def resolve_song(name_or_path: str, mapping=None) -> Score:
    """A built-in song at its written tempo, or the drum score of a MIDI file.

    A value ending in ``.mid``/``.midi`` or naming an existing file is read as MIDI
    (with ``mapping``); anything else must be a built-in name.
    """
    from dexdrummer.music.midi import load_midi

    if not str(name_or_path).strip():
        raise UnknownSongError("no song given: name a built-in song (`dexdrummer songs`) or a MIDI file")
    if is_midi_path(name_or_path):
        return load_midi(name_or_path, mapping)
    score = get_song(name_or_path).render()
    if mapping is not None:
        from dexdrummer.kit import get_mapping

        m = get_mapping(mapping)
        score = score.remap({p: m.piece(m.note_for(p)) or p for p in PIECE_INDEX})
    return score
