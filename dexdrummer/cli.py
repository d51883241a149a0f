"""The ``dexdrummer`` command: one subcommand per job.

The subcommands live in ``dexdrummer/commands/`` (music, jobs, stage); this
module holds the parser. The music subcommands (``songs``, ``song-info``,
``score-hits``, ``export``) import only the music layer, so they start in a
fraction of a second and can be scripted over folders of MIDI files. Subcommands
that run jobs take hydra overrides (``key=value``) after their name; they call
``dexdrummer.api``, the same functions Python users call.

Errors a user can cause end as one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
from typing import Callable, Sequence

from dexdrummer.commands import jobs, music, stage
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


def _positive_int(text: str) -> int:
    """argparse type: a whole number above zero (a usage error, exit 2, otherwise)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text} must be a positive whole number")
    return value


# Parser ------------------------------------------------------------------------------------------

class _Parser(argparse.ArgumentParser):
    """argparse with usage errors on one line and the project's exit status."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


STRICT_HELP = "refuse a policy trained on another plan (its fingerprint differs from today's) instead of warning"


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="dexdrummer", description="Simulated robots that learn to drum.")
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser, metavar="COMMAND")

    def add(name: str, func: Callable[[argparse.Namespace], int], help_text: str) -> argparse.ArgumentParser:
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.set_defaults(func=func)
        return p

    p = add("songs", music.cmd_songs, "list the built-in songs")
    p.add_argument("--json", action="store_true")

    p = add("song-info", music.cmd_song_info, "describe a MIDI file or built-in song")
    p.add_argument("song", metavar="PATH_OR_NAME")
    p.add_argument("--json", action="store_true")
    p.add_argument("--hits", action="store_true", help="list every hit")
    p.add_argument("--repeat", type=_positive_int, default=1, metavar="N",
                   help="the song N times over, whole bars apart (what play's repeat=N plays)")
    p.add_argument("--mapping", default=None, help="note mapping: default, two_drum or a .yaml/.json file")

    p = add("score-hits", music.cmd_score_hits, "hit F1 of a played MIDI file against a reference")
    p.add_argument("reference", metavar="REFERENCE")
    p.add_argument("played", metavar="PLAYED")
    p.add_argument("--window", type=_positive_float, default=0.05, metavar="S", help="matching window (default 0.05 s)")
    p.add_argument("--json", action="store_true")
    p.add_argument("--mapping", default=None)

    p = add("export", music.cmd_export, "write a built-in song as a MIDI file")
    p.add_argument("name", metavar="NAME")
    p.add_argument("out", metavar="OUT.mid")
    p.add_argument("--tempo-factor", type=float, default=None,
                   help="slow it down first (default: as written; 3 gives the paper's performance)")
    p.add_argument("--mapping", default=None)

    p = add("config", jobs.cmd_config, "print the resolved hydra config for the given overrides")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")

    p = add("play", jobs.cmd_play, "perform a song with the planner and score it (song=NAME_OR_PATH "
                               "[tempo_scale=3] [hands=2] [video=false] [video.cameras=drummer,front] "
                               "[video.fps=60] [audio.reference=true] [out=DIR] [task=...]; policy=FILE_OR_RUN: "
                               "with a trained policy on top of the planner, as eval plays it)")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")
    p.add_argument("--strict", action="store_true", help=STRICT_HELP)

    p = add("train", jobs.cmd_train, "train a policy with PPO ([preset=smoke|cpu|paper] [task=...] [song=...] "
                                 "[control=residual|scratch] [grasp=reactive|fixed] [drive=finger|arm] "
                                 "[logger=csv|wandb|tensorboard] [resume=DIR] [out=DIR])")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")

    p = add("eval", jobs.cmd_eval, "evaluate a trained policy as `play` does (checkpoint=RUN_DIR (its best.pt), "
                               "a .pt checkpoint or policy file [song=...] [video.KEY=VALUE] [audio.KEY=VALUE] "
                               "[out=DIR])")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")
    p.add_argument("--strict", action="store_true", help=STRICT_HELP)

    p = add("deploy", jobs.cmd_deploy, "run a trained policy at 20 Hz on a robot and score it (checkpoint=PATH "
                                   "[song=...] [robot=sim_twin] [mode=closed|open] [latency_ms=20] [noise_std=...] "
                                   "[deploy.KEY=VALUE] [out=DIR])")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")

    p = add("export-policy", jobs.cmd_export_policy, "write a checkpoint's policy (a run directory: its best "
                                                 "evaluation's) as TorchScript and JSON for deploying, or with "
                                                 "format=checkpoint as a small file that eval plays "
                                                 "(checkpoint=PATH out=FILE.pt [format=torchscript|checkpoint])")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")

    p = add("sweep", jobs.cmd_sweep, "run a grid of training runs from sweeps/NAME.yaml through hydra's launchers "
                                 "([out=DIR] [hydra/launcher=submitit_slurm] [KEY=VALUE ...])")
    p.add_argument("name")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")

    p = add("report", jobs.cmd_report, "the tables and figures of a sweep from its run directories, or of "
                                       "wandb:ENTITY/PROJECT's runs, as report.md and one self-contained "
                                       "report.html ([out=DIR] [group=G] [video=PATH])")
    p.add_argument("sweep_dir")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")

    p = add("play-all", jobs.cmd_play_all, "play every built-in song on its task and tabulate F1 and hold "
                                       "([songs=a,b] [workers=2] [video=false] [out=DIR] [KEY=VALUE ...])")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")

    p = add("env-info", stage.cmd_env_info, "observation and action dimensions of a task (task=NAME ...)")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")
    p.add_argument("--json", action="store_true")

    p = add("render-scene", stage.cmd_render_scene, "render the stage to a PNG (task=NAME out=FILE.png [camera=a,b])")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")

    p = add("grasp-synth", stage.cmd_grasp_synth,
            "search a matched grip and rank it by simulated trials (out=conf/grasps/NAME.yaml [n_starts=48] [seed=0] "
            "[back_sides=middle:palm,ring:away] [flex_margin=0.35])")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")
    p.add_argument("--json", action="store_true")

    p = add("grasp-check", stage.cmd_grasp_check,
            "hold ratio and drift through scripted strikes (task=NAME [grasp_mode=reactive,fixed] [duration_s=20]; "
            "mode=fingers [rate_hz=2,4] [perturb=table | perturb.KEY=VALUE])")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")
    p.add_argument("--json", action="store_true")

    p = add("bench", jobs.cmd_bench, "run a stage's benchmark")
    p.add_argument("stage", choices=["music", "env", "planner", "train", "tracker", "refusals", "soak"])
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
    except KeyboardInterrupt as exc:  # a job's Interrupted (performance.interrupt) says where its partial run is
        print(f"dexdrummer: interrupted{': ' + str(exc) if str(exc) else ''}", file=sys.stderr)
        return getattr(exc, "exit_status", 130)
    except BrokenPipeError:  # `dexdrummer songs | head`
        return 0


if __name__ == "__main__":
    sys.exit(main())
