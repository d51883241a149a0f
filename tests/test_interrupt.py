"""Ctrl-C (SIGINT) or SIGTERM mid-performance leaves a clearly marked partial run: a ``PARTIAL``
marker and ``metrics.json`` saying what was played, the video and WAV finalised up to there and
playable, no temporary files, exit 130 or 143 with one line (``performance.interrupt``)."""

import json
import os
import signal
import subprocess
import sys
import time
import wave
from pathlib import Path

import numpy as np
import pytest

from dexdrummer.performance.audio import write_wav
from dexdrummer.performance.interrupt import MARKER, Interrupted, StopSignals, partial_run, remove_temporary
from dexdrummer.performance.probe import probe_video, wav_seconds

REPO = Path(__file__).resolve().parents[1]


def test_a_first_signal_inside_the_steps_only_marks_the_stop_and_a_second_one_raises():
    stop = StopSignals()
    with stop.installed():
        with stop.deferred():
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.01)  # the handler runs at the next bytecode
            assert stop.signum == signal.SIGTERM  # marked, not raised: the step ends first
            with pytest.raises(Interrupted) as second:
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(0.01)
        assert second.value.exit_status == 143  # the first signal's status
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # the job's handlers are put back


def test_a_signal_outside_the_steps_raises_at_once_with_the_shells_status():
    stop = StopSignals()
    with stop.installed(), pytest.raises(Interrupted) as cut:
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.01)
    assert cut.value.exit_status == 130 and isinstance(cut.value, KeyboardInterrupt)


def test_an_interrupted_run_keeps_its_files_drops_its_temporary_ones_and_is_marked(tmp_path):
    for name in ("config.yaml", "video.silent.mp4", "played.wav.part", "video.part.mp4"):
        (tmp_path / name).write_text("x")
    progress = {"stage": "playing", "performance_s": 12.0, "played_s": 3.5}
    with pytest.raises(Interrupted) as cut, partial_run(tmp_path, StopSignals(), progress):
        raise KeyboardInterrupt  # a Ctrl-C as Python raises it
    assert sorted(p.name for p in tmp_path.iterdir()) == ["PARTIAL", "config.yaml"]
    marker = json.loads((tmp_path / MARKER).read_text())
    assert marker == {"partial": True, "signal": "SIGINT", "stage": "playing", "performance_s": 12.0,
                      "played_s": 3.5, "files": ["config.yaml"]}
    assert cut.value.exit_status == 130 and "3.5 of 12.0 s played" in str(cut.value) and str(tmp_path) in str(cut.value)
    assert remove_temporary(tmp_path) == []


def test_a_run_written_again_into_the_same_directory_drops_the_old_marker(tmp_path):
    (tmp_path / MARKER).write_text("{}")
    with partial_run(tmp_path, StopSignals(), {"stage": "planning", "performance_s": 1.0}):
        (tmp_path / "metrics.json").write_text("{}")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["metrics.json"]


def test_a_wav_is_written_whole_or_not_at_all(tmp_path):
    path = write_wav(tmp_path / "a.wav", np.zeros((4410, 2), np.float32))
    assert [p.name for p in tmp_path.iterdir()] == ["a.wav"] and wav_seconds(path) == pytest.approx(0.1)
    raw = path.read_bytes()
    (tmp_path / "cut.wav").write_bytes(raw[:len(raw) // 2])  # what a write cut short would leave
    with pytest.raises((wave.Error, EOFError)):
        wav_seconds(tmp_path / "cut.wav")


def test_a_video_cut_before_its_end_is_not_playable(tmp_path):
    import imageio.v2 as imageio

    whole = tmp_path / "whole.mp4"
    with imageio.get_writer(whole, format="FFMPEG", fps=20, codec="libx264", macro_block_size=8,
                            ffmpeg_log_level="error") as w:
        for i in range(20):
            w.append_data(np.full((64, 64, 3), i * 10, np.uint8))
    p = probe_video(whole)
    assert p.playable and p.frames == 20 and p.container_s == pytest.approx(1.0, abs=0.05) and p.sound_s is None
    raw = whole.read_bytes()
    (tmp_path / "cut.mp4").write_bytes(raw[:len(raw) // 2])
    assert not probe_video(tmp_path / "cut.mp4").playable
    assert not probe_video(tmp_path / "missing.mp4").playable


# A real performance, interrupted --------------------------------------------------------------------

FPS = 20
PLAY = ["play", "task=unimanual_exercise", "song=exercise_120", "tempo_scale=1", "repeat=3", "progress=false",
        "video.width=160", "video.height=120", f"video.fps={FPS}"]  # 18 s of performance, small and cheap frames


def _interrupted_play(out: Path, signum: int) -> subprocess.CompletedProcess:
    """``dexdrummer play`` in a subprocess, its process group sent ``signum`` a second into its
    performance (once the video stream exists and has frames)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(REPO), os.environ.get("PYTHONPATH")])),
           "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    # A session of its own, signalled as a whole: as a terminal's Ctrl-C reaches every process of
    # the job (FluidSynth, ffmpeg), not only Python.
    proc = subprocess.Popen([sys.executable, "-m", "dexdrummer.cli", *PLAY, f"out={out}"], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    silent = out / "video.silent.mp4"
    deadline = time.monotonic() + 240
    while not (silent.is_file() and silent.stat().st_size > 0) and proc.poll() is None:
        assert time.monotonic() < deadline, "the performance did not start"
        time.sleep(0.1)
    time.sleep(1.0)
    assert proc.poll() is None, "the performance ended before the signal"
    os.killpg(proc.pid, signum)
    stdout, stderr = proc.communicate(timeout=240)
    return subprocess.CompletedProcess(proc.args, proc.returncode, stdout, stderr)


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_performance_stopped_by_a_signal_leaves_a_marked_partial_run_with_playable_media(tmp_path, signum):
    out = tmp_path / "run"
    done = _interrupted_play(out, signum)
    assert done.returncode == 128 + signum, done.stderr
    lines = [line for line in done.stderr.splitlines() if not line.startswith("INFO ")]
    assert len(lines) == 1 and lines[0].startswith("dexdrummer: interrupted: ") and str(out) in lines[0], done.stderr

    files = sorted(p.name for p in out.iterdir())
    assert files == ["PARTIAL", "config.yaml", "drift.png", "metrics.json", "played.mid", "played.wav",
                     "timeline.png", "video.mp4"], files  # no video.silent.mp4, no *.part
    marker = json.loads((out / MARKER).read_text())
    metrics = json.loads((out / "metrics.json").read_text())
    assert marker["partial"] and marker["stage"] == "playing" and marker["signal"] == signal.Signals(signum).name
    assert metrics["partial"] is True and metrics["signal"] == marker["signal"]
    played = metrics["played_s"]
    assert 0 < played < metrics["performance_s"] == pytest.approx(18.0) and marker["played_s"] == played
    assert metrics["played_fraction"] == pytest.approx(played / metrics["performance_s"])

    frame = 1.0 / FPS + 1e-6
    video = probe_video(out / "video.mp4")
    assert video.playable, video.errors
    assert video.frames == round(played * FPS)  # the frames of the steps played, not one of the stop's moment
    for seconds in (video.container_s, video.sound_s):
        assert abs(seconds - played) <= frame, (seconds, played)
    assert abs(wav_seconds(out / "played.wav") - played) <= frame

