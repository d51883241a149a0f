"""The command line as users and scripts meet it: stable JSON, one-line errors, a fast start."""

import json
import subprocess
import sys

import pytest

from dexdrummer.cli import main
from dexdrummer.kit import PIECES


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "dexdrummer.cli", *args], capture_output=True, text=True,
                          timeout=120)


def test_songs_json_lists_the_library(capsys):
    assert main(["songs", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    names = {r["name"] for r in rows}
    assert {"rock_easy", "rock_hard", "exercise_240", "ccdd"} <= names
    rock = next(r for r in rows if r["name"] == "rock_easy")
    assert rock["duration_s"] == 20.0 and set(rock["hits_per_piece"]) == set(PIECES)


def test_song_info_json_fields(capsys, groove_files):
    assert main(["song-info", str(groove_files[0]), "--json", "--hits"]) == 0
    info = json.loads(capsys.readouterr().out)
    for key in ("name", "end_s", "first_hit_s", "tempo_bpm", "n_hits", "hits_per_piece", "dropped", "hits"):
        assert key in info
    assert set(info["hits_per_piece"]) == set(PIECES)
    assert set(info["dropped"]) == {"kick", "hihat_pedal", "unmapped"}
    assert info["n_hits"] == len(info["hits"]) == sum(info["hits_per_piece"].values())
    times = [h[0] for h in info["hits"]]
    assert times == sorted(times) and info["first_hit_s"] == times[0]


def test_score_hits_between_files_and_names(capsys, tmp_path):
    assert main(["export", "rock_hard", str(tmp_path / "rock.mid"), "--tempo-factor", "3"]) == 0
    capsys.readouterr()
    assert main(["score-hits", "rock_hard", str(tmp_path / "rock.mid"), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    # The library name is the song as written, the export is three times slower: almost nothing matches.
    assert result["f1"] < 0.3
    assert main(["score-hits", str(tmp_path / "rock.mid"), str(tmp_path / "rock.mid"), "--json"]) == 0
    same = json.loads(capsys.readouterr().out)
    assert same["f1"] == 1.0 and same["mean_abs_timing_error_s"] == 0.0
    assert set(same) >= {"precision", "recall", "f1", "per_piece", "mean_abs_timing_error_s"}


@pytest.mark.parametrize("args, needle", [
    (["song-info", "no_such_song"], "unknown song"),
    (["song-info", "{tmp}/junk.mid"], "not a MIDI file"),
    (["song-info", "{tmp}/empty.mid"], "truncated"),
    (["score-hits", "rock_easy", "{tmp}/missing.mid"], "no such file"),
    (["export", "rock_easyy", "{tmp}/x.mid"], "did you mean rock_easy"),
    (["song-info", "rock_easy", "--mapping", "nope"], "unknown mapping"),
    (["config", "tempo_factor=[1"], "bad config"),
    (["score-hits", "rock_easy", "rock_easy", "--window", "0"], "--window: 0 must be a positive number"),
    (["score-hits", "rock_easy", "rock_easy", "--window", "-1"], "--window: -1 must be a positive number"),
    (["score-hits", "rock_easy", "rock_easy", "--window", "abc"], "'abc' is not a number"),
    (["export", "rock_easy", "{tmp}/x.mid", "--tempo-factor", "1e9"], "cannot be written to MIDI"),
])
def test_user_errors_are_one_line_and_exit_2(tmp_path, args, needle):
    (tmp_path / "junk.mid").write_bytes(b"\x00\x01 not midi at all")
    (tmp_path / "empty.mid").write_bytes(b"")
    proc = run_cli(*[a.format(tmp=tmp_path) for a in args])
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in proc.stderr
    assert not (tmp_path / "x.mid").exists() and not (tmp_path / "x.mid.part").exists()


def test_music_commands_import_no_torch_or_mujoco(groove_files):
    code = ("import sys; from dexdrummer.cli import main; "
            f"main(['song-info', {str(groove_files[0])!r}, '--json']); "
            "main(['score-hits', 'rock_easy', 'rock_easy', '--json']); main(['songs']); "
            "heavy = [m for m in ('torch', 'torchrl', 'mujoco', 'dm_control', 'scipy') if m in sys.modules]; "
            "sys.stderr.write(repr(heavy))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and proc.stderr.strip() == "[]"


def test_config_passes_hydra_overrides(capsys):
    assert main(["config", "song=funk_hard", "tempo_scale=2"]) == 0
    out = capsys.readouterr().out
    assert "song: funk_hard" in out and "tempo_scale: 2" in out


def test_bench_music_json(capsys):
    assert main(["bench", "music", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["n_hits"] == 3000 and result["duration_s"] >= 290
    assert {"ms_per_1000_hits", "load_over_limit", "load_over_mido_parse"} <= set(result)


def test_song_info_json_of_every_groove_file_matches_mido(capsys, groove_files):
    from tests.conftest import NOTE_TO_PIECE
    from tests.music.test_midi import mido_reading

    for path in groove_files:
        assert main(["song-info", str(path), "--json", "--hits"]) == 0
        info = json.loads(capsys.readouterr().out)
        ref, last_off, _ = mido_reading(path)
        mapped = sorted((t, NOTE_TO_PIECE[n], v) for t, n, v in ref if n in NOTE_TO_PIECE)
        assert info["n_hits"] == len(mapped)
        expected = {p: 0 for p in PIECES}
        for _, p, _ in mapped:
            expected[p] += 1
        assert info["hits_per_piece"] == expected
        assert info["dropped"] == {"kick": sum(n in (35, 36) for _, n, _ in ref),
                                   "hihat_pedal": sum(n == 44 for _, n, _ in ref),
                                   "unmapped": sum(n not in NOTE_TO_PIECE and n not in (35, 36, 44)
                                                   for _, n, _ in ref)}
        assert abs(info["end_s"] - last_off) < 1e-3
        assert all(abs(a[0] - b[0]) < 1e-3 and a[1] == b[1] for a, b in zip(sorted(info["hits"]), mapped))


def test_score_hits_cli_agrees_with_mir_eval(capsys, tmp_path):
    import numpy as np

    from dexdrummer.music import get_song, load_midi, save_midi
    from tests.music.test_metrics import direct_mir_eval, perturb

    for seed in range(3):
        rng = np.random.default_rng(100 + seed)
        ref = get_song("rock_hard").performance()
        played = perturb(ref, rng, jitter=0.03, p_delete=0.2, p_insert=0.2, p_wrong=0.1)
        a, b = save_midi(ref, tmp_path / "ref.mid"), save_midi(played, tmp_path / "played.mid")
        assert main(["score-hits", str(a), str(b), "--json"]) == 0
        result = json.loads(capsys.readouterr().out)
        p, r, f = direct_mir_eval(load_midi(a), load_midi(b), 0.05)
        assert (result["precision"], result["recall"], result["f1"]) == pytest.approx((p, r, f))
