"""Bad input over every subcommand is refused in one line, exit 2, nothing written, and before the
heavy imports (issue 37). The cases are ``dexdrummer bench refusals``' (which times them; no timing
is asserted here)."""

import os
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from dexdrummer.benchmarks.refusals import CASES, run_case, write_fixtures


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory):
    fixtures = write_fixtures(tmp_path_factory.mktemp("fixtures"))
    with ThreadPoolExecutor(max_workers=4) as pool:  # each case is its own process
        return dict(zip([c.name for c in CASES], pool.map(lambda c: run_case(c, fixtures, timeout_s=120), CASES)))


def test_the_cases_cover_every_subcommand():
    from dexdrummer.cli import build_parser

    parser = build_parser()
    commands = set(next(a for a in parser._actions if a.dest == "command").choices)
    covered = {c.args[0] for c in CASES}
    assert commands - {"songs"} <= covered, commands - covered  # `songs` takes nothing to get wrong
    assert len(CASES) >= 32 and len({c.name for c in CASES}) == len(CASES)


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_a_bad_input_is_one_line_exit_2_and_writes_nothing(outcomes, case):
    o = outcomes[case.name]
    assert o.returncode == 2, o.stderr[-2000:]
    assert len(o.error_lines) == 1 and "Traceback" not in o.stderr, o.stderr[-2000:]
    assert case.needle in o.line, o.line
    assert o.wrote == [], o.wrote


def test_refusals_come_before_torch_and_the_simulator(tmp_path):
    # What a refusal imports, not how long it takes: the heavy modules stay out of it.
    cases = [["play", "nosuch.key=1"], ["play", "hands=3"], ["play", "planner.stroke=fingers"],
             ["play", "video.cameras=nosuch"], ["play", "segment.start_s=1000"],
             ["train", "preset=smoke", "agent.lr=abc"], ["train", f"resume={tmp_path}/none"],
             ["eval", f"checkpoint={tmp_path}/none"], ["deploy", f"checkpoint={tmp_path}/none"],
             ["export-policy", f"checkpoint={tmp_path}/none", f"out={tmp_path}/p.pt"],
             ["env-info", "task.lookahead=0"], ["render-scene", "camera=nosuch"],
             ["grasp-check", "mode=fingers", "rate_hz=1000"], ["grasp-check", "duration_s=1.2"],
             ["grasp-synth", "n_starts=0"], ["sweep", "smoke", "agent.lr=abc"], ["bench", "planner", "nosuch.key=1"]]
    code = ("import sys; from dexdrummer.cli import main\n"
            f"for args in {cases!r}:\n"
            "    assert main(args) == 2, args\n"
            "heavy = [m for m in ('torch', 'torchrl', 'tensordict', 'mujoco', 'dm_control') if m in sys.modules]\n"
            "sys.stdout.write(repr(heavy))")
    root = str(Path(__file__).resolve().parents[1])  # this checkout's package, whatever the working directory
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [root, os.environ.get("PYTHONPATH")]))}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, env=env,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout == "[]", proc.stdout


def test_finger_strokes_play_one_drum_on_any_kit(tmp_path):
    # Measured (F1, held): the snare alone (exercise_120) 1.0, 1.0 on every kit, the toms alone on the
    # full kit likewise; the hi-hat alone 0.0, 0.52 on the full kit (0.84, 0.99 on the pad and cymbal);
    # rock_easy (snare and hi-hat, one a hand) on the full kit 0.15, a stick dropped.
    import mido

    from dexdrummer.config import ConfigError, compose
    from dexdrummer.envs.config import task_config_from
    from dexdrummer.envs.episode_score import target_score
    from dexdrummer.envs.nominal import check_finger_score

    def only(name, note):
        track = mido.MidiTrack([mido.MetaMessage("set_tempo", tempo=500_000, time=0)])
        for i in range(4):
            track.append(mido.Message("note_on", channel=9, note=note, velocity=100, time=0 if i == 0 else 450))
            track.append(mido.Message("note_off", channel=9, note=note, velocity=0, time=30))
        mid = mido.MidiFile(type=0, ticks_per_beat=480)
        mid.tracks.append(track)
        mid.save(tmp_path / name)
        return tmp_path / name

    def check(*overrides):
        task = task_config_from(compose(["planner.stroke=fingers", *overrides]))
        check_finger_score(task, target_score(task))

    for task in ("unimanual_exercise", "unimanual_two_drum", "bimanual_song"):
        check(f"task={task}", "song=exercise_120")
    check(f"song={only('toms.mid', 48)}", "tempo_scale=1")
    for args, what in ((["song=rock_easy"], "rock_easy on task bimanual_song plays 2 pieces (snare, hihat)"),
                       (["task=unimanual_two_drum", "song=ccdd"], "ccdd on task unimanual_two_drum plays 2 pieces"),
                       ([f"song={only('hats.mid', 42)}"], "hats on task bimanual_song plays the hihat, a cymbal")):
        with pytest.raises(ConfigError, match=rf"over one drum; {re.escape(what)}.*: use planner\.stroke=arm"):
            check(*args)
    check("song=rock_easy", "planner.stroke=arm")  # the arm's strokes play anything
    with pytest.raises(ConfigError, match="needs the reactive grasp"):
        check("task=unimanual_exercise", "grasp=fixed")


@pytest.mark.parametrize("rate, ok", [(10.0, True), (10.5, False), (1000.0, False), (0.5, True)])
def test_a_stroke_rate_is_at_most_half_the_control_rate(rate, ok):
    from dexdrummer.commands.stage import _stroke_rate
    from dexdrummer.config import ConfigError

    if ok:
        assert _stroke_rate({}, str(rate), 0.05) == rate
    else:
        with pytest.raises(ConfigError, match="at most 10 Hz"):
            _stroke_rate({}, str(rate), 0.05)
