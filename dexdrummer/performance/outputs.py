"""A performance's files in its run directory: ``metrics.json``, ``played.mid``, ``timeline.png``,
``drift.png``, ``played.wav`` and ``video.mp4`` (with the sound of the hits), the same for every job."""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

from dexdrummer.performance.audio import AudioSettings
from dexdrummer.performance.video import VideoSettings


def run_path(out: str | None, job: str) -> Path:
    """Where a job writes: ``out``, or ``runs/<job>/<timestamp>``; not created."""
    return Path(out) if out else Path("runs") / job / time.strftime("%Y%m%d-%H%M%S")


def run_dir(out: str | None, job: str) -> Path:
    path = run_path(out, job)
    path.mkdir(parents=True, exist_ok=True)
    return path


@dataclass(frozen=True)
class MediaSettings:
    """What a performance's video and sound are made of (the config's ``video`` and ``audio``)."""

    video: VideoSettings = field(default_factory=VideoSettings)
    audio: AudioSettings = field(default_factory=AudioSettings)

    def recorder(self, path: Path):
        """A ``VideoRecorder`` into ``path`` for ``perform``, or ``None`` with the video off."""
        from dexdrummer.performance.video import VideoRecorder

        return VideoRecorder(self.video, path) if self.video.enabled else None


def media_settings(cfg) -> MediaSettings:
    """``MediaSettings`` from a composed config (a bad value is a ``ConfigError``)."""
    return MediaSettings(VideoSettings.from_config(cfg.get("video", True)),
                         AudioSettings.from_config(cfg.get("audio", True)))


def write_media(task, record: dict, media: MediaSettings, wav: Path, played_s: float | None = None) -> dict:
    """The performance's sound as ``wav`` (with audio on and FluidSynth there) and its recorded
    video (``record["video"]``) with that sound; returns their figures for the metrics. Without a
    video the sound lasts ``played_s`` (default: the whole episode)."""
    from dexdrummer.performance.audio import performance_wav
    from dexdrummer.performance.video import mux

    video = record.get("video")
    figures = {}
    sound = None
    if media.audio.enabled:
        # As long as the video; without one, the episode played.
        whole = task.n_steps * task.cfg.control_timestep
        duration = video.duration_s if video is not None else whole if played_s is None else played_s
        sound = performance_wav(task.played_score(), task.score, wav, media.audio, duration)
        figures["audio"] = sound.to_dict() if sound is not None else None
    if video is not None:
        t0 = time.perf_counter()
        mux(video, sound.path if sound is not None else None)
        video.extra["mux_s"] = time.perf_counter() - t0
        figures["video"] = video.to_dict()
    return figures


def write_partial(out: Path, task, record: dict, media: MediaSettings, signum: int, **extra) -> dict:
    """What an interrupted performance played (``PerformanceInterrupted.record``), written as a
    whole one is, into ``out``, with ``metrics.json`` saying ``"partial": true``: the signal, the
    seconds played of the performance's, and the scores of those steps against the whole score
    (recall counts the hits not reached). The media end where the performance stopped. ``extra``
    goes into the metrics (a job's ``plan_s``). Returns the metrics."""
    import signal

    from dexdrummer.performance.record import performance_metrics

    dt = task.cfg.control_timestep
    metrics, match = performance_metrics(task, record)
    metrics.update({"partial": True, "signal": signal.Signals(signum).name, "played_s": len(record["held"]) * dt,
                    "performance_s": task.n_steps * dt, **extra})
    write_performance(out, task, record, metrics, match, media, played_s=metrics["played_s"])
    return metrics


def write_performance(out: Path, task, record: dict, metrics: dict, match, media: MediaSettings | None = None,
                      played_s: float | None = None) -> None:
    """``played.mid``, ``timeline.png``, ``drift.png`` (from a record with drift), ``played.wav``,
    (with a recorded video) ``video.mp4`` and ``metrics.json`` in ``out``; the media's figures are
    added to ``metrics``."""
    from dexdrummer.music.midi import save_midi
    from dexdrummer.performance.drift_plot import drift_png

    played = task.played_score()
    save_midi(played, out / "played.mid")
    timeline_png(task.score, played, match, out / "timeline.png", task.score.name)
    if record.get("drift") is not None:
        drift_png(record["drift"], record["held"], task, out / "drift.png")
    metrics.update(write_media(task, record, media or MediaSettings(), out / "played.wav", played_s))
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2))


def timeline_png(reference, played, match, path: Path, title: str) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from dexdrummer.kit import PIECES

    fig, ax = plt.subplots(figsize=(11, 3.6))
    rows = {p: i for i, p in enumerate(PIECES)}
    matched_ref = {a for a, _ in match.matches}
    matched_est = {b for _, b in match.matches}
    for i, h in enumerate(reference):
        ax.scatter(h.time_s, rows[h.piece], s=70, facecolors="none",
                   edgecolors="tab:green" if i in matched_ref else "tab:red", linewidths=1.5)
    for j, h in enumerate(played):
        ax.scatter(h.time_s, rows[h.piece], s=18, color="tab:green" if j in matched_est else "tab:orange")
    ax.set_yticks(range(len(PIECES)), PIECES)
    ax.set_xlabel("time (s)")
    ax.set_title(f"{title}: F1 {match.f1:.2f}  (rings: score, green matched, red missed; dots: played, "
                 f"orange extra)", fontsize=9)
    ax.grid(axis="x", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
