"""``dexdrummer play-all``: ``dexdrummer play`` on every built-in song, and the table of results.

Each song plays on the task made for it (the genre tracks bimanually on the full
kit, the exercise with one hand on the single drum, the two-drum sequences on the
pad and cymbal) in its own run directory under ``out``; the table (``table.md``,
``table.json``) gives F1 and the stick-hold ratio per song. Songs run in parallel
worker processes (``workers=2``); a song that fails leaves its error in the table
and does not stop the others.
"""

from __future__ import annotations

import json
import multiprocessing
from pathlib import Path
from typing import Sequence

TASK_OF_GENRE = {"exercise": "unimanual_exercise", "two_drum": "unimanual_two_drum"}
DEFAULT_TASK = "bimanual_song"


def task_for(song: str) -> str:
    from dexdrummer.music.library import get_song

    return TASK_OF_GENRE.get(get_song(song).genre, DEFAULT_TASK)


def _play_one(job: tuple[str, list[str]]) -> dict:
    from dexdrummer.config import compose
    from dexdrummer.errors import DexDrummerError
    from dexdrummer.play_song import play

    song, overrides = job
    try:
        m = play(compose(overrides))
    except DexDrummerError as exc:
        return {"song": song, "error": str(exc)}
    return {"song": song, "task": m["task"], "f1": m["f1"], "precision": m["precision"], "recall": m["recall"],
            "stick_hold_ratio": m["stick_hold_ratio"], "n_reference": m["n_reference"], "n_played": m["n_played"],
            "mean_abs_timing_error_s": m["mean_abs_timing_error_s"],
            "stick_tip_trajectory_error_m": m["stick_tip_trajectory_error_m"], "out": m["out"]}


def markdown_table(rows: Sequence[dict]) -> str:
    from dexdrummer.music.library import get_song

    lines = ["| song | task | difficulty | hits | F1 | hold | timing (ms) | tip error (mm) |",
             "|---|---|---|---:|---:|---:|---:|---:|"]
    for r in rows:
        difficulty = get_song(r["song"]).difficulty
        if "error" in r:
            lines.append(f"| {r['song']} | | {difficulty} | | failed: {r['error']} | | | |")
            continue
        timing = r["mean_abs_timing_error_s"]
        lines.append(f"| {r['song']} | {r['task']} | {difficulty} | {r['n_reference']} | {r['f1']:.2f} | "
                     f"{r['stick_hold_ratio']:.2f} | {'' if timing is None else f'{timing * 1000:.0f}'} | "
                     f"{r['stick_tip_trajectory_error_m'] * 1000:.0f} |")
    return "\n".join(lines) + "\n"


def play_all(out: str | Path, songs: Sequence[str] | None = None, overrides: Sequence[str] = (),
             workers: int = 2, video: bool = False) -> list[dict]:
    """Plays ``songs`` (default: every built-in song); writes and returns the table's rows."""
    from dexdrummer.music.library import SONGS, get_song

    names = list(songs) if songs else list(SONGS)
    for name in names:
        get_song(name)  # an unknown name fails here, before anything runs
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    jobs = [(name, [f"task={task_for(name)}", f"song={name}", f"out={out / name}", f"video={str(video).lower()}", "progress=false",
                    *overrides]) for name in names]
    if workers > 1 and len(jobs) > 1:
        # spawn: MuJoCo and torch state are not fork-safe.
        with multiprocessing.get_context("spawn").Pool(min(workers, len(jobs))) as pool:
            rows = pool.map(_play_one, jobs, chunksize=1)
    else:
        rows = [_play_one(job) for job in jobs]
    (out / "table.json").write_text(json.dumps(rows, indent=2))
    (out / "table.md").write_text(markdown_table(rows))
    return rows
