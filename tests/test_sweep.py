"""Sweeps through hydra's launchers, relaunch after a kill, and the report built from the runs."""

import subprocess
import sys

import pytest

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


@pytest.mark.slow
def test_relaunching_a_killed_sweep_runs_only_what_is_missing(swept):
    import shutil

    done = sorted(p for p in swept.iterdir() if (p / "DONE").is_file())
    kept, killed = done
    stamp = (kept / "DONE").stat().st_mtime_ns
    shutil.rmtree(killed)  # as if the sweep had been killed before this run finished
    assert main(["sweep", "smoke", f"out={swept}", "song=exercise_120,no_such_song", *FAST]) == 0
    assert (killed / "DONE").is_file()
    assert (kept / "DONE").stat().st_mtime_ns == stamp  # finished before: not run again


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
