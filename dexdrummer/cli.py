"""The ``dexdrummer`` command: one subcommand per job.

The music subcommands (``songs``, ``song-info``, ``score-hits``, ``export``)
import only the music layer, so they start in a fraction of a second and can be
scripted over folders of MIDI files. Subcommands that run jobs take hydra
overrides (``key=value``) after their name.

Errors a user can cause end as one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
from typing import Callable, Sequence

from dexdrummer.errors import DexDrummerError

EXIT_USAGE = 2
log = logging.getLogger("dexdrummer")


def _positive_float(text: str) -> float:
    """argparse type: a finite number above zero (a usage error, exit 2, otherwise)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (value > 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"{text} must be a positive number")
    return value


# Music subcommands -------------------------------------------------------------------------------

def _cmd_songs(args: argparse.Namespace) -> int:
    from dexdrummer.music.library import SONGS

    rows = []
    for spec in SONGS.values():
        perf = spec.performance()
        rows.append({"name": spec.name, "genre": spec.genre, "difficulty": spec.difficulty,
                     "tempo_bpm": spec.tempo_bpm, "tempo_factor": spec.tempo_factor,
                     "duration_s": round(perf.end_s, 6), "n_hits": len(perf),
                     "hits_per_piece": perf.hits_per_piece(), "description": spec.description})
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    print(f"{'name':<14} {'genre':<9} {'difficulty':<10} {'bpm':>5} {'x':>3} {'dur_s':>6} {'hits':>5}  per piece")
    for r in rows:
        per = " ".join(f"{p}={n}" for p, n in r["hits_per_piece"].items() if n)
        print(f"{r['name']:<14} {r['genre']:<9} {r['difficulty']:<10} {r['tempo_bpm']:>5g} "
              f"{r['tempo_factor']:>3g} {r['duration_s']:>6g} {r['n_hits']:>5}  {per}")
    return 0


def _song_summary(source: str, mapping: str | None, with_hits: bool) -> dict:
    from dexdrummer.kit import DROPPED_CATEGORIES
    from dexdrummer.music.library import is_midi_path, resolve_song
    from dexdrummer.music.midi import read_midi

    if not is_midi_path(source):
        score = resolve_song(source, mapping)
        info = {"name": score.name, "source": "library", "end_s": score.end_s,
                "tempo_bpm": score.tempo_bpm, "dropped": {c: 0 for c in DROPPED_CATEGORIES}}
    else:
        read = read_midi(source, mapping)
        score = read.score
        info = {"name": score.name, "source": source, "end_s": read.end_s, "tempo_bpm": read.tempo_bpm,
                "dropped": read.dropped, "format": read.format, "ticks_per_beat": read.ticks_per_beat}
    info.update(first_hit_s=score.first_hit_s, n_hits=len(score), hits_per_piece=score.hits_per_piece())
    if with_hits:
        info["hits"] = [[h.time_s, h.piece, h.velocity] for h in score.hits]
    return info


def _cmd_song_info(args: argparse.Namespace) -> int:
    info = _song_summary(args.song, args.mapping, args.hits)
    if args.json:
        print(json.dumps(info))
        return 0
    print(f"{info['name']}: {info['n_hits']} hits, {info['end_s']:.3f} s, {info['tempo_bpm']:.1f} BPM at the start")
    print("  per piece: " + ", ".join(f"{p} {n}" for p, n in info["hits_per_piece"].items()))
    print("  dropped:   " + ", ".join(f"{c} {n}" for c, n in info["dropped"].items()))
    for t, piece, vel in info.get("hits", []):
        print(f"  {t:9.4f}  {piece:<9} {vel:>3}")
    return 0


def _cmd_score_hits(args: argparse.Namespace) -> int:
    from dexdrummer.music.library import resolve_song
    from dexdrummer.music.metrics import match_hits

    result = match_hits(resolve_song(args.reference, args.mapping), resolve_song(args.played, args.mapping),
                        args.window)
    if args.json:
        print(json.dumps(result.to_dict()))
        return 0
    err = result.mean_abs_timing_error_s
    print(f"F1 {result.f1:.3f}  precision {result.precision:.3f}  recall {result.recall:.3f}  "
          f"({result.n_reference} reference, {result.n_played} played, window {result.window_s:g} s)"
          + (f"  mean |timing error| {err * 1000:.1f} ms" if err is not None else ""))
    for piece, r in result.per_piece.items():
        print(f"  {piece:<9} F1 {r.f1:.3f}  P {r.precision:.3f}  R {r.recall:.3f}  "
              f"({r.n_reference} ref, {r.n_played} played)")
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    from dexdrummer.music.library import get_song
    from dexdrummer.music.midi import save_midi

    spec = get_song(args.name)
    score = spec.render() if args.tempo_factor is None else spec.performance(args.tempo_factor)
    path = save_midi(score, args.out, args.mapping)
    print(f"wrote {path} ({len(score)} hits, {score.end_s:.2f} s at {score.tempo_bpm:.1f} BPM)")
    return 0


# Jobs and benchmarks -----------------------------------------------------------------------------

def _cmd_config(args: argparse.Namespace) -> int:
    from dexdrummer.config import compose, to_yaml

    print(to_yaml(compose(args.overrides)), end="")
    return 0


def _split_own(overrides: list[str], keys: tuple[str, ...]) -> tuple[dict[str, str], list[str]]:
    """This command's own ``key=value`` options, and the rest."""
    from dexdrummer.config import ConfigError

    own, rest = {}, []
    for o in overrides:
        key, sep, value = o.partition("=")
        if not sep:
            raise ConfigError(f"expected KEY=VALUE, got {o!r}")
        (own.__setitem__(key, value) if key in keys else rest.append(o))
    return own, rest


def _dotlist(overrides: list[str]):
    """``key=value`` overrides as an OmegaConf config, a grammar error as one line."""
    from omegaconf import OmegaConf

    from dexdrummer.config import ConfigError

    try:
        return OmegaConf.from_dotlist(overrides)
    except Exception as exc:  # omegaconf's grammar errors
        raise ConfigError(f"bad override: {str(exc).splitlines()[0]}") from None


def _task_overrides(overrides: list[str]) -> tuple[list[str], dict[str, str]]:
    """Splits ``task=NAME``/``task.KEY=V`` (hydra) from this command's own ``key=value`` options."""
    own, hydra = _split_own(overrides, ("out", "camera", "width", "height", "duration_s", "rate_hz", "grasp_mode",
                                        "lift", "press", "mode"))
    return hydra, own


def _cmd_env_info(args: argparse.Namespace) -> int:
    from dexdrummer.envs.torchrl_env import load_task_config, make_env

    hydra, _ = _task_overrides(args.overrides)
    cfg = load_task_config(hydra)
    env = make_env(cfg, seed=0)
    obs = {k: list(env.observation_spec[k].shape) for k in env.base_env.task.observation_dims()}
    info = {"task": cfg.name, "observation": obs, "observation_dim": int(env.observation_spec["observation"].shape[-1]),
            "action_dim": int(env.action_spec.shape[-1]), "lookahead": cfg.lookahead,
            "control_timestep": cfg.control_timestep, "physics_timestep": cfg.physics_timestep,
            "info": {k: list(env.observation_spec["info", k].shape) for k in env.base_env.task.info_shapes()},
            "episode_steps": env.base_env.task.n_steps}
    if args.json:
        print(json.dumps(info))
    else:
        print(f"{cfg.name}: observation {info['observation_dim']}, action {info['action_dim']}, "
              f"{info['episode_steps']} steps of {cfg.control_timestep} s")
        for k, shape in obs.items():
            print(f"  {k:<18} {shape}")
    return 0


def _cmd_render_scene(args: argparse.Namespace) -> int:
    from dexdrummer.envs.render import DEFAULT_VIEWS, render_views, write_png
    from dexdrummer.envs.torchrl_env import load_task_config, make_env

    hydra, own = _task_overrides(args.overrides)
    out = own.get("out", "scene.png")
    cfg = load_task_config(hydra)
    env = make_env(cfg, seed=0, transforms=False)
    env.reset()
    task = env.task
    cameras = own["camera"].split(",") if "camera" in own else list(DEFAULT_VIEWS) + [task.camera_names()[-1]]
    unknown = [c for c in cameras if c not in task.camera_names()]
    if unknown:
        from dexdrummer.config import ConfigError

        raise ConfigError(f"unknown camera {', '.join(unknown)} (cameras: {', '.join(task.camera_names())})")
    image = render_views(env.physics, cameras, int(own.get("width", 640)), int(own.get("height", 480)))
    path = write_png(image, out)
    print(f"wrote {path} ({', '.join(cameras)})")
    return 0


def _cmd_grasp_check(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from dexdrummer.config import ConfigError
    from dexdrummer.envs.grasp_check import (DEFAULT_LIFT, DEFAULT_PRESS, RAMP_S,
                                             check_finger_strokes, check_grasp)
    from dexdrummer.envs.torchrl_env import load_task_config

    hydra, own = _task_overrides(args.overrides)
    mode = own.get("mode", "arm")
    if mode not in ("arm", "fingers"):
        raise ConfigError(f"grasp-check mode must be 'arm' or 'fingers', not {mode!r}")
    cfg = load_task_config(hydra)
    if mode == "fingers":
        from dexdrummer.config import compose
        from dexdrummer.planning.actions import finger_params

        stroke = finger_params(compose(hydra))
        rates = [_positive(own, "rate_hz", r) for r in own.get("rate_hz", "2,4").split(",")]
        reports = check_finger_strokes(replace(cfg, grasp_mode="reactive"), rates_hz=rates,
                                       duration_s=_positive(own, "duration_s", own.get("duration_s", 20.0)),
                                       lift=float(own.get("lift", stroke.lift)), stroke=stroke)
        if args.json:
            print(json.dumps({"finger_strokes": [r.to_dict() for r in reports]}))
            return 0
        for r in reports:
            print(f"{cfg.name} finger strokes at {r.rate_hz:g} Hz: tip {r.tip_peak_to_peak_mm} mm peak to peak, "
                  f"{r.hits} hits in {r.cycles} cycles ({r.single_hit_cycles} with exactly one), impact "
                  f"{r.impact_speed_mean} m/s, hold {r.hold_ratio}, max drift {r.max_drift_mm} mm, "
                  f"finger contact {r.finger_contact_fraction}")
        return 0
    duration_s, rate_hz = (_positive(own, key, own.get(key, default)) for key, default in
                           (("duration_s", 20.0), ("rate_hz", 2.0)))
    if duration_s < RAMP_S + 1.0 / rate_hz:
        raise ConfigError(f"duration_s must leave a strike after the {RAMP_S:g} s ramp: at least "
                          f"{RAMP_S + 1.0 / rate_hz:g} s at rate_hz={rate_hz:g}, not {duration_s:g}")
    lift, press = (_positive(own, key, own.get(key, default)) for key, default in
                   (("lift", DEFAULT_LIFT), ("press", DEFAULT_PRESS)))
    modes = own.get("grasp_mode", "reactive,fixed").split(",")
    reports = [check_grasp(replace(cfg, grasp_mode=mode), duration_s, rate_hz, lift, press) for mode in modes]
    if args.json:
        print(json.dumps([r.to_dict() for r in reports]))
        return 0
    for r in reports:
        print(f"{r.task} [{r.grasp_mode}] {r.duration_s:g} s of strikes at {r.rate_hz:g} Hz: hold ratio "
              f"{r.hold_ratio}, max drift {r.max_drift_mm} mm, hits {r.hits} of {r.strikes} strikes "
              f"({r.single_hit_strikes} with exactly one), impact speed {r.impact_speed_range} m/s")
    return 0


def _positive(own: dict, key: str, value) -> float:
    """A positive number from a command's own option, or one clear error naming the key."""
    from dexdrummer.config import ConfigError

    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{key} must be a number, not {value!r}") from None
    if not x > 0:
        raise ConfigError(f"{key} must be positive, not {value!r}")
    return x


def _synthesis_targets(own: dict):
    """``SynthesisTargets`` from grasp-synth's ``back_sides=middle:palm,ring:away`` and ``flex_margin=0.35``."""
    from dexdrummer.config import ConfigError
    from dexdrummer.envs.grasp_synth import SynthesisTargets

    sides = {}
    for item in filter(None, str(own.get("back_sides", "")).split(",")):
        finger, _, side = item.partition(":")
        sides[finger.strip()] = side.strip()
    try:
        margin = float(own.get("flex_margin", 0.0))
    except ValueError:
        raise ConfigError(f"flex_margin must be a number of radians, not {own['flex_margin']!r}") from None
    try:
        return SynthesisTargets(back_sides=sides, flex_margin=margin)
    except ValueError as exc:
        raise ConfigError(f"grasp-synth {exc}") from None


def _cmd_grasp_synth(args: argparse.Namespace) -> int:
    from pathlib import Path

    from dexdrummer.config import ConfigError, compose
    from dexdrummer.envs import grasp_synth, grasp_trials
    from dexdrummer.envs.torchrl_env import load_task_config
    from dexdrummer.planning.actions import finger_params

    own, hydra = _split_own(args.overrides, ("out", "n_starts", "seed", "top", "back_sides", "flex_margin"))
    cfg = load_task_config(hydra)
    targets = _synthesis_targets(own)
    out = Path(own.get("out", "conf/grasps/synthesised.yaml"))
    if out.is_dir():
        raise ConfigError(f"out={out} is a directory: give the grasp file's path")
    try:
        n_starts, seed, top = int(own.get("n_starts", 48)), int(own.get("seed", 0)), int(own.get("top", 12))
    except ValueError:
        raise ConfigError("n_starts, seed and top must be integers") from None
    if n_starts < 1 or top < 1:
        raise ConfigError("n_starts and top must be at least 1")
    model = grasp_synth.GripModel(timestep=cfg.physics_timestep,
                                  pad_torsion=grasp_trials.DEFAULT_SQUEEZE.get("pad_torsion"),
                                  pad_rolling=grasp_trials.DEFAULT_SQUEEZE.get("pad_rolling"),
                                  back_timeconst=grasp_trials.DEFAULT_SQUEEZE.get("back_timeconst"))
    print(f"searching from {n_starts} starts (seed {seed}) ...", file=sys.stderr)
    candidates = grasp_synth.synthesise(n_starts=n_starts, seed=seed, model=model, targets=targets)
    stroke = finger_params(compose(hydra))
    ranked = grasp_trials.rank(candidates, model, top=top, stroke=stroke,
                               progress=lambda k, n: print(f"trial {k}/{n}", file=sys.stderr))
    best, trial = ranked[0]
    asks = "".join(f" {k}={own[k]}" for k in ("back_sides", "flex_margin") if k in own)
    note = (f"Written by `dexdrummer grasp-synth n_starts={n_starts} seed={seed} top={top}{asks}` (task {cfg.name}, "
            f"physics step {cfg.physics_timestep * 1000:g} ms): the best of {len(ranked)} candidates by trial score "
            f"{trial.score:.1f}.")
    text = grasp_trials.grasp_yaml(best, trial, grasp_trials.DEFAULT_SQUEEZE, note)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    if args.json:
        print(json.dumps([{"start": c.start, "cost": round(c.cost, 4), "gaps_mm": c.gaps_mm, **t.to_dict()}
                          for c, t in ranked]))
    else:
        for c, t in ranked:
            print(f"start {c.start:3d}: score {t.score:6.1f}, fingers {','.join(t.settled_fingers) or '-'}, wrist hold "
                  f"{t.arm_hold} ({t.arm_drift_mm} mm), finger hold {t.finger_hold} ({t.finger_drift_mm} mm, "
                  f"tip {t.finger_tip_p2p_mm} mm)")
        print(f"wrote {out}")
    return 0


def _cmd_play(args: argparse.Namespace) -> int:
    from dexdrummer.config import compose
    from dexdrummer.play import play

    own, rest = _split_own(args.overrides, ("policy",))
    if own.get("policy"):
        # A trained policy on top of the planner: what ``eval`` plays, with play's command line
        # (``out=``, the media keys, ``song=`` and the rest; ``progress`` is play's own).
        return _eval_and_report(own["policy"], [o for o in rest if not o.startswith("progress=")])
    m = play(compose(rest))
    err = m["mean_abs_timing_error_s"]
    print(f"{m['song']}: F1 {m['f1']:.3f} (precision {m['precision']:.3f}, recall {m['recall']:.3f}, "
          f"{m['n_reference']} hits in the score, {m['n_played']} played"
          + (f", timing {err * 1000:.0f} ms" if err is not None else "")
          + f"), stick held {m['stick_hold_ratio']:.2f}, tip error {m['stick_tip_trajectory_error_m'] * 1000:.0f} mm"
          f" -> {m['out']}")
    return 0


def _cmd_train(args: argparse.Namespace) -> int:
    from pathlib import Path

    from omegaconf import OmegaConf

    from dexdrummer.agents.checkpoint import load_checkpoint
    from dexdrummer.agents.ppo import train
    from dexdrummer.agents.runs import TrainingInterrupted, resumed_config, run_of
    from dexdrummer.config import compose
    from dexdrummer.performance import run_path

    # Training randomises the stage as the paper does unless told otherwise; evaluation never does.
    chosen = any(o.split("=", 1)[0].lstrip("+~") == "randomization" for o in args.overrides)
    cfg = compose(args.overrides if chosen else ["randomization=paper", *args.overrides])
    if cfg.get("resume"):
        # A resumed run continues in its own directory, with its own config.
        run_cfg = OmegaConf.create(load_checkpoint(cfg.resume)["config"])
        out = Path(cfg.out) if cfg.get("out") else run_of(cfg.resume)
        cfg = resumed_config(run_cfg, args.overrides, cfg)
        cfg.out = str(out)
    else:
        out = run_path(cfg.get("out"), "train")  # created once the run is known to start
    try:
        m = train(cfg, out)
    except TrainingInterrupted as stop:
        print(f"dexdrummer: interrupted: {stop}", file=sys.stderr)
        return stop.exit_status
    f1 = f"evaluation F1 {m['f1']:.3f} (planner only {m.get('planner_only_f1', float('nan')):.3f}), " if m else ""
    best = m.get("best")
    best = (f"; best F1 {best['f1']:.3f} at {best['frames']} frames (checkpoints/best.pt, what eval plays)"
            if best else "")
    print(f"trained: {f1}stick held {m.get('stick_hold_ratio', float('nan')):.2f}{best} -> {out}")
    return 0


MEDIA_KEYS = ("video", "audio")  # a performance's video.* and audio.* (conf/config.yaml)


def _cmd_eval(args: argparse.Namespace) -> int:
    own, rest = _split_own(args.overrides, ("checkpoint",))
    return _eval_and_report(own.get("checkpoint"), rest)


def _eval_and_report(checkpoint: str | None, overrides: list[str]) -> int:
    """``eval checkpoint=...`` (and ``play policy=...``): the policy's performance, one line."""
    from omegaconf import OmegaConf

    from dexdrummer.agents.evaluate import run_eval
    from dexdrummer.config import compose

    own, rest = _split_own(overrides, ("out",))
    # The video and sound are this command's (conf/config.yaml's keys, the run's own aside).
    media = [o for o in rest if o.split("=", 1)[0].lstrip("+").split(".", 1)[0] in MEDIA_KEYS]
    composed = compose(media)
    cfg = OmegaConf.create({"checkpoint": checkpoint, "out": own.get("out"), "video": composed.video,
                            "audio": composed.audio})
    m = run_eval(cfg, _dotlist([o for o in rest if o not in media]))
    print(f"{m['song']}: F1 {m['f1']:.3f} (precision {m['precision']:.3f}, recall {m['recall']:.3f}), stick held "
          f"{m['stick_hold_ratio']:.2f}, tip error {m['stick_tip_trajectory_error_m'] * 1000:.0f} mm -> {m['out']}")
    return 0


def _cmd_deploy(args: argparse.Namespace) -> int:
    from dexdrummer.deploy.loop import deploy

    own, rest = _split_own(args.overrides, ("checkpoint", "out", "robot", "mode", "latency_ms", "noise_std"))
    twin = [o for o in rest if o.split("=", 1)[0].startswith("deploy.")]
    m = deploy(own, _dotlist([o for o in rest if o not in twin]), twin)
    stop = "completed" if m["completed"] else f"stopped: {m['stop_reason']}"
    print(f"{m['song']} [{m['mode']} loop on {m['robot']}, latency {m['latency_ms']:g} ms, "
          f"noise {m['noise_std']:g} rad]: F1 {m['f1']:.3f} (precision {m['precision']:.3f}, recall {m['recall']:.3f}), {stop}, period max deviation "
          f"{m['period_max_abs_dev_ms']:.1f} ms -> {m['out']}")
    return 0


def _cmd_export_policy(args: argparse.Namespace) -> int:
    from dexdrummer.config import ConfigError

    own, rest = _split_own(args.overrides, ("checkpoint", "out", "format"))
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
    from dexdrummer.deploy.export import export_policy, load_policy, meta_path

    path = export_policy(own["checkpoint"], own["out"])
    _, meta = load_policy(path)  # what a deployment will load
    print(f"wrote {path} and {meta_path(path).name} (observation {meta['obs_dim']}, action {meta['action_dim']}, "
          f"{meta['task']} / {meta['song']}, {meta['frames']} frames)")
    return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    from pathlib import Path

    from dexdrummer.sweep import launch

    scale = next((o.split("=", 1)[1] for o in reversed(args.overrides) if o.startswith("scale=")), "cpu")
    default_out = f"runs/sweeps/{args.name}" + ("" if scale == "cpu" else f"_{scale}")  # scales never share runs
    out = next((o.split("=", 1)[1] for o in args.overrides if o.startswith("out=")), default_out)
    rest = [o for o in args.overrides if not o.startswith("out=")]
    failed = launch(args.name, Path(out).resolve(), rest)
    print(f"sweep {args.name} -> {out} (dexdrummer report {out})")
    if failed:
        print(f"dexdrummer: error: {len(failed)} run{'s' if len(failed) > 1 else ''} failed (see each error.txt): "
              + ", ".join(failed), file=sys.stderr)
        return 1
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from dexdrummer.report import write_report

    own = dict(o.split("=", 1) for o in args.overrides if "=" in o)
    print(f"wrote {write_report(args.sweep_dir, own.get('out'), own.get('group'), video=own.get('video'))} "
          "and report.html beside it")
    return 0


def _cmd_play_all(args: argparse.Namespace) -> int:
    from dexdrummer.config import ConfigError
    from dexdrummer.play_all import play_all

    own, rest = _split_own(args.overrides, ("out", "songs", "workers", "video"))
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


def _cmd_bench(args: argparse.Namespace) -> int:
    from dexdrummer.benchmarks import run_benchmark

    return run_benchmark(args.stage, json_output=args.json, overrides=args.overrides)


# Parser ------------------------------------------------------------------------------------------

class _Parser(argparse.ArgumentParser):
    """argparse with usage errors on one line and the project's exit status."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="dexdrummer", description="Simulated robots that learn to drum.")
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser, metavar="COMMAND")

    def add(name: str, func: Callable[[argparse.Namespace], int], help_text: str) -> argparse.ArgumentParser:
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.set_defaults(func=func)
        return p

    p = add("songs", _cmd_songs, "list the built-in songs")
    p.add_argument("--json", action="store_true")

    p = add("song-info", _cmd_song_info, "describe a MIDI file or built-in song")
    p.add_argument("song", metavar="PATH_OR_NAME")
    p.add_argument("--json", action="store_true")
    p.add_argument("--hits", action="store_true", help="list every hit")
    p.add_argument("--mapping", default=None, help="note mapping: default, two_drum or a .yaml/.json file")

    p = add("score-hits", _cmd_score_hits, "hit F1 of a played MIDI file against a reference")
    p.add_argument("reference", metavar="REFERENCE")
    p.add_argument("played", metavar="PLAYED")
    p.add_argument("--window", type=_positive_float, default=0.05, metavar="S", help="matching window (default 0.05 s)")
    p.add_argument("--json", action="store_true")
    p.add_argument("--mapping", default=None)

    p = add("export", _cmd_export, "write a built-in song as a MIDI file")
    p.add_argument("name", metavar="NAME")
    p.add_argument("out", metavar="OUT.mid")
    p.add_argument("--tempo-factor", type=float, default=None,
                   help="slow it down first (default: as written; 3 gives the paper's performance)")
    p.add_argument("--mapping", default=None)

    p = add("config", _cmd_config, "print the resolved hydra config for the given overrides")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")

    p = add("play", _cmd_play, "perform a song with the planner and score it (song=NAME_OR_PATH "
                               "[tempo_scale=3] [hands=2] [video=false] [video.cameras=drummer,front] "
                               "[video.fps=60] [audio.reference=true] [out=DIR] [task=...]; policy=FILE_OR_RUN: "
                               "with a trained policy on top of the planner, as eval plays it)")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")

    p = add("train", _cmd_train, "train a policy with PPO ([preset=smoke|cpu|paper] [task=...] [song=...] "
                                 "[control=residual|scratch] [grasp=reactive|fixed] [drive=finger|arm] "
                                 "[logger=csv|wandb|tensorboard] [resume=DIR] [out=DIR])")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")

    p = add("eval", _cmd_eval, "evaluate a trained policy as `play` does (checkpoint=RUN_DIR (its best.pt), "
                               "a .pt checkpoint or policy file [song=...] [video.KEY=VALUE] [audio.KEY=VALUE] "
                               "[out=DIR])")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")

    p = add("deploy", _cmd_deploy, "run a trained policy at 20 Hz on a robot and score it (checkpoint=PATH "
                                   "[song=...] [robot=sim_twin] [mode=closed|open] [latency_ms=20] [noise_std=...] "
                                   "[deploy.KEY=VALUE] [out=DIR])")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")

    p = add("export-policy", _cmd_export_policy, "write a checkpoint's policy (a run directory: its best "
                                                 "evaluation's) as TorchScript and JSON for deploying, or with "
                                                 "format=checkpoint as a small file that eval plays "
                                                 "(checkpoint=PATH out=FILE.pt [format=torchscript|checkpoint])")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")

    p = add("sweep", _cmd_sweep, "run a grid of training runs from sweeps/NAME.yaml through hydra's launchers "
                                 "([out=DIR] [hydra/launcher=submitit_slurm] [KEY=VALUE ...])")
    p.add_argument("name")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")

    p = add("report", _cmd_report, "the tables and figures of a sweep from its run directories, or of "
                                   "wandb:ENTITY/PROJECT's runs, as report.md and one self-contained report.html "
                                   "([out=DIR] [group=G] [video=PATH])")
    p.add_argument("sweep_dir")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")

    p = add("play-all", _cmd_play_all, "play every built-in song on its task and tabulate F1 and hold "
                                       "([songs=a,b] [workers=2] [video=false] [out=DIR] [KEY=VALUE ...])")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")

    p = add("env-info", _cmd_env_info, "observation and action dimensions of a task (task=NAME ...)")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")
    p.add_argument("--json", action="store_true")

    p = add("render-scene", _cmd_render_scene, "render the stage to a PNG (task=NAME out=FILE.png [camera=a,b])")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")

    p = add("grasp-synth", _cmd_grasp_synth,
            "search a matched grip and rank it by simulated trials (out=conf/grasps/NAME.yaml [n_starts=48] [seed=0] "
            "[back_sides=middle:palm,ring:away] [flex_margin=0.35])")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")
    p.add_argument("--json", action="store_true")

    p = add("grasp-check", _cmd_grasp_check,
            "hold ratio and drift through scripted strikes (task=NAME [grasp_mode=reactive,fixed] [duration_s=20])")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")
    p.add_argument("--json", action="store_true")

    p = add("bench", _cmd_bench, "run a stage's benchmark")
    p.add_argument("stage", choices=["music", "env", "planner", "train", "tracker"])
    p.add_argument("--json", action="store_true")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    logging.getLogger("dexdrummer").setLevel(logging.DEBUG if args.verbose else logging.INFO)
    # TorchRL logs routine INFO lines to stdout, which would break `--json` output; it reads its
    # level from RL_LOGGING_LEVEL when first imported.
    os.environ.setdefault("RL_LOGGING_LEVEL", "DEBUG" if args.verbose else "WARNING")
    logging.getLogger("torchrl").setLevel(os.environ["RL_LOGGING_LEVEL"])
    try:
        return int(args.func(args) or 0)
    except DexDrummerError as exc:
        print(f"dexdrummer: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("dexdrummer: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `dexdrummer songs | head`
        return 0


if __name__ == "__main__":
    sys.exit(main())
