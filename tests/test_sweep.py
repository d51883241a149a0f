"""Sweeps through hydra's launchers, relaunch after a kill, and the report built from the runs."""

import itertools
import json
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
    assert len(ok) == 3 and len(bad) == 3  # one condition of each ablation x the two songs
    assert all((runs[n] / "DONE").is_file() for n in ok)
    assert all("unknown song" in (runs[n] / "error.txt").read_text() for n in bad)


@pytest.mark.slow
def test_the_report_tabulates_each_condition_and_lists_the_missing(swept):
    assert main(["report", str(swept)]) == 0
    report = (swept / "report" / "report.md").read_text()
    for condition in ("planner_only", "fixed_grasp", "arm_driven"):
        assert f"| {condition} | exercise_120 | 1 |" in report
    assert "(condition=fixed_grasp, song=no_such_song)" in report and "failed:" in report
    summary = (swept / "report" / "summary.csv").read_text().strip().splitlines()
    assert len(summary) == 1 + 6 and summary[0].startswith("run,status")
    # One condition of each ablation: every figure is drawn from the smoke sweep's own runs.
    for figure in ("fig_grasp.png", "fig_finger_vs_arm.png", "fig_arm_control.png", "learning_curves.png"):
        assert (swept / "report" / figure).stat().st_size > 0, figure
        assert f"]({figure})" in report
    assert "| arm control | planner only | F1 | 0.8 | 1.00 (n=1) |" in report


def _wandb_records(path):
    """The records of an offline wandb run's ``run-ID.wandb`` file (wandb's LevelDB-style log:
    a 7-byte header, then 32 KiB blocks of records, each a CRC, a length, a type and a piece of a
    protobuf ``Record``)."""
    import struct

    from wandb.proto import wandb_internal_pb2 as pb

    data = path.read_bytes()
    assert data[:4] == b":W&B", path
    pos, chunk, records = 7, b"", []
    while pos + 7 <= len(data):
        if 32768 - pos % 32768 < 7:
            pos += 32768 - pos % 32768
            continue
        _, length, kind = struct.unpack("<IHB", data[pos:pos + 7])
        body, pos = data[pos + 7:pos + 7 + length], pos + 7 + length
        if kind == 0:
            continue
        chunk = body if kind in (1, 2) else chunk + body
        if kind in (1, 4):  # a full record, or the last piece of one
            record = pb.Record()
            record.ParseFromString(chunk)
            records.append(record)
    return records


@pytest.mark.slow
def test_a_sweep_run_logs_offline_to_wandb_with_its_group_tags_scalars_and_video(swept):
    run = next(p for p in swept.iterdir() if "arm_driven" in p.name and "exercise_120" in p.name)
    (wandb_file,) = run.glob("wandb/offline-run-*/run-*.wandb")
    records = _wandb_records(wandb_file)
    (info,) = [r.run for r in records if r.WhichOneof("record_type") == "run"]
    assert info.run_group == "smoke" and info.project == "dexdrummer"
    assert {"condition=arm_driven", "song=exercise_120", "ablation=finger_vs_arm"} <= set(info.tags)
    config = {i.key: i.value_json for i in info.config.update}
    assert config["ablation"] == '"finger_vs_arm"' and config["drive"] == '"arm"' and config["experiment"] == '"smoke"'
    logged = {}
    for r in records:
        if r.WhichOneof("record_type") == "history":
            items = {i.key or "/".join(i.nested_key): i.value_json for i in r.history.item}
            logged.update({k: v for k, v in items.items() if k.startswith("eval/")})
    assert {"eval/f1", "eval/stick_hold_ratio", "eval/stick_tip_trajectory_error_m", "eval/arm_energy"} <= set(logged)
    assert logged["eval/rollout/_type"] == '"video-file"'  # moviepy is a dependency: the video is there
    video = wandb_file.parent / "files" / json.loads(logged["eval/rollout/path"])
    assert video.stat().st_size > 1000
    # The planner-only run is a wandb run of the same group too.
    (planner,) = [p for p in swept.iterdir() if "planner_only" in p.name and "exercise_120" in p.name]
    (pinfo,) = [r.run for r in _wandb_records(next(planner.glob("wandb/offline-run-*/run-*.wandb")))
                if r.WhichOneof("record_type") == "run"]
    assert pinfo.run_group == "smoke" and "ablation=arm_control" in pinfo.tags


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
        _wait_for(lambda: len(list(out.glob("*/checkpoints/last.pt"))) == 2 and len(list(out.glob("*/DONE"))) == 1,
                  300, "the planner-only run to finish and both training runs' first checkpoints")
        proc.kill()  # SIGKILL: the sweep's main process runs no cleanup at all
        proc.wait()
        # Its joblib workers notice and end (each with a checkpoint), instead of running on orphaned.
        _wait_for(lambda: not _group_alive(proc.pid), 30, "the killed sweep's workers to end")
    finally:
        for pid in _group_alive(proc.pid):
            os.kill(pid, signal.SIGKILL)
    (finished,) = [p for p in out.iterdir() if (p / "DONE").is_file()]
    assert "planner_only" in finished.name
    def record(run):  # what the run wrote (hydra rewrites its own .hydra/ and job log on every launch;
        # wandb's service process appends to its own debug logs after the run has ended)
        return {p: p.stat().st_mtime_ns for p in run.rglob("*")
                if p.is_file() and ".hydra" not in p.parts and p.name != "sweep.log"
                and not ("wandb" in p.parts and p.name.startswith("debug"))}

    finished_files = record(finished)
    assert (finished / "eval" / "step_0.json") in finished_files
    runs = sorted(p for p in out.iterdir() if p.is_dir() and p != finished)
    assert len(runs) == 2 and not any((r / "DONE").is_file() for r in runs)
    stopped_at = {r: torch.load(r / "checkpoints" / "last.pt", weights_only=False)["frames"] for r in runs}
    assert all(0 < f < 1280 for f in stopped_at.values())

    assert main(args) == 0  # the same command again
    # The finished run is skipped: nothing in it is written again.
    assert record(finished) == finished_files
    for r in runs:
        # Both attempts log to the same wandb run (one id), so a sync joins them.
        ids = {p.name.rsplit("-", 1)[1] for p in r.glob("wandb/offline-run-*")}
        assert len(ids) == 1 and len(list(r.glob("wandb/offline-run-*"))) == 2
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
                      overrides=[f"hydra.searchpath=[file://{config_dir()}]", "scale/fixed_vs_reactive=paper",
                                 "hydra/launcher=submitit_slurm", "hydra.launcher.partition=gpu",
                                 "hydra.launcher.timeout_min=600", "hydra.launcher.gpus_per_node=1"])
    assert cfg.hydra.launcher._target_.endswith("SlurmLauncher")
    assert cfg.hydra.launcher.partition == "gpu" and cfg.hydra.launcher.timeout_min == 600
    assert "seed" in cfg.hydra.sweeper.params and cfg.task.name == "bimanual_song"
    assert cfg.agent.num_envs == 1024 and len(cfg.hydra.sweeper.params.song.split(",")) == 12  # the paper's grid


def test_a_slurm_sweep_runs_through_dexdrummers_launcher_with_the_plugins_options(tmp_path):
    from hydra import compose, initialize_config_dir
    from hydra.core.plugins import Plugins
    from hydra.plugins.launcher import Launcher

    from dexdrummer.config import config_dir
    from dexdrummer.sweep import SLURM_LAUNCHER_TARGET, SWEEPS_DIR, hydra_args

    args = hydra_args("smoke", tmp_path, ["hydra/launcher=submitit_slurm", "hydra.launcher.partition=cpu"])
    assert f"hydra.launcher._target_={SLURM_LAUNCHER_TARGET}" in args
    assert not any("_target_" in a for a in hydra_args("smoke", tmp_path, []))  # joblib: unchanged
    with initialize_config_dir(str(SWEEPS_DIR), version_base="1.3"):
        cfg = compose("smoke", return_hydra_config=True,
                      overrides=[f"hydra.searchpath=[file://{config_dir()}]", *[a for a in args if a.startswith("hydra")
                                                                                  and "sweep" not in a]])
    assert cfg.hydra.launcher._target_ == SLURM_LAUNCHER_TARGET and cfg.hydra.launcher.partition == "cpu"
    # hydra makes launchers only of the plugins it finds under hydra_plugins.
    assert SLURM_LAUNCHER_TARGET in {f"{c.__module__}.{c.__name__}" for c in Plugins.instance().discover(Launcher)}


def test_without_accounting_a_job_gone_from_squeue_has_ended(monkeypatch, tmp_path):
    import subprocess as sp

    from dexdrummer import sweep_slurm

    answers = {}

    def squeue(cmd, **kw):
        out, err, rc = answers[cmd[cmd.index("-j") + 1]]
        return sp.CompletedProcess(cmd, rc, out, err)

    monkeypatch.setattr(sweep_slurm.subprocess, "run", squeue)
    answers.update({"1_0": ("RUNNING\n", "", 0), "1_1": ("CANCELLED\n", "", 0), "1_2": ("", "", 0),
                    "1_3": ("", "slurm_load_jobs error: Invalid job id specified", 1),
                    "1_4": ("", "slurm_load_jobs error: Unable to contact slurm controller", 1)})

    class Job:
        def __init__(self, job_id):
            self.job_id = job_id
            self.paths = type("P", (), {"result_pickle": tmp_path / f"{job_id}_result.pkl"})()

    ended = {j: sweep_slurm._ended(Job(j), accounting=False) for j in answers}
    # A controller that does not answer says nothing: the job is waited for.
    assert ended == {"1_0": False, "1_1": True, "1_2": True, "1_3": True, "1_4": False}
    (tmp_path / "1_0_result.pkl").write_bytes(b"")
    assert sweep_slurm._ended(Job("1_0"), accounting=False)  # its result is written


def test_slurms_time_limit_warning_stops_a_run_as_sigterm_does():
    import dexdrummer.sweep as sweep

    got = []
    before = {s: signal.getsignal(s) for s in (signal.SIGUSR2, signal.SIGTERM)}
    try:
        signal.signal(signal.SIGTERM, lambda signum, frame: got.append(signum))  # a training run's handler
        sweep._stop_at_slurms_warning()
        os.kill(os.getpid(), signal.SIGUSR2)  # `--signal=USR2@signal_delay_s` before the time limit
        _wait_for(lambda: got, 5, "SIGTERM")
    finally:
        for s, handler in before.items():
            signal.signal(s, handler)
    assert got == [signal.SIGTERM]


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


# Measured on this two-core machine (docs/sweeps_and_report.md): training frames/s, and the
# minutes a run spends outside training (start-up, evaluations, the last evaluation's video). The
# two-drum rate is the residual sweep's (160-190 frames/s, 48 min for its four runs), the exercise's
# the finger_vs_arm sweep's (194 frames/s, 71 min for 24 runs), all three on two environments; the
# bimanual one is preset=cpu's 32 environments (bench train: 221 frames/s on rock_easy, 2 x 16).
MEASURED_FRAMES_PER_S = {"bimanual_song": 200, "unimanual_exercise": 190, "unimanual_two_drum": 160}
MEASURED_OVERHEAD_MIN = {"bimanual_song": 2.0, "unimanual_exercise": 0.75, "unimanual_two_drum": 1.0}


def _composed(name, scale):
    from hydra import compose, initialize_config_dir

    from dexdrummer.config import config_dir
    from dexdrummer.sweep import SWEEPS_DIR

    with initialize_config_dir(str(SWEEPS_DIR), version_base="1.3"):
        return compose(name, return_hydra_config=True,
                       overrides=[f"hydra.searchpath=[file://{config_dir()}]", f"scale/{name}={scale}"])


@pytest.mark.parametrize("name", ["fixed_vs_reactive", "finger_vs_arm", "residual"])
def test_each_ablation_takes_a_cpu_scale_within_150_minutes_and_the_papers(name):
    from dexdrummer.sweep import scales

    assert scales(name) == ["cpu", "paper"]
    grid = {}
    for scale in ("cpu", "paper"):
        cfg = _composed(name, scale)
        params = {k.lstrip("+"): str(v).split(",") for k, v in cfg.hydra.sweeper.params.items()}
        grid[scale] = params
        runs = [dict(zip(params, values)) for values in itertools.product(*params.values())]
        trained = [r for r in runs if r.get("control") != "planner_only"]
        if scale == "cpu":
            assert cfg.agent.num_envs == 32 and cfg.agent.total_frames is not None  # preset=cpu
            minutes = len(trained) * (cfg.agent.total_frames / MEASURED_FRAMES_PER_S[cfg.task.name] / 60
                                      + MEASURED_OVERHEAD_MIN[cfg.task.name])
            assert minutes <= 135, minutes  # 150 minutes with a margin for the machine's 20% wander
            assert len(params["seed"]) >= 2  # a spread over seeds
        else:
            assert cfg.agent.num_envs == 1024 and cfg.agent.total_frames is None  # 60M / 40M by hands
    # The reduced grid keeps every condition of the comparison and only drops songs, tempi or seeds.
    for key, values in grid["cpu"].items():
        assert set(values) <= set(grid["paper"][key]), key
    comparison = {"fixed_vs_reactive": "grasp", "finger_vs_arm": "condition", "residual": "control"}[name]
    assert grid["cpu"][comparison] == grid["paper"][comparison]


def test_finger_driven_runs_correct_finger_strokes_and_arm_driven_runs_arm_strokes():
    from omegaconf import OmegaConf

    from dexdrummer.agents.setup import agent_config
    from dexdrummer.planning.actions import planner_settings

    cfg = _composed("finger_vs_arm", "cpu")
    seen = {}
    for condition in cfg.conditions:
        run = OmegaConf.merge(cfg, cfg.conditions[condition])
        agent = agent_config(run)
        seen[condition] = (agent.drive, planner_settings(run).stroke, agent.curriculum_frames)
    assert seen == {"finger": ("finger", "fingers", 10_000), "arm": ("arm", "arm", 10_000),
                    "finger_no_curriculum": ("finger", "fingers", 0)}


def test_scale_is_checked_and_a_directory_keeps_its_scale(tmp_path):
    from dexdrummer.config import ConfigError
    from dexdrummer.sweep import launch

    assert main(["sweep", "smoke", f"out={tmp_path / 's'}", "scale=cpu"]) == 2  # smoke has no scales
    assert main(["sweep", "residual", f"out={tmp_path / 'r'}", "scale=huge"]) == 2
    out = tmp_path / "residual"
    out.mkdir()
    (out / "sweep.json").write_text(json.dumps({"name": "residual", "scale": "cpu", "keys": ["control", "seed"]}))
    with pytest.raises(ConfigError, match="at scale cpu"):
        launch("residual", out, ["scale=paper"])


def test_runs_stopped_on_slurm_are_named_apart_from_failed_ones(capsys, monkeypatch, tmp_path):
    import dexdrummer.sweep as sweep

    monkeypatch.setattr(sweep, "launch", lambda name, out, overrides: sweep.RunsNotDone(["a"], ["b"]))
    assert main(["sweep", "smoke", f"out={tmp_path}"]) == 1
    assert capsys.readouterr().err.strip().splitlines() == [
        "dexdrummer: error: 1 run failed (see each error.txt): a",
        "dexdrummer: error: 1 run stopped before finishing (the same command continues from the checkpoints): b"]
