"""``dexdrummer play planner.stroke=fingers``: the arm still, the fingers strike."""

import json

import pytest

from dexdrummer.cli import main


@pytest.mark.slow
def test_finger_strokes_play_the_exercise_with_a_still_arm(tmp_path):
    common = ["task=unimanual_exercise", "song=exercise_240", "video=false", "progress=false"]
    assert main(["play", *common, "planner.stroke=fingers", f"out={tmp_path / 'fingers'}"]) == 0
    assert main(["play", *common, f"out={tmp_path / 'arm'}"]) == 0
    fingers = json.loads((tmp_path / "fingers" / "metrics.json").read_text())
    arm = json.loads((tmp_path / "arm" / "metrics.json").read_text())
    assert fingers["n_reference"] == 20 and fingers["f1"] >= 0.9 and fingers["stick_hold_ratio"] == 1.0
    # The arm only holds its pose against the fingers' strokes: 0.09 of the arm-driven energy, measured
    # (issue 13 asks for a quarter at most).
    assert fingers["arm_energy"] <= 0.25 * arm["arm_energy"]


@pytest.mark.slow
def test_slow_finger_strokes_land_on_the_note(tmp_path):
    # exercise_120's strokes are 0.5 s apart, the slow form alone (exercise_240's the fast form):
    # with a lead set on the fast form they hit 40 ms early (F1 0.9); measured 17 ms off, F1 1.0.
    args = ["task=unimanual_exercise", "song=exercise_120", "planner.stroke=fingers", "video=false",
            "progress=false", f"out={tmp_path / 'run'}"]
    assert main(["play", *args]) == 0
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["f1"] == 1.0 and metrics["stick_hold_ratio"] == 1.0
    assert metrics["mean_abs_timing_error_s"] < 0.02


@pytest.mark.parametrize("args", [["planner.stroke=elbows"], ["planner.stroke=fingers", "grasp=fixed"],
                                  ["planner.stroke=fingers", "planner.fingers.strike.ring=3"]])
def test_finger_strokes_refuse_what_they_cannot_play(tmp_path, capsys, args):
    assert main(["play", *args, "video=false", "progress=false", f"out={tmp_path / 'run'}"]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
