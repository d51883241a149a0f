"""``Score.repeat`` and ``repeat=N``: a song played N times over, each pass whole bars after the last."""

import json

import mido
import pytest

from dexdrummer.music import Hit, Score, ScoreError
from dexdrummer.music.library import resolve_song
from dexdrummer.music.midi import load_midi, read_midi, save_midi


def groove(tempo_bpm=120.0, end_s=3.1, **kw):
    """Three bars' worth at 120 BPM in 4/4 (a bar is 2 s): the last hit mid-bar, the end before the bar line."""
    hits = (Hit(0.0, "crash", 120), Hit(0.5, "snare", 45), Hit(1.25, "hihat", 90), Hit(3.0, "tom_floor", 7))
    return Score(hits, "g", tempo_bpm, end_s, **kw)


def test_repeat_keeps_every_hit_and_shifts_each_pass_by_whole_bars():
    s = groove()
    assert s.bar_s == 2.0 and s.repeat_period_s == 4.0  # 3.1 s rounds up to two whole bars
    r = s.repeat(3)
    assert len(r) == 3 * len(s)
    for k in range(3):
        part = r.hits[k * len(s):(k + 1) * len(s)]
        assert [(h.piece, h.velocity) for h in part] == [(h.piece, h.velocity) for h in s.hits]
        assert [h.time_s - k * 4.0 for h in part] == pytest.approx([h.time_s for h in s.hits], abs=1e-12)
    # It ends where the last pass ends, not a bar later; the tempo and bar stay the score's.
    assert r.end_s == pytest.approx(2 * 4.0 + 3.1) and (r.tempo_bpm, r.beats_per_bar) == (120.0, 4.0)


def test_the_period_follows_the_time_signature_and_a_song_ending_on_a_bar_line_gains_no_bar():
    assert groove(beats_per_bar=3.0).repeat_period_s == pytest.approx(4.5)  # 3/4 at 120: bars of 1.5 s
    on_the_line = groove(end_s=4.0 + 1e-12)  # a file's ticks to seconds, one bar line off by rounding
    assert on_the_line.repeat_period_s == pytest.approx(4.0)
    assert Score((Hit(0.0, "snare"),), "one", 120.0, 0.0).repeat_period_s == 2.0  # at least a bar


def test_repeat_once_is_the_score_itself_and_a_bad_count_is_refused():
    s = groove()
    assert s.repeat(1) is s
    for bad in (0, -2, 1.5, True, "2", None):
        with pytest.raises(ScoreError, match="positive whole number"):
            s.repeat(bad)


def test_repeat_and_stretch_commute_and_keep_the_bar():
    s = groove()
    a, b = s.repeat(2).stretch(3), s.stretch(3).repeat(2)
    assert a.times == pytest.approx(b.times) and a.end_s == pytest.approx(b.end_s)
    assert s.stretch(3).bar_s == pytest.approx(6.0) and s.segment(0.0, 2.0).beats_per_bar == 4.0


def test_a_midi_file_gives_its_time_signature_and_a_repeated_score_round_trips(tmp_path):
    s = groove(beats_per_bar=3.0).repeat(2)
    path = save_midi(s, tmp_path / "waltz.mid")
    sigs = [m for m in mido.MidiFile(path) if m.type == "time_signature"]
    assert [(m.numerator, m.denominator) for m in sigs] == [(3, 4)]
    back = load_midi(path)
    assert back.beats_per_bar == 3.0 and back.end_s == pytest.approx(s.end_s, abs=1e-3)
    assert [(h.piece, h.velocity) for h in back] == [(h.piece, h.velocity) for h in s]
    # A 4/4 score writes no time signature: files written before bars were kept stay as they were.
    assert not [m for m in mido.MidiFile(save_midi(groove(), tmp_path / "g.mid")) if m.type == "time_signature"]


def test_a_groove_file_repeats_whole_bars_at_its_tempo(groove_files):
    pop = next(f for f in groove_files if "_pop_142_" in f.name)
    s = read_midi(pop).score
    assert s.beats_per_bar == 4.0 and s.bar_s == pytest.approx(4 * 60 / 142, rel=1e-3)
    r = s.repeat(3)
    bars = s.repeat_period_s / s.bar_s
    assert bars == pytest.approx(round(bars)) and s.end_s <= s.repeat_period_s < s.end_s + s.bar_s
    assert len(r) == 3 * len(s) and r.velocities.tolist() == s.velocities.tolist() * 3


def test_repeat_n_plays_the_song_n_times_before_the_segment_is_cut():
    from dexdrummer.config import ConfigError
    from dexdrummer.envs.stage_plan import build_score
    from dexdrummer.envs.torchrl_env import load_task_config
    from dexdrummer.kit import PIECES

    once, _ = build_score(load_task_config(["song=rock_easy"]), PIECES)
    cfg = load_task_config(["song=rock_easy", "repeat=3"])
    assert cfg.repeat == 3 and load_task_config(["song=rock_easy", "song.repeat=3"]) == cfg  # the same key
    thrice, _ = build_score(cfg, PIECES)
    period = resolve_song("rock_easy").repeat_period_s * cfg.tempo_factor  # 3 bars of the written song, slowed
    assert len(thrice) == 3 * len(once)
    assert thrice.end_s == pytest.approx(once.end_s + 2 * period)  # whole: no segment asked for
    assert [h.time_s for h in thrice.hits[-len(once):]] == pytest.approx([h.time_s + 2 * period for h in once.hits])
    # A segment is cut from the repeated song, so it can start in a later pass.
    part, _ = build_score(load_task_config(["song=rock_easy", "repeat=3", f"segment.start_s={2 * period}"]), PIECES)
    assert [h.time_s for h in part] == pytest.approx([h.time_s for h in once])
    for bad, needle in (("repeat=0", "positive whole number"), ("repeat=2.5", "whole number")):
        with pytest.raises(ConfigError, match=needle):
            load_task_config(["song=rock_easy", bad])


def test_play_with_a_bad_repeat_is_one_line(tmp_path):
    import subprocess
    import sys

    proc = subprocess.run([sys.executable, "-m", "dexdrummer.cli", "play", "repeat=0", f"out={tmp_path / 'r'}"],
                          capture_output=True, text=True, timeout=120)
    lines = [ln for ln in proc.stderr.strip().splitlines() if not ln.startswith("INFO")]
    assert proc.returncode == 2 and len(lines) == 1 and "repeat" in lines[0], proc.stderr
    assert not (tmp_path / "r").exists()


def test_song_info_shows_a_repeated_song(capsys):
    from dexdrummer.cli import main

    assert main(["song-info", "rock_easy", "--json"]) == 0
    once = json.loads(capsys.readouterr().out)
    assert main(["song-info", "rock_easy", "--repeat", "2", "--json"]) == 0
    twice = json.loads(capsys.readouterr().out)
    assert twice["n_hits"] == 2 * once["n_hits"] and twice["repeat"] == 2
    assert twice["end_s"] == pytest.approx(once["repeat_period_s"] + once["end_s"])
    assert once["bar_s"] == pytest.approx(2.4) and once["repeat_period_s"] == pytest.approx(7.2)
