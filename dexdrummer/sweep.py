"""``dexdrummer sweep NAME``: a grid of training runs from ``sweeps/NAME.yaml`` through hydra's multirun.

A sweep file is a hydra config on top of ``conf/config.yaml`` whose ``hydra.sweeper.params`` is the
grid. Runs go through hydra's launchers: ``joblib`` (processes on this machine, the default) or
``submitit_slurm`` (``hydra/launcher=submitit_slurm hydra.launcher.partition=... timeout_min=...
gpus_per_node=... cpus_per_task=...``, the plugin's options; its launcher made to wait for every
job: ``sweep_slurm.py``). Each run's directory is named by its overrides,
so a relaunch finds the runs that finished (``DONE``) and skips them; a run that fails leaves
``error.txt`` and does not stop the others.

A sweep file with a ``scale/NAME`` group takes ``scale=cpu|paper`` (``sweeps/scale/NAME/*.yaml``:
the grid and the frames; ``cpu`` by default). ``launch`` writes ``sweep.json`` into the sweep's
directory (its name, scale and swept keys): each run logs to wandb with the sweep as its group and
its values of those keys as tags, and a relaunch into a directory of another scale is refused.
"""

from __future__ import annotations

import json
import logging
import os
import sys
import time
import traceback
from pathlib import Path

from dexdrummer.agents.runs import TrainingInterrupted
from dexdrummer.config import ConfigError, composition_error, config_dir
from dexdrummer.paths import sweeps_dir

log = logging.getLogger(__name__)
SWEEPS_DIR = sweeps_dir()
SLURM_LAUNCHER_TARGET = "hydra_plugins.dexdrummer_slurm.SlurmLauncher"  # dexdrummer/sweep_slurm.py


def sweep_names() -> list[str]:
    return sorted(p.stem for p in SWEEPS_DIR.glob("*.yaml"))


def scales(name: str) -> list[str]:
    """The scales a sweep takes (``sweeps/scale/NAME/*.yaml``), none for a sweep without them."""
    return sorted(p.stem for p in (SWEEPS_DIR / "scale" / name).glob("*.yaml"))


def scale_of(name: str, overrides: list[str]) -> tuple[str | None, list[str]]:
    """``scale=X`` of the command line as the sweep's own group override (``scale/NAME=X``)."""
    given = [o.split("=", 1)[1] for o in overrides if o.startswith("scale=")]
    rest = [o for o in overrides if not o.startswith("scale=")]
    if not scales(name):
        if given:
            raise ConfigError(f"sweep {name} has no scales (scale= is for {', '.join(n for n in sweep_names() if scales(n))})")
        return None, rest
    scale = given[-1] if given else "cpu"
    if scale not in scales(name):
        raise ConfigError(f"sweep {name}: no scale {scale!r} (scales: {', '.join(scales(name))})")
    return scale, [f"scale/{name}={scale}", *rest]


def swept_keys(overrides: list[str], params: dict) -> list[str]:
    """The keys a sweep varies: its file's grid and the command line's ``KEY=a,b``."""
    keys = [str(k).lstrip("+") for k in params]
    for o in overrides:
        key, _, value = o.partition("=")
        if "," in value and not key.startswith("hydra") and not value.startswith(("[", "{")):
            keys.append(key.lstrip("+"))
    return list(dict.fromkeys(keys))


def hydra_args(name: str, out: Path, overrides: list[str], launcher: str = "joblib") -> list[str]:
    if name not in sweep_names():
        raise ConfigError(f"unknown sweep {name!r} (sweeps: {', '.join(sweep_names())})")
    scale, overrides = scale_of(name, overrides)
    given = {o.split("=", 1)[0] for o in overrides}
    args = ["-m", f"--config-dir={SWEEPS_DIR}", f"--config-name={name}",
            f"hydra.searchpath=[file://{config_dir()}]", f"hydra.sweep.dir={out}",
            "hydra.sweep.subdir=${hydra.job.override_dirname}", "hydra.job.chdir=false",
            f"hydra.job.config.override_dirname.exclude_keys=[out,progress,hydra.launcher.n_jobs,scale/{name}]"]
    if "hydra/launcher" not in given:
        args += [f"hydra/launcher={launcher}"]
        if launcher == "joblib" and "hydra.launcher.n_jobs" not in given:
            # At scale=cpu one run at a time: its two worker environments fill the two cores, which
            # is how the throughput its frame budget was sized on was measured.
            args += [f"hydra.launcher.n_jobs={1 if scale == 'cpu' else 2}"]
    elif "hydra.launcher._target_" not in given and \
            [o for o in overrides if o.startswith("hydra/launcher=")][-1] == "hydra/launcher=submitit_slurm":
        # The plugin's launcher with its options unchanged, waiting for all the jobs (sweep_slurm.py).
        import importlib.util

        if importlib.util.find_spec(SLURM_LAUNCHER_TARGET.rsplit(".", 1)[0]) is None:
            raise ConfigError("hydra/launcher=submitit_slurm: no hydra_plugins.dexdrummer_slurm (an install older "
                              "than its launcher: pip install -e . again, or make install)")
        args += [f"hydra.launcher._target_={SLURM_LAUNCHER_TARGET}"]
    return args + list(overrides)


def check_overrides(name: str, overrides: list[str]) -> None:
    """Composes the sweep with each command-line value (``KEY=a,b`` one value at a time) and builds
    its agent, task and planner configs, so that an unknown key or a value of the wrong kind is one
    line before any run starts, rather than hydra's multi-line message or every run failing alike.
    What only a run can find out (a song that does not resolve, a checkpoint) is left to the runs."""
    from hydra import compose, initialize_config_dir
    from hydra.errors import HydraException
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    from dexdrummer.agents.setup import agent_config
    from dexdrummer.config import check_group_choices
    from dexdrummer.envs.config import task_config_from  # the simulator not imported to check a config
    from dexdrummer.planning.actions import arm_costs

    def values(o: str) -> list[str]:
        key, sep, value = o.partition("=")
        plain = sep and not key.startswith("hydra") and not value.startswith(("[", "{", "'", '"'))
        return [f"{key}={v}" for v in value.split(",")] if plain and "," in value else [o]

    _, overrides = scale_of(name, overrides)
    choices = [values(o) for o in overrides]
    points = [[c[0] for c in choices]]
    for i, c in enumerate(choices):
        points += [[*(x[0] for x in choices[:i]), v, *(x[0] for x in choices[i + 1:])] for v in c[1:]]
    for point in points:
        check_group_choices(point)
        try:
            with initialize_config_dir(str(SWEEPS_DIR), version_base="1.3"):
                cfg = compose(name, overrides=[f"hydra.searchpath=[file://{config_dir()}]", *point])
        except (HydraException, OmegaConfBaseException) as exc:
            raise composition_error(exc, prefix=f"sweep {name}: ") from None
        condition = cfg.get("condition")
        if condition is not None:
            if condition not in (cfg.get("conditions") or {}):
                raise ConfigError(f"sweep {name}: unknown condition {condition!r}")
            cfg = OmegaConf.merge(cfg, cfg.conditions[condition])
        agent_config(cfg)
        task_config_from(cfg)
        arm_costs(cfg)


def _grid_params(name: str, overrides: list[str]) -> dict:
    """The sweep file's grid (``hydra.sweeper.params``) at the command line's scale."""
    from hydra import compose, initialize_config_dir

    _, overrides = scale_of(name, overrides)
    picks = [o for o in overrides if o.startswith(("scale/", "hydra/"))]
    with initialize_config_dir(str(SWEEPS_DIR), version_base="1.3"):
        cfg = compose(name, return_hydra_config=True, overrides=[f"hydra.searchpath=[file://{config_dir()}]", *picks])
    return dict(cfg.hydra.sweeper.params or {})


def failed_runs(out: Path) -> list[str]:
    """The runs under ``out`` whose last attempt failed (``error.txt``; a rerun removes it first)."""
    return sorted(p.parent.name for p in out.glob("*/error.txt"))


def run_one(cfg) -> dict:
    """One run of a sweep, in its own directory; never raises, so the other runs go on."""
    from hydra.core.hydra_config import HydraConfig
    from omegaconf import OmegaConf, open_dict

    _end_with_the_sweep()
    out = Path(HydraConfig.get().runtime.output_dir)
    if (out / "DONE").is_file():
        log.info("%s: finished before, skipped", out.name)
        return json.loads((out / "DONE").read_text())
    (out / "error.txt").unlink(missing_ok=True)
    if _in_slurm_job():
        # Which job trains which run: the run's sweep.log says (squeue, scancel and sacct name jobs).
        env = os.environ
        job = f"{env['SLURM_ARRAY_JOB_ID']}_{env['SLURM_ARRAY_TASK_ID']}" if "SLURM_ARRAY_JOB_ID" in env else env["SLURM_JOB_ID"]
        log.info("%s: SLURM job %s on %s", out.name, job, env.get("SLURMD_NODENAME", "?"))
        _stop_at_slurms_warning()
    try:
        condition = cfg.get("condition")
        if condition is not None:
            if condition not in (cfg.get("conditions") or {}):
                raise ConfigError(f"unknown condition {condition!r}")
            cfg = OmegaConf.merge(cfg, cfg.conditions[condition])
        with open_dict(cfg):
            cfg.out = str(out)
            _wandb_identity(cfg, out, condition)
            if (out / "checkpoints" / "last.pt").is_file():
                # Stopped before (a killed sweep, a signal, a node lost): continue from its checkpoint
                # rather than train again into the same logs.
                log.info("%s: resuming from its checkpoint", out.name)
                cfg.resume = str(out)
        if cfg.get("control") == "planner_only":
            metrics = _planner_only(cfg, out)
        else:
            from dexdrummer.agents.ppo import train

            metrics = train(cfg, out)
    except TrainingInterrupted as exc:
        if _sweep_gone():
            os._exit(143)  # its checkpoint is written; with no sweep to report to, nothing is left to do
        if _in_slurm_job():
            # Cancelled, at its time limit or preempted: the job ends here, and its result tells the
            # sweep that the run stopped (rather than no result, which a cluster without accounting
            # cannot tell from a job still running).
            log.warning("%s: %s", out.name, exc)
            return {"stopped": str(exc)}
        raise
    except Exception as exc:  # a failed run must not stop the sweep
        (out / "error.txt").write_text(f"{type(exc).__name__}: {exc}\n\n{traceback.format_exc()}")
        log.error("%s failed: %s", out.name, exc)
        return {"error": str(exc)}
    finally:
        _finish_wandb()
    summary = {k: metrics.get(k) for k in ("f1", "stick_hold_ratio", "planner_only_f1")}
    (out / "DONE").write_text(json.dumps(summary))
    return summary


def _wandb_identity(cfg, out: Path, condition: str | None) -> None:
    """A run's wandb group (the sweep), tags (its values of the swept keys, the ablation, the scale)
    and id (from its directory, so a resumed run logs to the same wandb run)."""
    import hashlib

    from hydra.core.hydra_config import HydraConfig
    from omegaconf import OmegaConf

    hc = HydraConfig.get()
    info_path = Path(hc.sweep.dir) / "sweep.json"
    info = json.loads(info_path.read_text()) if info_path.is_file() else {}
    name = info.get("name") or hc.job.config_name
    values = {o.split("=", 1)[0].lstrip("+"): o.split("=", 1)[1] for o in hc.overrides.task if "=" in o}
    keys = info.get("keys") or [str(k).lstrip("+") for k in (hc.sweeper.get("params") or {})]
    tags = [f"{k}={values[k]}" for k in keys if k in values]
    if cfg.get("ablation"):
        tags.append(f"ablation={cfg.ablation}")
    if info.get("scale"):
        tags.append(f"scale={info['scale']}")
    if not cfg.get("experiment"):
        cfg.experiment = name
    given = OmegaConf.to_container(cfg.wandb, resolve=True) if cfg.get("wandb") else {}
    run_id = hashlib.sha1(str(out.resolve()).encode()).hexdigest()[:16]
    # A launcher's worker runs one job after another in the same process: wandb's default there
    # would hand the next job the previous job's run ("return_previous").
    cfg.wandb = {"tags": [t[:64] for t in tags], "id": run_id, "resume": "allow", "reinit": "finish_previous",
                 **given}


def _planner_only(cfg, out: Path) -> dict:
    """The planner alone: `play`, written as an evaluation at frame 0 so the report reads it too."""
    from omegaconf import open_dict

    from dexdrummer.play_song import play

    with open_dict(cfg):
        cfg.video = False
    metrics = play(cfg)
    (out / "eval").mkdir(exist_ok=True)
    (out / "eval" / "step_0.json").write_text(json.dumps({"frames": 0, **metrics}, indent=2))
    if str(cfg.get("logger")) == "wandb":
        _planner_only_to_wandb(cfg, out, metrics)
    return metrics


def _planner_only_to_wandb(cfg, out: Path, metrics: dict) -> None:
    """The planner-only run as a wandb run of its own, beside the sweep's trained ones: the same
    group, tags and config, its metrics as the evaluation at frame 0."""
    from omegaconf import OmegaConf

    from dexdrummer.agents.ppo import make_loggers

    loggers = make_loggers("wandb", out, out.name, str(cfg.get("experiment") or cfg.task.name),
                           OmegaConf.to_container(cfg, resolve=True), OmegaConf.to_container(cfg.wandb, resolve=True))
    for lg in loggers:
        for k in ("f1", "precision", "recall", "stick_hold_ratio", "stick_tip_trajectory_error_m", "arm_energy"):
            if isinstance(metrics.get(k), (int, float)):
                lg.log_scalar(f"eval/{k}", float(metrics[k]), step=0)
    _finish_wandb()


def _in_slurm_job() -> bool:
    """Whether this run is a job of the SLURM launcher (submitit's job, not a local sweep that
    happens to run inside a SLURM allocation)."""
    return os.environ.get("SUBMITIT_EXECUTOR") == "slurm" and "SLURM_JOB_ID" in os.environ


def _stop_at_slurms_warning() -> None:
    """SLURM's warning before a job's time limit (``--signal=USR2@signal_delay_s``) stops the run
    as SIGTERM does, with a checkpoint of its last batch. submitit's own handler of it raises in
    the middle of training (with ``max_num_timeout=0``, hydra's default), which recorded the run as
    failed and lost what it had trained since its last periodic checkpoint."""
    import signal

    def as_sigterm(signum, frame):
        log.warning("SLURM's time-limit warning (%s): stopping with a checkpoint", signal.Signals(signum).name)
        os.kill(os.getpid(), signal.SIGTERM)

    signal.signal(signal.SIGUSR2, as_sigterm)


def _finish_wandb() -> None:
    """Ends this job's wandb run, if any, before the worker takes the next job."""
    wandb = sys.modules.get("wandb")
    if wandb is not None and getattr(wandb, "run", None) is not None:
        wandb.finish()


SWEEP_PID_ENV = "DEXDRUMMER_SWEEP_PID"
_watching = False


def _sweep_gone() -> bool:
    """In a local worker: whether the sweep's main process, its parent, has ended (the worker was
    reparented)."""
    return _watching and os.getppid() != int(os.environ[SWEEP_PID_ENV])


def _end_with_the_sweep(poll_s: float = 1.0) -> None:
    """In a launcher's worker process: end this process when the sweep's main process is gone.

    joblib's workers are children of the main process but outlive it when it is killed outright
    (SIGKILL runs no cleanup), and finish their runs minutes later, orphaned. A daemon thread
    polls the parent's pid (PR_SET_PDEATHSIG would fire when the thread that forked the worker
    ends, which in loky's executor is not the main process's end) and sends this process SIGTERM,
    which a training run answers with a checkpoint before it exits."""
    global _watching
    import signal
    import threading

    sweep_pid = os.environ.get(SWEEP_PID_ENV)
    if _watching or not sweep_pid or int(sweep_pid) == os.getpid() or os.getppid() != int(sweep_pid):
        # Already watching; or not a local worker: the basic launcher runs the jobs in the main
        # process, and a SLURM job (which inherits the environment) is no child of the sweep.
        return
    _watching = True
    # The first job in this worker: a wandb service token here can only be inherited, a service of
    # the process that started the sweep. Runs of jobs killed with their worker stay open in such a
    # shared service, and a relaunch then fails with "run ID ... is in use": start our own.
    os.environ.pop("WANDB_SERVICE", None)

    def watch() -> None:
        while not _sweep_gone():
            time.sleep(poll_s)
        log.error("the sweep's main process %s is gone: ending this run", sweep_pid)
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(60)  # the run's handler writes its checkpoint; then nothing may keep this alive
        os._exit(143)

    threading.Thread(target=watch, name="end-with-the-sweep", daemon=True).start()


class RunsNotDone(list):
    """The runs a launch left unfinished: those that failed (``error.txt``), then those whose SLURM
    jobs ended before the run finished (``stopped``: cancelled, out of time, lost)."""

    def __init__(self, failed: list[str], stopped: list[str]):
        self.failed, self.stopped = list(failed), [r for r in stopped if r not in failed]
        super().__init__([*self.failed, *self.stopped])


def launch(name: str, out: Path, overrides: list[str]) -> RunsNotDone:
    """Runs the sweep in this process through ``hydra.main`` (hydra parses ``sys.argv``); returns
    the names of the runs that failed (``error.txt``) and of those whose SLURM jobs ended before
    the run finished (cancelled, out of time, lost: the same command continues them)."""
    import hydra

    args = hydra_args(name, out, overrides)  # an unknown sweep first
    check_overrides(name, overrides)
    scale, _ = scale_of(name, overrides)
    info = {"name": name, "scale": scale, "keys": swept_keys(overrides, _grid_params(name, overrides))}
    info_path = out / "sweep.json"
    if info_path.is_file():
        before = json.loads(info_path.read_text())
        if before.get("name") != name or before.get("scale") != scale:
            raise ConfigError(f"{out} holds sweep {before.get('name')} at scale {before.get('scale')}: "
                              f"another out= for {name} at scale {scale}")
    out.mkdir(parents=True, exist_ok=True)
    info_path.write_text(json.dumps(info))
    main = hydra.main(config_path=None, config_name=None, version_base="1.3")(run_one)
    argv = sys.argv
    sys.argv = [argv[0], *args]
    os.environ[SWEEP_PID_ENV] = str(os.getpid())
    try:
        main()
    finally:
        sys.argv = argv
        os.environ.pop(SWEEP_PID_ENV, None)
    unfinished = []
    if f"hydra.launcher._target_={SLURM_LAUNCHER_TARGET}" in args:
        from dexdrummer.sweep_slurm import take_unfinished

        unfinished = take_unfinished()
    return RunsNotDone(failed_runs(out), unfinished)
