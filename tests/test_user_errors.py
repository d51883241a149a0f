"""Input a user can get wrong: one line on stderr naming the problem, exit 2, nothing written.

Each case here once ended in a traceback, in a message that pointed elsewhere, or in a run that
went ahead as if the input had been right (issue 17).
"""

import json

import mido
import pytest

from dexdrummer.cli import main

TINY = ["preset=smoke", "agent.frames_per_batch=64", "agent.minibatch_size=32", "agent.total_frames=64",
        "agent.eval_every_frames=64", "agent.checkpoint_every_frames=64", "segment.duration_s=1.0", "progress=false"]


def _one_error_line(capsys, rc, needle):
    err = capsys.readouterr().err
    lines = [ln for ln in err.strip().splitlines() if ln.startswith("dexdrummer")]
    assert rc == 2, err[-2000:]
    assert len(lines) == 1 and needle in lines[0], err[-2000:]
    assert "Traceback" not in err


def _drum_file(path, notes, tempo=500_000, last_note_length=30):
    """A format-0 file of drum notes (channel index 9), one a beat."""
    track = mido.MidiTrack([mido.MetaMessage("set_tempo", tempo=tempo, time=0)])
    for i, note in enumerate(notes):
        track.append(mido.Message("note_on", channel=9, note=note, velocity=100, time=0 if i == 0 else 450))
        length = last_note_length if i == len(notes) - 1 else 30
        track.append(mido.Message("note_off", channel=9, note=note, velocity=0, time=length))
    mid = mido.MidiFile(type=0, ticks_per_beat=480)
    mid.tracks.append(track)
    mid.save(path)
    return path


@pytest.mark.parametrize("args, needle", [
    (["train", "preset=nosuch"], "no preset 'nosuch' (options: cpu, paper, smoke)"),
    (["train", "nosuch.key=1"], "unknown key 'nosuch.key'"),
    (["play", "nosuch.key=1"], "unknown key 'nosuch.key'"),
    (["train", "preset=smoke", "agent.lr=abc"], "agent.lr must be a number, not 'abc'"),
    (["play", "tempo_scale=abc"], "tempo_scale must be a number, not 'abc'"),
    (["play", "task.lookahead=x"], "task.lookahead must be a whole number"),
    (["play", "song="], "no song given"),
    (["play", "segment.start_s=1000"], "segment start 1000 s is at or past the end of the song (20 s)"),
    (["grasp-check", "task=unimanual_exercise", "duration_s=0"], "duration_s must be positive, not '0'"),
    (["grasp-check", "task=unimanual_exercise", "duration_s=abc"], "duration_s must be a number, not 'abc'"),
    (["grasp-check", "task=unimanual_exercise", "duration_s=1.2"], "must leave a strike after the 1 s ramp"),
    (["sweep", "smoke", "nosuch.key=1"], "unknown key 'nosuch.key'"),
    (["sweep", "smoke", "agent.lr=abc"], "agent.lr must be a number, not 'abc'"),
    (["sweep", "smoke", "agent.lr=0.001,abc"], "agent.lr must be a number, not 'abc'"),
])
def test_bad_job_input_is_one_line_and_writes_nothing(capsys, tmp_path, args, needle):
    out = tmp_path / "out"
    rc = main([*args, f"out={out}"])
    _one_error_line(capsys, rc, needle)
    assert not out.exists()


def test_a_file_of_kick_drums_has_nothing_to_play(capsys, tmp_path):
    song = _drum_file(tmp_path / "kicks.mid", [36, 35, 36, 36])
    out = tmp_path / "out"
    rc = main(["play", f"song={song}", "video=false", f"out={out}"])
    _one_error_line(capsys, rc, "no playable drums")
    assert not out.exists()


def test_a_tempo_of_zero_is_an_error_not_infinite_bpm(capsys, tmp_path):
    song = _drum_file(tmp_path / "zero.mid", [38, 38], tempo=0)
    rc = main(["song-info", str(song)])
    _one_error_line(capsys, rc, "a tempo of 0 microseconds per beat at tick 0")


def test_a_zero_length_last_note_at_the_songs_end_is_played(tmp_path):
    from dexdrummer.envs.task import build_score
    from dexdrummer.envs.torchrl_env import load_task_config
    from dexdrummer.kit import load_kit_layout
    from dexdrummer.music.midi import read_midi

    song = _drum_file(tmp_path / "last.mid", [38, 38, 38], last_note_length=0)
    read = read_midi(song)
    assert read.end_s == pytest.approx(read.score.hits[-1].time_s)  # the file ends on its last note
    cfg = load_task_config([f"song={song}", "tempo_scale=1"], name="unimanual_exercise")
    score, _ = build_score(cfg, load_kit_layout(cfg.kit).piece_names)
    assert len(score) == 3
    assert score.hits[-1].time_s == pytest.approx(cfg.lead_in_s + 1.0)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    out = tmp_path_factory.mktemp("train") / "run"
    assert main(["train", *TINY, f"out={out}"]) == 0
    return out


@pytest.mark.slow
def test_eval_refuses_unknown_keys_and_another_task(capsys, trained, tmp_path):
    out = tmp_path / "eval"
    _one_error_line(capsys, main(["eval", f"checkpoint={trained}", "nosuch.key=1", f"out={out}"]),
                    "unknown key nosuch.key")
    _one_error_line(capsys, main(["eval", f"checkpoint={trained}", "agent.lrr=1", f"out={out}"]),
                    "unknown key agent.lrr")
    _one_error_line(capsys, main(["eval", f"checkpoint={trained}", "task=bimanual_song", f"out={out}"]),
                    "trained on task unimanual_exercise, not bimanual_song")
    assert not out.exists()
    # Its own task by name is no change (this was "Input cfg is not an OmegaConf config object").
    assert main(["eval", f"checkpoint={trained}", "task=unimanual_exercise", "video=false", f"out={out}"]) == 0
    assert json.loads((out / "metrics.json").read_text())["song"] == "exercise_120"


@pytest.mark.slow
def test_deploy_refuses_unknown_keys(capsys, trained, tmp_path):
    out = tmp_path / "deploy"
    rc = main(["deploy", f"checkpoint={trained}", "nosuch.key=1", f"out={out}"])
    _one_error_line(capsys, rc, "unknown key nosuch.key")
    assert not out.exists()


@pytest.mark.slow
def test_export_policy_into_a_directory_is_one_line(capsys, trained, tmp_path):
    rc = main(["export-policy", f"checkpoint={trained}", f"out={tmp_path}"])
    _one_error_line(capsys, rc, "is a directory: out= names the policy file")
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def _run_dir(root, name, f1=0.5):
    run = root / name
    (run / "eval").mkdir(parents=True)
    (run / "config.yaml").write_text("song: exercise_120\ngrasp: fixed\nseed: 0\ntask: {name: unimanual_exercise}\n")
    (run / "eval" / "step_64.json").write_text(json.dumps({"frames": 64, "f1": f1, "stick_hold_ratio": 1.0}))
    (run / "DONE").write_text("{}")
    return run


@pytest.mark.parametrize("damage, needle", [
    (lambda run: (run / "eval" / "step_64.json").write_text("{half a json"), "b/eval/step_64.json: not a readable evaluation"),
    (lambda run: (run / "eval" / "step_64.json").write_text("[1, 2]"), "b/eval/step_64.json: not an evaluation"),
    (lambda run: (run / "config.yaml").write_bytes(bytes(range(256))), "b/config.yaml: not a readable config"),
    (lambda run: (run / "config.yaml").write_text("a: [unclosed"), "b/config.yaml: not a readable config"),
    (lambda run: (run / "config.yaml").write_text("just words"), "b/config.yaml: not a config (a YAML mapping)"),
])
def test_report_on_an_unreadable_run_file_is_one_line_naming_it(capsys, tmp_path, damage, needle):
    _run_dir(tmp_path, "a")
    damage(_run_dir(tmp_path, "b"))
    rc = main(["report", str(tmp_path)])
    _one_error_line(capsys, rc, needle)
    assert not (tmp_path / "report").exists()


def test_report_warns_when_runs_have_no_evaluation(capsys, caplog, tmp_path):
    run = tmp_path / "a"
    (run / "logs" / "scalars").mkdir(parents=True)
    (run / "config.yaml").write_text("song: exercise_120\n")
    (run / "logs" / "scalars" / "f1.csv").write_text("garbage,,,\n\x00\x01")
    with caplog.at_level("WARNING", logger="dexdrummer.report"):
        assert main(["report", str(tmp_path)]) == 0
    assert "a: no evaluation yet" in caplog.text and "none of its 1 runs has an evaluation" in caplog.text


def test_report_lists_a_run_that_failed_before_writing_its_config(tmp_path):
    _run_dir(tmp_path, "grasp=fixed")
    failed = tmp_path / "grasp=reactive"
    (failed / ".hydra").mkdir(parents=True)
    (failed / ".hydra" / "config.yaml").write_text("grasp: reactive\nagent: {lr: abc}\n")
    (failed / "error.txt").write_text("ConfigError: agent.lr must be a number, not 'abc'\n\nTraceback ...")
    assert main(["report", str(tmp_path)]) == 0
    report = (tmp_path / "report" / "report.md").read_text()
    assert "2 runs (1 done, 1 failed)" in report
    assert "- failed: `grasp=reactive`: ConfigError: agent.lr must be a number, not 'abc'" in report
    summary = (tmp_path / "report" / "summary.csv").read_text().splitlines()
    assert any(line.startswith("grasp=reactive,failed,") for line in summary)


def test_a_sweep_whose_runs_fail_exits_1_naming_them(capsys, monkeypatch, tmp_path):
    import dexdrummer.sweep as sweep

    monkeypatch.setattr(sweep, "launch", lambda name, out, overrides: ["grasp=fixed,song=x", "grasp=reactive,song=x"])
    assert main(["sweep", "smoke", f"out={tmp_path}"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["dexdrummer: error: 2 runs failed (see each error.txt): grasp=fixed,song=x, grasp=reactive,song=x"]


def test_failed_runs_are_those_whose_last_attempt_left_an_error(tmp_path):
    from dexdrummer.sweep import failed_runs

    for name, files in {"a": ["DONE"], "b": ["error.txt"], "c": ["config.yaml"]}.items():
        (tmp_path / name).mkdir()
        for f in files:
            (tmp_path / name / f).write_text("x")
    assert failed_runs(tmp_path) == ["b"]


def test_a_long_performance_is_announced_and_logs_its_progress(caplog, monkeypatch):
    from dexdrummer.envs.torchrl_env import load_task_config, make_env
    from dexdrummer.play_song import warn_if_long

    cfg = load_task_config(["song=exercise_60", "tempo_scale=30"], name="unimanual_exercise")  # 150 s
    with caplog.at_level("WARNING", logger="dexdrummer.play"):
        warn_if_long(cfg)
    assert "exercise_60: 5 hits over 151 s (0.03 hits/s)" in caplog.text and "segment.duration_s=S plays a part" in caplog.text
    caplog.clear()
    short = load_task_config(["song=exercise_60", "segment.duration_s=1.0"], name="unimanual_exercise")
    warn_if_long(short)
    assert caplog.text == ""
    # Progress: a line at every tenth of a performance counted as long (here a 2 s one).
    import dexdrummer.performance.record as record

    monkeypatch.setattr(record, "LONG_PERFORMANCE_S", 1.0)
    env = make_env(short, seed=0)
    hold = env.base_env.hold_action()
    with caplog.at_level("INFO", logger="dexdrummer.performance.record"):
        record.perform(env, lambda td, k: td.set("action", hold), progress=True)
    lines = [r.getMessage() for r in caplog.records if r.getMessage().startswith("played ")]
    assert len(lines) == 10 and lines[0].startswith("played 4 of 40 steps (10%)"), lines


def test_only_the_composed_groups_have_their_options_checked():
    from dexdrummer.config import ConfigError, check_group_choices

    check_group_choices(["task=unimanual_exercise", "preset=null", "mapping=my_kit.yaml", "kit=anything"])
    with pytest.raises(ConfigError, match="no randomization 'papr' \\(options: none, paper\\)"):
        check_group_choices(["randomization=papr"])
