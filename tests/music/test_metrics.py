import mir_eval
import numpy as np
import pytest

from dexdrummer.kit import PIECES
from dexdrummer.music import Score, get_song, match_hits

SPREAD_S = 1000.0  # pieces placed this far apart in time, so one mir_eval call scores them pooled


def direct_mir_eval(reference: Score, played: Score, window: float):
    """Pooled F1 with mir_eval alone: each piece moved to its own stretch of time."""
    ref = reference.times + SPREAD_S * reference.piece_indices
    est = played.times + SPREAD_S * played.piece_indices
    f, p, r = mir_eval.onset.f_measure(np.sort(ref), np.sort(est), window=window)
    return p, r, f


def perturb(score: Score, rng: np.random.Generator, jitter: float, p_delete: float, p_insert: float,
            p_wrong: float) -> Score:
    times = score.times + rng.normal(0, jitter, len(score))
    pieces = score.piece_indices.copy()
    wrong = rng.random(len(score)) < p_wrong
    pieces[wrong] = (pieces[wrong] + rng.integers(1, 7, wrong.sum())) % 7
    keep = rng.random(len(score)) >= p_delete
    n_ins = rng.binomial(len(score), p_insert)
    times = np.concatenate([times[keep], rng.uniform(0, score.end_s, n_ins)])
    pieces = np.concatenate([pieces[keep], rng.integers(0, 7, n_ins)])
    return Score.from_arrays(np.clip(times, 0, None), pieces.tolist(), end_s=score.end_s + 1)


@pytest.mark.parametrize("seed", range(12))
def test_agrees_with_direct_mir_eval_on_perturbations(seed):
    rng = np.random.default_rng(seed)
    reference = get_song(["rock_hard", "funk_easy", "jazz_hard", "latin_easy"][seed % 4]).performance()
    played = perturb(reference, rng, jitter=rng.uniform(0, 0.06), p_delete=rng.uniform(0, 0.3),
                     p_insert=rng.uniform(0, 0.3), p_wrong=rng.uniform(0, 0.2))
    result = match_hits(reference, played, 0.05)
    p, r, f = direct_mir_eval(reference, played, 0.05)
    assert result.precision == pytest.approx(p) and result.recall == pytest.approx(r)
    assert result.f1 == pytest.approx(f)
    for piece, pr in result.per_piece.items():
        if len(reference.on(piece)) and len(played.on(piece)):
            fp, pp, _ = mir_eval.onset.f_measure(reference.on(piece).times, played.on(piece).times, window=0.05)
            assert pr.f1 == pytest.approx(fp) and pr.precision == pytest.approx(pp)


def test_perfect_and_shifted_performances():
    ref = get_song("rock_easy").performance()
    perfect = match_hits(ref, ref)
    assert perfect.f1 == 1.0 and perfect.mean_abs_timing_error_s == 0.0
    late = Score.from_arrays(ref.times + 0.03, ref.piece_indices.tolist(), end_s=ref.end_s + 1)
    res = match_hits(ref, late)
    assert res.f1 == 1.0 and res.mean_abs_timing_error_s == pytest.approx(0.03)
    assert match_hits(ref, Score.from_arrays(ref.times + 0.06, ref.piece_indices.tolist())).f1 == 0.0


def test_a_hit_on_the_wrong_piece_does_not_match():
    ref = Score.from_arrays([1.0], ["snare"])
    assert match_hits(ref, Score.from_arrays([1.0], ["tom_high"])).f1 == 0.0


def test_matching_is_one_to_one():
    ref = Score.from_arrays([1.0], ["snare"])
    played = Score.from_arrays([0.99, 1.0, 1.01], ["snare"] * 3)
    res = match_hits(ref, played)
    assert res.recall == 1.0 and res.precision == pytest.approx(1 / 3)


def test_empty_sets_have_documented_values():
    empty, one = Score(), Score.from_arrays([1.0], ["snare"])
    both = match_hits(empty, empty)
    assert (both.precision, both.recall, both.f1, both.mean_abs_timing_error_s) == (1.0, 1.0, 1.0, None)
    silent = match_hits(one, empty)
    assert (silent.precision, silent.recall, silent.f1) == (1.0, 0.0, 0.0)
    spurious = match_hits(empty, one)
    assert (spurious.precision, spurious.recall, spurious.f1) == (0.0, 1.0, 0.0)
    assert set(silent.per_piece) == {"snare"} and set(PIECES) >= set(silent.per_piece)
