"""Reading and writing drum MIDI with mido.

Reading honours everything a real file throws at a drum loader: SMF formats 0
and 1, drums on channel index 9 in any track, every tempo change in any track,
note-on with velocity 0 as a note-off, running status (mido's parser), and the
Roland TD-11's non-GM pitches through the kit mapping. Times are computed from
absolute ticks through the tempo map, so they do not accumulate rounding.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import mido
import numpy as np

from dexdrummer.errors import DexDrummerError
from dexdrummer.kit import DROPPED_CATEGORIES, NoteMapping, get_mapping
from dexdrummer.music.score import Hit, Score, ScoreError

DRUM_CHANNEL = 9
"""General MIDI percussion: channel 10, index 9 in mido."""
DEFAULT_TEMPO_US = 500_000  # 120 BPM, the SMF default until a set_tempo says otherwise
DEFAULT_TICKS_PER_BEAT = 480
NOTE_LENGTH_TICKS = 30  # drum notes are instantaneous; a short note keeps players happy
# A set_tempo stores microseconds per beat in three bytes, so a file can hold only these tempi.
MAX_TEMPO_US = 0xFFFFFF
MIN_BPM, MAX_BPM = 60e6 / MAX_TEMPO_US, 60e6


class MidiError(DexDrummerError):
    """A file that is not a usable drum MIDI file."""

    def __init__(self, path: str | Path, problem: str):
        super().__init__(f"{path}: {problem}")
        self.path = str(path)
        self.problem = problem


@dataclass(frozen=True)
class MidiRead:
    """What reading a drum MIDI file found, beyond the score itself.

    Attributes:
        score: the mapped hits (every note-on with velocity > 0 on a played piece, unmerged).
        end_s: the time of the last drum note-off (or velocity-0 note-on), or of the last
            note-on if it is later; the tempo map is honoured.
        tempo_bpm: the tempo at tick 0.
        dropped: note-ons that map to no piece, counted by ``kick``, ``hihat_pedal``, ``unmapped``.
        ticks_per_beat: the file's resolution.
        format: SMF format (0 or 1).
    """

    score: Score
    end_s: float
    tempo_bpm: float
    dropped: dict[str, int] = field(default_factory=dict)
    ticks_per_beat: int = DEFAULT_TICKS_PER_BEAT
    format: int = 0


class TempoMap:
    """Converts absolute ticks to seconds through a sequence of tempo changes."""

    def __init__(self, changes: list[tuple[int, int]], ticks_per_beat: int):
        changes = sorted(changes, key=lambda c: c[0])  # stable: the last change at a tick wins
        ticks, tempos = [0], [DEFAULT_TEMPO_US]
        for tick, tempo in changes:
            if tick == ticks[-1]:
                tempos[-1] = tempo
            else:
                ticks.append(tick)
                tempos.append(tempo)
        self.ticks = np.asarray(ticks, dtype=np.int64)
        self.tempos = np.asarray(tempos, dtype=np.float64)
        self.tpb = ticks_per_beat
        seconds_per_tick = self.tempos / (1e6 * ticks_per_beat)
        self.start_s = np.concatenate([[0.0], np.cumsum(np.diff(self.ticks) * seconds_per_tick[:-1])])
        self._spt = seconds_per_tick

    def seconds(self, ticks: np.ndarray) -> np.ndarray:
        ticks = np.asarray(ticks, dtype=np.int64)
        i = np.searchsorted(self.ticks, ticks, side="right") - 1
        return self.start_s[i] + (ticks - self.ticks[i]) * self._spt[i]

    @property
    def initial_bpm(self) -> float:
        return float(mido.tempo2bpm(self.tempos[0]))


def _open(path: Path) -> mido.MidiFile:
    if not path.exists():
        raise MidiError(path, "no such file")
    if path.is_dir():
        raise MidiError(path, "is a directory, not a MIDI file")
    try:
        return mido.MidiFile(path)
    except EOFError:
        raise MidiError(path, "truncated MIDI file") from None
    except OSError as exc:
        text = str(exc)
        problem = "not a MIDI file (no MThd header)" if "MThd" in text else f"cannot read ({text})"
        raise MidiError(path, problem) from None
    except Exception as exc:  # noqa: BLE001 - mido raises many types on corrupt data
        raise MidiError(path, f"corrupt MIDI data ({type(exc).__name__}: {exc})") from None


def read_midi(path: str | Path, mapping: NoteMapping | str | None = None) -> MidiRead:
    """Reads the drum part of a MIDI file.

    Raises:
        MidiError: the file is missing, not MIDI, truncated, corrupt, format 2, or has no
            drum notes on channel index 9.
    """
    path = Path(path)
    mapping = get_mapping(mapping)
    mid = _open(path)
    if mid.type not in (0, 1):
        raise MidiError(path, f"SMF format {mid.type} is not supported (only formats 0 and 1)")
    if mid.ticks_per_beat <= 0:
        raise MidiError(path, "SMPTE time division is not supported (ticks per beat must be positive)")

    tempo_changes: list[tuple[int, int]] = []
    on_ticks: list[int] = []
    on_notes: list[int] = []
    on_vels: list[int] = []
    last_off = -1
    meter: tuple[int, float] | None = None  # the first time signature (at its earliest tick): the bar of ``repeat``
    for track in mid.tracks:
        tick = 0
        for msg in track:
            tick += msg.time
            kind = msg.type
            if kind == "set_tempo":
                if msg.tempo <= 0:  # zero microseconds a beat: no time would pass (an infinite BPM)
                    raise MidiError(path, f"a tempo of 0 microseconds per beat at tick {tick} (track "
                                          f"{mid.tracks.index(track)}): not a playable tempo")
                tempo_changes.append((tick, msg.tempo))
            elif kind == "time_signature" and (meter is None or tick < meter[0]) and msg.numerator > 0:
                meter = (tick, msg.numerator * 4 / msg.denominator)  # in quarter notes, the tempo's beats
            elif kind == "note_on" and msg.channel == DRUM_CHANNEL:
                if msg.velocity > 0:
                    on_ticks.append(tick)
                    on_notes.append(msg.note)
                    on_vels.append(msg.velocity)
                else:
                    last_off = max(last_off, tick)
            elif kind == "note_off" and msg.channel == DRUM_CHANNEL:
                last_off = max(last_off, tick)
    if not on_ticks:
        raise MidiError(path, "no drum notes (no note-on on MIDI channel 10)")

    tempo_map = TempoMap(tempo_changes, mid.ticks_per_beat)
    times = tempo_map.seconds(np.asarray(on_ticks))
    end_s = float(tempo_map.seconds(np.asarray([max(last_off, max(on_ticks))]))[0])

    hits: list[Hit] = []
    dropped: Counter[str] = Counter()
    for t, note, vel in zip(times.tolist(), on_notes, on_vels):
        piece = mapping.piece(note)
        if piece is None:
            dropped[mapping.drop_category(note)] += 1
        else:
            hits.append(Hit(t, piece, vel))
    bpm = tempo_map.initial_bpm
    score = Score(tuple(hits), path.stem, bpm, end_s, meter[1] if meter is not None else 4.0)
    return MidiRead(score, end_s, bpm, {c: dropped.get(c, 0) for c in DROPPED_CATEGORIES},
                    mid.ticks_per_beat, mid.type)


def load_midi(path: str | Path, mapping: NoteMapping | str | None = None) -> Score:
    """The drum score of a MIDI file (see ``read_midi``)."""
    return read_midi(path, mapping).score


def seconds_to_ticks(times_s: np.ndarray, tempo_us: int, ticks_per_beat: int) -> np.ndarray:
    """Ticks at a constant tempo, rounded to the nearest tick."""
    return np.rint(np.asarray(times_s, dtype=np.float64) * 1e6 * ticks_per_beat / tempo_us).astype(np.int64)


def time_signature(beats_per_bar: float) -> tuple[int, int]:
    """A bar of ``beats_per_bar`` quarter notes as a time signature: 3.0 is 3/4, 3.5 is 7/8."""
    for denominator in (4, 8, 16, 32):
        numerator = beats_per_bar * denominator / 4
        if abs(numerator - round(numerator)) < 1e-9 and 1 <= round(numerator) <= 255:
            return int(round(numerator)), denominator
    raise ScoreError(f"a bar of {beats_per_bar:g} beats has no time signature (a whole number of 32nd notes)")


def score_to_midi(score: Score, mapping: NoteMapping | str | None = None,
                  ticks_per_beat: int = DEFAULT_TICKS_PER_BEAT) -> mido.MidiFile:
    """A format-0 drum MIDI file for a score, at the score's tempo.

    Each hit is a note-on on channel index 9 with the piece's General MIDI note and the
    hit's velocity; the last note-off falls at ``score.end_s`` so that reading the file
    back gives the same end time.
    """
    mapping = get_mapping(mapping)
    if not MIN_BPM <= score.tempo_bpm <= MAX_BPM:
        raise ScoreError(f"{score.name or 'the score'}: a tempo of {score.tempo_bpm:g} BPM cannot be written to MIDI "
                         f"(a file holds {MIN_BPM:.2f} to {MAX_BPM:g} BPM)")
    tempo_us = int(mido.bpm2tempo(score.tempo_bpm))
    on = seconds_to_ticks(score.times, tempo_us, ticks_per_beat)
    end_tick = int(seconds_to_ticks(np.asarray([score.end_s]), tempo_us, ticks_per_beat)[0])
    notes = [mapping.note_for(h.piece) for h in score.hits]

    events: list[tuple[int, int, mido.Message]] = []  # (tick, order, message): offs before ons
    next_on: dict[int, int] = {}
    for i in range(len(notes) - 1, -1, -1):
        off = max(int(on[i]), min(int(on[i]) + NOTE_LENGTH_TICKS, next_on.get(notes[i], end_tick), end_tick))
        next_on[notes[i]] = int(on[i])
        events.append((int(on[i]), 1, mido.Message("note_on", channel=DRUM_CHANNEL, note=notes[i],
                                                     velocity=score.hits[i].velocity)))
        events.append((off, 0, mido.Message("note_off", channel=DRUM_CHANNEL, note=notes[i], velocity=0)))
    if events:
        # The latest note-off carries the score's end, so end_s survives the round trip.
        last = max(range(len(events)), key=lambda k: (events[k][1] == 0, events[k][0]))
        tick, order, msg = events[last]
        events[last] = (max(tick, end_tick), order, msg)
    events.sort(key=lambda e: (e[0], e[1]))

    track = mido.MidiTrack()
    track.append(mido.MetaMessage("track_name", name=score.name or "drums", time=0))
    track.append(mido.MetaMessage("set_tempo", tempo=tempo_us, time=0))
    meter = time_signature(score.beats_per_bar)
    if meter != (4, 4):  # 4/4 is the SMF default: files of 4/4 scores stay as they were written before
        track.append(mido.MetaMessage("time_signature", numerator=meter[0], denominator=meter[1], time=0))
    now = 0
    for tick, _, msg in events:
        track.append(msg.copy(time=tick - now))
        now = tick
    track.append(mido.MetaMessage("end_of_track", time=max(end_tick - now, 0)))
    mid = mido.MidiFile(type=0, ticks_per_beat=ticks_per_beat)
    mid.tracks.append(track)
    return mid


def save_midi(score: Score, path: str | Path, mapping: NoteMapping | str | None = None,
              ticks_per_beat: int = DEFAULT_TICKS_PER_BEAT) -> Path:
    """Writes a score as a drum MIDI file (see ``score_to_midi``); returns the path."""
    path = Path(path)
    mid = score_to_midi(score, mapping, ticks_per_beat)
    tmp = path.with_name(path.name + ".part")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        mid.save(tmp)
        tmp.replace(path)  # never leave a half-written file under the real name
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise MidiError(path, f"cannot write ({exc.strerror or exc})") from None
    return path
