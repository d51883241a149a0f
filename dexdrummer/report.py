"""``dexdrummer report SWEEP_DIR``: the tables and figures of a sweep, from its run directories.

Reads each run's ``config.yaml`` and ``eval/step_N.json`` (no network, no wandb account), or
with ``wandb:ENTITY/PROJECT`` the runs of a wandb project, and writes
``summary.csv`` (one row per run), ``report.md`` with a table per condition (the swept keys, seeds
pooled: mean and spread), the reactive-over-fixed ratio of mean F1 per difficulty when the grasp
was swept (the paper's Fig. 5 figure: 1.87x Easy, 1.22x Hard), the paper's figures whose grid is
present (``fig_grasp.png``, ``fig_finger_vs_arm.png``, ``fig_arm_control.png``: ``dexdrummer.figures``)
with a table of the paper's numbers beside ours, and ``learning_curves.png``; and all of it, with a
performance's video and sound, in one self-contained ``report.html`` (``dexdrummer.report_html``).
Conditions of the grid with no finished run are listed, never dropped.
"""

from __future__ import annotations

import csv
import itertools
import json
import logging
from pathlib import Path

import numpy as np

from dexdrummer.errors import DexDrummerError

log = logging.getLogger(__name__)
METRICS = ("f1", "stick_hold_ratio", "stick_tip_trajectory_error_m", "arm_energy")


class ReportError(DexDrummerError):
    """Nothing to report on."""


def _grid(sweep_dir: Path) -> dict[str, list[str]]:
    """The swept keys and their values, from hydra's ``multirun.yaml``."""
    import yaml

    path = sweep_dir / "multirun.yaml"
    if not path.is_file():
        return {}
    hydra = yaml.safe_load(path.read_text()).get("hydra", {})
    params = dict((hydra.get("sweeper") or {}).get("params") or {})
    # Keys swept on the command line (`song=a,b`) are overrides rather than sweeper params.
    for override in (hydra.get("overrides") or {}).get("task") or []:
        key, _, values = str(override).partition("=")
        if "," in values and not values.startswith("["):
            params[key] = values
    return {k.lstrip("+"): [v.strip() for v in str(values).split(",")] for k, values in params.items()}


def _row(name: str, status: str, cfg: dict, evals: list[tuple[int, dict]]) -> dict:
    """One run's row from its config and its evaluations ``(frames, metrics)``, oldest first."""
    agent, task = cfg.get("agent") or {}, cfg.get("task") or {}
    row = {"run": name, "status": status, "song": cfg.get("song") or task.get("song"), "task": task.get("name"),
           "grasp": cfg.get("grasp") or task.get("grasp_mode"), "drive": cfg.get("drive") or agent.get("drive"),
           "control": cfg.get("control") or agent.get("control"), "condition": cfg.get("condition"),
           "seed": cfg.get("seed"), "ablation": cfg.get("ablation"), "curriculum_frames": agent.get("curriculum_frames"),
           "curve": [(f, m["f1"]) for f, m in evals if m.get("f1") is not None]}
    last = evals[-1][1] if evals else {}
    row.update({k: last.get(k) for k in METRICS})
    row["frames"] = evals[-1][0] if evals else None
    row["planner_only_f1"] = last.get("planner_only_f1")
    return row


def _read_config(run: Path) -> dict:
    """A run's config: its ``config.yaml``, or for a run that failed before writing one, the config
    hydra composed for it (``.hydra/config.yaml``)."""
    import yaml

    for path in (run / "config.yaml", run / ".hydra" / "config.yaml"):
        if not path.is_file():
            continue
        try:
            cfg = yaml.safe_load(path.read_text())
        except (UnicodeDecodeError, yaml.YAMLError) as exc:
            problem = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise ReportError(f"{path}: not a readable config ({problem}); fix or remove the run to report the "
                              "others") from None
        if not isinstance(cfg, dict):
            raise ReportError(f"{path}: not a config (a YAML mapping); fix or remove the run to report the others")
        return cfg
    return {}


def _read_eval(path: Path) -> tuple[int, dict]:
    try:
        frames = int(path.stem.split("_")[1])
        metrics = json.loads(path.read_text())
    except (ValueError, IndexError, UnicodeDecodeError) as exc:  # JSONDecodeError is a ValueError
        raise ReportError(f"{path}: not a readable evaluation ({str(exc).splitlines()[0]}); fix or remove it to "
                          "report the others") from None
    if not isinstance(metrics, dict) or not isinstance(metrics.get("f1"), (int, float)):
        raise ReportError(f"{path}: not an evaluation (a JSON object with an f1); fix or remove it to report the "
                          "others")
    return frames, metrics


def _runs(sweep_dir: Path) -> list[dict]:
    """One row per run directory: one with a ``config.yaml``, or one that failed (``error.txt``)
    before it wrote one. Every file is read before anything is written, so an unreadable one is
    one line naming it."""
    rows = []
    runs = sorted({p.parent for pattern in ("*/config.yaml", "*/error.txt") for p in sweep_dir.glob(pattern)})
    for run in runs:
        evals = sorted(_read_eval(p) for p in run.glob("eval/step_*.json"))
        status = "done" if (run / "DONE").is_file() else ("failed" if (run / "error.txt").is_file() else "unfinished")
        rows.append(_row(run.name, status, _read_config(run), evals))
    return rows


def wandb_runs(project: str, group: str | None = None, api=None) -> list[dict]:
    """The rows of a wandb project's runs (``ENTITY/PROJECT``, optionally one group), from the
    config and the ``eval/*`` scalars that ``dexdrummer train`` logs there."""
    if api is None:
        import wandb

        api = wandb.Api()
    try:
        runs = api.runs(project, filters={"group": group} if group else None)
    except Exception as exc:  # wandb raises its own kinds for a missing project, no network, no key
        raise ReportError(f"wandb: cannot read runs of {project!r} ({type(exc).__name__}: {exc})") from None
    rows = []
    for run in runs:
        evals = []
        # TorchRL's WandbLogger logs each group's step beside it: "eval/step" is the frame count.
        for h in run.scan_history(keys=["eval/step", *(f"eval/{k}" for k in METRICS)]):
            evals.append((int(h["eval/step"]), {k: h.get(f"eval/{k}") for k in METRICS}))
        status = "done" if run.state == "finished" else ("failed" if run.state in ("failed", "crashed") else "unfinished")
        rows.append(_row(run.name, status, dict(run.config), sorted(evals, key=lambda e: e[0])))
    return rows


def _key(row: dict, keys: list[str]) -> tuple:
    return tuple(str(row.get(k)) for k in keys)


def _difficulty(song: str | None) -> str:
    from dexdrummer.music.library import SONGS

    return SONGS[song].difficulty if song in SONGS else "other"


def _fmt(values) -> str:
    values = [v for v in values if v is not None]
    if not values:
        return "-"
    return f"{np.mean(values):.2f}" + (f" ± {np.std(values):.2f}" if len(values) > 1 else "")


SWEPT = ("task", "song", "grasp", "drive", "control", "condition")


def write_report(source: str | Path, out: str | Path | None = None, group: str | None = None, api=None,
                 video: str | Path | None = None) -> Path:
    """The report of a sweep directory, or of a wandb project's runs (``wandb:ENTITY/PROJECT``;
    ``out`` is then required and the swept keys are those that vary across the runs). ``video``:
    the performance ``report.html`` embeds, instead of the best run's last evaluation video."""
    from dexdrummer import report_html

    if video is not None and not Path(video).is_file():
        raise ReportError(f"video={video}: no such file")
    if str(source).startswith("wandb:"):
        if out is None:
            raise ReportError("a report of wandb runs needs out=DIR")
        name, rows, grid = str(source)[len("wandb:"):], wandb_runs(str(source)[len("wandb:"):], group, api), {}
        keys = [k for k in SWEPT if len({str(r.get(k)) for r in rows}) > 1] or ["song"]
        if not rows:
            raise ReportError(f"wandb: no runs in {name}" + (f" (group {group})" if group else ""))
    else:
        sweep_dir = Path(source)
        if not sweep_dir.is_dir():
            raise ReportError(f"no sweep directory at {sweep_dir}")
        name, rows, grid = sweep_dir.name, _runs(sweep_dir), _grid(sweep_dir)
        if not rows:
            raise ReportError(f"{sweep_dir}: no run directories (with a config.yaml or an error.txt) in it")
        for r in rows:
            if r["status"] != "failed" and not r["curve"]:
                log.warning("%s: no evaluation yet (eval/step_N.json): a row without metrics", r["run"])
        if not any(r["curve"] for r in rows):
            log.warning("%s: none of its %d runs has an evaluation: the tables will be empty", sweep_dir, len(rows))
        keys = [k for k in grid if k != "seed"] or ["song"]
        out = out or sweep_dir / "report"
        video = video or report_html.find_video(sweep_dir, rows)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)

    with (out / "summary.csv").open("w", newline="") as f:
        fields = ["run", "status", "ablation", "task", "song", "grasp", "drive", "control", "condition", "seed", "frames",
                  *METRICS, "planner_only_f1"]
        writer = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)

    done = [r for r in rows if r["f1"] is not None]
    lead = (f"{len(rows)} runs ({sum(r['status'] == 'done' for r in rows)} done, "
            f"{sum(r['status'] == 'failed' for r in rows)} failed); one row per run in `summary.csv`.")
    lines = ["| " + " | ".join(keys) + " | runs | F1 | hold | tip error (m) | arm energy |",
             "|" + "---|" * (len(keys) + 5)]
    groups: dict[tuple, list[dict]] = {}
    for r in done:
        groups.setdefault(_key(r, keys), []).append(r)
    for k in sorted(groups):
        g = groups[k]
        lines.append("| " + " | ".join(k) + f" | {len(g)} | " + " | ".join(_fmt([r[m] for r in g]) for m in METRICS) + " |")
    if "grasp" in keys:
        lines += ["", "Reactive over fixed grasp, ratio of mean F1 (the paper: 1.87x Easy, 1.22x Hard):", ""]
        for difficulty in ("easy", "hard", "exercise", "sequence", "other"):
            f1 = {g: [r["f1"] for r in done if r["grasp"] == g and _difficulty(r["song"]) == difficulty]
                  for g in ("fixed", "reactive")}
            if f1["fixed"] and f1["reactive"]:
                ratio = np.mean(f1["reactive"]) / max(np.mean(f1["fixed"]), 1e-9)
                lines.append(f"- {difficulty}: {np.mean(f1['reactive']):.2f} / {np.mean(f1['fixed']):.2f} = {ratio:.2f}x")
    expected = set(itertools.product(*[grid[k] for k in keys])) if grid else set()
    missing = sorted(expected - {tuple(str(x) for x in k) for k in groups})
    lines += ["", "Missing conditions (no finished run): " + (", ".join(
        "(" + ", ".join(f"{k}={v}" for k, v in zip(keys, m)) + ")" for m in missing) if missing else "none.")]
    for r in rows:
        if r["status"] == "failed":
            error = Path(source) / r["run"] / "error.txt"
            text = error.read_text(errors="replace").splitlines() if error.is_file() else []
            first = text[0] if text else "(see the run)"
            lines.append(f"- failed: `{r['run']}`: {first}")
    figure_lines, paper_lines = _figures(done, keys, out)
    curves = ["![Learning curves](learning_curves.png)"] if _curves_png(groups, out / "learning_curves.png") else []
    path = out / "report.md"
    markdown = [f"# Report: {name}", "", lead, "", *lines, "", *figure_lines, *paper_lines,
                *([""] + curves if curves else [])]
    path.write_text("\n".join(markdown) + "\n")
    # The page puts the paper's numbers first, then the video, the figures and the table per condition.
    report_html.write_html(out / "report.html", f"DexDrummer report: {name}", [lead],
                           [("The paper's numbers beside ours", paper_lines[2:]), ("Figures", figure_lines + curves),
                            ("Per condition (seeds pooled)", lines)], Path(video) if video else None)
    _log_to_wandb(out)
    return path


def _figures(done: list[dict], keys: list[str], out: Path) -> tuple[list[str], list[str]]:
    """The paper's figures whose ablation has finished runs here (markdown lines), and its numbers
    beside ours (a heading and a table)."""
    from dexdrummer import figures

    grasp, finger, control = (figures.grasp_rows(done, keys), figures.finger_rows(done, keys),
                              figures.control_rows(done, keys))
    lines = []
    for rows, draw, file, title in ((grasp, figures.fig_grasp, "fig_grasp.png", "Fixed vs reactive grasp (Fig. 5)"),
                                    (finger, figures.fig_finger_vs_arm, "fig_finger_vs_arm.png",
                                     "Finger- vs arm-driven (Fig. 6)"),
                                    (control, figures.fig_arm_control, "fig_arm_control.png", "Arm control ablation")):
        (out / file).unlink(missing_ok=True)  # a figure whose runs are gone must not linger
        if draw(rows, out / file):
            lines += [f"![{title}]({file})", ""]
    return lines, figures.paper_table(grasp, finger, control) if grasp or finger or control else []


FIGURES = ("fig_grasp.png", "fig_finger_vs_arm.png", "fig_arm_control.png", "learning_curves.png")


def _log_to_wandb(out: Path) -> None:
    """When a wandb run is active, the report's table and figures as panels of that run."""
    try:
        import wandb
    except ImportError:
        return
    if wandb.run is None:
        return
    with (out / "summary.csv").open() as f:
        rows = list(csv.reader(f))
    panels = {"report/summary": wandb.Table(columns=rows[0], data=rows[1:])}
    for file in FIGURES:
        if (out / file).is_file():
            panels[f"report/{Path(file).stem}"] = wandb.Image(str(out / file))
    wandb.log(panels)


def _curves_png(groups: dict, path: Path) -> bool:
    """Evaluation F1 against frames per condition: the mean over seeds, the band their range."""
    curves = {k: [r["curve"] for r in g if len(r["curve"]) > 0] for k, g in groups.items()}
    curves = {k: c for k, c in curves.items() if c}
    if not curves:
        return False
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    # A colour per condition; with two or more condition keys, one colour per value of the leading
    # keys and a line style per value of the last (song x grasp: a colour per song, a style per
    # grasp), so a dozen conditions do not share colours.
    keys = sorted(curves)
    styles = ["-", "--", ":", "-."]
    lasts = sorted({k[-1] for k in keys})
    split = all(len(k) > 1 for k in keys) and len(lasts) <= len(styles)
    leads = sorted({k[:-1] if split else k for k in keys})
    palette = plt.get_cmap("tab10" if len(leads) <= 10 else "tab20").colors

    fig, ax = plt.subplots(figsize=(9, 4))
    for k in keys:
        runs = curves[k]
        frames = sorted({f for run in runs for f, _ in run})
        values = np.array([[dict(run).get(f, np.nan) for f in frames] for run in runs])
        mean = np.nanmean(values, axis=0)
        colour = palette[leads.index(k[:-1] if split else k) % len(palette)]
        style = styles[lasts.index(k[-1])] if split else "-"
        line, = ax.plot(frames, mean, marker="o", linestyle=style, color=colour, label=", ".join(k), markersize=3)
        if len(runs) > 1:
            ax.fill_between(frames, np.nanmin(values, axis=0), np.nanmax(values, axis=0), color=line.get_color(),
                            alpha=0.2)
    ax.set_xlabel("frames")
    ax.set_ylabel("evaluation F1")
    # From a tenth below the lowest point (or 0): curves that all sit near 1 stay apart.
    lowest = min(float(np.nanmin([v for run in runs for _, v in run])) for runs in curves.values())
    ax.set_ylim(max(0.0, np.floor(lowest * 10 - 1) / 10) - 0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5), handlelength=3.5)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return True
