"""The music layer: drum scores, MIDI in and out, the song library, hit F1.

Knows nothing of robots; imports no torch or MuJoCo.
"""

from dexdrummer.music.library import SONGS, SongSpec, get_song, resolve_song
from dexdrummer.music.metrics import HitMatch, match_hits
from dexdrummer.music.midi import MidiError, MidiRead, load_midi, read_midi, save_midi, score_to_midi
from dexdrummer.music.score import Hit, Score, ScoreError

__all__ = [
    "SONGS", "SongSpec", "get_song", "resolve_song", "HitMatch", "match_hits", "MidiError", "MidiRead",
    "load_midi", "read_midi", "save_midi", "score_to_midi", "Hit", "Score", "ScoreError",
]
