"""A performance stopped by SIGINT or SIGTERM (Ctrl-C; a scheduler or ``kill`` before it kills),
and the run directory it leaves: a clearly marked partial run, never a half-written file.

``StopSignals`` turns both signals into an exception while a job holds its run directory. During
the episode (``perform``) the first signal only marks the stop: the control step ends, the video
is finalised up to there and ``perform`` raises ``PerformanceInterrupted`` with what was played,
for the job to write it out (``outputs.write_partial``). Anywhere else, or at a second signal,
the job stops at once. ``partial_run`` then removes the temporary files, writes the ``PARTIAL``
marker and ends the job with ``Interrupted``, whose exit status is the shell's (130, 143).
"""

from __future__ import annotations

import contextlib
import json
import signal
import threading
from pathlib import Path

SIGNALS = (signal.SIGINT, signal.SIGTERM)
MARKER = "PARTIAL"
# What a run directory holds only while a file is being made (video.silent.mp4, the mux's and the
# WAV's temporary files): never left behind by an interrupted run.
TEMPORARY = ("*.silent.mp4", "*.part", "*.part.*")


class Interrupted(KeyboardInterrupt):
    """A job stopped by a signal, its run directory marked partial. A ``KeyboardInterrupt``: code
    that stops on Ctrl-C stops on this (the CLI says it in one line and exits ``exit_status``)."""

    def __init__(self, signum: int, message: str = ""):
        super().__init__(message or signal.Signals(signum).name)
        self.signum = signum

    @property
    def exit_status(self) -> int:
        return 128 + self.signum


class PerformanceInterrupted(Interrupted):
    """``perform`` stopped by a signal at the end of a control step: ``record`` holds the steps
    played (and the video finalised up to them), as ``perform`` returns a whole one."""

    def __init__(self, signum: int, record: dict):
        super().__init__(signum, f"{signal.Signals(signum).name} after {len(record['held'])} control steps")
        self.record = record


class StopSignals:
    """SIGINT and SIGTERM raise ``Interrupted`` while ``installed``; inside ``deferred`` (the
    episode's steps) the first one only sets ``signum``, for the loop to stop at its next check,
    and a second one raises at once (a user pressing Ctrl-C again wants out). Outside the main
    thread signals cannot be handled and this does nothing."""

    def __init__(self):
        self.signum: int | None = None
        self._deferring = False
        self._previous: dict = {}

    def _handle(self, signum, frame):
        first = self.signum is None
        if first:
            self.signum = signum
        if not (self._deferring and first):
            raise Interrupted(self.signum)

    @contextlib.contextmanager
    def installed(self):
        if threading.current_thread() is threading.main_thread():
            for s in SIGNALS:
                self._previous[s] = signal.signal(s, self._handle)
        try:
            yield self
        finally:
            for s, handler in self._previous.items():
                signal.signal(s, handler)
            self._previous.clear()

    @contextlib.contextmanager
    def deferred(self):
        self._deferring = True
        try:
            yield self
        finally:
            self._deferring = False


def remove_temporary(out: Path) -> list[str]:
    """Removes the temporary files of an unfinished write from ``out``; returns their names."""
    gone = []
    for pattern in TEMPORARY:
        for path in sorted(out.glob(pattern)):
            if path.is_file():
                path.unlink()
                gone.append(path.name)
    return gone


def write_marker(out: Path, signum: int, stage: str, **what) -> Path:
    """``out/PARTIAL``: the run was stopped by ``signum`` during ``stage`` (planning, playing,
    writing) and what it holds (JSON: ``played_s``, ``performance_s``, ``files``)."""
    marker = out / MARKER
    files = sorted(p.name for p in out.iterdir() if p.is_file() and p.name != MARKER)
    marker.write_text(json.dumps({"partial": True, "signal": signal.Signals(signum).name, "stage": stage, **what,
                                  "files": files}, indent=2) + "\n")
    return marker


@contextlib.contextmanager
def partial_run(out: Path, stop: StopSignals, progress: dict):
    """The job's stretch that writes into ``out``, with ``stop`` installed: an interruption leaves
    ``out`` without temporary files and with its ``PARTIAL`` marker, and ends as ``Interrupted``
    with a one-line message. ``progress`` is the job's to fill as it goes: ``stage`` (planning,
    playing, writing) and, once known, ``played_s`` and ``performance_s``. A marker left by an
    earlier run into the same ``out`` goes first: the run written now says what it is."""
    (out / MARKER).unlink(missing_ok=True)
    with stop.installed():
        try:
            yield
        except BaseException as exc:
            # Interrupted, or a Ctrl-C as Python raises it; or, once a signal came, whatever it broke
            # (a terminal's Ctrl-C also stops FluidSynth or the mux's ffmpeg mid-file)
            if not isinstance(exc, KeyboardInterrupt) and stop.signum is None:
                raise
            signum = getattr(exc, "signum", None) or stop.signum or signal.SIGINT
            if threading.current_thread() is threading.main_thread():
                for s in SIGNALS:  # the clean-up takes milliseconds: not itself cut (installed restores)
                    signal.signal(s, signal.SIG_IGN)
            remove_temporary(out)
            write_marker(out, signum, **progress)
            played = progress.get("played_s")
            what = (f"{played:.1f} of {progress['performance_s']:.1f} s played" if played is not None
                    else f"during {progress['stage']}, nothing played")
            raise Interrupted(signum, f"{signal.Signals(signum).name}: {what}; partial run in {out} "
                                      f"(see {MARKER})") from None
