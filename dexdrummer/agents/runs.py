"""A training run's directory across interruptions: resuming one, and stopping one on a signal.

``resume=RUN`` continues RUN in RUN, with RUN's own config: the command line may change only what
a continued run can change (``RESUMABLE``); anything else it sets must equal the run's value, so a
resume never trains a different run under the old name. Resuming truncates the run's scalar CSVs
and evaluations to the checkpoint's frame count (and drops ``best.pt`` if it is later): frames logged after the last checkpoint (a run
killed outright) are trained again, and would otherwise appear twice.

SIGINT and SIGTERM (Ctrl-C; SLURM before it kills) stop a run with a checkpoint of its last
complete batch and its learning curve; the run then ends with ``TrainingInterrupted``.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from pathlib import Path

from dexdrummer.config import ConfigError

# What may change when a run continues: its length, how often it evaluates and checkpoints, and how
# it reports. Everything else defines the run.
RESUMABLE = ("agent.total_frames", "agent.time_limit_min", "agent.eval_every_frames", "agent.eval_episodes",
             "agent.eval_seed", "agent.checkpoint_every_frames", "progress", "logger", "experiment", "wandb", "out",
             "resume")


class TrainingInterrupted(BaseException):
    """A run stopped by a signal, after its checkpoint. A ``BaseException``, like
    ``KeyboardInterrupt``: a sweep's ``except Exception`` must not record it as a failed run."""

    def __init__(self, signum: int, frames: int, out: Path):
        super().__init__(f"{signal.Signals(signum).name} at {frames} frames: checkpoint (and the learning curve of "
                         f"its evaluations) in {out}; resume={out} continues")
        self.signum, self.frames, self.out = signum, frames, out

    @property
    def exit_status(self) -> int:
        return 128 + self.signum


def run_of(resume) -> Path:
    """The run directory of ``resume=`` (a run directory or a checkpoint inside one)."""
    path = Path(resume)
    if path.is_dir():
        return path
    return path.parent.parent if path.parent.name == "checkpoints" else path.parent


def _resumable(key: str) -> bool:
    key = key.lstrip("+~")
    return any(key == r or key.startswith(r + ".") for r in RESUMABLE)


def resumed_config(run_cfg, overrides: list[str], composed):
    """The config a resumed run trains with: the run's own, with the command line's resumable
    overrides on top. ``composed`` is the command line composed as a fresh run would be; where
    the command line sets anything else, it must agree with the run."""
    from omegaconf import OmegaConf

    from dexdrummer.config import group_options

    resumable = [o for o in overrides if _resumable(o.split("=", 1)[0])]
    defining = [o.split("=", 1)[0].lstrip("+~") for o in overrides if o not in resumable]
    if defining:
        # A config group (preset=, task=) can change any key: compare them all. Keys set one by one
        # are compared alone, so that the message names the key the user typed.
        differ = _differences(run_cfg, composed)
        if not any(group_options(key) for key in defining):
            differ = [d for d in differ if any(d[0] == k or d[0].startswith(k + ".") for k in defining)]
        if differ:
            key, was, now = differ[0]
            more = f" (and {len(differ) - 1} more)" if len(differ) > 1 else ""
            raise ConfigError(f"resume: {key} is {was!r} in the run and {now!r} here{more}; a resumed run keeps "
                              f"its config (only {', '.join(RESUMABLE[:-2])} may change)")
    cfg = OmegaConf.merge(run_cfg, OmegaConf.from_dotlist([o for o in resumable if not o.startswith(("out=",))]))
    return cfg


def _differences(run_cfg, composed) -> list[tuple[str, object, object]]:
    from omegaconf import OmegaConf

    a = _flat(OmegaConf.to_container(run_cfg, resolve=True))
    b = _flat(OmegaConf.to_container(composed, resolve=True))
    keys = sorted((set(a) | set(b)))
    return [(k, a.get(k), b.get(k)) for k in keys if not _resumable(k) and a.get(k) != b.get(k)]


def _flat(d, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict) and v:
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def truncate_to(out: Path, frames: int) -> None:
    """Drops what the run logged after ``frames``: CSV rows (``step,value``) of a later step, and
    later evaluations; rows that do not parse are dropped too (a line cut by a kill)."""
    for csv in (out / "logs").rglob("*.csv") if (out / "logs").is_dir() else ():
        kept = []
        for line in csv.read_text(errors="replace").splitlines():
            step = line.split(",", 1)[0]
            if step.isdigit() and int(step) <= frames and "," in line:
                kept.append(line)
        csv.write_text("".join(line + "\n" for line in kept))
    for pattern in ("eval/step_*.json", "eval/step_*.mp4", "eval/step_*.wav", "checkpoints/step_*.pt"):
        for path in out.glob(pattern):
            step = path.stem.split("_", 1)[1]
            if step.isdigit() and int(step) > frames:
                path.unlink()
    best = out / "checkpoints" / "best.pt"
    if best.is_file():
        import torch

        # The best evaluation's state, when it came after the checkpoint, belongs to frames trained again.
        try:
            later = int(torch.load(best, map_location="cpu", weights_only=False)["frames"]) > frames
        except Exception:  # a file cut by a kill: no state to keep
            later = True
        if later:
            best.unlink()


class StopOnSignal:
    """SIGINT and SIGTERM end the training loop: at once during collection (whose partial batch is
    thrown away), after the update during one (a half-applied optimiser step is no state to save).
    ``signum`` is set once a signal came. In a thread other than the main one, signals cannot be
    handled and this does nothing."""

    class Stop(BaseException):
        pass

    def __init__(self):
        self.signum: int | None = None
        self._updating = False
        self._previous = {}

    def _handle(self, signum, frame):
        self.signum = signum
        if not self._updating:
            raise self.Stop()

    @contextlib.contextmanager
    def installed(self):
        if threading.current_thread() is threading.main_thread():
            for s in (signal.SIGINT, signal.SIGTERM):
                self._previous[s] = signal.signal(s, self._handle)
        try:
            yield self
        finally:
            for s, handler in self._previous.items():
                signal.signal(s, handler)
            self._previous.clear()

    @contextlib.contextmanager
    def updating(self):
        """A stretch during which a signal only marks the stop; checked after it."""
        self._updating = True
        try:
            yield
        finally:
            self._updating = False
        if self.signum is not None:
            raise self.Stop()
