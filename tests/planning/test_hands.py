"""Hand assignment: chords split, fast runs alternate, the impossible is dropped, and it is optimal."""

import itertools

import numpy as np
import pytest

from dexdrummer.kit import load_kit_layout
from dexdrummer.music import Score, get_song
from dexdrummer.planning.hands import LEFT, RIGHT, HandCosts, assign_hands

LAYOUT = load_kit_layout("full")
POINTS = {p: LAYOUT.pieces[p].strike_point for p in LAYOUT.piece_names}
START = ((0.57, -0.165, 0.735), (0.57, 0.165, 0.735))


def brute_force_cost(score, costs):
    """The same objective by exhaustion over every R / L / drop assignment (small scores only)."""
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
                p = np.array(POINTS[pieces[i]])
                cost += np.linalg.norm(p - where[h])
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


@pytest.mark.parametrize("seed", range(8))
def test_the_programme_is_exact(seed):
    rng = np.random.default_rng(seed)
    n = 6
    times = np.sort(rng.choice(np.arange(0, 2.0, 0.1), size=n, replace=False))
    if seed % 2:
        times[2] = times[1]  # a chord
    pieces = rng.choice(list(POINTS), size=n).tolist()
    score = Score.from_arrays(times, pieces)
    costs = HandCosts()
    result = assign_hands(score, POINTS, START, costs)
    assert result.cost + 1e6 * result.n_dropped == pytest.approx(brute_force_cost(score, costs), abs=1e-6)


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


def test_a_whole_song_is_assigned_quickly_and_fully():
    score = get_song("funk_easy").performance()
    a = assign_hands(score, POINTS, START)
    assert a.n_dropped == 0 and len(a.hand_of_hit) == len(score)
    # The hi-hat sits on the left, the snare in the middle: the left hand takes most hi-hat strokes.
    hihat = a.hand_of_hit[[h.piece == "hihat" for h in score]]
    assert np.mean(hihat == LEFT) > 0.5
