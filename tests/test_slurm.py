"""A sweep on a real SLURM scheduler, through hydra's submitit launcher: one job cancelled mid-run,
the sweep relaunched. Needs a cluster: ``make test-slurm`` starts the one-node cluster of
``scripts/slurm/local_cluster.sh`` and runs ``pytest -m slurm``; ``make test`` deselects it."""

import csv
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

pytestmark = [pytest.mark.slurm, pytest.mark.slow]

TOTAL = 768  # frames a run trains: 20-60 s a run here (two side by side on two cores), by the load
SWEEP = ["sweep", "smoke", "+condition=fixed_grasp,arm_driven", "logger=csv", f"agent.total_frames={TOTAL}",
         "agent.frames_per_batch=64", "agent.minibatch_size=32", "agent.eval_every_frames=384",
         "agent.checkpoint_every_frames=128", "segment.duration_s=1.0",
         # The options a user sets on a real cluster (scripts/slurm/local_cluster.sh maps them).
         "hydra/launcher=submitit_slurm", f"hydra.launcher.partition={os.environ.get('DEXDRUMMER_SLURM_PARTITION', 'local')}",
         "hydra.launcher.timeout_min=10", "hydra.launcher.cpus_per_task=1", "hydra.launcher.mem_gb=2"]


@pytest.fixture(scope="module")
def cluster():
    conf = os.environ.get("SLURM_CONF") or str(Path(os.environ.get("DEXDRUMMER_SLURM_DIR", "/tmp/dexdrummer-slurm"))
                                                / "slurm.conf")
    env = {**os.environ, "SLURM_CONF": conf}
    try:
        state = subprocess.run(["sinfo", "-h", "-o", "%t"], env=env, capture_output=True, text=True, timeout=30)
    except FileNotFoundError:
        pytest.fail("no SLURM client (sinfo): `make test-slurm` installs and starts a one-node cluster")
    if state.returncode != 0 or not {"idle", "mix", "alloc"} & set(state.stdout.split()):
        pytest.fail(f"no SLURM node up ({(state.stdout + state.stderr).strip()[:200]}): `make test-slurm` "
                    "(scripts/slurm/local_cluster.sh start) starts one")
    return env


class KeyLog:
    """The test's key lines, printed and, with DEXDRUMMER_SLURM_TEST_LOG set (make test-slurm), appended there."""

    def __init__(self):
        self.path = os.environ.get("DEXDRUMMER_SLURM_TEST_LOG")

    def __call__(self, line: str) -> None:
        line = f"[{time.strftime('%H:%M:%S')}] {line}"
        print(line, flush=True)
        if self.path:
            with open(self.path, "a") as f:
                f.write(line + "\n")


def _sweep(out: Path, env: dict, log_path: Path) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "dexdrummer.cli", *SWEEP[:2], f"out={out}", *SWEEP[2:]]
    return subprocess.Popen(cmd, env=env, stdout=log_path.open("w"), stderr=subprocess.STDOUT)


def _wait_for(predicate, timeout: float, what: str, proc: subprocess.Popen | None = None):
    t0 = time.monotonic()
    while not (value := predicate()):
        if proc is not None and proc.poll() is not None:
            raise AssertionError(f"the sweep ended (exit {proc.returncode}) before {what}")
        if time.monotonic() - t0 > timeout:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.5)
    return value


def _job_of(run: Path) -> str | None:
    """The SLURM job training ``run`` (its sweep.log names it: ``...: SLURM job 12_0 on vm``)."""
    log = run / "sweep.log"
    found = re.findall(r": SLURM job (\S+) on ", log.read_text(errors="replace")) if log.is_file() else []
    return found[-1] if found else None


def _files(run: Path) -> dict:
    """What a run wrote, with mtimes (hydra rewrites its own .hydra/ and job log on every launch)."""
    return {p: p.stat().st_mtime_ns for p in run.rglob("*") if p.is_file() and ".hydra" not in p.parts
            and p.name != "sweep.log"}


def test_a_cancelled_job_resumes_from_its_checkpoint_and_the_finished_run_is_skipped(cluster, tmp_path):
    key = KeyLog()
    out = tmp_path / "smoke"
    key(f"sweep: dexdrummer {' '.join(SWEEP)} out={out}")
    first = _sweep(out, cluster, tmp_path / "first.log")
    jobs = {}
    try:
        def both_started():
            found = {p.name.split(",", 1)[0].split("=", 1)[1]: p for p in out.glob("+condition=*") if p.is_dir()}
            return found if len(found) == 2 and all(_job_of(p) for p in found.values()) else None

        runs = _wait_for(both_started, 180, "both runs' jobs to start", first)
        jobs = {c: _job_of(p) for c, p in runs.items()}
        key(f"jobs: {jobs}")
        # The job of the array's first task: the plugin's launcher, which collects the results in
        # order, returned as soon as that one was cancelled and left the other running.
        (victim,) = [c for c, j in jobs.items() if j.endswith("_0")]
        (other,) = [c for c in runs if c != victim]
        _wait_for(lambda: (runs[victim] / "checkpoints" / "last.pt").is_file(), 180,
                  f"{victim}'s first checkpoint", first)
        assert not (runs[victim] / "DONE").exists()
        subprocess.run(["scancel", jobs[victim]], env=cluster, check=True, timeout=30)
        key(f"scancel {jobs[victim]} ({victim}) after its first checkpoint")
        rc = first.wait(timeout=300)
    finally:
        if first.poll() is None:
            first.kill()
            if jobs:
                subprocess.run(["scancel", *jobs.values()], env=cluster, timeout=30)
    text = (tmp_path / "first.log").read_text()
    key(f"first sweep: exit {rc}; " + " | ".join(l for l in text.splitlines() if "dexdrummer: error" in l))
    assert rc == 1 and "1 run stopped before finishing" in text and runs[victim].name in text
    # The sweep waited for the other job: it had finished when the sweep returned.
    assert (runs[other] / "DONE").is_file() and not (runs[victim] / "DONE").exists()
    stopped_at = torch.load(runs[victim] / "checkpoints" / "last.pt", weights_only=False)["frames"]
    assert 0 < stopped_at < TOTAL
    key(f"{victim}: stopped at {stopped_at} frames (checkpoints: "
        f"{sorted(p.name for p in (runs[victim] / 'checkpoints').iterdir())}); {other}: DONE")
    finished_files, done_text = _files(runs[other]), (runs[other] / "DONE").read_text()
    checkpoint_at_stop = runs[victim] / "checkpoints" / f"step_{stopped_at}.pt"
    stop_mtime = checkpoint_at_stop.stat().st_mtime_ns

    second = _sweep(out, cluster, tmp_path / "second.log")
    try:
        rc = second.wait(timeout=300)
    finally:
        if second.poll() is None:
            second.kill()
    text = (tmp_path / "second.log").read_text()
    key(f"relaunch: exit {rc}")
    assert rc == 0, text[-3000:]

    # The finished run was skipped: nothing in it written again, its DONE as it was.
    assert _files(runs[other]) == finished_files and (runs[other] / "DONE").read_text() == done_text
    job_logs = "".join(p.read_text(errors="replace") for p in out.glob(".submitit/*/*_log.*"))
    assert f"{runs[other].name}: finished before, skipped" in job_logs
    # The cancelled one continued from its checkpoint: its checkpoint at the stop is the first
    # attempt's, and its training curve has every frame count once, from 64 to the end.
    resumed = re.findall(r"resuming \S+ at (\d+) frames", job_logs)
    assert resumed == [str(stopped_at)], resumed
    assert (runs[victim] / "DONE").is_file() and checkpoint_at_stop.stat().st_mtime_ns == stop_mtime
    assert torch.load(runs[victim] / "checkpoints" / "last.pt", weights_only=False)["frames"] == TOTAL
    steps = [int(line.split(",")[0]) for line in
             (runs[victim] / "logs" / "scalars" / "train" / "reward_per_step.csv").read_text().splitlines()]
    assert steps == list(range(64, TOTAL + 1, 64)), steps
    key(f"{victim}: resumed at {stopped_at} frames, DONE at {TOTAL}; train curve {steps[0]}..{steps[-1]} "
        f"({len(steps)} rows, none twice); {other}: skipped, {len(finished_files)} files untouched")

    # The sweep's summary: one row per run, none twice.
    from dexdrummer.cli import main

    assert main(["report", str(out)]) == 0
    with (out / "report" / "summary.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert sorted(r["run"] for r in rows) == sorted(p.name for p in runs.values())
    assert all(r["status"] == "done" for r in rows)
    key(f"summary.csv: {len(rows)} rows, " + ", ".join(f"{r['condition']} {r['status']} f1={r['f1']}" for r in rows))
