"""Stick motion primitives: strikes at the strike points on time, lifts that grow with the gap."""

import numpy as np
import pytest

from dexdrummer.kit import load_kit_layout
from dexdrummer.music import Score, get_song
from dexdrummer.planning.hands import assign_hands
from dexdrummer.planning.primitives import STICK_TIP_TO_TAIL, PrimitiveParams, clearance_lift, kit_surfaces, stick_plan

LAYOUT = load_kit_layout("full")
POINTS = {p: LAYOUT.pieces[p].strike_point for p in LAYOUT.piece_names}
START = np.array([(0.57, -0.165, 0.735), (0.57, 0.165, 0.735)])
BASES = np.array([(0.0, -0.22), (0.0, 0.22)])
DT = 0.05


def plan_for(score, n_steps=None):
    a = assign_hands(score, POINTS, tuple(map(tuple, START)))
    n_steps = n_steps or int(score.end_s / DT) + 10
    return a, stick_plan(score, a.hand_of_hit, POINTS, START, BASES, n_steps, DT)


def test_every_hit_lands_on_its_strike_point_at_its_time():
    score = get_song("rock_hard").performance().quantise(DT)
    a, plan = plan_for(score)
    assert plan.tip.shape == plan.tail.shape == (2, plan.n_steps, 3)
    for i, hit in enumerate(score):
        k = int(round(hit.time_s / DT))
        assert np.allclose(plan.tip[a.hand_of_hit[i], k], POINTS[hit.piece], atol=1e-9)


def test_a_strike_bottoms_on_the_step_nearest_its_note_plus_the_strike_lead():
    # 1.01 s: nearest step 1.00 s; with the 20 ms lead (the tip meets the head about that long
    # before the bottom, which is planned through the surface) 1.05 s, whose crossing is nearer.
    score = Score.from_arrays([1.01], ["snare"])
    a = assign_hands(score, POINTS, tuple(map(tuple, START)))
    h = a.hand_of_hit[0]
    for lead, step in ((0.0, 20), (0.02, 21)):
        plan = stick_plan(score, a.hand_of_hit, POINTS, START, BASES, 40, DT, PrimitiveParams(strike_lead_s=lead))
        bottom = int(np.argmin(plan.tip[h, 5:30, 2])) + 5
        assert bottom == step and np.allclose(plan.tip[h, step], POINTS["snare"], atol=1e-9)


def test_the_tip_stays_above_the_line_between_strikes_and_lifts_with_the_gap():
    slow = Score.from_arrays([1.0, 2.0], ["snare", "snare"])
    fast = Score.from_arrays([1.0, 1.2], ["snare", "snare"])
    top = []
    for score in (slow, fast):
        a, plan = plan_for(score, 60)
        h = a.hand_of_hit[0] if a.hand_of_hit[0] == a.hand_of_hit[1] else None
        assert h is not None, "two slow strokes on one drum are one hand's"
        between = plan.tip[h, int(1.0 / DT):int(score.times[1] / DT) + 1, 2]
        assert np.all(between >= POINTS["snare"][2] - 1e-9)
        top.append(between.max() - POINTS["snare"][2])
    p = PrimitiveParams()
    assert top[0] == pytest.approx(p.max_lift * (1 + p.velocity_gain * (100 / 127 - 0.5)), rel=1e-6)
    assert top[1] < top[0]


def test_the_tail_keeps_the_stick_length_and_a_natural_pitch():
    _, plan = plan_for(get_song("jazz_hard").performance())
    stick = plan.tip - plan.tail
    assert np.allclose(np.linalg.norm(stick, axis=-1), STICK_TIP_TO_TAIL)
    pitch = np.degrees(np.arcsin(-stick[..., 2] / STICK_TIP_TO_TAIL))
    assert pitch.min() >= 15.0 - 1e-6 and pitch.max() <= 25.0 + 1e-6


def test_a_move_to_the_cymbal_lifts_over_its_rim_not_through_it():
    layout = load_kit_layout("pad_cymbal")
    points = {p: layout.pieces[p].strike_point for p in layout.piece_names}
    surfaces = kit_surfaces(layout)
    score = Score.from_arrays([1.0, 1.6], ["snare", "hihat"])  # pad, then the cymbal
    start = np.array([points["snare"]]) + [0.0, 0.0, 0.1]
    args = (score, np.array([0, 0]), points, start, BASES[:1], 60, DT)
    cymbal = layout.pieces["hihat"]
    c, n = np.asarray(cymbal.position), np.asarray(cymbal.normal)

    def lowest_over_cymbal(plan):
        tip = plan.tip[0, int(1.0 / DT) + 1:int(1.6 / DT)]
        rel = tip - c
        height = rel @ n
        over = np.linalg.norm(rel - height[:, None] * n, axis=1) < cymbal.radius
        far = np.linalg.norm((tip - points["hihat"])[:, :2], axis=1) > 0.05  # short of the landing
        return height[over & far].min()

    params = PrimitiveParams(min_lift=0.01, lift_per_s=0.02)  # low strokes, as a fast passage has
    assert lowest_over_cymbal(stick_plan(*args, params)) < 0.0  # blind: under the rim, into the cymbal
    assert lowest_over_cymbal(stick_plan(*args, params, surfaces)) >= params.clearance - 2e-3


def test_a_move_from_the_ride_to_the_drum_beneath_its_rim_passes_over_the_rim():
    # The tilted ride overhangs the floor tom: the straight line from one strike point to the other
    # runs through the cymbal, 0.2 m under its plane at the rim. Whether the lifted path is over the
    # ride is a matter of where it is seen from above (the lift is vertical).
    surfaces = kit_surfaces(LAYOUT)
    score = Score.from_arrays([1.0, 1.45], ["ride", "tom_floor"])  # one stroke (a half sine), no wait at the top
    points = {p: LAYOUT.pieces[p].strike_point for p in LAYOUT.piece_names}
    start = np.array([points["ride"]]) + [0.0, 0.0, 0.1]
    params = PrimitiveParams(max_clearance_lift=0.5)
    ride = LAYOUT.pieces["ride"]
    c, n = np.asarray(ride.position), np.asarray(ride.normal)

    def lowest_over_ride(plan):
        tip = plan.tip[0, int(1.0 / DT) + 1:int(1.45 / DT) + 2]
        over = np.linalg.norm((tip - c)[:, :2], axis=1) < ride.radius + 0.02  # the rim and its margin
        far = np.minimum(np.linalg.norm((tip - points["ride"])[:, :2], axis=1),
                         np.linalg.norm((tip - points["tom_floor"])[:, :2], axis=1)) > 0.05
        return ((tip - c) @ n)[over & far].min()

    args = (score, np.array([0, 0]), points, start, BASES[:1], 60, DT, params)
    assert lowest_over_ride(stick_plan(*args)) < 0.0  # blind: through the ride
    assert lowest_over_ride(stick_plan(*args, surfaces)) >= params.clearance - 2e-3


def test_clearance_adds_nothing_where_no_surface_is_in_the_way():
    snare = LAYOUT.pieces["snare"]
    above = np.asarray(snare.strike_point) + [0.0, 0.0, 0.05]
    surfaces = kit_surfaces(LAYOUT)
    assert clearance_lift(above, np.asarray(snare.strike_point), surfaces, 0.03) == 0.0
