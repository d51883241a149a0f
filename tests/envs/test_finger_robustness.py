"""Finger strokes on a stage a little off (issue 37, item 4): the perturbations and their table.

docs/notes/finger_stroke_robustness.md has the full table (20 s, every corner of the issue's bounds).
"""

from dataclasses import replace

import numpy as np
import pytest

from dexdrummer.config import ConfigError
from dexdrummer.envs.perturbation import (ISSUE_BOUNDS, Perturbation, make_perturbed_env,
                                          perturbation_from_options, table_cases)


@pytest.mark.parametrize("options, message", [
    ({"nosuch": "1"}, "unknown perturb.nosuch"),
    ({"seed": "1.5"}, "perturb.seed must be a whole number"),
    ({"joint_noise_rad": "-0.001"}, "perturb.joint_noise_rad is a noise half-width"),
    ({"stick_mass_scale": "abc"}, "perturb.stick_mass_scale must be a number"),
    ({"stick_friction_scale": "nan"}, "perturb.stick_friction_scale must be within"),
    ({"grip_offset_m": "0.02"}, "perturb.grip_offset_m must be within"),
    ({"readings": "fingers"}, "perturb.readings must be one of hand, all"),
])
def test_a_bad_perturbation_is_one_config_error_naming_its_key(options, message):
    with pytest.raises(ConfigError, match=message):
        perturbation_from_options(options)


def test_perturbation_options_parse_and_label():
    p = perturbation_from_options({"seed": "3", "joint_noise_rad": "0.001", "stick_mass_scale": "1.05",
                                   "grip_offset_m": "-0.002"})
    assert p == Perturbation(seed=3, joint_noise_rad=0.001, stick_mass_scale=1.05, grip_offset_m=-0.002)
    assert p.label() == "noise 1 mrad (seed 3), mass +5 %, grip -2 mm"
    assert Perturbation(seed=4).is_nominal and Perturbation().label() == "nominal"
    assert Perturbation(joint_bias_rad=-0.001, readings="all").label() == "bias -1 mrad, readings: all joints"


def test_the_table_covers_each_bound_at_both_ends_and_draws_within_them():
    cases = table_cases(n_random=3)
    assert len(cases) == 14 and cases[0].is_nominal  # nominal, 4 reading errors, 3 x 2 corners, 3 random
    b = ISSUE_BOUNDS
    assert {c.joint_bias_rad for c in cases[1:3]} == {b["joint_rad"], -b["joint_rad"]}
    assert {c.grip_offset_m for c in cases} >= {b["grip_offset_m"], -b["grip_offset_m"]}
    for c in cases[-3:]:
        assert c.joint_noise_rad == b["joint_rad"] and abs(c.joint_bias_rad) <= b["joint_rad"]
        assert abs(c.stick_mass_scale - 1) <= b["stick_mass"] and abs(c.stick_friction_scale - 1) <= b["stick_friction"]
        assert abs(c.grip_offset_m) <= b["grip_offset_m"]
    assert table_cases(n_random=3) == cases  # seeded


def _report(rate, swing, single=40, cycles=40, drift=4.0, ring=0.55):
    from dexdrummer.envs.grasp_check import FingerStrokeReport

    return FingerStrokeReport(rate_hz=rate, cycles=cycles, hits=cycles, single_hit_cycles=single,
                              tip_peak_to_peak_mm=swing, rotation_deg=10.0, impact_speed_mean=0.6, hold_ratio=1.0,
                              max_drift_mm=drift, finger_contact_fraction={"middle": 0.7, "ring": ring})


def test_the_goals_are_issue_13s_at_each_rate():
    from dexdrummer.envs.finger_robustness import RobustnessRow, goals_met, markdown_table, summary

    assert all(goals_met(_report(2.0, 50.0)).values())
    assert goals_met(_report(2.0, 49.9)) == {**goals_met(_report(2.0, 50.0)), "swing": False}
    assert goals_met(_report(4.0, 30.0))["swing"] and not goals_met(_report(4.0, 29.9))["swing"]
    assert goals_met(_report(4.0, 40.0, single=76, cycles=80))["one_hit"]  # 95 %
    assert not goals_met(_report(4.0, 40.0, single=75, cycles=80))["one_hit"]
    missed = goals_met(_report(2.0, 49.5, drift=5.1, ring=0.49))
    assert [k for k, ok in missed.items() if not ok] == ["swing", "drift", "back_contact"]
    with pytest.raises(ValueError, match="goals are set at"):
        goals_met(_report(3.0, 50.0))
    row = RobustnessRow("bias -1 mrad", {}, _report(2.0, 49.5).to_dict(), goals_met(_report(2.0, 49.5)))
    assert "| bias -1 mrad | 2 | 49.5 **x** |" in markdown_table([row]) and "NOT met" in markdown_table([row])
    assert summary([row]).startswith("2 Hz over 1 cases: swing >= 49.5 mm (goal 50; met 0)")


@pytest.mark.parametrize("args", [["perturb.seed=x"], ["perturb=tabel"], ["perturb=table", "perturb.seed=1"],
                                  ["perturb=table", "rate_hz=3"], ["mode=arm", "perturb.seed=1"]])
def test_grasp_check_bad_perturb_options_are_one_line_and_exit_2(capsys, args):
    from dexdrummer.cli import main

    assert main(["grasp-check", "task=unimanual_exercise", "mode=fingers", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("dexdrummer: error:")


def test_the_perturbed_stage_carries_the_perturbation(unimanual_cfg):
    p = Perturbation(stick_mass_scale=1.05, stick_friction_scale=0.95, grip_offset_m=0.002)
    env = make_perturbed_env(replace(unimanual_cfg, stroke="fingers"), p, seed=0)
    env.reset()
    task, physics = env.task, env.physics
    m = physics.model
    assert m.body_mass[task._stick_body] == pytest.approx([0.05 * 1.05])
    assert np.allclose(task._nominal_friction, 0.95)
    hand = physics.bind([g for g in task.hands[0].mjcf_model.find_all("geom") if g.contype != 0]).element_id
    touching = hand[m.geom_contype[hand] != 0]
    assert np.allclose(m.geom_friction[touching, 0], 0.95)  # the larger of the two is the contact's
    spec = task.grasp_spec
    from dexdrummer.envs.task import SongTask

    nominal = SongTask(replace(unimanual_cfg, stroke="fingers")).grasp_spec
    moved = nominal.fulcrum_in_palm - spec.fulcrum_in_palm
    axis = nominal.axis_in_palm / np.linalg.norm(nominal.axis_in_palm)
    assert moved == pytest.approx(0.002 * axis)  # gripped 2 mm nearer the tip: the stick 2 mm further back


def test_no_perturbation_is_the_unperturbed_check_and_reading_noise_moves_it(unimanual_cfg):
    from dexdrummer.envs.grasp_check import check_finger_strokes

    (plain,) = check_finger_strokes(unimanual_cfg, rates_hz=(4.0,), duration_s=2.0)
    (same,) = check_finger_strokes(unimanual_cfg, rates_hz=(4.0,), duration_s=2.0, perturbation=Perturbation(seed=7))
    (noisy,) = check_finger_strokes(unimanual_cfg, rates_hz=(4.0,), duration_s=2.0,
                                    perturbation=Perturbation(joint_noise_rad=0.001, seed=1))
    assert same == plain
    assert noisy.tip_peak_to_peak_mm != plain.tip_peak_to_peak_mm


# The table's three random cases (every factor within issue 37's bounds, seeds 100-102), measured
# over 20 s as docs/grip.md's goals are (over 8 s the 2 Hz swing's peak to peak is smaller: 49.0
# and 49.2 mm for seeds 101 and 102, so a shorter check would not measure the goal).
RANDOM_CASES = slice(-3, None)


@pytest.mark.slow
def test_finger_strokes_meet_their_goals_under_three_seeded_perturbations(unimanual_cfg):
    """Issue 37: at 2 Hz the tip swings >= 50 mm and every stroke hits once, at 4 Hz >= 30 mm likewise
    (95 % of cycles with exactly one hit, issue 13's goal), on the unimanual task. Measured
    (docs/notes/finger_stroke_robustness.md), seeds 100 / 101 / 102: 2 Hz swing 52.4 / 50.5 / 50.5 mm,
    40 of 40 cycles one hit each; 4 Hz 42.8 / 41.0 / 40.9 mm, 79 of 80; impact >= 0.639 m/s, hold
    1.0, drift <= 4.09 mm, middle / ring >= 0.517. The bimanual task's right hand misses the 2 Hz
    swing in seed 101 (the next test)."""
    from dexdrummer.envs.finger_robustness import run_table

    rows = run_table(unimanual_cfg, table_cases()[RANDOM_CASES], rates_hz=(2.0, 4.0), duration_s=20.0)
    assert len(rows) == 6
    for row in rows:
        assert set(row.goals) == {"swing", "one_hit", "impact", "hold", "drift", "back_contact"}
        assert all(row.goals.values()), (row.case, row.report)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="issue 37 goal not met: the bimanual right hand's 2 Hz swing under seed 101 "
                                       "is 49.5 mm against 50 (docs/notes/finger_stroke_robustness.md)")
def test_the_bimanual_right_hands_two_hertz_swing_under_seed_101_reaches_fifty_mm(bimanual_cfg):
    from dexdrummer.envs.grasp_check import check_finger_strokes

    case = table_cases()[RANDOM_CASES][1]
    assert case.seed == 101
    (r,) = check_finger_strokes(bimanual_cfg, rates_hz=(2.0,), duration_s=20.0, perturbation=case)
    assert r.single_hit_cycles == r.cycles == 40  # every stroke hits once: met (40 of 40)
    assert r.tip_peak_to_peak_mm >= 50.0  # measured 49.5 mm: NOT met
