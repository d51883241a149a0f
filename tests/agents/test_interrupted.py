"""Interrupted training: resume in place with the run's own config, nothing written before a resume
is known to fit, no rows logged twice, a checkpoint on SIGINT/SIGTERM.
(A killed sweep's workers and its relaunch: tests/test_sweep.py.)"""

import os
import shutil
import signal
import subprocess
import sys
import time

import pytest
import torch

from dexdrummer.cli import main

TINY = ["preset=smoke", "agent.frames_per_batch=64", "agent.minibatch_size=32", "agent.total_frames=128",
        "agent.eval_every_frames=128", "agent.checkpoint_every_frames=64", "segment.duration_s=1.0", "progress=false"]


def _steps(csv):
    return [int(line.split(",")[0]) for line in csv.read_text().splitlines()]


def _snapshot(run):
    return {p.relative_to(run): p.read_bytes() for p in sorted(run.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    out = tmp_path_factory.mktemp("train") / "run"
    assert main(["train", *TINY, f"out={out}"]) == 0
    return out


@pytest.fixture
def run(trained, tmp_path):
    """A copy of the trained run for a test to resume (or fail to)."""
    copy = tmp_path / "run"
    shutil.copytree(trained, copy)
    return copy


@pytest.mark.slow
def test_resume_continues_in_the_run_with_its_own_config(run, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # where a new timestamped runs/train/... would appear
    # Nothing but the length on the command line: the run's own config (preset, networks, task).
    assert main(["train", f"resume={run}", "agent.total_frames=192"]) == 0
    assert "-> " + str(run) in capsys.readouterr().out
    assert not (tmp_path / "runs").exists()
    assert torch.load(run / "checkpoints" / "last.pt", weights_only=False)["frames"] == 192
    assert (run / "checkpoints" / "step_128.pt").is_file() and (run / "checkpoints" / "step_192.pt").is_file()
    assert "total_frames: 192" in (run / "config.yaml").read_text()
    assert _steps(run / "logs" / "scalars" / "train" / "reward_per_step.csv") == [64, 128, 192]


@pytest.mark.slow
def test_a_resume_that_does_not_fit_changes_nothing_in_the_run(run, capsys):
    before = _snapshot(run)
    rc = main(["train", f"resume={run}", "agent.total_frames=192", "agent.cells=[32]"])
    err = capsys.readouterr().err
    assert rc == 2 and "resume: agent.cells is [64, 64] in the run and [32] here" in err
    assert _snapshot(run) == before
    # A checkpoint whose weights do not fit its own recorded config (as after a code change).
    state = torch.load(run / "checkpoints" / "last.pt", weights_only=False)
    state["config"]["agent"]["cells"] = [32]
    torch.save(state, run / "checkpoints" / "last.pt")
    before = _snapshot(run)
    rc = main(["train", f"resume={run}", "agent.total_frames=192"])
    err = capsys.readouterr().err
    assert rc == 2 and "the checkpoint does not fit this config" in err
    assert _snapshot(run) == before  # config.yaml, the CSVs and the checkpoints as they were


@pytest.mark.slow
def test_resume_after_a_kill_logs_each_frame_count_once(run):
    # As if killed after logging and evaluating 128 frames but before their checkpoint: last.pt is at 64.
    shutil.copy(run / "checkpoints" / "step_64.pt", run / "checkpoints" / "last.pt")
    (run / "checkpoints" / "step_128.pt").unlink()
    csv = run / "logs" / "scalars" / "train" / "reward_per_step.csv"
    csv.write_text(csv.read_text() + "19")  # and a row cut short by the kill
    assert _steps(run / "logs" / "scalars" / "train" / "loss_critic.csv") == [64, 128]
    assert main(["train", f"resume={run}", "agent.total_frames=192"]) == 0
    for path in (run / "logs" / "scalars").rglob("*.csv"):
        steps = _steps(path)
        assert steps == sorted(set(steps)), (path.name, steps)  # each frame count once, in order
    assert _steps(run / "logs" / "scalars" / "train" / "reward_per_step.csv") == [64, 128, 192]
    assert _steps(run / "logs" / "scalars" / "eval" / "f1.csv") == [128, 192]  # 128 evaluated again, once


def _wait_for(predicate, timeout, what):
    t0 = time.monotonic()
    while not predicate():
        if time.monotonic() - t0 > timeout:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.2)


@pytest.mark.slow
@pytest.mark.parametrize("sig, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_writes_a_checkpoint_and_the_curve(tmp_path, sig, status):
    out = tmp_path / "run"
    args = [a for a in TINY if not a.startswith(("agent.total_frames", "agent.eval_every", "agent.checkpoint_every"))]
    proc = subprocess.Popen([sys.executable, "-m", "dexdrummer.cli", "train", *args, "agent.total_frames=100000",
                             "agent.eval_every_frames=64", "agent.checkpoint_every_frames=100000", f"out={out}"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        _wait_for(lambda: (out / "eval" / "step_64.json").is_file(), 240, "the first evaluation")
        # SIGINT as Ctrl-C sends it, to the whole process group (the worker envs too).
        os.killpg(proc.pid, sig) if sig == signal.SIGINT else proc.send_signal(sig)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == status, err[-2000:]
    assert f"interrupted: {sig.name} at" in err and "Traceback" not in err
    state = torch.load(out / "checkpoints" / "last.pt", weights_only=False)
    assert state["frames"] >= 64 and (out / "checkpoints" / f"step_{state['frames']}.pt").is_file()
    assert _steps(out / "logs" / "scalars" / "train" / "reward_per_step.csv")[-1] == state["frames"]
    assert (out / "learning_curve.png").stat().st_size > 0


@pytest.mark.slow
def test_a_fresh_run_into_a_run_directory_is_refused(run, capsys):
    before = _snapshot(run)
    rc = main(["train", *TINY, f"out={run}"])
    err = capsys.readouterr().err
    assert rc == 2 and f"{run} already holds a run (checkpoints/last.pt): resume={run} continues it" in err
    assert _snapshot(run) == before
