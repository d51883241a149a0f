"""The finger stroke primitive: press profiles and the joints they move."""

import numpy as np
import pytest

from dexdrummer.envs.models.dg5f import FINGER_NAMES, FINGERS, JOINT_NAMES, STROKE_FINGERS
from dexdrummer.planning.finger_stroke import (FingerJoints, FingerStrokeParams, finger_offsets, finger_profiles,
                                               periodic_profile, score_profile, stroke_intervals, stroke_offsets)

HAND = STROKE_FINGERS  # the hand's joint layout, which the planner takes as data (it imports no model)


def test_the_flexion_table_is_the_hand_s():
    for f, name in FINGER_NAMES.items():
        assert [JOINT_NAMES[i] for i in HAND.flexion[name]] == [j.name for j in FINGERS[f] if j.kind == "flex"]
        assert all(HAND.finger_of_joint[JOINT_NAMES.index(j.name)] == f - 1 for j in FINGERS[f])
    assert HAND.n_joints == len(JOINT_NAMES)


def test_strokes_follow_the_joint_layout_they_are_given():
    """A hand without a little finger (its four joints gone): the offsets fit its 16 joints, and a
    stroke that names the little finger is refused."""
    reduced = FingerJoints(flexion={k: v for k, v in HAND.flexion.items() if k != "little"},
                           finger_of_joint=HAND.finger_of_joint[:16])
    p = FingerStrokeParams(strike={"middle": 0.12}, top={"ring": -0.2})
    s = np.array([1.0, 0.0])
    assert np.array_equal(finger_offsets(s, p, reduced), finger_offsets(s, p, HAND)[:, :16])
    with pytest.raises(ValueError, match="no little finger"):
        finger_offsets(np.array([1.0]), FingerStrokeParams(strike={"little": 0.1}), reduced)


def test_periodic_profile_presses_at_each_strike_and_releases_between():
    rate = 4.0
    strikes = np.arange(1, 9) / rate
    assert np.allclose(periodic_profile(strikes, rate), 1.0)
    assert np.allclose(periodic_profile(strikes - 0.5 / rate, rate), 0.0, atol=1e-12)
    # It reverses sharply at a strike: the same value just before and just after.
    assert periodic_profile(np.array([0.25 - 1e-3]), rate) == pytest.approx(periodic_profile(np.array([0.25 + 1e-3]), rate))


def test_score_profile_waits_at_the_top_through_long_gaps():
    hits = np.array([1.0, 1.25, 3.0])
    t = np.array([1.0, 1.125, 1.25, 2.0, 2.5, 3.0, 4.0])
    s = score_profile(t, hits, max_stroke_s=0.5)
    assert s[0] == pytest.approx(1.0) and s[2] == pytest.approx(1.0) and s[5] == pytest.approx(1.0)
    assert s[1] == pytest.approx(0.0, abs=1e-12)  # half-way between two close strikes: the top
    assert s[3] == 0.0 and s[6] == 0.0  # a long gap and after the last strike: held at the top
    assert 0.0 < score_profile(np.array([2.9]), hits, 0.5)[0] < 1.0  # coming down for the strike at 3 s


def test_score_profile_makes_the_first_strike_a_full_stroke():
    """A song's first strike is a whole stroke (up from the head, a downstroke from the top), the
    stick resting as at a strike before it; a long lead-in divides by no zero-length stroke."""
    hits = np.array([1.0, 1.25])
    t = np.array([-0.1, 0.0, 0.5, 0.5 + 1e-9, 0.75, 0.875, 1.0])
    with np.errstate(all="raise"):
        s = score_profile(t, hits, max_stroke_s=0.5)
    assert np.all(s[:3] == 1.0) and s[3] == pytest.approx(1.0) and s[4] == pytest.approx(0.0, abs=1e-12)
    assert 0.0 < s[5] < 1.0 and s[6] == pytest.approx(1.0)
    # the downstroke into the first strike is that into any strike after a long gap
    later = score_profile(np.array([10.875]), np.r_[hits[0] - 9.0, hits + 10.0], max_stroke_s=0.5)
    assert later[0] == pytest.approx(s[5])


def test_offsets_take_each_finger_s_strike_and_top_values():
    p = FingerStrokeParams(strike={"middle": 0.12, "ring": 0.0}, top={"index": 0.15, "ring": -0.2})
    strike, top = finger_offsets(np.array([1.0, 0.0]), p, HAND)
    for name in ("3_2", "3_3", "3_4"):
        assert strike[JOINT_NAMES.index(name)] == pytest.approx(0.12) and top[JOINT_NAMES.index(name)] == 0.0
    for name in ("2_2", "2_3", "2_4"):
        assert top[JOINT_NAMES.index(name)] == pytest.approx(0.15) and strike[JOINT_NAMES.index(name)] == 0.0
    assert top[JOINT_NAMES.index("4_3")] == pytest.approx(-0.2)
    for name in ("1_1", "1_2", "2_1", "3_1", "4_1", "5_1"):  # the positioning joints stay put
        assert strike[JOINT_NAMES.index(name)] == 0.0 and top[JOINT_NAMES.index(name)] == 0.0
    half = finger_offsets(np.array([0.5]), p, HAND)[0]
    assert half[JOINT_NAMES.index("3_3")] == pytest.approx(0.06) and half[JOINT_NAMES.index("2_2")] == pytest.approx(0.075)


def test_a_finger_may_take_one_offset_per_flexion_joint():
    p = FingerStrokeParams(strike={"ring": [0.1, -0.05, 0.0]}, top={"thumb": [0.02, -0.03]})
    strike, top = finger_offsets(np.array([1.0, 0.0]), p, HAND)
    assert [strike[JOINT_NAMES.index(n)] for n in ("4_2", "4_3", "4_4")] == pytest.approx([0.1, -0.05, 0.0])
    assert [top[JOINT_NAMES.index(n)] for n in ("1_3", "1_4")] == pytest.approx([0.02, -0.03])
    assert top[JOINT_NAMES.index("4_2")] == 0.0 and strike[JOINT_NAMES.index("1_3")] == 0.0


def test_a_finger_with_its_own_lead_presses_that_much_ahead_of_the_others():
    rate = 4.0
    p = FingerStrokeParams(strike={"middle": 0.1, "index": 0.1}, top={}, lead_s=0.01, finger_lead_s={"middle": 0.03})
    t = np.linspace(0.0, 1.0, 41)
    press = finger_profiles(lambda tt: periodic_profile(tt, rate), t, p)
    assert press.shape == (41, 5)
    assert np.allclose(press[:, 2], periodic_profile(t + 0.04, rate))  # the middle: 10 + 30 ms ahead
    assert np.allclose(press[:, 1], periodic_profile(t + 0.01, rate))  # the index: the stroke's lead only
    offsets = finger_offsets(press, p, HAND)
    assert np.allclose(offsets[:, JOINT_NAMES.index("3_3")], 0.1 * press[:, 2])
    assert np.allclose(offsets[:, JOINT_NAMES.index("2_2")], 0.1 * press[:, 1])
    # With no leads of their own every finger shares the one profile, as before.
    same = FingerStrokeParams(strike={"middle": 0.1}, top={"ring": -0.2})
    shared = periodic_profile(t + same.lead_s, rate)
    assert np.allclose(finger_offsets(finger_profiles(lambda tt: periodic_profile(tt, rate), t, same), same, HAND),
                       finger_offsets(shared, same, HAND))


def test_a_stroke_s_shape_narrows_the_press_about_the_strike():
    """``shape`` raises every finger's press to a power: the strike and the top stay where they
    are, and in between a shape above 1 presses less (a quicker downstroke from a longer top)."""
    rate, t = 2.0, np.linspace(0.0, 1.0, 81)
    press = lambda tt: periodic_profile(tt, rate)  # noqa: E731
    plain = FingerStrokeParams(strike={"middle": 0.1}, top={"ring": -0.2}, lead_s=0.01)
    narrow = FingerStrokeParams(strike={"middle": 0.1}, top={"ring": -0.2}, lead_s=0.01, shape=2.0)
    s1, s2 = finger_profiles(press, t, plain), finger_profiles(press, t, narrow)
    assert np.allclose(s2, s1 ** 2)
    between = (s1 > 1e-6) & (s1 < 1 - 1e-6)
    assert np.all(s2[between] < s1[between])
    at = np.isclose(s1, 1.0) | np.isclose(s1, 0.0, atol=1e-12)
    assert np.allclose(s2[at], s1[at], atol=1e-12)
    # The fast form takes its own shape, or the slow one's where it names none.
    both = FingerStrokeParams(shape=1.5, fast={"lead_s": 0.02})
    assert both.fast_form().shape == 1.5
    assert FingerStrokeParams(shape=1.5, fast={"shape": 1.0}).fast_form().shape == 1.0
    # Rounding below zero at the top gives no NaN.
    assert np.isfinite(finger_profiles(lambda tt: np.full_like(tt, -1e-17), t, narrow)).all()


def test_the_stroke_length_changes_smoothly_from_one_tempo_to_the_next():
    hits = np.array([1.0, 1.5, 1.75, 2.0, 4.0])
    mids = np.array([0.75, 1.25, 1.625, 1.875, 3.0, 4.25])
    assert np.allclose(stroke_intervals(mids, hits, 0.5), [0.5, 0.5, 0.25, 0.25, 0.5, 0.5])
    # No jump at a strike, wherever the sample falls against it: a form never flips on rounding.
    for hit in hits:
        near = stroke_intervals(np.array([hit - 1e-9, hit, hit + 1e-9]), hits, 0.5)
        assert np.ptp(near) < 1e-6
    assert np.allclose(stroke_intervals(np.array([0.0, 9.0]), np.array([]), 0.5), 0.5)


def test_fast_strokes_take_the_fast_form_and_slow_ones_the_slow_form():
    rate, t = 4.0, np.linspace(0.0, 1.0, 41)
    press = lambda tt: periodic_profile(tt, rate)  # noqa: E731
    slow = FingerStrokeParams(strike={"middle": 0.1}, top={"ring": -0.2}, lead_s=0.01)
    both = FingerStrokeParams(strike={"middle": 0.1}, top={"ring": -0.2}, lead_s=0.01,
                              fast={"strike": {"middle": 0.2}, "lead_s": 0.02})
    fast = FingerStrokeParams(strike={"middle": 0.2}, top={"ring": -0.2}, lead_s=0.02)
    assert both.fast_form() == fast
    # Each form to the last bit at its own end, so that the fast stroke's figures do not move with
    # the slow form's settings (the 4 Hz check's did, by 0.03 m/s, when the blend was slow + w (fast - slow))
    assert np.array_equal(stroke_offsets(press, t, both, 0.5, HAND), stroke_offsets(press, t, slow, 0.5, HAND))
    assert np.array_equal(stroke_offsets(press, t, both, 0.2, HAND), stroke_offsets(press, t, fast, 0.2, HAND))
    mid = stroke_offsets(press, t, both, 0.375, HAND)  # half-way between 0.25 and 0.5
    assert np.allclose(mid, (stroke_offsets(press, t, slow, 1, HAND) + stroke_offsets(press, t, fast, 1, HAND)) / 2)
    # With no fast form every tempo plays the one stroke, as before.
    assert np.allclose(stroke_offsets(press, t, slow, 0.1, HAND), finger_offsets(finger_profiles(press, t, slow), slow, HAND))


def test_impossible_stroke_parameters_are_refused():
    with pytest.raises(ValueError, match="fast: unknown keys"):
        FingerStrokeParams(fast={"lift": 0.1})
    with pytest.raises(ValueError, match="fast.strike.ring"):
        FingerStrokeParams(fast={"strike": {"ring": 2.0}})
    with pytest.raises(ValueError, match="fast_interval_s"):
        FingerStrokeParams(fast={"lead_s": 0.02}, fast_interval_s=0.5, slow_interval_s=0.25)
    with pytest.raises(ValueError, match="finger_lead_s"):
        FingerStrokeParams(finger_lead_s={"wrist": 0.01})
    with pytest.raises(ValueError, match="finger_lead_s.ring"):
        FingerStrokeParams(finger_lead_s={"ring": 0.5})
    with pytest.raises(ValueError, match="strike.ring"):
        FingerStrokeParams(strike={"ring": 2.0})
    with pytest.raises(ValueError, match="one per flexion joint"):
        HAND.check(FingerStrokeParams(top={"thumb": [0.1, 0.0, 0.0]}))  # the thumb flexes at two joints
    with pytest.raises(ValueError, match="fast.strike.ring: one offset or one per flexion joint"):
        HAND.check(FingerStrokeParams(fast={"strike": {"ring": [0.1, 0.0]}}))
    with pytest.raises(ValueError, match="top.index"):
        FingerStrokeParams(top={"index": [0.1, 1.5, 0.0]})
    with pytest.raises(ValueError, match="unknown finger"):
        FingerStrokeParams(top={"pinky": 0.1})
    with pytest.raises(ValueError, match="max_stroke_s"):
        FingerStrokeParams(max_stroke_s=0.0)
    with pytest.raises(ValueError, match="shape"):
        FingerStrokeParams(shape=0.0)
    with pytest.raises(ValueError, match="head_pitch_deg"):
        FingerStrokeParams(head_pitch_deg=90.0)
    with pytest.raises(ValueError, match="fast.shape"):
        FingerStrokeParams(fast={"shape": 9.0})


def test_a_null_fast_form_leaves_one_stroke_at_every_tempo():
    """`planner.fingers.fast=null` turns the default planner's fast form off (an override of {}
    would merge into it and keep it)."""
    from dexdrummer.config import compose
    from dexdrummer.planning.actions import finger_params

    assert finger_params(compose([])).fast
    one = finger_params(compose(["planner.fingers.fast=null"]))
    assert one.fast == {} and one.fast_form() == one
