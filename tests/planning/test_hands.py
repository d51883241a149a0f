"""Hand assignment: chords split, fast runs alternate, the impossible is dropped, and it is optimal."""

import itertools

import numpy as np
import pytest

from dexdrummer.kit import load_kit_layout
from dexdrummer.music import Score, get_song
from dexdrummer.planning.hands import LEFT, RIGHT, HandCosts, assign_hands, assign_one_hand
from dexdrummer.planning.primitives import PrimitiveParams, kit_surfaces, move_climb, unshared_pieces

LAYOUT = load_kit_layout("full")
POINTS = {p: LAYOUT.pieces[p].strike_point for p in LAYOUT.piece_names}
START = ((0.57, -0.165, 0.735), (0.57, 0.165, 0.735))


def brute_force_cost(score, costs, climb=None, unshared=()):
    """The same objective by exhaustion over every R / L / drop assignment (small scores only); with
    ``climb``, a move between strike points counts as its peak speed times its duration; with
    ``unshared``, a hand may not strike such a piece, nor leave it, after the other hand's stroke on it;
    and no hand's move passes the other's strike point of less than ``pass_window_s`` before."""
    times, pieces = score.times, [h.piece for h in score]
    best = None
    for choice in itertools.product((RIGHT, LEFT, -1), repeat=len(times)):
        last = [-1, -1]
        where = [np.array(START[0]), np.array(START[1])]
        cost, ok = 0.0, True
        for i, h in enumerate(choice):
            if h < 0:
                cost += 1e6
            else:
                if last[h] >= 0 and times[i] - times[last[h]] < costs.min_interval_s - 1e-9:
                    ok = False
                    break
                mine, other = last[h], last[1 - h]
                if (other >= 0 and pieces[other] in unshared and (mine < 0 or times[other] >= times[mine])
                        and pieces[other] in (pieces[i], pieces[mine] if mine >= 0 else None)):
                    ok = False  # where the other hand still is
                    break
                if other >= 0 and times[i] - times[other] < costs.pass_window_s - 1e-9:
                    y_from, y_to, y_other = where[h][1], POINTS[pieces[i]][1], POINTS[pieces[other]][1]
                    if min(y_from, y_to) + 1e-9 < y_other < max(y_from, y_to) - 1e-9:
                        ok = False  # past the other hand, which is still there
                        break
                p = np.array(POINTS[pieces[i]])
                travel = np.linalg.norm(p - where[h])
                if climb is not None and last[h] >= 0:
                    travel = np.hypot(travel, np.pi * climb(where[h], p))
                if (last[h] >= 0 and costs.max_travel_speed is not None
                        and travel > costs.max_travel_speed * (times[i] - times[last[h]]) + 1e-9):
                    ok = False  # faster than a hand may travel between strike points
                    break
                cost += travel
                if (h == RIGHT and p[1] > 0) or (h == LEFT and p[1] < 0):
                    cost += costs.far_side
                where[h], last[h] = p, i
            # chords: two hits of one event on one hand is already caught by the interval check
            last_event = i == len(times) - 1 or times[i + 1] - times[i] >= costs.chord_window_s
            if last_event and where[RIGHT][1] > where[LEFT][1] + 1e-9:
                cost += costs.crossing
        if ok and (best is None or cost < best):
            best = cost
    return best


@pytest.mark.parametrize("speed", [None, 1.75, 1.0])
@pytest.mark.parametrize("seed", range(8))
def test_the_programme_is_exact(seed, speed):
    rng = np.random.default_rng(seed)
    n = 6
    times = np.sort(rng.choice(np.arange(0, 2.0, 0.1), size=n, replace=False))
    if seed % 2:
        times[2] = times[1]  # a chord
    pieces = rng.choice(list(POINTS), size=n).tolist()
    score = Score.from_arrays(times, pieces)
    costs = HandCosts(max_travel_speed=speed)
    result = assign_hands(score, POINTS, START, costs)
    assert result.cost + 1e6 * result.n_dropped == pytest.approx(brute_force_cost(score, costs), abs=1e-6)
    if speed is not None:  # and with the climbs over the kit counted
        climb = move_climb(kit_surfaces(LAYOUT))
        result = assign_hands(score, POINTS, START, costs, climb=climb)
        assert result.cost + 1e6 * result.n_dropped == pytest.approx(brute_force_cost(score, costs, climb), abs=1e-6)
    # Two pieces the hands may not take turns on (the merged states must keep which hand struck last).
    unshared = ("ride", "crash")
    times = np.sort(rng.choice(np.arange(0, 2.0, 0.1), size=n, replace=False))
    pieces = rng.choice(["ride", "crash", "snare"], size=n).tolist()
    if seed % 2:
        times[3] = times[2]
    score = Score.from_arrays(times, pieces)
    result = assign_hands(score, POINTS, START, costs, unshared=unshared)
    assert result.cost + 1e6 * result.n_dropped == pytest.approx(
        brute_force_cost(score, costs, unshared=unshared), abs=1e-6)


def test_no_hand_travels_faster_than_its_limit_and_what_is_left_is_dropped():
    # Hi-hat, ride and floor tom, far apart, in turn in 16ths at 142 BPM: unlimited (and allowed to
    # pass each other), each hand crosses the kit every other 16th (a Groove pop file at its own
    # tempo asked 2-5.4 m/s so).
    t = np.arange(24) * 60 / 142 / 4
    cycle = ["hihat", "ride", "tom_floor"]
    score = Score.from_arrays(t, [cycle[k % 3] for k in range(len(t))])
    unlimited = assign_hands(score, POINTS, START, HandCosts(max_travel_speed=None, pass_window_s=0.0))
    assert unlimited.n_dropped == 0
    for speed in (1.75, 1.0):
        result = assign_hands(score, POINTS, START, HandCosts(max_travel_speed=speed))
        for hand in (RIGHT, LEFT):
            idx = np.flatnonzero(result.hand_of_hit == hand)
            p = np.array([POINTS[score.hits[i].piece] for i in idx])
            v = np.linalg.norm(np.diff(p, axis=0), axis=1) / np.diff(score.times[idx])
            assert len(idx) > 4 and (v <= speed + 1e-6).all()
        # One piece of the three is left out: each hand keeps to one of the other two.
        assert result.n_dropped == 8 and len(result.dropped_by_piece) == 1


def test_the_hands_do_not_take_turns_where_their_palms_would_meet():
    # A ride ostinato in 8ths with 16th pickups at 108 BPM (a Groove ijexa): one hand cannot repeat
    # within 0.14 s, so without the rule the left hand reaches over for each pickup and lands its
    # palm on the right hand's stick (both sticks on one strike point put the grips 9.5 cm apart).
    bases = np.array([[0.0, -0.22], [0.0, 0.22]])
    unshared = unshared_pieces(POINTS, bases)
    assert unshared == ["crash", "ride"]  # the far pieces; the snare, toms and hi-hat keep 13-18 cm
    eighth = 60 / 108 / 2
    times = np.sort(np.r_[np.arange(16) * eighth, np.arange(3, 16, 4) * eighth + eighth / 2])
    score = Score.from_arrays(times, ["ride"] * len(times))
    shared = assign_hands(score, POINTS, START)
    assert shared.n_dropped == 0 and set(shared.hand_of_hit.tolist()) == {RIGHT, LEFT}
    apart = assign_hands(score, POINTS, START, unshared=unshared)
    assert set(apart.hand_of_hit[apart.hand_of_hit >= 0].tolist()) == {RIGHT}  # the right hand's alone
    assert apart.n_dropped == 4  # the pickups, too soon after an 8th for one hand
    # The gap is the knob (planner.primitives.shared_grip_gap): 0 lets the hands share everything,
    # 0.15 keeps them off all but the snare.
    assert unshared_pieces(POINTS, bases, PrimitiveParams(shared_grip_gap=0.0)) == []
    assert unshared_pieces(POINTS, bases, PrimitiveParams(shared_grip_gap=0.15)) == sorted(set(POINTS) - {"snare"})
    # Chords on two different far pieces are fine: each hand on its own.
    chord = assign_hands(Score.from_arrays([1.0, 1.0], ["ride", "crash"]), POINTS, START, unshared=unshared)
    assert chord.n_dropped == 0 and sorted(chord.hand_of_hit.tolist()) == [RIGHT, LEFT]


def _passes(score, hand_of_hit, window):
    """The strokes whose move passes the other hand, struck less than ``window`` s before."""
    last, out = [-1, -1], []
    for i, h in enumerate(hand_of_hit):
        if h < 0:
            continue
        other = last[1 - h]
        if other >= 0 and score.times[i] - score.times[other] < window:
            y_from = POINTS[score.hits[last[h]].piece][1] if last[h] >= 0 else START[h][1]
            y_to, y_other = POINTS[score.hits[i].piece][1], POINTS[score.hits[other].piece][1]
            if min(y_from, y_to) < y_other < max(y_from, y_to):
                out.append(i)
        last[h] = i
    return out


def test_no_hand_moves_past_the_other_while_it_is_there(groove_files):
    # The Groove funk file's first minute at its own tempo: at 49.2 s the left hand plays the crash,
    # the right goes from the snare to the hi-hat, and 0.3 s later the left comes from the crash to
    # the snare, through the right hand; on the stage the arms met and both sticks were lost.
    from dexdrummer.music import load_midi

    funk = next(f for f in groove_files if "_funk_" in f.name)
    score = load_midi(funk).segment(0.0, 60.0)
    climb = move_climb(kit_surfaces(LAYOUT))
    free = assign_hands(score, POINTS, START, HandCosts(pass_window_s=0.0), climb=climb)
    assert _passes(score, free.hand_of_hit, 0.5)  # the search alone lets them pass
    kept = assign_hands(score, POINTS, START, climb=climb)
    assert _passes(score, kept.hand_of_hit, 0.5) == []
    assert kept.n_dropped <= free.n_dropped + 2  # at the price of a hit or two


def test_simultaneous_hits_use_both_hands():
    score = Score.from_arrays([1.0, 1.0, 2.0, 2.0], ["hihat", "snare", "crash", "tom_floor"])
    a = assign_hands(score, POINTS, START)
    assert a.n_dropped == 0
    assert sorted(a.hand_of_hit[:2].tolist()) == [0, 1] and sorted(a.hand_of_hit[2:].tolist()) == [0, 1]
    hand = {h.piece: int(a.hand_of_hit[i]) for i, h in enumerate(score)}
    assert hand["tom_floor"] == RIGHT and hand["crash"] == LEFT  # each on its own side: no crossing


def test_a_fast_roll_alternates_hands():
    times = np.arange(10) * 0.1  # faster than one hand's 0.15 s, not than two
    a = assign_hands(Score.from_arrays(times, ["snare"] * 10), POINTS, START)
    assert a.n_dropped == 0
    assert np.all(np.diff(a.hand_of_hit) != 0)


def test_what_cannot_be_played_is_dropped_and_reported():
    chord = Score.from_arrays([1.0, 1.0, 1.0], ["snare", "hihat", "crash"])
    a = assign_hands(chord, POINTS, START)
    assert a.n_dropped == 1 and sum(a.dropped_by_piece.values()) == 1
    burst = Score.from_arrays([1.0, 1.04, 1.08], ["snare"] * 3)  # three strokes in 80 ms
    b = assign_hands(burst, POINTS, START)
    assert b.n_dropped == 1 and b.dropped_by_piece == {"snare": 1}


def test_a_tie_goes_the_same_way_whatever_the_last_bits():
    # Toms and snare, where two assignments cost the same to rounding (the same moves, summed in
    # another order): the first-found of the two flipped with 1e-12 m on the strike points.
    score = Score.from_arrays([0.0, 0.35, 0.55, 0.85, 0.9, 1.1, 1.3],
                              ["tom_mid", "snare", "tom_high", "snare", "snare", "tom_high", "tom_high"])
    # Three snare strokes in 80 ms: one must go, each choice costing the same, as does which hand
    # starts: the tie-break drops the last and gives the first to the right hand.
    burst = Score.from_arrays([1.0, 1.04, 1.08], ["snare"] * 3)
    rng = np.random.default_rng(0)
    seen, burst_seen = set(), set()
    for _ in range(12):
        points = {p: tuple(np.asarray(x) + rng.uniform(-1e-12, 1e-12, 3)) for p, x in POINTS.items()}
        start = tuple(tuple(np.asarray(s) + rng.uniform(-1e-12, 1e-12, 3)) for s in START)
        seen.add(tuple(assign_hands(score, points, start).hand_of_hit.tolist()))
        burst_seen.add(tuple(assign_hands(burst, points, start).hand_of_hit.tolist()))
    assert len(seen) == 1
    assert burst_seen == {(RIGHT, LEFT, -1)}


def test_one_hand_keeps_its_strokes_apart_and_within_reach():
    # Snare and floor tom (0.46 m apart) in turn every 0.2 s: 2.3 m/s between them.
    score = Score.from_arrays(np.arange(8) * 0.2, ["snare", "tom_floor"] * 4)
    assert assign_one_hand(score).n_dropped == 0  # without strike points: only the repeat interval
    limited = assign_one_hand(score, strike_points=POINTS)
    assert limited.hand_of_hit.tolist() == [RIGHT, -1] * 4  # the floor tom is never within reach in time
    slow = Score.from_arrays(np.arange(8) * 0.4, ["snare", "tom_floor"] * 4)  # 1.15 m/s
    assert assign_one_hand(slow, strike_points=POINTS).n_dropped == 0


def test_a_move_over_the_kit_counts_its_climb_against_the_travel_limit():
    # Ride and floor tom in turn every 0.4 s: 0.44 m apart in a straight line (1.1 m/s), but the
    # floor tom lies beneath the ride's rim, so the plan lifts the tip about 0.3 m over the ride.
    climb = move_climb(kit_surfaces(LAYOUT))
    a, b = np.asarray(POINTS["ride"]), np.asarray(POINTS["tom_floor"])
    # The plan's tip over the move: the line at a constant pace, a half-sine lift over it.
    t = np.linspace(0, 0.4, 401)[:, None]
    tip = a + t / 0.4 * (b - a) + climb(a, b) * np.sin(np.pi * t / 0.4) * [0, 0, 1]
    peak = np.linalg.norm(np.diff(tip, axis=0), axis=1).max() / (t[1, 0] - t[0, 0])
    assert np.linalg.norm(b - a) / 0.4 < 1.75 < peak
    score = Score.from_arrays(np.arange(8) * 0.4, ["ride", "tom_floor"] * 4)
    assert assign_one_hand(score, strike_points=POINTS).n_dropped == 0
    assert assign_one_hand(score, strike_points=POINTS, climb=climb).hand_of_hit.tolist() == [RIGHT, -1] * 4
    # Two hands: each keeps to one of the two pieces rather than climbing between them.
    both = assign_hands(score, POINTS, START, climb=climb)
    assert both.n_dropped == 0
    for hand in (RIGHT, LEFT):
        assert len({score.hits[i].piece for i in np.flatnonzero(both.hand_of_hit == hand)}) == 1


def test_a_whole_song_is_assigned_quickly_and_fully():
    score = get_song("funk_easy").performance()
    a = assign_hands(score, POINTS, START)
    assert a.n_dropped == 0 and len(a.hand_of_hit) == len(score)
    # The hi-hat sits on the left, the snare in the middle: the left hand takes most hi-hat strokes.
    hihat = a.hand_of_hit[[h.piece == "hihat" for h in score]]
    assert np.mean(hihat == LEFT) > 0.5
