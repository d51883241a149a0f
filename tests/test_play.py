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
    for name in ("metrics.json", "played.mid", "timeline.png", "drift.png", "video.mp4", "config.yaml"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    m = json.loads((out / "metrics.json").read_text())
    for key in ("precision", "recall", "f1", "per_piece", "mean_abs_timing_error_s", "stick_hold_ratio",
                "stick_tip_trajectory_error_m", "arm_energy", "max_arm_speed_ratio", "arm_speed_over_limit"):
        assert key in m
    # The planner plays the exercise's first four strokes exactly (deterministic; docs/planner.md's table).
    assert m["n_reference"] == m["n_played"] == m["n_matched"] == 4
    assert m["f1"] == 1.0 and m["stick_hold_ratio"] == 1.0
    assert m["first_stick_loss_s"] == [None] and 0 < m["fulcrum_drift_max_mm"][0] < 20  # the one hand held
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


@pytest.mark.parametrize("override, needle", [("planner.arm.tolerance=-1", "tolerance must be positive"),
                                              ("planner.arm.velocity_margin=1.5", "velocity_margin"),
                                              ("planner.primitives.strike_lead_s=-0.01", "strike_lead_s"),
                                              ("planner.hands.min_interval_s=0", "min_interval_s must be positive")])
def test_play_with_an_impossible_planner_config_is_one_line_and_writes_nothing(tmp_path, override, needle):
    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-m", "dexdrummer.cli", "play", override, f"out={out}"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    lines = [ln for ln in proc.stderr.strip().splitlines() if not ln.startswith("INFO")]
    assert len(lines) == 1 and needle in lines[0] and not out.exists()


@pytest.mark.slow
def test_play_all_tabulates_each_song_in_its_own_run_directory(tmp_path, capsys):
    out = tmp_path / "all"
    assert main(["play-all", "songs=exercise_60,ccdd", "workers=1", "segment.duration_s=2.0", f"out={out}"]) == 0
    rows = json.loads((out / "table.json").read_text())
    assert [r["song"] for r in rows] == ["exercise_60", "ccdd"]
    assert [r["task"] for r in rows] == ["unimanual_exercise", "unimanual_two_drum"]
    for r in rows:
        assert (out / r["song"] / "metrics.json").is_file()
        metrics = json.loads((out / r["song"] / "metrics.json").read_text())
        assert r["f1"] == metrics["f1"] == 1.0 and r["n_reference"] == metrics["n_reference"] == 2, r
    table = (out / "table.md").read_text()
    assert table.count("\n") == 4 and "| exercise_60 | unimanual_exercise |" in table
    assert "table.md" in capsys.readouterr().out


def test_play_all_with_an_unknown_song_is_one_line_and_plays_nothing(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "dexdrummer.cli", "play-all", "songs=exercise_60,nope",
                           f"out={tmp_path / 'all'}"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "unknown song 'nope'" in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "all" / "exercise_60").exists()


def test_the_planner_config_reaches_the_stick_plan():
    from dexdrummer.config import ConfigError, compose
    from dexdrummer.envs.torchrl_env import task_config_from
    from dexdrummer.planning.actions import arm_costs
    from dexdrummer.planning.hands import HandCosts

    cfg = compose(["planner.primitives.max_lift=0.05", "planner.arm.posture=0.01", "planner.hands.pass_window_s=0",
                   "planner.hands.max_travel_speed=null"])
    task = task_config_from(cfg)
    assert task.primitives.max_lift == 0.05
    assert task.hands.pass_window_s == 0.0 and task.hands.max_travel_speed is None
    assert arm_costs(cfg).posture == 0.01
    assert task_config_from(compose([])).hands == HandCosts()  # conf/planner's hands are the code's defaults
    # The stroke reaches the stage, which holds the grip with that stroke's servo settings.
    assert task_config_from(compose([])).stroke == "arm"
    assert task_config_from(compose(["planner.stroke=fingers"])).stroke == "fingers"
    with pytest.raises(ConfigError, match="planner.stroke"):
        task_config_from(compose(["planner.stroke=feet"]))
    with pytest.raises(ConfigError):
        compose(["planner.primitives.no_such_key=1"])


@pytest.mark.slow
def test_play_with_a_shipped_policy_writes_what_play_writes_and_plays_better_than_the_planner(tmp_path, capsys):
    """``play policy=FILE``: the policy on top of the planner, scored and written as ``play`` is."""
    common = ["song=jazz_hard", "task=bimanual_song", "video=false", "progress=false"]
    assert main(["play", *common, f"out={tmp_path / 'planner'}"]) == 0
    # jazz_hard_separate: the reactive grasp's residual that plays today's plan best (docs/training.md)
    assert main(["play", *common, "policy=policies/jazz_hard_separate.pt", f"out={tmp_path / 'policy'}"]) == 0
    planner, policy = (tmp_path / "planner", tmp_path / "policy")
    assert sorted(p.name for p in planner.iterdir()) == sorted(p.name for p in policy.iterdir())
    a, b = (json.loads((d / "metrics.json").read_text()) for d in (planner, policy))
    assert b["checkpoint"] == "policies/jazz_hard_separate.pt" and b["n_reference"] == a["n_reference"]
    # The shipped residual policy plays more of the song than the planner alone (docs/training.md).
    assert b["stick_hold_ratio"] == 1.0 and b["n_matched"] > a["n_matched"] and b["f1"] > a["f1"]
