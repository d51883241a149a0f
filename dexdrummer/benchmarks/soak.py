"""A long performance with video and sound, watched for memory growth and damaged files.

``dexdrummer bench soak [duration_s=600] [sample_s=1] [out=DIR] [KEY=VALUE ...] [--json]`` plays
a song looped (``repeat=N``) to at least ``duration_s`` at its own tempo (``tempo_scale=1``), with
the default video (60 fps) and sound, in this process, sampling its resident memory (RSS) every
``sample_s`` of performance time into ``rss.csv`` and ``rss.png`` in the run directory (the
figures also in its ``soak.json``). The limits are the issue's: RSS may grow at most ``LIMIT_MB``
from the first minute (``FROM_S``) to the performance's end, and ``video.mp4`` (decoded to its
end: frames, container, sound track) and ``played.wav`` must each last the performance's length
within one video frame.

The default is the unimanual single-drum exercise (``exercise_120``, a 6 s loop): planning a long
bimanual song takes about its own length here, the exercise a small share of it. Any other task
and song can be given (``task=bimanual_song song=rock_easy``). The 10 min soak takes about twenty
minutes on two cores; ``make test`` runs none of it (tests/test_interrupt.py plays a few seconds).
"""

from __future__ import annotations

import json
import logging
import math
import os
import time
from pathlib import Path

LIMIT_MB = 100.0
FROM_S = 60.0  # growth is measured from this far into the performance (the caches and encoder are warm)
DEFAULTS = ("task=unimanual_exercise", "song=exercise_120", "tempo_scale=1")
LOG_EVERY_S = 60.0  # a progress line per minute of performance

log = logging.getLogger("dexdrummer.bench.soak")


def rss_bytes() -> int:
    """This process's resident set size (psutil where installed, else /proc/self/statm)."""
    try:
        import psutil
    except ImportError:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    return psutil.Process().memory_info().rss


def children_rss_bytes() -> int | None:
    """The RSS of this process's children (the video encoder): ``None`` without psutil."""
    try:
        import psutil
    except ImportError:
        return None
    total = 0
    for child in psutil.Process().children(recursive=True):
        try:
            total += child.memory_info().rss
        except psutil.Error:  # ended between the listing and the reading
            pass
    return total


class RssSampler:
    """``perform``'s ``on_step``: the process's RSS every ``every_s`` of performance time, with
    the wall time since the sampler was made, and a log line every ``LOG_EVERY_S``."""

    def __init__(self, every_s: float, n_steps: int, control_timestep: float):
        self.every_s, self.n_steps, self.performance_s = every_s, n_steps, n_steps * control_timestep
        self.rows: list[tuple[float, float, float]] = []  # (performance s, wall s, RSS MB)
        self.children_mb: list[float | None] = []  # the encoder's, beside each row (not in the limit)
        self._t0 = time.perf_counter()
        self._next_s, self._next_log_s = 0.0, LOG_EVERY_S

    def __call__(self, k: int, t_s: float) -> None:
        if t_s + 1e-9 < self._next_s and k != self.n_steps:  # the last step always: the end's RSS
            return
        wall = time.perf_counter() - self._t0
        self.rows.append((t_s, wall, rss_bytes() / 1e6))
        children = children_rss_bytes()
        self.children_mb.append(None if children is None else children / 1e6)
        self._next_s = (math.floor(t_s / self.every_s + 1e-9) + 1) * self.every_s
        if t_s + 1e-9 >= self._next_log_s:
            log.info("soak: %.0f of %.0f s played in %.0f s wall, RSS %.0f MB", t_s, self.performance_s, wall,
                     self.rows[-1][2])
            self._next_log_s += LOG_EVERY_S

    def write_csv(self, path: Path) -> Path:
        lines = ["performance_s,wall_s,rss_mb,children_rss_mb",
                 *(f"{t:.3f},{w:.3f},{r:.2f},{'' if c is None else f'{c:.2f}'}"
                   for (t, w, r), c in zip(self.rows, self.children_mb))]
        path.write_text("\n".join(lines) + "\n")
        return path


def growth(rows: list, from_s: float) -> dict:
    """RSS at ``from_s`` (the first sample there or after), at the end, and the growth between;
    also the peak after ``from_s``."""
    after = [r for r in rows if r[0] + 1e-9 >= from_s] or rows[-1:]
    start, end = after[0][2], after[-1][2]
    return {"from_s": after[0][0], "rss_from_mb": start, "rss_end_mb": end, "growth_mb": end - start,
            "peak_after_mb": max(r[2] for r in after), "growth_over_limit": (end - start) / LIMIT_MB}


def rss_png(rows: list, figures: dict, path: Path, title: str) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = [r[0] for r in rows]
    fig, ax = plt.subplots(figsize=(9, 3.4))
    ax.plot(t, [r[2] for r in rows], color="tab:blue", linewidth=1.2, label="RSS")
    ax.axvline(figures["from_s"], color="grey", linestyle=":", linewidth=1.0)
    ax.axhline(figures["rss_from_mb"] + LIMIT_MB, color="tab:red", linestyle="--", linewidth=1.0,
               label=f"limit: {LIMIT_MB:g} MB over the RSS at {figures['from_s']:.0f} s")
    ax.set_xlabel("performance time (s)")
    ax.set_ylabel("RSS (MB)")
    ax.set_ylim(0, max(figures["peak_after_mb"], figures["rss_from_mb"] + LIMIT_MB, max(r[2] for r in rows)) * 1.08)
    ax.set_title(f"{title}: RSS {figures['rss_from_mb']:.0f} MB at {figures['from_s']:.0f} s, "
                 f"{figures['rss_end_mb']:.0f} MB at the end ({figures['growth_mb']:+.1f} MB)", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def episode_s(task_cfg) -> float:
    """The task's performance length (s): its score's, after the lead-in, and the tail."""
    from dexdrummer.envs.episode_score import build_score
    from dexdrummer.kit import load_kit_layout

    return build_score(task_cfg, load_kit_layout(task_cfg.kit).piece_names)[0].end_s + task_cfg.tail_s


def repeats_for(task_cfg, duration_s: float) -> int:
    """How many passes of the task's song make a performance of at least ``duration_s``."""
    from dataclasses import replace

    once = episode_s(replace(task_cfg, repeat=1))
    if once >= duration_s:
        return 1
    period = episode_s(replace(task_cfg, repeat=2)) - once
    return 1 + math.ceil((duration_s - once) / period - 1e-9)


def media_figures(out: Path, performance_s: float, fps: float) -> dict:
    """The run's ``video.mp4`` and ``played.wav`` against the length played (``performance_s``;
    one frame's tolerance)."""
    from dexdrummer.performance.interrupt import TEMPORARY
    from dexdrummer.performance.probe import probe_video, wav_seconds

    frame = 1.0 / fps
    tolerance = frame + 1e-6  # one frame, and the rounding of the times' decimals
    figures: dict = {"frame_s": frame}
    video = out / "video.mp4"
    if video.is_file():
        p = probe_video(video)
        lengths = {"frames_s": p.frames / fps, "container_s": p.container_s, "sound_track_s": p.sound_s}
        figures["video"] = {**p.to_dict(), **lengths,
                            "within_one_frame": p.playable and all(v is not None and abs(v - performance_s) <= tolerance
                                                                   for v in lengths.values())}
    wav = out / "played.wav"
    if wav.is_file():
        s = wav_seconds(wav)
        figures["wav"] = {"duration_s": s, "within_one_frame": abs(s - performance_s) <= tolerance}
    figures["temporary_files"] = sorted({p.name for pattern in TEMPORARY for p in out.glob(pattern)})
    return figures


def run(overrides: list[str]) -> dict:
    from dexdrummer.config import ConfigError, compose, split_own
    from dexdrummer.envs.config import task_config_from

    own, rest = split_own(overrides, ("duration_s", "sample_s"))
    try:
        duration_s, sample_s = float(own.get("duration_s", 600)), float(own.get("sample_s", 1.0))
    except ValueError as exc:
        raise ConfigError(f"bench soak: duration_s and sample_s must be numbers ({exc})") from None
    if not duration_s > 0 or not sample_s > 0:
        raise ConfigError("bench soak: duration_s and sample_s must be above 0")
    if not any(o.startswith("out=") for o in rest):
        rest.append(f"out=runs/bench/soak/{time.strftime('%Y%m%d-%H%M%S')}")
    base = [*DEFAULTS, *rest, "progress=false"]
    n = repeats_for(task_config_from(compose(base)), duration_s)
    cfg = compose([*base, f"repeat={n}"])
    task_cfg = task_config_from(cfg)
    from dexdrummer.play_song import play

    from dexdrummer.performance import media_settings

    dt = task_cfg.control_timestep
    n_steps = int(math.ceil(episode_s(task_cfg) / dt))  # the task's own count (SongTask.n_steps)
    performance_s = n_steps * dt
    media = media_settings(cfg)
    sampler = RssSampler(sample_s, n_steps, dt)
    t0 = time.perf_counter()
    metrics = play(cfg, on_step=sampler)
    wall_s = time.perf_counter() - t0
    after_writing_mb = rss_bytes() / 1e6  # with the outputs written (a 10 min WAV is made in memory)
    out = Path(metrics["out"])
    sampler.write_csv(out / "rss.csv")
    figures = growth(sampler.rows, min(FROM_S, performance_s / 10))
    children = [c for (t, _, _), c in zip(sampler.rows, sampler.children_mb) if t + 1e-9 >= figures["from_s"]] or [None]
    title = f"{task_cfg.song} x{n} ({performance_s:.0f} s at 1x, {task_cfg.name})"
    rss_png(sampler.rows, figures, out / "rss.png", title)
    # A dropped stick ends the episode early (task.terminate_on_drop): the media are as long as what was played.
    played_s = round(metrics["played_fraction"] * n_steps) * dt
    files = media_figures(out, played_s, media.video.fps) if media.video.enabled or media.audio.enabled else {}
    result = {"song": task_cfg.song, "task": task_cfg.name, "repeat": n, "performance_s": performance_s,
              "played_s": played_s, "first_stick_loss_s": metrics.get("first_stick_loss_s"), "wall_s": wall_s,
              "plan_s": metrics["plan_s"], "f1": metrics["f1"], "stick_hold_ratio": metrics["stick_hold_ratio"],
              "limit_mb": LIMIT_MB,
              "rss": {**figures, "after_writing_mb": after_writing_mb, "samples": len(sampler.rows),
                      "children_from_mb": children[0], "children_end_mb": children[-1]},
              "media": files, "out": str(out)}
    (out / "soak.json").write_text(json.dumps(result, indent=2) + "\n")  # beside rss.csv, for the record
    return result


def _yes(ok: bool) -> str:
    return "yes" if ok else "NO"


def describe(r: dict) -> str:
    g, m = r["rss"], r["media"]
    lines = [f"soak {r['song']} x{r['repeat']} on {r['task']}: {r['played_s']:.1f} of {r['performance_s']:.1f} s "
             f"played at 1x in {r['wall_s']:.0f} s wall (plan {r['plan_s']:.0f} s), F1 {r['f1']:.3f}, stick held "
             f"{r['stick_hold_ratio']:.2f} (first lost at {r.get('first_stick_loss_s')} s)"
             + ("" if r["played_s"] >= r["performance_s"] - 1e-6 else
                "; the episode ended early: a dropped stick (task.terminate_on_drop=false plays on)"),
             f"RSS {g['rss_from_mb']:.0f} MB at {g['from_s']:.0f} s, {g['rss_end_mb']:.0f} MB at the end: growth "
             f"{g['growth_mb']:+.1f} MB = {g['growth_over_limit']:.3f} of the limit ({r['limit_mb']:g} MB; goal "
             f"<= 1); peak {g['peak_after_mb']:.0f} MB, {g['after_writing_mb']:.0f} MB after writing the outputs"
             + (f"; the encoder's {g['children_from_mb']:.0f} -> {g['children_end_mb']:.0f} MB"
                if g.get("children_end_mb") is not None else "")]
    frame = m.get("frame_s", 0.0)
    if "video" in m:
        v = m["video"]
        fmt = lambda x: "none" if x is None else f"{x:.3f} s"  # noqa: E731
        playable = "yes" if v["playable"] else "NO: " + "; ".join(v["errors"][:2])
        lines.append(f"video.mp4: {v['frames']} frames = {v['frames_s']:.3f} s, container {fmt(v['container_s'])}, "
                     f"sound track {fmt(v['sound_track_s'])}; playable {playable}; within one frame "
                     f"({frame * 1000:.1f} ms) of the performance played: {_yes(v['within_one_frame'])}")
    if "wav" in m:
        w = m["wav"]
        lines.append(f"played.wav: {w['duration_s']:.3f} s; within one frame: {_yes(w['within_one_frame'])}")
    if m:
        left = m["temporary_files"]
        lines.append(f"temporary files left: {', '.join(left) if left else 'none'} -> {r['out']}")
    return "\n".join(lines)
