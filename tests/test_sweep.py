"""Sweeps through hydra's launchers, relaunch after a kill, and the report built from the runs."""

import os
import signal
import subprocess
import sys
import time

import pytest
import torch

from dexdrummer.cli import main

FAST = ["agent.total_frames=128", "agent.frames_per_batch=64", "agent.minibatch_size=32", "agent.eval_every_frames=64",
        "agent.checkpoint_every_frames=128", "segment.duration_s=1.0"]


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "smoke"
    # One value of the extra swept key fails (an unknown song): its runs must not stop the others,
    # and the sweep ends non-zero naming them.
    assert main(["sweep", "smoke", f"out={out}", "song=exercise_120,no_such_song", *FAST]) == 1
    return out


@pytest.mark.slow
def test_a_failed_run_leaves_its_error_and_the_others_finish(swept):
    runs = {p.name: p for p in swept.iterdir() if p.is_dir()}
    ok = [n for n in runs if "exercise_120" in n]
    bad = [n for n in runs if "no_such_song" in n]
    assert len(ok) == 2 and len(bad) == 2
    assert all((runs[n] / "DONE").is_file() for n in ok)
    assert all("unknown song" in (runs[n] / "error.txt").read_text() for n in bad)


@pytest.mark.slow
def test_the_report_tabulates_each_condition_and_lists_the_missing(swept):
    assert main(["report", str(swept)]) == 0
    report = (swept / "report" / "report.md").read_text()
    assert "| fixed | exercise_120 | 1 |" in report and "| reactive | exercise_120 | 1 |" in report
    assert "(grasp=fixed, song=no_such_song)" in report and "failed:" in report
    summary = (swept / "report" / "summary.csv").read_text().strip().splitlines()
    assert len(summary) == 1 + 4 and summary[0].startswith("run,status")
    assert (swept / "report" / "learning_curves.png").stat().st_size > 0


def _group_alive(pgid: int) -> list[int]:
    """The live (not zombie) processes of a process group, from /proc."""
    alive = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            alive.append(int(pid))
    return alive


def _wait_for(predicate, timeout, what):
    t0 = time.monotonic()
    while not predicate():
        if time.monotonic() - t0 > timeout:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.2)


@pytest.mark.slow
def test_a_killed_sweep_ends_its_workers_and_a_relaunch_resumes_its_runs(tmp_path):
    out = tmp_path / "smoke"
    args = ["sweep", "smoke", f"out={out}", "agent.total_frames=1280", "agent.frames_per_batch=64",
            "agent.minibatch_size=32", "agent.eval_every_frames=640", "agent.checkpoint_every_frames=64",
            "segment.duration_s=1.0"]
    proc = subprocess.Popen([sys.executable, "-m", "dexdrummer.cli", *args], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        _wait_for(lambda: len(list(out.glob("*/checkpoints/last.pt"))) == 2, 300, "both runs' first checkpoints")
        proc.kill()  # SIGKILL: the sweep's main process runs no cleanup at all
        proc.wait()
        # Its joblib workers notice and end (each with a checkpoint), instead of running on orphaned.
        _wait_for(lambda: not _group_alive(proc.pid), 30, "the killed sweep's workers to end")
    finally:
        for pid in _group_alive(proc.pid):
            os.kill(pid, signal.SIGKILL)
    runs = sorted(p for p in out.iterdir() if p.is_dir())
    assert len(runs) == 2 and not any((r / "DONE").is_file() for r in runs)
    stopped_at = {r: torch.load(r / "checkpoints" / "last.pt", weights_only=False)["frames"] for r in runs}
    assert all(0 < f < 1280 for f in stopped_at.values())

    assert main(args) == 0  # the same command again
    for r in runs:
        assert (r / "DONE").is_file()
        assert torch.load(r / "checkpoints" / "last.pt", weights_only=False)["frames"] == 1280
        assert (r / "checkpoints" / f"step_{stopped_at[r]}.pt").is_file()  # continued, not started over
        for csv in (r / "logs" / "scalars").rglob("*.csv"):
            steps = [int(line.split(",")[0]) for line in csv.read_text().splitlines()]
            assert steps == sorted(set(steps)), (csv.name, steps)  # every frame count once
        steps = [int(line.split(",")[0]) for line in
                 (r / "logs" / "scalars" / "train" / "reward_per_step.csv").read_text().splitlines()]
        assert steps == list(range(64, 1281, 64))


def test_the_slurm_launcher_config_composes():
    from hydra import compose, initialize_config_dir

    from dexdrummer.config import config_dir
    from dexdrummer.sweep import SWEEPS_DIR

    with initialize_config_dir(str(SWEEPS_DIR), version_base="1.3"):
        cfg = compose("fixed_vs_reactive", return_hydra_config=True,
                      overrides=[f"hydra.searchpath=[file://{config_dir()}]", "hydra/launcher=submitit_slurm", "hydra.launcher.partition=gpu",
                                 "hydra.launcher.timeout_min=600", "hydra.launcher.gpus_per_node=1"])
    assert cfg.hydra.launcher._target_.endswith("SlurmLauncher")
    assert cfg.hydra.launcher.partition == "gpu" and cfg.hydra.launcher.timeout_min == 600
    assert "seed" in cfg.hydra.sweeper.params and cfg.task.name == "bimanual_song"


def test_an_unknown_sweep_is_one_line(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "dexdrummer.cli", "sweep", "nope", f"out={tmp_path}"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "unknown sweep 'nope'" in proc.stderr and "Traceback" not in proc.stderr


class _FakeRun:
    def __init__(self, name, grasp, f1s):
        self.name, self.state = name, "finished"
        self.config = {"song": "rock_easy", "grasp": grasp, "seed": 0, "task": {"name": "bimanual_song"}}
        self._history = [{"eval/step": 100 * (i + 1), "eval/f1": f, "eval/stick_hold_ratio": 1.0,
                          "eval/stick_tip_trajectory_error_m": 0.01, "eval/arm_energy": 20.0} for i, f in enumerate(f1s)]

    def scan_history(self, keys):
        return [{k: h[k] for k in keys if k in h} for h in self._history]


class _FakeApi:
    def __init__(self, runs):
        self._runs = runs
        self.asked = None

    def runs(self, path, filters=None):
        self.asked = (path, filters)
        return self._runs


def test_the_report_reads_runs_from_a_wandb_project(tmp_path):
    from dexdrummer.report import write_report

    api = _FakeApi([_FakeRun("a", "fixed", [0.2, 0.4]), _FakeRun("b", "reactive", [0.5, 0.8])])
    path = write_report("wandb:lab/dexdrummer", tmp_path / "r", group="fig5", api=api)
    assert api.asked == ("lab/dexdrummer", {"group": "fig5"})
    report = path.read_text()
    assert "| fixed | 1 | 0.40 |" in report and "| reactive | 1 | 0.80 |" in report
    assert "easy: 0.80 / 0.40 = 2.00x" in report  # the ratio of the final evaluations' F1
    assert (tmp_path / "r" / "learning_curves.png").is_file()


def test_only_a_child_of_the_sweep_watches_it(monkeypatch):
    import dexdrummer.sweep as sweep

    monkeypatch.setattr(sweep, "_watching", False)
    # A SLURM job inherits the sweep's environment but is no child of it: it must not end itself.
    not_parent = os.getppid() + 1 if os.getppid() != 1 else 2
    monkeypatch.setenv(sweep.SWEEP_PID_ENV, str(not_parent))
    sweep._end_with_the_sweep()
    assert not sweep._watching and not sweep._sweep_gone()
    # The basic launcher runs the jobs in the sweep's own process.
    monkeypatch.setenv(sweep.SWEEP_PID_ENV, str(os.getpid()))
    sweep._end_with_the_sweep()
    assert not sweep._watching
