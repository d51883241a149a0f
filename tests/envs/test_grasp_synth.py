"""Grasp synthesis and the five-finger grip it wrote (conf/grasps/five_finger.yaml)."""

from dataclasses import replace

import numpy as np
import pytest

from dexdrummer.config import ConfigError
from dexdrummer.envs import grasp as grasp_lib
from dexdrummer.envs import grasp_synth, grasp_trials


@pytest.fixture(scope="module")
def model():
    return grasp_synth.GripModel()


def test_the_shipped_grip_touches_with_all_five_fingers_and_nothing_sinks_in(model):
    g = grasp_lib.load_grasp("five_finger")
    model.set(g.hand_qpos, g.fulcrum_in_palm, g.axis_in_palm)
    gaps = {}
    for name, geoms in {"thumb": ["pad_1"], "index": ["geom_2_3"], "middle": ["geom_3_3", "geom_3_4"],
                        "ring": ["geom_4_3", "geom_4_4"], "little": ["geom_5_3", "geom_5_4"]}.items():
        gaps[name] = min(model.gap(model.geom[n])[0] for n in geoms)
    assert all(-0.0011 < v < 0.0001 for v in gaps.values()), gaps  # each finger touches the shaft
    worst = min(model.gap(gid, sg, distmax=0.01)[0] for gid in model.geom.values() for sg in model.stick_geoms)
    assert worst > -0.0011  # no link more than 1 mm into the stick


def test_the_search_from_the_shipped_grips_start_finds_its_contacts(model):
    """Start 61 of seed 1, which wrote the grasp file, finds a grip with its contacts: every finger
    on the shaft, each at the file's place along it, nothing sunk in. Not its joint angles: the
    search's solutions form a manifold (25 variables, 17 asks), and which point of it a start
    reaches follows the path, which 1e-12 on the start changes (docs/notes/developers_log.md)."""
    c = grasp_synth.synthesise(seed=1, starts=[61], model=model)[0]
    g = grasp_lib.load_grasp("five_finger")
    ax = g.axis_in_palm
    shipped = grasp_synth.describe(model, np.r_[g.hand_qpos, g.fulcrum_in_palm, np.arccos(ax[2]),
                                                np.arctan2(ax[0], ax[1])], 0.0, start=61)
    assert c.all_touch and shipped.all_touch
    for finger, along in shipped.positions_mm.items():
        assert abs(c.positions_mm[finger] - along) < 1.0, (finger, c.positions_mm, shipped.positions_mm)
    assert c.worst_penetration_mm <= 1.0 and shipped.worst_penetration_mm <= 1.0


def test_a_small_search_meets_its_constraints_or_reports_the_gap(model):
    cands = grasp_synth.synthesise(n_starts=3, seed=0, max_nfev=40, model=model)
    assert [round(c.cost, 6) for c in cands] == sorted(round(c.cost, 6) for c in cands)
    assert sorted(c.start for c in cands) == [0, 1, 2]
    best = cands[0]
    # The fulcrum contacts sit at the stick's fulcrum, the back fingers on the butt side.
    assert abs(best.positions_mm["thumb"]) < 25 and abs(best.positions_mm["index"]) < 25
    assert all(best.positions_mm[f] < 0 for f in ("middle", "ring"))
    assert np.isclose(np.linalg.norm(best.axis_in_palm), 1.0)
    lo, hi = model.lo, model.hi
    assert np.all(best.hand_qpos >= lo - 1e-9) and np.all(best.hand_qpos <= hi + 1e-9)


def test_the_grip_settles_on_the_stage_with_the_back_fingers_on_the_stick(unimanual_cfg):
    from dexdrummer.envs.composer_env import make_composer_env

    env = make_composer_env(replace(unimanual_cfg, grasp="five_finger"), seed=0)
    env.reset()
    task = env.task
    # Thumb, index, middle and ring on the stick; the little finger, on its stiff back-finger servo
    # with 0.15 N m, settles just off it (grasp_trials.DEFAULT_SQUEEZE; docs/notes/developers_log.md).
    assert task.finger_contacts(env.physics)[0].tolist()[:4] == [True] * 4
    assert task.settled.settle_move_m[0] < 0.005
    # The squeeze is a torque, not a servo error of milliradians: at rest no flexion servo pulls
    # the fingers open or presses much harder than its set torque (the index's knuckle carries the
    # stick's weight on top of its squeeze: 0.41 of 0.3 N m), and the fulcrum's thumb and index
    # flexions press with most of theirs (the stick re-seats after the re-reference, so the back
    # fingers share the load unevenly).
    import mujoco

    mujoco.mj_forward(env.physics.model.ptr, env.physics.data.ptr)
    force = env.physics.data.actuator_force[task._hand_act[0]]
    want = grasp_lib.squeeze_torques(task.grasp_spec)
    flex = np.array(grasp_lib.default_hand_model().flex_mask)
    assert np.all(force[flex] > -0.05) and np.all(force[flex] < want[flex] + 0.15)
    fulcrum = [grasp_lib.default_hand_model().joint_names.index(n) for n in ("1_3", "1_4", "2_2", "2_3")]
    assert force[fulcrum].mean() > 0.6 * want[fulcrum].mean()


def test_trials_rank_a_grip_that_holds_above_one_that_does_not(model):
    good = grasp_lib.load_grasp("five_finger")
    held = grasp_synth.Candidate(good.hand_qpos, good.fulcrum_in_palm, good.axis_in_palm, cost=0.0)
    opened = grasp_synth.Candidate(np.where(np.array(grasp_lib.default_hand_model().flex_mask), 0.0, good.hand_qpos), good.fulcrum_in_palm,
                                   good.axis_in_palm, cost=0.0)
    a = grasp_trials.run_trials(model, held, grasp_trials.DEFAULT_SQUEEZE, duration_s=1.0)
    b = grasp_trials.run_trials(model, opened, grasp_trials.DEFAULT_SQUEEZE, duration_s=1.0)
    assert a.arm_hold > 0.95 and {"thumb", "index", "middle", "ring"} <= set(a.settled_fingers)
    assert b.arm_hold < 0.5 and a.score > b.score


def test_a_squeeze_beyond_the_rated_torque_is_a_config_error(tmp_path):
    text = (grasp_lib.CONF_DIR / "five_finger.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("squeeze_torque: [0.3, 0.3,", "squeeze_torque: [0.9, 0.3,"))
    with pytest.raises(ConfigError, match="rated"):
        grasp_lib.load_grasp(str(bad))


def test_a_pad_torsion_that_is_not_a_patch_size_is_a_config_error(tmp_path):
    text = (grasp_lib.CONF_DIR / "five_finger.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("pad_torsion: 0.002", "pad_torsion: 2"))  # millimetres, not metres
    with pytest.raises(ConfigError, match="pad_torsion"):
        grasp_lib.load_grasp(str(bad))


def test_back_sides_ask_which_side_of_the_shaft_each_back_finger_pushes_from(model):
    """The shipped grip's middle finger pushes the butt toward the palm (under it, turning the tip
    down) and its ring away from it: asking for that costs little, asking for the reverse a lot."""
    g = grasp_lib.load_grasp("five_finger")
    ax = g.axis_in_palm
    x = np.r_[g.hand_qpos, g.fulcrum_in_palm, np.arccos(ax[2]), np.arctan2(ax[0], ax[1])]
    c = grasp_synth.describe(model, x, 0.0, start=61)
    assert c.across["middle"] < -0.5 and c.across["ring"] > 0.2
    base = grasp_synth.residuals(model, x, grasp_synth.SynthesisTargets())
    as_is = grasp_synth.SynthesisTargets(back_sides={"middle": "palm", "ring": "away"})
    reverse = grasp_synth.SynthesisTargets(back_sides={"middle": "away", "ring": "palm"})
    r_as_is = grasp_synth.residuals(model, x, as_is)[len(base):]
    r_reverse = grasp_synth.residuals(model, x, reverse)[len(base):]
    assert len(r_as_is) == 2
    pushes = np.abs([c.across["middle"], c.across["ring"]])
    np.testing.assert_allclose(r_as_is, 10.0 * (1.0 - pushes), atol=0.06)  # across has 2 decimals
    assert np.all(r_reverse > 10.0) and np.all(r_as_is < 8.0)


def test_flex_margin_keeps_the_back_fingers_flexions_off_their_limits(model):
    g = grasp_lib.load_grasp("five_finger")
    ax = g.axis_in_palm
    x = np.r_[g.hand_qpos, g.fulcrum_in_palm, np.arccos(ax[2]), np.arctan2(ax[0], ax[1])]
    n_base = len(grasp_synth.residuals(model, x, grasp_synth.SynthesisTargets()))
    margin = grasp_synth.SynthesisTargets(flex_margin=0.35)
    r = grasp_synth.residuals(model, x, margin)[n_base:]
    assert len(r) == 9  # middle, ring and little: three flexions each
    ring_3 = grasp_lib.default_hand_model().joint_names.index("4_3")  # 1.46 rad in the shipped grip, its limit 1.571
    k = grasp_synth.BACK_FLEXIONS.index(ring_3)
    assert r[k] == pytest.approx(100.0 * (0.35 - (model.hi[ring_3] - g.hand_qpos[ring_3])), abs=1e-9)
    x_inside = x.copy()
    x_inside[grasp_synth.BACK_FLEXIONS] = 0.5 * (model.lo + model.hi)[grasp_synth.BACK_FLEXIONS]
    assert np.all(grasp_synth.residuals(model, x_inside, margin)[-9:] == 0.0)


def test_a_back_side_that_is_not_a_back_finger_or_a_side_is_a_config_error(capsys):
    from dexdrummer.cli import main

    assert main(["grasp-synth", "back_sides=thumb:palm", "n_starts=1", "out=/nonexistent/x.yaml"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "back_sides" in err[0] and "thumb" in err[0]
    assert main(["grasp-synth", "flex_margin=abc", "n_starts=1", "out=/nonexistent/x.yaml"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "flex_margin" in err[0] and "'abc'" in err[0]
    with pytest.raises(ValueError, match="flex_margin"):
        grasp_synth.SynthesisTargets(flex_margin=35.0)  # degrees, not radians
