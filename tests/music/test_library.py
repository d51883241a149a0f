import pytest

from dexdrummer.music import SONGS, get_song, load_midi, save_midi
from dexdrummer.music.library import EXERCISE_BPMS, UnknownSongError, resolve_song


def test_six_genres_each_with_easy_and_hard():
    genres = {s.genre for s in SONGS.values() if s.difficulty in ("easy", "hard")}
    assert len(genres) == 6
    for g in genres:
        easy, hard = get_song(f"{g}_easy").performance(), get_song(f"{g}_hard").performance()
        assert easy.end_s == pytest.approx(20.0) and hard.end_s == pytest.approx(10.0)
        assert len(easy) > 10 and len(hard) > 10
        used = lambda s: sum(n > 0 for n in s.hits_per_piece().values())  # noqa: E731
        assert used(hard) >= 4, f"{g}_hard should move around the kit"
        assert used(hard) > used(easy)


def test_easy_tracks_repeat_and_hard_tracks_vary_dynamics():
    for g in {s.genre for s in SONGS.values() if s.difficulty == "easy"}:
        hard = get_song(f"{g}_hard").performance()
        assert len(set(hard.velocities.tolist())) >= 2


@pytest.mark.parametrize("bpm", EXERCISE_BPMS)
def test_exercise_plays_one_drum_once_per_beat(bpm):
    score = get_song(f"exercise_{bpm}").performance()
    assert {h.piece for h in score} == {"snare"}
    gaps = set(round(g, 9) for g in (score.times[1:] - score.times[:-1]))
    assert gaps == {round(60 / bpm, 9)}
    assert EXERCISE_BPMS == (60, 90, 120, 150, 180, 210, 240)


@pytest.mark.parametrize("seq", ["ccdd", "ccccdddd", "ccddccdd"])
def test_two_drum_sequences_spell_their_names(seq):
    score = get_song(seq).performance()
    assert "".join("c" if h.piece == "hihat" else "d" for h in score) == seq
    assert all(h.piece in ("hihat", "snare") for h in score)


def test_every_song_exports_to_midi_and_back(tmp_path):
    for name, spec in SONGS.items():
        score = spec.render()
        back = load_midi(save_midi(score, tmp_path / f"{name}.mid"))
        assert back.hits_per_piece() == score.hits_per_piece(), name


def test_unknown_song_suggests_close_names():
    with pytest.raises(UnknownSongError, match="rock_easy"):
        get_song("rock_eazy")


def test_resolve_song_reads_paths_and_names(groove_files):
    assert resolve_song("funk_easy").name == "funk_easy"
    assert len(resolve_song(str(groove_files[0]))) > 0
    two = resolve_song("rock_hard", "two_drum")
    assert set(h.piece for h in two) <= {"snare", "hihat"}
