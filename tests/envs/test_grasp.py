"""The grasp through 20 s of scripted strikes at 2 Hz (slow: several seconds of wall time each)."""

from dataclasses import replace

import numpy as np
import pytest

from dexdrummer.envs.grasp_check import check_grasp


def arm_grip_text(drop: str | None = None) -> str:
    """five_finger.yaml without its finger_stroke block (and without the top-level key ``drop``):
    the grip as arm strokes hold it, for a test to add its own settings to."""
    from dexdrummer.envs.grasp import CONF_DIR

    rows, in_block = [], False
    for row in (CONF_DIR / "five_finger.yaml").read_text().splitlines():
        in_block = row.startswith("finger_stroke:") or (in_block and row.startswith((" ", "#")))
        if not in_block and not (drop and row.startswith(drop + ":")):
            rows.append(row)
    return "\n".join(rows) + "\n"


@pytest.mark.slow
@pytest.mark.parametrize("task", ["unimanual_exercise", "bimanual_song"])
@pytest.mark.parametrize("mode", ["reactive", "fixed"])
def test_grasp_holds_through_twenty_seconds_of_strikes(request, task, mode):
    cfg = request.getfixturevalue("unimanual_cfg" if task.startswith("uni") else "bimanual_cfg")
    r = check_grasp(replace(cfg, grasp_mode=mode), duration_s=20.0, rate_hz=2.0)
    assert r.strikes == 38
    assert r.hold_ratio == [1.0] * cfg.n_hands
    assert max(r.max_drift_mm) < 12.0  # 8.2-9.6 mm measured (issue 13 asks for 10)
    # Every strike lands, with exactly one hit.
    assert r.hits == [r.strikes] * cfg.n_hands and r.single_hit_strikes == r.hits


def test_reactive_hand_holding_its_targets_equals_the_fixed_grasp(unimanual_cfg):
    a = check_grasp(replace(unimanual_cfg, grasp_mode="reactive"), duration_s=2.0)
    b = check_grasp(replace(unimanual_cfg, grasp_mode="fixed"), duration_s=2.0)
    assert np.allclose(a.max_drift_mm, b.max_drift_mm) and a.hits == b.hits


@pytest.mark.slow
def test_a_finer_physics_step_stiffens_the_pads_and_the_stick_creeps_less(unimanual_cfg):
    """The hand-stick contacts take the stiffest time constant the step allows (twice the step):
    at 0.5 ms the stick creeps along matched.yaml's pinch a third as fast as at 1 ms (on
    five_finger.yaml, whose drift is mostly slip while the pads unload, two thirds)."""
    from dexdrummer.envs.composer_env import make_composer_env

    unimanual_cfg = replace(unimanual_cfg, grasp="matched")
    fine = replace(unimanual_cfg, physics_timestep=0.0005)
    env = make_composer_env(fine, seed=0)
    m = env.physics.model
    pad = [i for i in range(m.ngeom) if m.geom(i).name.endswith("pad_1")][0]
    assert m.geom_solref[pad, 0] == pytest.approx(0.001)
    coarse_drift = max(check_grasp(unimanual_cfg, duration_s=10.0).max_drift_mm)
    fine_drift = max(check_grasp(fine, duration_s=10.0).max_drift_mm)
    assert fine_drift < 0.5 * coarse_drift


def test_finger_strokes_strike_with_the_arm_still(unimanual_cfg):
    from dexdrummer.envs.grasp_check import check_finger_strokes

    (r,) = check_finger_strokes(unimanual_cfg, rates_hz=(4.0,), duration_s=2.0)
    d = r.to_dict()
    assert set(d) == {"rate_hz", "cycles", "hits", "single_hit_cycles", "tip_peak_to_peak_mm", "rotation_deg",
                      "impact_speed_mean", "hold_ratio", "max_drift_mm", "finger_contact_fraction"}
    assert r.cycles == 8
    # The fingers alone swing the tip a drummer's finger stroke onto the head (measured 7 of 8 cycles
    # one hit, 0.76 m/s, 33.8 mm; the first cycle sets the stroke in).
    assert r.single_hit_cycles >= 6 and r.impact_speed_mean > 0.35 and r.tip_peak_to_peak_mm > 30.0
    assert r.hold_ratio == 1.0
    assert set(r.finger_contact_fraction) == {"thumb", "index", "middle", "ring", "little"}
    fraction = r.finger_contact_fraction
    assert fraction["thumb"] > 0.9 and fraction["index"] > 0.8 and fraction["middle"] > 0.4  # measured 0.75


def test_the_grip_file_sets_the_pads_torsion_and_a_free_pivot_lets_the_fingers_turn_the_stick(
        unimanual_cfg, tmp_path):
    from dexdrummer.envs.composer_env import make_composer_env
    from dexdrummer.envs.grasp_check import check_finger_strokes
    from dexdrummer.envs.grasp import CONF_DIR

    def pad_torsion(cfg):
        env = make_composer_env(cfg, seed=0)
        m, stick = env.physics.model, env.physics.bind(env.task.sticks[0].body).element_id
        grip = [g for g in range(m.ngeom) if m.geom_condim[g] == 6 and (m.geom_bodyid[g] == stick or m.geom_contype[g])]
        return set(map(tuple, np.round(m.geom_friction[grip, 1:], 6)))

    # Torsional and rolling friction: the two-point pinch needs the brake and its rolling friction;
    # the five-finger grip pivots freely and has none to roll against (GraspSpec.pad_rolling).
    assert pad_torsion(replace(unimanual_cfg, grasp="matched")) == {(0.01, 0.005)}
    five = replace(unimanual_cfg, grasp="five_finger")
    assert pad_torsion(five) == {(0.002, 0.0)}
    # The same grip with matched's torsional brake: the fingers drag the stick more than they turn it
    # (32 mm of tip travel at 4 Hz against 58 mm; 18 against 57 when the pads had rolling friction).
    braked = tmp_path / "braked.yaml"
    braked.write_text((CONF_DIR / "five_finger.yaml").read_text().replace("pad_torsion: 0.002", "pad_torsion: 0.01"))
    (free,) = check_finger_strokes(five, rates_hz=(4.0,), duration_s=2.0)
    (brake,) = check_finger_strokes(replace(five, grasp=str(braked)), rates_hz=(4.0,), duration_s=2.0)
    assert free.tip_peak_to_peak_mm > 1.5 * brake.tip_peak_to_peak_mm


def test_finger_strokes_need_the_reactive_grasp(unimanual_cfg):
    from dexdrummer.envs.grasp_check import check_finger_strokes

    with pytest.raises(ValueError, match="reactive"):
        check_finger_strokes(replace(unimanual_cfg, grasp_mode="fixed"), duration_s=1.0)


@pytest.mark.parametrize("args", [["mode=nosuch"], ["mode=fingers", "rate_hz=0"], ["mode=fingers", "duration_s=abc"]])
def test_grasp_check_bad_options_are_one_line_and_exit_2(capsys, args):
    from dexdrummer.cli import main

    assert main(["grasp-check", "task=unimanual_exercise", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("dexdrummer: error:")


def test_grasp_synth_writes_a_grasp_file_the_stage_loads(tmp_path, capsys):
    from dexdrummer.cli import main
    from dexdrummer.envs.grasp import load_grasp

    out = tmp_path / "g.yaml"
    assert main(["grasp-synth", "n_starts=2", "top=1", f"out={out}"]) == 0
    g = load_grasp(str(out))
    assert g.squeeze == "torque" and g.hand_qpos.shape == (20,)
    assert out.read_text().startswith("# Written by `dexdrummer grasp-synth n_starts=2 seed=0 top=1`")
    assert main(["grasp-synth", f"out={tmp_path}"]) == 2  # a directory is not a grasp file


def test_the_back_fingers_contacts_yield_as_the_grip_file_asks_and_keep_the_sticks_friction(unimanual_cfg, tmp_path):
    from dexdrummer.envs.composer_env import make_composer_env
    from dexdrummer.envs.config import VariationConfig
    from dexdrummer.envs.models.contact import grip_solref

    soft = tmp_path / "soft.yaml"
    soft.write_text(arm_grip_text(drop="back_timeconst") + "back_timeconst: 0.02\n")
    cfg = replace(unimanual_cfg, grasp=str(soft), variation=VariationConfig(stick_friction=0.2))
    env = make_composer_env(cfg, seed=3)
    env.reset()
    m = env.physics.model
    hand = env.task.hands[0]
    back = env.physics.bind(hand.link_geoms(4)).element_id  # the ring finger's links
    pinch = env.physics.bind(hand.link_geoms(2)).element_id  # the index's
    assert np.allclose(m.geom_solref[back], (0.02, 1.0)) and np.all(m.geom_priority[back] > 0)
    assert np.allclose(m.geom_solref[pinch], grip_solref(cfg.physics_timestep)) and np.all(m.geom_priority[pinch] == 0)
    # The softened links' priority makes their friction the contact's, so they take the varied
    # stick's when it is the larger, as MuJoCo does between equals.
    stick = m.geom_friction[env.physics.bind(env.task.sticks[0].geoms).element_id, 0].max()
    assert np.allclose(m.geom_friction[back, 0], max(1.0, stick))
    drawn = []
    for seed in range(6):  # draws above and below the hand's 1.0
        env.task.initialize_episode(env.physics, np.random.RandomState(seed))
        drawn.append(m.geom_friction[env.physics.bind(env.task.sticks[0].geoms).element_id, 0].max())
        assert np.allclose(m.geom_friction[back, 0], max(1.0, drawn[-1]))
    assert min(drawn) < 1.0 < max(drawn)


@pytest.mark.parametrize("entry", ["back_timeconst: 0.5", "back_timeconst: 0.0001", "back_timeconst: soft",
                                   "pad_torsion: null", "flex_kv: stiff", "no_such_key: 1",
                                   "finger_stroke: {hand_qpos: 1}", "finger_stroke: {flex_kp: [1, 2]}",
                                   "finger_stroke: {squeeze_torque: [0.3, 0.3, 0.3, 0.9, 0.1]}", "finger_stroke: soft",
                                   "finger_stroke: {back_timeconst: 0.5}"])
def test_a_grip_file_value_of_the_wrong_kind_is_a_config_error(tmp_path, entry):
    from dexdrummer.config import ConfigError
    from dexdrummer.envs.grasp import load_grasp

    key = entry.split(":")[0]
    bad = tmp_path / "bad.yaml"
    bad.write_text(arm_grip_text(drop=key) + f"{entry}\n")
    with pytest.raises(ConfigError, match="bad.yaml") as err:  # one line naming the file and what is wrong
        load_grasp(str(bad))
    assert "\n" not in str(err.value) and (key in str(err.value) or "stiff" in str(err.value))


def test_finger_strokes_hold_the_grip_with_its_finger_stroke_servo_settings(unimanual_cfg, tmp_path):
    """A grip file's finger_stroke block sets the servos and the back fingers' contacts for finger
    strokes only, on both hands; the joints and stick pose the fingers settle on are the grip's
    either way."""
    from dexdrummer.envs.composer_env import make_composer_env
    from dexdrummer.envs.grasp import flex_mask, load_grasp
    from dexdrummer.envs.models.contact import grip_solref

    grip = tmp_path / "grip.yaml"
    grip.write_text(arm_grip_text() + "finger_stroke:\n  flex_kp: [20, 20, 40, 3, 40]\n"
                    "  squeeze_torque: [0.3, 0.3, 0.2, 0.35, 0.15]\n  back_timeconst: 0.02\n")
    spec = load_grasp(str(grip))
    assert spec.for_stroke("arm") is spec and spec.flex_kp == (20, 20, 40, 40, 40) and spec.back_timeconst is None
    for side in (spec, spec.mirrored()):
        held = side.for_stroke("fingers")
        assert held.flex_kp == (20, 20, 40, 3, 40) and held.squeeze_torque[3] == 0.35 and held.flex_kv == spec.flex_kv
        assert held.back_timeconst == 0.02
        assert np.array_equal(held.hand_qpos, spec.hand_qpos) and np.array_equal(held.axis_in_palm, side.axis_in_palm)
    hand = spec.hand_model
    ring = np.flatnonzero(flex_mask(spec) & (np.array(hand.finger_of_joint) == hand.finger_names.index("ring")))
    for stroke, kp, solref in (("arm", 40.0, grip_solref(unimanual_cfg.physics_timestep)), ("fingers", 3.0, (0.02, 1.0))):
        env = make_composer_env(replace(unimanual_cfg, grasp=str(grip), stroke=stroke), seed=0)
        env.reset()
        for hand in env.task.hands:
            act = env.physics.bind(hand.actuators).element_id[ring]
            assert np.allclose(env.physics.model.actuator_gainprm[act, 0], kp)
            links = env.physics.bind(hand.link_geoms(4)).element_id  # the ring finger's
            assert np.allclose(env.physics.model.geom_solref[links], solref)


def test_the_grips_finger_stroke_settings_keep_the_back_fingers_on_the_shaft(unimanual_cfg, tmp_path):
    """The default grip holds finger strokes with its finger_stroke settings (yielding back-finger
    contacts, a spring of a ring) and strikes with the default stroke (a slow and a fast form);
    held as for arm strokes and struck with the stroke grasp-synth tries (FingerStrokeParams'
    defaults), the same grip touches the shaft only at the stroke's ends. Both at 2 and 4 Hz."""
    from dexdrummer.envs.grasp_check import check_finger_strokes
    from dexdrummer.planning.finger_stroke import FingerStrokeParams

    firm = tmp_path / "firm.yaml"
    firm.write_text(arm_grip_text())
    rates = (2.0, 4.0)
    # 3 s: over 2 s the slow form's ring (planner.fingers.lead_s -0.06) touched 0.43 against 0.215,
    # twice to the last digit, a bound met exactly
    stiff = check_finger_strokes(replace(unimanual_cfg, grasp=str(firm)), rates_hz=rates, duration_s=3.0,
                                 stroke=FingerStrokeParams())
    follow = check_finger_strokes(unimanual_cfg, rates_hz=rates, duration_s=3.0)  # the default planner's stroke
    for s, f in zip(stiff, follow):
        # measured 6 of 6 and 11 of 12 cycles with one hit
        assert f.hold_ratio == 1.0 and f.single_hit_cycles >= 0.75 * f.cycles and f.tip_peak_to_peak_mm > 30.0
        # measured middle / ring 0.78 / 0.49 at 2 Hz and 0.74 / 0.47 at 4 Hz, against 0.23 / 0.19 and 0.16 / 0.12
        for finger in ("middle", "ring"):
            assert f.finger_contact_fraction[finger] > 0.4
            assert f.finger_contact_fraction[finger] > 2 * s.finger_contact_fraction[finger]
