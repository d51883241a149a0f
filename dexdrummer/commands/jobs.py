"""The subcommands that run jobs: ``config``, ``play``, ``train``, ``eval``, ``deploy``,
``export-policy``, ``sweep``, ``report``, ``play-all`` and ``bench``.

Each takes hydra overrides (``key=value``) after its name. The jobs themselves are
``dexdrummer.api``'s (the same defaults from Python as from here); these print their one line.
"""

from __future__ import annotations

import argparse
import sys

from dexdrummer import api
from dexdrummer.config import dotlist, split_own


def cmd_config(args: argparse.Namespace) -> int:
    from dexdrummer.config import compose, to_yaml

    print(to_yaml(compose(args.overrides)), end="")
    return 0


def _strict(args: argparse.Namespace) -> list[str]:
    """``--strict`` (eval, play): refuse a policy trained on another plan (agents/fingerprint.py)."""
    return ["strict=true"] if getattr(args, "strict", False) else []


def cmd_play(args: argparse.Namespace) -> int:
    m = api.play(args.overrides + _strict(args))
    if split_own(args.overrides, ("policy",))[0].get("policy"):  # a trained policy played: eval's line
        _report_eval(m)
        return 0
    err = m["mean_abs_timing_error_s"]
    print(f"{m['song']}: F1 {m['f1']:.3f} (precision {m['precision']:.3f}, recall {m['recall']:.3f}, "
          f"{m['n_reference']} hits in the score, {m['n_played']} played"
          + (f", timing {err * 1000:.0f} ms" if err is not None else "")
          + f"), stick held {m['stick_hold_ratio']:.2f}, tip error {m['stick_tip_trajectory_error_m'] * 1000:.0f} mm"
          f" -> {m['out']}")
    return 0


def cmd_train(args: argparse.Namespace) -> int:
    from dexdrummer.agents.runs import TrainingInterrupted

    try:
        m, out = api.train_run(args.overrides)
    except TrainingInterrupted as stop:
        print(f"dexdrummer: interrupted: {stop}", file=sys.stderr)
        return stop.exit_status
    f1 = f"evaluation F1 {m['f1']:.3f} (planner only {m.get('planner_only_f1', float('nan')):.3f}), " if m else ""
    best = m.get("best")
    best = (f"; best F1 {best['f1']:.3f} at {best['frames']} frames (checkpoints/best.pt, what eval plays)"
            if best else "")
    print(f"trained: {f1}stick held {m.get('stick_hold_ratio', float('nan')):.2f}{best} -> {out}")
    return 0


def cmd_eval(args: argparse.Namespace) -> int:
    _report_eval(api.evaluate(args.overrides + _strict(args)))
    return 0


def _report_eval(m: dict) -> None:
    """``eval checkpoint=...`` (and ``play policy=...``): the policy's performance, one line."""
    print(f"{m['song']}: F1 {m['f1']:.3f} (precision {m['precision']:.3f}, recall {m['recall']:.3f}), stick held "
          f"{m['stick_hold_ratio']:.2f}, tip error {m['stick_tip_trajectory_error_m'] * 1000:.0f} mm -> {m['out']}")


def cmd_deploy(args: argparse.Namespace) -> int:
    from dexdrummer.deploy.loop import deploy

    own, rest = split_own(args.overrides, ("checkpoint", "out", "robot", "mode", "latency_ms", "noise_std"))
    twin = [o for o in rest if o.split("=", 1)[0].startswith("deploy.")]
    m = deploy(own, dotlist([o for o in rest if o not in twin]), twin)
    stop = "completed" if m["completed"] else f"stopped: {m['stop_reason']}"
    print(f"{m['song']} [{m['mode']} loop on {m['robot']}, latency {m['latency_ms']:g} ms, "
          f"noise {m['noise_std']:g} rad]: F1 {m['f1']:.3f} (precision {m['precision']:.3f}, recall {m['recall']:.3f}), {stop}, period max deviation "
          f"{m['period_max_abs_dev_ms']:.1f} ms -> {m['out']}")
    return 0


def cmd_export_policy(args: argparse.Namespace) -> int:
    from dexdrummer.config import ConfigError

    own, rest = split_own(args.overrides, ("checkpoint", "out", "format"))
    if rest:
        raise ConfigError(f"export-policy takes checkpoint=, out= and format= only, not {rest[0]!r}")
    if not own.get("checkpoint") or not own.get("out"):
        raise ConfigError("export-policy needs checkpoint=PATH and out=FILE.pt")
    kind = own.get("format", "torchscript")
    if kind == "checkpoint":
        from dexdrummer.agents.checkpoint import checkpoint_file, load_checkpoint, save_policy

        source = checkpoint_file(own["checkpoint"], prefer="best")  # a run directory: its best evaluation's
        state = load_checkpoint(source)
        path = save_policy(state, own["out"], source=str(source))
        evaluation = state.get("evaluation")
        scored = f", evaluation F1 {evaluation['f1']:.3f}" if evaluation else ""
        print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB: the policy of {source}, {state['frames']} frames"
              f"{scored}; dexdrummer eval checkpoint={path} plays it)")
        return 0
    if kind != "torchscript":
        raise ConfigError(f"format must be torchscript or checkpoint, not {kind!r}")
    from dexdrummer.agents.checkpoint import existing_checkpoint

    existing_checkpoint(own["checkpoint"], prefer="best")  # a missing one refused before torch is imported
    from dexdrummer.deploy.export import export_policy, load_policy, meta_path

    path = export_policy(own["checkpoint"], own["out"])
    _, meta = load_policy(path)  # what a deployment will load
    print(f"wrote {path} and {meta_path(path).name} (observation {meta['obs_dim']}, action {meta['action_dim']}, "
          f"{meta['task']} / {meta['song']}, {meta['frames']} frames)")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from pathlib import Path

    from dexdrummer.sweep import RunsNotDone, launch

    scale = next((o.split("=", 1)[1] for o in reversed(args.overrides) if o.startswith("scale=")), "cpu")
    default_out = f"runs/sweeps/{args.name}" + ("" if scale == "cpu" else f"_{scale}")  # scales never share runs
    out = next((o.split("=", 1)[1] for o in args.overrides if o.startswith("out=")), default_out)
    rest = [o for o in args.overrides if not o.startswith("out=")]
    not_done = launch(args.name, Path(out).resolve(), rest)
    print(f"sweep {args.name} -> {out} (dexdrummer report {out})")
    stopped = not_done.stopped if isinstance(not_done, RunsNotDone) else []
    failed = [r for r in not_done if r not in stopped]
    if failed:
        print(f"dexdrummer: error: {len(failed)} run{'s' if len(failed) > 1 else ''} failed (see each error.txt): "
              + ", ".join(failed), file=sys.stderr)
    if stopped:  # SLURM jobs cancelled, out of time or lost
        print(f"dexdrummer: error: {len(stopped)} run{'s' if len(stopped) > 1 else ''} stopped before finishing "
              "(the same command continues from the checkpoints): " + ", ".join(stopped), file=sys.stderr)
    return 1 if not_done else 0


def cmd_report(args: argparse.Namespace) -> int:
    from dexdrummer.report import write_report

    own = dict(o.split("=", 1) for o in args.overrides if "=" in o)
    print(f"wrote {write_report(args.sweep_dir, own.get('out'), own.get('group'), video=own.get('video'))} "
          "and report.html beside it")
    return 0


def cmd_play_all(args: argparse.Namespace) -> int:
    from dexdrummer.config import ConfigError
    from dexdrummer.play_all import play_all

    own, rest = split_own(args.overrides, ("out", "songs", "workers", "video"))
    try:
        workers = int(own.get("workers", 2))
    except ValueError:
        raise ConfigError(f"workers must be a whole number, got {own['workers']!r}") from None
    out = own.get("out", "runs/play_all")
    rows = play_all(out, own["songs"].split(",") if own.get("songs") else None, rest, workers,
                    own.get("video", "false").lower() in ("1", "true", "yes"))
    from dexdrummer.play_all import markdown_table

    print(markdown_table(rows), end="")
    print(f"-> {out}/table.md")
    return 1 if any("error" in r for r in rows) else 0


def cmd_bench(args: argparse.Namespace) -> int:
    from dexdrummer.benchmarks import run_benchmark

    return run_benchmark(args.stage, json_output=args.json, overrides=args.overrides)
