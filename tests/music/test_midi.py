import csv
import random
from pathlib import Path

import mido
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dexdrummer.music import Hit, MidiError, Score, get_song, load_midi, read_midi, save_midi
from tests.conftest import GROOVE_DIR, NOTE_TO_PIECE


def mido_reading(path: Path):
    """The hits as mido itself plays the file: seconds from its own merged, tempo-aware iteration."""
    now, hits, last_off, last_cc = 0.0, [], 0.0, 0.0
    for msg in mido.MidiFile(path):
        now += msg.time
        if msg.type == "note_on" and msg.channel == 9 and msg.velocity > 0:
            hits.append((now, msg.note, msg.velocity))
        elif msg.type in ("note_on", "note_off") and msg.channel == 9:
            last_off = now
        elif msg.type == "control_change":
            last_cc = now
    return hits, last_off, last_cc


def test_groove_files_match_an_independent_count_and_mido_times(groove_files):
    durations = {row["file"]: float(row["duration"]) for row in csv.DictReader(open(GROOVE_DIR / "info.csv"))}
    for path in groove_files:
        read = read_midi(path)
        ref, last_off, last_cc = mido_reading(path)
        mapped = [(t, NOTE_TO_PIECE[n], v) for t, n, v in ref if n in NOTE_TO_PIECE]
        assert len(read.score) == len(mapped), path.name
        assert read.dropped["kick"] == sum(n in (35, 36) for _, n, _ in ref)
        assert read.dropped["hihat_pedal"] == sum(n == 44 for _, n, _ in ref)
        assert sum(read.dropped.values()) + len(read.score) == len(ref)
        ours = sorted((h.time_s, h.piece, h.velocity) for h in read.score)
        theirs = sorted(mapped)
        for (t0, p0, v0), (t1, p1, v1) in zip(ours, theirs):
            assert abs(t0 - t1) < 1e-3 and p0 == p1 and v0 == v1
        assert abs(read.end_s - last_off) < 1e-3
        # The dataset's own `duration` (pretty_midi's end time) also counts the TD-11's trailing
        # control changes; our end is the last note-off, as song-info documents.
        assert abs(max(read.end_s, last_cc) - durations[path.name]) < 1e-3, path.name


def _format1_file(path: Path, running_status_bytes: bool = False) -> Path:
    """Tempo map in track 0 with changes, drums in track 2, a piano in track 1."""
    mid = mido.MidiFile(type=1, ticks_per_beat=96)
    tempo = mido.MidiTrack([mido.MetaMessage("set_tempo", tempo=500000, time=0),
                            mido.MetaMessage("set_tempo", tempo=250000, time=192),  # 120 -> 240 BPM at beat 2
                            mido.MetaMessage("set_tempo", tempo=1000000, time=192)])  # -> 60 BPM at beat 4
    piano = mido.MidiTrack([mido.Message("note_on", channel=0, note=38, velocity=100, time=0),
                            mido.Message("note_off", channel=0, note=38, time=96)])
    drums = mido.MidiTrack()
    for tick_gap, note in [(0, 38), (96, 42), (96, 38), (96, 42), (96, 49), (96, 36)]:
        drums.append(mido.Message("note_on", channel=9, note=note, velocity=100, time=tick_gap))
        drums.append(mido.Message("note_on", channel=9, note=note, velocity=0, time=10))
        drums[-2] = drums[-2].copy(time=max(tick_gap - (10 if len(drums) > 2 else 0), 0))
    mid.tracks.extend([tempo, piano, drums])
    mid.save(path)
    return path


def test_format1_tempo_changes_in_another_track_and_velocity_zero_off(tmp_path):
    path = _format1_file(tmp_path / "f1.mid")
    read = read_midi(path)
    ref, _, _ = mido_reading(path)
    assert read.format == 1
    assert len(read.score) == 5 and read.dropped["kick"] == 1
    assert all(abs(h.time_s - t) < 1e-9 for h, (t, _, _) in zip(read.score, [r for r in ref if r[1] != 36]))
    # 0.5 s per beat for two beats, 0.25 s per beat for two beats, then 1 s per beat.
    assert [round(h.time_s, 6) for h in read.score] == [0.0, 0.5, 1.0, 1.25, 1.5]
    assert read.tempo_bpm == pytest.approx(120.0)


def test_running_status_is_read(tmp_path):
    # Hand-written SMF: one track, the second and third note-ons omit their status byte.
    events = bytes([0x00, 0x99, 38, 100, 0x60, 42, 90, 0x60, 38, 0, 0x00, 0xFF, 0x2F, 0x00])
    data = b"MThd" + (6).to_bytes(4, "big") + (0).to_bytes(2, "big") + (1).to_bytes(2, "big") + (96).to_bytes(2, "big")
    data += b"MTrk" + len(events).to_bytes(4, "big") + events
    path = tmp_path / "rs.mid"
    path.write_bytes(data)
    score = load_midi(path)
    assert [(h.time_s, h.piece, h.velocity) for h in score] == [(0.0, "snare", 100), (0.5, "hihat", 90)]


def test_round_trip_is_exact_to_the_tick(tmp_path, groove_files):
    for path in groove_files[:4]:
        original = mido.MidiFile(path)
        tick, orig_ticks = 0, []
        for msg in original.tracks[0]:
            tick += msg.time
            if msg.type == "note_on" and msg.velocity > 0 and msg.note in NOTE_TO_PIECE:
                orig_ticks.append(tick)
        read = read_midi(path)
        out = save_midi(read.score, tmp_path / "out.mid")
        written = mido.MidiFile(out)
        tick, new_ticks = 0, []
        for msg in written.tracks[0]:
            tick += msg.time
            if msg.type == "note_on" and msg.velocity > 0:
                new_ticks.append(tick)
        assert sorted(new_ticks) == sorted(orig_ticks), path.name
        again = read_midi(out)
        assert again.score.hits_per_piece() == read.score.hits_per_piece()
        assert [h.velocity for h in again.score] == [h.velocity for h in read.score]
        assert abs(again.end_s - read.end_s) < 1e-3


def test_score_round_trip_preserves_hits_and_end(tmp_path):
    score = get_song("funk_hard").render()
    back = load_midi(save_midi(score, tmp_path / "funk.mid"))
    assert [(h.piece, h.velocity) for h in back] == [(h.piece, h.velocity) for h in score]
    assert np.allclose(back.times, score.times, atol=1e-3)
    assert back.end_s == pytest.approx(score.end_s, abs=1e-3)
    assert save_midi(back.with_name(score.name), tmp_path / "again.mid").read_bytes() == (tmp_path / "funk.mid").read_bytes()


@pytest.mark.parametrize("problem, content", [
    ("not a MIDI file", b"hello, this is text"),
    ("truncated", None),
    ("no drum notes", "piano"),
    ("no such file", "missing"),
    ("format 2", "format2"),
])
def test_bad_files_raise_one_midi_error(tmp_path, groove_files, problem, content):
    path = tmp_path / "bad.mid"
    if content is None:
        path.write_bytes(groove_files[0].read_bytes()[:40])
    elif content == "piano":
        mid = mido.MidiFile()
        mid.tracks.append(mido.MidiTrack([mido.Message("note_on", channel=0, note=60, velocity=90)]))
        mid.save(path)
    elif content == "format2":
        mid = mido.MidiFile(type=2)
        mid.tracks.append(mido.MidiTrack([mido.Message("note_on", channel=9, note=38, velocity=90)]))
        mid.save(path)
    elif content != "missing":
        path.write_bytes(content)
    with pytest.raises(MidiError, match=problem):
        read_midi(path)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.binary(max_size=400), header=st.booleans())
def test_random_bytes_raise_midi_error_or_parse(tmp_path, data, header):
    path = tmp_path / "fuzz.mid"
    if header:  # a valid header, so the fuzz reaches the track parser
        data = b"MThd\x00\x00\x00\x06\x00\x00\x00\x01\x01\xe0MTrk" + len(data).to_bytes(4, "big") + data
    path.write_bytes(data)
    try:
        read = read_midi(path)
    except MidiError as exc:
        assert str(exc).startswith(str(path)) and "\n" not in str(exc)
        if not header and data[:4] != b"MThd":
            assert exc.problem in ("truncated MIDI file", "not a MIDI file (no MThd header)"), exc.problem
        return
    # Bytes without a header never parse; what does parse, mido reads the same way: every drum
    # note-on is a hit or counted as dropped.
    assert header or data[:4] == b"MThd"
    ons = [m for t in mido.MidiFile(path).tracks for m in t if m.type == "note_on" and m.channel == 9 and m.velocity]
    assert len(read.score) + sum(read.dropped.values()) == len(ons) > 0


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cut=st.integers(min_value=0, max_value=15599))
def test_truncations_of_a_real_file_never_escape(tmp_path, cut):
    source = GROOVE_DIR / "drummer5__session2__7_neworleans-secondline_124_beat_4-4.mid"
    path = tmp_path / "cut.mid"
    data = source.read_bytes()
    assert cut < len(data)
    path.write_bytes(data[:cut])
    # Every cut of this file ends inside a chunk that its header says is longer: never a score.
    with pytest.raises(MidiError) as info:
        read_midi(path)
    assert info.value.problem == "truncated MIDI file" and str(info.value).startswith(str(path))


def test_hit_velocity_and_piece_survive_through_the_default_mapping(tmp_path):
    score = Score((Hit(0.0, "tom_floor", 33), Hit(0.25, "ride", 127)), "x", 100.0, 1.0)
    back = load_midi(save_midi(score, tmp_path / "x.mid"))
    assert [(h.piece, h.velocity) for h in back] == [("tom_floor", 33), ("ride", 127)]
    assert back.tempo_bpm == pytest.approx(100.0)
    random.seed(0)
