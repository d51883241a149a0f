import pytest

from dexdrummer.music import Hit, Score, ScoreError


def make(*hits, **kw):
    return Score(tuple(Hit(t, p, v) for t, p, v in hits), **kw)


def test_hits_are_sorted_and_end_defaults_to_last_hit():
    s = make((1.0, "snare", 90), (0.5, "hihat", 80), (0.5, "snare", 70))
    assert [h.time_s for h in s] == [0.5, 0.5, 1.0]
    assert [h.piece for h in s][:2] == ["snare", "hihat"]  # kit order breaks ties
    assert s.end_s == 1.0


def test_invalid_hits_are_refused():
    with pytest.raises(ScoreError):
        Hit(0.0, "cowbell", 90)
    with pytest.raises(ScoreError):
        Hit(0.0, "snare", 0)
    with pytest.raises(ScoreError):
        Hit(-1.0, "snare", 90)


def test_stretch_scales_times_end_and_tempo():
    s = make((0.5, "snare", 90), (1.0, "ride", 90), tempo_bpm=120, end_s=2.0)
    t = s.stretch(3)
    assert [h.time_s for h in t] == [1.5, 3.0] and t.end_s == 6.0 and t.tempo_bpm == 40
    assert s.hits[0].time_s == 0.5  # the original is untouched
    with pytest.raises(ScoreError):
        s.stretch(0)


def test_segment_keeps_half_open_window_and_shifts():
    s = make((0.0, "snare", 90), (1.0, "snare", 90), (2.0, "snare", 90), (3.0, "snare", 90), end_s=4.0)
    seg = s.segment(1.0, 2.0)
    assert [h.time_s for h in seg] == [0.0, 1.0] and seg.end_s == 2.0
    assert [h.time_s for h in s.segment(2.5)] == [0.5] and s.segment(2.5).end_s == 1.5
    with pytest.raises(ScoreError):
        s.segment(0.0, 0.0)


def test_remap_and_quantise():
    s = make((0.12, "crash", 90), (0.26, "tom_mid", 90))
    r = s.remap({"crash": "hihat", "tom_mid": "snare"})
    assert [h.piece for h in r] == ["hihat", "snare"]
    q = s.quantise(0.05)
    assert [round(h.time_s, 9) for h in q] == [0.1, 0.25]


def test_merge_flams_keeps_first_time_and_loudest_velocity():
    s = make((1.0, "snare", 60), (1.02, "snare", 110), (1.02, "hihat", 80), (1.2, "snare", 70))
    m = s.merge_flams(0.03)
    assert [(h.time_s, h.piece, h.velocity) for h in m] == [(1.0, "snare", 110), (1.02, "hihat", 80),
                                                            (1.2, "snare", 70)]
    assert len(s.merge_flams(0.0)) == 4


def test_hits_per_piece_lists_all_seven():
    counts = make((0.0, "snare", 90)).hits_per_piece()
    assert len(counts) == 7 and counts["snare"] == 1 and counts["ride"] == 0
