"""How fast the music layer reads a long drum file.

The limit is the issue's: a 5-minute, 3000-hit MIDI file must load well under a
second. The floor is mido's own parse of the same file, which the loader cannot
beat; the ratio to it is the loader's own overhead.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

import mido
import numpy as np

LIMIT_S = 1.0
N_HITS = 3000
DURATION_S = 300.0
REPEATS = 5


def write_long_file(path: Path, n_hits: int = N_HITS, duration_s: float = DURATION_S, seed: int = 0) -> Path:
    """A format-1 file: a tempo track with a change every 30 s, a drum track of random hits."""
    rng = np.random.default_rng(seed)
    tpb = 480
    tempo_track, drums = mido.MidiTrack(), mido.MidiTrack()
    bpms = rng.uniform(90, 150, size=int(duration_s // 30))
    seconds_per_tick = [mido.bpm2tempo(b) / 1e6 / tpb for b in bpms]
    ticks_per_segment = [int(30.0 / s) for s in seconds_per_tick]
    for bpm, seg_ticks in zip(bpms, ticks_per_segment):
        tempo_track.append(mido.MetaMessage("set_tempo", tempo=mido.bpm2tempo(bpm), time=0))
        tempo_track.append(mido.MetaMessage("marker", text="", time=seg_ticks))
    total_ticks = sum(ticks_per_segment)
    on = np.sort(rng.integers(0, total_ticks, size=n_hits))
    notes = rng.choice([38, 42, 46, 48, 45, 43, 49, 51, 36, 44], size=n_hits)
    now = 0
    for tick, note in zip(on.tolist(), notes.tolist()):
        drums.append(mido.Message("note_on", channel=9, note=note, velocity=int(rng.integers(30, 127)),
                                  time=tick - now))
        drums.append(mido.Message("note_on", channel=9, note=note, velocity=0, time=0))
        now = tick
    mid = mido.MidiFile(type=1, ticks_per_beat=tpb)
    mid.tracks.extend([tempo_track, drums])
    mid.save(path)
    return path


def _median_time(fn, repeats: int = REPEATS) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def run(overrides: list[str]) -> dict:
    from dexdrummer.music.midi import read_midi

    with tempfile.TemporaryDirectory() as tmp:
        path = write_long_file(Path(tmp) / "long.mid")
        read = read_midi(path)
        load_s = _median_time(lambda: read_midi(path))
        parse_s = _median_time(lambda: mido.MidiFile(path))
    n = len(read.score) + sum(read.dropped.values())
    return {
        "n_hits": n, "duration_s": round(read.end_s, 3), "load_s": load_s,
        "ms_per_1000_hits": 1000 * load_s / n * 1000, "limit_s": LIMIT_S,
        "load_over_limit": load_s / LIMIT_S, "mido_parse_s": parse_s, "load_over_mido_parse": load_s / parse_s,
    }


def describe(r: dict) -> str:
    return (f"music: {r['n_hits']} hits over {r['duration_s']:.0f} s loaded in {r['load_s'] * 1000:.1f} ms "
            f"({r['ms_per_1000_hits']:.1f} ms per 1000 hits); {r['load_over_limit']:.3f} of the "
            f"{r['limit_s']:g} s limit; {r['load_over_mido_parse']:.2f}x mido's own parse")
