"""The stage's subcommands: ``env-info``, ``render-scene``, ``grasp-check`` and ``grasp-synth``."""

from __future__ import annotations

import argparse
import json
import sys

from dexdrummer.api import make_env
from dexdrummer.config import split_own


def _task_overrides(overrides: list[str]) -> tuple[list[str], dict[str, str]]:
    """Splits ``task=NAME``/``task.KEY=V`` (hydra) from this command's own ``key=value`` options."""
    # perturb=table and perturb.KEY=VALUE (grasp-check mode=fingers) are this command's own too: an
    # unknown perturb.KEY is refused by name, not passed to hydra.
    perturb = [o.partition("=")[0] for o in overrides if o.partition("=")[0].split(".")[0] == "perturb"]
    own, hydra = split_own(overrides, ("out", "camera", "width", "height", "duration_s", "rate_hz", "grasp_mode",
                                       "lift", "press", "mode", *perturb))
    return hydra, own


def cmd_env_info(args: argparse.Namespace) -> int:
    hydra, _ = _task_overrides(args.overrides)
    env = make_env(hydra)
    cfg = env.base_env.cfg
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


def cmd_render_scene(args: argparse.Namespace) -> int:
    from dexdrummer.config import ConfigError
    from dexdrummer.envs.config import camera_names, load_task_config
    from dexdrummer.envs.render import DEFAULT_VIEWS, render_views, write_png

    hydra, own = _task_overrides(args.overrides)
    out = own.get("out", "scene.png")
    # The cameras and the size are checked before the stage is built.
    known = camera_names(load_task_config(hydra).n_hands)
    cameras = own["camera"].split(",") if "camera" in own else list(DEFAULT_VIEWS) + [known[-1]]
    unknown = [c for c in cameras if c not in known]
    if unknown:
        raise ConfigError(f"unknown camera {', '.join(unknown)} (cameras: {', '.join(known)})")
    try:
        width, height = int(own.get("width", 640)), int(own.get("height", 480))
    except ValueError:
        raise ConfigError("width and height must be whole numbers of pixels") from None
    env = make_env(hydra, transforms=False)
    env.reset()
    image = render_views(env.physics, cameras, width, height)
    path = write_png(image, out)
    print(f"wrote {path} ({', '.join(cameras)})")
    return 0


def cmd_grasp_check(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from dexdrummer.config import ConfigError, compose
    from dexdrummer.envs.config import task_config_from
    from dexdrummer.envs.grasp_check import DEFAULT_LIFT, DEFAULT_PRESS, RAMP_S

    # Every option is checked before the stage (MuJoCo) is imported.
    hydra, own = _task_overrides(args.overrides)
    mode = own.get("mode", "arm")
    if mode not in ("arm", "fingers"):
        raise ConfigError(f"grasp-check mode must be 'arm' or 'fingers', not {mode!r}")
    perturb_options = {k.partition(".")[2]: v for k, v in own.items() if k.startswith("perturb.")}
    table = own.get("perturb")
    if (table is not None or perturb_options) and mode != "fingers":
        raise ConfigError("perturb= and perturb.KEY= are grasp-check mode=fingers options")
    if table is not None and table != "table":
        raise ConfigError(f"perturb= takes 'table' (the robustness table), not {table!r}; perturb.KEY=VALUE sets one "
                          "perturbation")
    if table is not None and perturb_options:
        raise ConfigError("perturb=table runs its own cases: give it no perturb.KEY= options")
    from dexdrummer.envs.perturbation import perturbation_from_options

    perturbation = perturbation_from_options(perturb_options) if perturb_options else None
    composed = compose(hydra)
    cfg = task_config_from(composed)
    if mode == "fingers":
        from dexdrummer.planning.actions import finger_params

        stroke = finger_params(composed)
        rates = [_stroke_rate(own, r, cfg.control_timestep) for r in own.get("rate_hz", "2,4").split(",")]
        duration_s = _positive(own, "duration_s", own.get("duration_s", 20.0))
        slowest = min(rates)
        if duration_s * slowest < 1.0:
            raise ConfigError(f"duration_s must hold a whole stroke: at least {1.0 / slowest:g} s at "
                              f"rate_hz={slowest:g}, not {duration_s:g}")
        lift = _positive(own, "lift", own.get("lift", stroke.lift))
        reactive = replace(cfg, grasp_mode="reactive")
        if table is not None:
            return _finger_robustness_table(args, reactive, rates, duration_s, lift, stroke)

        from dexdrummer.envs.grasp_check import check_finger_strokes

        reports = check_finger_strokes(reactive, rates_hz=rates, duration_s=duration_s, lift=lift, stroke=stroke,
                                       perturbation=perturbation)
        if perturbation is not None and not args.json:
            print(f"perturbed: {perturbation.label()}")
        if args.json:
            out = {"finger_strokes": [r.to_dict() for r in reports]}
            if perturbation is not None:
                from dataclasses import asdict

                out["perturbation"] = asdict(perturbation)
            print(json.dumps(out))
            return 0
        for r in reports:
            print(f"{cfg.name} finger strokes at {r.rate_hz:g} Hz: tip {r.tip_peak_to_peak_mm} mm peak to peak, "
                  f"{r.hits} hits in {r.cycles} cycles ({r.single_hit_cycles} with exactly one), impact "
                  f"{r.impact_speed_mean} m/s, hold {r.hold_ratio}, max drift {r.max_drift_mm} mm, "
                  f"finger contact {r.finger_contact_fraction}")
        return 0
    duration_s = _positive(own, "duration_s", own.get("duration_s", 20.0))
    rate_hz = _stroke_rate(own, own.get("rate_hz", 2.0), cfg.control_timestep)
    if duration_s < RAMP_S + 1.0 / rate_hz:
        raise ConfigError(f"duration_s must leave a strike after the {RAMP_S:g} s ramp: at least "
                          f"{RAMP_S + 1.0 / rate_hz:g} s at rate_hz={rate_hz:g}, not {duration_s:g}")
    lift, press = (_positive(own, key, own.get(key, default)) for key, default in
                   (("lift", DEFAULT_LIFT), ("press", DEFAULT_PRESS)))
    tasks = [replace(cfg, grasp_mode=m) for m in own.get("grasp_mode", "reactive,fixed").split(",")]

    from dexdrummer.envs.grasp_check import check_grasp

    reports = [check_grasp(task, duration_s, rate_hz, lift, press) for task in tasks]
    if args.json:
        print(json.dumps([r.to_dict() for r in reports]))
        return 0
    for r in reports:
        print(f"{r.task} [{r.grasp_mode}] {r.duration_s:g} s of strikes at {r.rate_hz:g} Hz: hold ratio "
              f"{r.hold_ratio}, max drift {r.max_drift_mm} mm, hits {r.hits} of {r.strikes} strikes "
              f"({r.single_hit_strikes} with exactly one), impact speed {r.impact_speed_range} m/s")
    return 0


def _finger_robustness_table(args, cfg, rates, duration_s: float, lift: float, stroke) -> int:
    """``grasp-check mode=fingers perturb=table``: the finger strokes under each of the table's
    perturbations (``envs.finger_robustness``), one line per case and rate as it comes, then the
    markdown table and the worst figure of each goal."""
    from dataclasses import asdict

    from dexdrummer.config import ConfigError
    from dexdrummer.envs import finger_robustness as robustness
    from dexdrummer.envs.perturbation import table_cases

    other = [r for r in rates if r not in robustness.SWING_GOAL_MM]
    if other:
        raise ConfigError(f"perturb=table measures the goals set at {sorted(robustness.SWING_GOAL_MM)} Hz, not "
                          f"rate_hz={other[0]:g}")

    def progress(row):
        r = row.report
        print(f"{row.case} at {r['rate_hz']:g} Hz: tip {r['tip_peak_to_peak_mm']} mm, {r['single_hit_cycles']} of "
              f"{r['cycles']} cycles one hit ({r['hits']} hits), {r['impact_speed_mean']} m/s, hold {r['hold_ratio']}, "
              f"drift {r['max_drift_mm']} mm; goals missed: "
              f"{', '.join(k for k, ok in row.goals.items() if not ok) or 'none'}", file=sys.stderr, flush=True)

    rows = robustness.run_table(cfg, table_cases(), rates_hz=rates, duration_s=duration_s, stroke=stroke, lift=lift,
                                progress=progress)
    if args.json:
        print(json.dumps({"task": cfg.name, "duration_s": duration_s, "rows": [asdict(r) for r in rows]}))
    else:
        print(f"{cfg.name}: finger strokes for {duration_s:g} s at {', '.join(f'{r:g}' for r in rates)} Hz "
              "under perturbation (**x**: a goal missed)\n")
        print(robustness.markdown_table(rows))
        print()
        print(robustness.summary(rows))
    return 0


def _stroke_rate(own: dict, value, control_timestep: float) -> float:
    """A stroke rate (``rate_hz``) the control loop can make: a strike and a lift each take at least
    one control step, so at most half the control rate (10 Hz at 20 Hz); above it every step would
    land in the same phase of the stroke and the stick would never strike (1000 Hz once ran
    20 000 cycles for no hit, without a word)."""
    from dexdrummer.config import ConfigError

    rate = _positive(own, "rate_hz", value)
    limit = 0.5 / control_timestep
    if rate > limit + 1e-9:
        raise ConfigError(f"rate_hz={rate:g} is faster than the control loop can stroke: a strike and a lift take "
                          f"a control step each ({control_timestep:g} s), so at most {limit:g} Hz")
    return rate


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

    sides = {}
    for item in filter(None, str(own.get("back_sides", "")).split(",")):
        finger, _, side = item.partition(":")
        sides[finger.strip()] = side.strip()
    try:
        margin = float(own.get("flex_margin", 0.0))
    except ValueError:
        raise ConfigError(f"flex_margin must be a number of radians, not {own['flex_margin']!r}") from None
    from dexdrummer.envs.grasp_synth import SynthesisTargets

    try:
        return SynthesisTargets(back_sides=sides, flex_margin=margin)
    except ValueError as exc:
        raise ConfigError(f"grasp-synth {exc}") from None


def cmd_grasp_synth(args: argparse.Namespace) -> int:
    from pathlib import Path

    from dexdrummer.config import ConfigError, compose
    from dexdrummer.envs.config import task_config_from
    from dexdrummer.planning.actions import finger_params

    # The options are checked before the simulator is imported.
    own, hydra = split_own(args.overrides, ("out", "n_starts", "seed", "top", "back_sides", "flex_margin"))
    composed = compose(hydra)
    cfg = task_config_from(composed)
    out = Path(own.get("out", "conf/grasps/synthesised.yaml"))
    if out.is_dir():
        raise ConfigError(f"out={out} is a directory: give the grasp file's path")
    try:
        n_starts, seed, top = int(own.get("n_starts", 48)), int(own.get("seed", 0)), int(own.get("top", 12))
    except ValueError:
        raise ConfigError("n_starts, seed and top must be integers") from None
    if n_starts < 1 or top < 1:
        raise ConfigError("n_starts and top must be at least 1")
    stroke = finger_params(composed)
    targets = _synthesis_targets(own)

    from dexdrummer.envs import grasp_synth, grasp_trials

    model = grasp_synth.GripModel(timestep=cfg.physics_timestep,
                                  pad_torsion=grasp_trials.DEFAULT_SQUEEZE.get("pad_torsion"),
                                  pad_rolling=grasp_trials.DEFAULT_SQUEEZE.get("pad_rolling"),
                                  back_timeconst=grasp_trials.DEFAULT_SQUEEZE.get("back_timeconst"))
    print(f"searching from {n_starts} starts (seed {seed}) ...", file=sys.stderr)
    candidates = grasp_synth.synthesise(n_starts=n_starts, seed=seed, model=model, targets=targets)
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
