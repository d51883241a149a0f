"""The SLURM launcher of ``dexdrummer sweep ... hydra/launcher=submitit_slurm``: hydra-submitit-launcher's,
with every option unchanged (``sweep.hydra_args`` points ``hydra.launcher._target_`` at its plugin,
``hydra_plugins/dexdrummer_slurm``), waiting for every job and telling the ones that ended without
a result.

The plugin's launcher collects the jobs' results one after another, so that

- the first job that was cancelled or failed ends the sweep while the later jobs still run: a
  relaunch then trains those runs a second time, at once, into the same directories;
- on a cluster without accounting (no ``sacct``: scripts/slurm/local_cluster.sh, small sites) a job
  that ended without writing its result (cancelled, killed at its time limit, its node lost) is
  ``UNKNOWN`` to submitit for ever, and the sweep waits for it for ever.

This one waits until every job has ended (its result written, ``sacct``'s final state, or, without
accounting, ``squeue``'s), then returns each finished job's result and, for each job that ended
without one, a result naming the run as unfinished (``take_unfinished``): the same sweep command
continues those runs from their checkpoints.
"""

from __future__ import annotations

import logging
import subprocess
import time
from pathlib import Path
from typing import Any, Sequence

from hydra.core.singleton import Singleton
from hydra.core.utils import JobReturn, JobStatus, filter_overrides
from hydra_plugins.hydra_submitit_launcher import submitit_launcher as plugin
from hydra_plugins.hydra_submitit_launcher.config import BaseQueueConf
from omegaconf import OmegaConf

log = logging.getLogger(__name__)
# squeue's states of a job that has not ended (squeue --help, JOB STATE CODES).
NOT_ENDED = {"PENDING", "CONFIGURING", "RUNNING", "COMPLETING", "REQUEUED", "REQUEUE_HOLD", "REQUEUE_FED",
             "RESIZING", "SUSPENDED", "STOPPED", "SIGNALING", "STAGE_OUT", "RESV_DEL_HOLD", "SPECIAL_EXIT"}
_unfinished: list[str] = []


def take_unfinished() -> list[str]:
    """The runs whose jobs ended without a result in the launches of this process, since the last call."""
    runs = sorted(set(_unfinished))
    _unfinished.clear()
    return runs


class SlurmLauncher(plugin.SlurmLauncher):
    poll_s = 2.0

    def launch(self, job_overrides: Sequence[Sequence[str]], initial_job_idx: int) -> Sequence[JobReturn]:
        # The plugin's launch up to its submission (hydra-submitit-launcher 1.2), unchanged.
        import submitit

        assert self.config is not None and len(job_overrides) > 0
        params = self.params
        init_keys = {"max_num_timeout", "submitit_folder"}
        init = {"folder": params["submitit_folder"],
                **{f"{self._EXECUTOR}_{k}": v for k, v in params.items() if k == "max_num_timeout"}}
        executor = submitit.AutoExecutor(cluster=self._EXECUTOR, **init)
        base = set(OmegaConf.structured(BaseQueueConf).keys())
        executor.update_parameters(**{k if k in base else f"{self._EXECUTOR}_{k}": v
                                      for k, v in params.items() if k not in init_keys})
        sweep_dir = Path(str(self.config.hydra.sweep.dir))
        log.info(f"Submitit '{self._EXECUTOR}' sweep output dir : {sweep_dir}")
        sweep_dir.mkdir(parents=True, exist_ok=True)
        if "mode" in self.config.hydra.sweep:
            sweep_dir.chmod(int(str(self.config.hydra.sweep.mode), 8))
        job_params = []
        for idx, overrides in enumerate(job_overrides, start=initial_job_idx):
            log.info(f"\t#{idx} : {' '.join(filter_overrides(overrides))}")
            job_params.append((list(overrides), "hydra.sweep.dir", idx, f"job_id_for_{idx}", Singleton.get_state()))
        jobs = executor.map_array(self, *zip(*job_params))

        self._wait_for_all(jobs)
        return [self._outcome(job, list(overrides), sweep_dir) for job, overrides in zip(jobs, job_overrides)]

    def _wait_for_all(self, jobs) -> None:
        self._accounting = _has_accounting(jobs[0].job_id)
        if not self._accounting:
            log.info("no SLURM accounting (sacct): telling ended jobs by squeue")
        pending = list(jobs)
        while pending:
            pending = [j for j in pending if not _ended(j, self._accounting)]
            if pending:
                time.sleep(self.poll_s)

    def _outcome(self, job, overrides: list[str], sweep_dir: Path) -> JobReturn:
        if job.paths.result_pickle.exists():
            try:
                ret = job.results()[0]
            except Exception as exc:  # the job itself failed: hydra reports it, as with the plugin
                ret = JobReturn(overrides=overrides, status=JobStatus.FAILED)
                ret.return_value = exc
                return ret
            stopped = isinstance(ret.return_value, dict) and ret.return_value.get("stopped")
            if not stopped:
                return ret
            why = f"stopped: {stopped}"
        else:
            state = _sacct_state(job) if self._accounting else _squeue_state(job.job_id)
            why = f"ended {state or 'UNKNOWN'} before its run finished"
        run = self._run_dir(overrides, sweep_dir)
        log.error("%s: SLURM job %s %s; the same sweep command continues it", run.name, job.job_id, why)
        _unfinished.append(run.name)
        ret = JobReturn(overrides=overrides, status=JobStatus.COMPLETED)
        ret.return_value = {"unfinished": why}
        return ret

    def _run_dir(self, overrides: list[str], sweep_dir: Path) -> Path:
        """The run's directory, as its job names it (``hydra.sweep.subdir``)."""
        assert self.hydra_context is not None and self.config is not None
        cfg = self.hydra_context.config_loader.load_sweep_config(self.config, overrides)
        return sweep_dir / str(cfg.hydra.job.override_dirname)


def _has_accounting(job_id: str) -> bool:
    try:
        return subprocess.run(["sacct", "-n", "-X", "-j", str(job_id)], capture_output=True, timeout=60).returncode == 0
    except (OSError, subprocess.TimeoutExpired):
        return False


def _squeue_state(job_id: str) -> str | None:
    """The job's state in the controller (``squeue -t all`` keeps ended jobs MinJobAge, 300 s by
    default); ``"GONE"`` once it has none; None when the controller does not answer."""
    try:
        proc = subprocess.run(["squeue", "-h", "-t", "all", "-j", str(job_id), "-o", "%T"], capture_output=True,
                              text=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired):
        return None
    if proc.returncode == 0:
        states = proc.stdout.split()
        return states[0] if states else "GONE"
    return "GONE" if "Invalid job id" in proc.stderr else None


def _sacct_state(job) -> str | None:
    try:
        return job.watcher.get_state(job.job_id, mode="force")
    except Exception:
        return None


def _ended(job, accounting: bool) -> bool:
    if job.paths.result_pickle.exists():
        return True
    if accounting:
        return job.done()
    state = _squeue_state(job.job_id)
    return state is not None and state not in NOT_ENDED

