"""``dexdrummer play``: the main job writes its run directory and scores the performance."""

import json
import subprocess
import sys

import mido
import pytest

from dexdrummer.cli import main


@pytest.mark.slow
def test_play_writes_metrics_midi_timeline_video_and_config(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["play", "task=unimanual_exercise", "song=exercise_120", "segment.duration_s=2.0",
                 f"out={out}"]) == 0
    summary = capsys.readouterr().out
    assert "F1" in summary and str(out) in summary
    for name in ("metrics.json", "played.mid", "timeline.png", "video.mp4", "config.yaml"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    m = json.loads((out / "metrics.json").read_text())
    for key in ("precision", "recall", "f1", "per_piece", "mean_abs_timing_error_s", "stick_hold_ratio",
                "stick_tip_trajectory_error_m", "arm_energy"):
        assert key in m
    assert m["n_reference"] == 4 and 0.0 <= m["f1"] <= 1.0 and m["stick_hold_ratio"] == 1.0
    assert m["arm_energy"] > 0 and m["stick_tip_trajectory_error_m"] < 0.05
    # The reward terms were logged along the way: the drum-hit term counts the matched hits.
    terms = m["reward_terms_sum"]
    assert set(terms) == {"fingertip", "fulcrum", "arm_energy", "trajectory", "drum_hit"}
    assert terms["drum_hit"] == m["n_matched"] and terms["arm_energy"] < 0 < terms["trajectory"]
    played = mido.MidiFile(out / "played.mid")
    n_on = sum(1 for msg in played if msg.type == "note_on" and msg.velocity > 0)
    assert n_on == m["n_played"]


def test_play_with_an_unknown_song_is_one_line(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "dexdrummer.cli", "play", "song=no_such_song", f"out={tmp_path}"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    lines = [ln for ln in proc.stderr.strip().splitlines() if not ln.startswith("INFO")]
    assert len(lines) == 1 and "unknown song" in lines[0] and "Traceback" not in proc.stderr
