"""How quickly bad input is refused: every case one line, exit 2, within ``LIMIT_S``.

A user who mistypes a key or names a missing file should hear so at once, not after torch,
MuJoCo and dm_control have been imported and a stage built (3 to 8 s here before issue 37). Each
case runs ``python -m dexdrummer.cli ARGS`` in a fresh process, so the imports count, in an empty
working directory that must stay empty (nothing written). The limit is the issue's: 1.5 s on the
development machine (two cores). ``tests/test_refusals.py`` runs the same cases and checks each
exits 2 with one line on stderr and no traceback (not the times).

``dexdrummer bench refusals [cases=NAME,NAME] [timeout_s=60]``: the table, or ``--json``.
"""

from __future__ import annotations

import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

LIMIT_S = 1.5
EXIT_USAGE = 2


@dataclass(frozen=True)
class Case:
    """A bad input: the arguments after ``dexdrummer`` (``{tmp}``: the folder of ``fixtures``,
    ``{out}``: a path in the working directory that must not be created) and a part of the one
    line that refuses it."""

    name: str
    args: tuple[str, ...]
    needle: str


def _case(name: str, args: str, needle: str) -> Case:
    return Case(name, tuple(args.split()), needle)


CASES = (
    # The music layer: files and names.
    _case("song-info unknown song", "song-info no_such_song", "unknown song"),
    _case("song-info not MIDI", "song-info {tmp}/junk.mid", "not a MIDI file"),
    _case("song-info empty file", "song-info {tmp}/empty.mid", "truncated"),
    _case("song-info tempo 0", "song-info {tmp}/zero_tempo.mid", "a tempo of 0 microseconds per beat"),
    _case("song-info unknown mapping", "song-info rock_easy --mapping nope", "unknown mapping"),
    _case("score-hits missing file", "score-hits rock_easy {tmp}/missing.mid", "no such file"),
    _case("score-hits window 0", "score-hits rock_easy rock_easy --window 0", "0 must be a positive number"),
    _case("score-hits window abc", "score-hits rock_easy rock_easy --window abc", "'abc' is not a number"),
    _case("export misspelt song", "export rock_easyy {out}/x.mid", "did you mean rock_easy"),
    _case("export tempo 1e9", "export rock_easy {out}/x.mid --tempo-factor 1e9", "cannot be written to MIDI"),
    _case("unknown subcommand", "nosuch", "invalid choice"),
    # Configs: names, keys, kinds of value, impossible values.
    _case("config bad grammar", "config tempo_factor=[1", "bad config"),
    _case("config unknown task", "config task=nosuch", "no task 'nosuch'"),
    _case("play unknown key", "play nosuch.key=1 out={out}", "unknown key 'nosuch.key'"),
    _case("play unknown song", "play song=no_such_song out={out}", "unknown song"),
    _case("play song empty", "play song= out={out}", "no song given"),
    _case("play tempo_scale abc", "play tempo_scale=abc out={out}", "tempo_scale must be a number, not 'abc'"),
    _case("play lookahead x", "play task.lookahead=x out={out}", "task.lookahead must be a whole number"),
    _case("play hands 3", "play hands=3 out={out}", "n_hands must be 1 or 2"),
    _case("play segment past end", "play segment.start_s=1000 out={out}",
          "segment start 1000 s is at or past the end of the song (20 s)"),
    _case("play kick drums only", "play song={tmp}/kicks.mid out={out}", "no playable drums"),
    _case("play corrupt MIDI", "play song={tmp}/junk.mid out={out}", "not a MIDI file"),
    _case("play planner.stroke elbows", "play planner.stroke=elbows out={out}", "planner.stroke must be one of"),
    _case("play fingers on the full kit", "play planner.stroke=fingers out={out}",
          "planner.stroke=fingers strokes with the arm still over one drum"),
    _case("play fingers two pieces one hand", "play task=unimanual_two_drum planner.stroke=fingers out={out}",
          "planner.stroke=fingers strokes with the arm still over one drum"),
    _case("play unknown camera", "play video.cameras=nosuch out={out}", "unknown camera nosuch"),
    _case("play missing policy", "play policy={tmp}/missing.pt out={out}", "missing.pt"),
    _case("train unknown preset", "train preset=nosuch out={out}", "no preset 'nosuch' (options: cpu, paper, smoke)"),
    _case("train unknown key", "train nosuch.key=1 out={out}", "unknown key 'nosuch.key'"),
    _case("train lr abc", "train preset=smoke agent.lr=abc out={out}", "agent.lr must be a number, not 'abc'"),
    _case("train unknown randomization", "train randomization=papr out={out}", "no randomization 'papr'"),
    _case("train missing resume", "train resume={tmp}/no_run out={out}", "no_run"),
    _case("eval missing checkpoint", "eval checkpoint={tmp}/no_run out={out}", "no_run"),
    _case("eval no checkpoint", "eval out={out}", "checkpoint"),
    _case("deploy missing checkpoint", "deploy checkpoint={tmp}/no_run out={out}", "no_run"),
    _case("deploy bad mode", "deploy checkpoint={tmp}/no_run mode=sideways out={out}", "mode"),
    _case("export-policy no out", "export-policy checkpoint={tmp}/no_run", "needs checkpoint=PATH and out=FILE.pt"),
    _case("export-policy bad format", "export-policy checkpoint={tmp}/no_run out={out}/p.pt format=onnx",
          "format must be torchscript or checkpoint"),
    _case("export-policy missing checkpoint", "export-policy checkpoint={tmp}/no_run out={out}/p.pt", "no_run"),
    _case("sweep unknown sweep", "sweep nosuch out={out}", "nosuch"),
    _case("sweep unknown key", "sweep smoke nosuch.key=1 out={out}", "unknown key 'nosuch.key'"),
    _case("sweep lr abc", "sweep smoke agent.lr=abc out={out}", "agent.lr must be a number, not 'abc'"),
    _case("sweep lr list abc", "sweep smoke agent.lr=0.001,abc out={out}", "agent.lr must be a number, not 'abc'"),
    _case("report missing folder", "report {tmp}/no_sweep out={out}", "no_sweep"),
    _case("report unreadable evaluation", "report {tmp}/bad_eval out={out}", "step_64.json: not a readable evaluation"),
    _case("report binary config", "report {tmp}/bad_config out={out}", "config.yaml: not a readable config"),
    _case("play-all unknown song", "play-all songs=nosuch out={out}", "nosuch"),
    _case("env-info unknown task", "env-info task=nosuch", "no task 'nosuch'"),
    _case("env-info lookahead 0", "env-info task.lookahead=0", "lookahead must be >= 1"),
    _case("render-scene unknown camera", "render-scene camera=nosuch out={out}/s.png", "unknown camera nosuch"),
    _case("grasp-check duration 0", "grasp-check task=unimanual_exercise duration_s=0", "duration_s must be positive"),
    _case("grasp-check duration abc", "grasp-check task=unimanual_exercise duration_s=abc",
          "duration_s must be a number, not 'abc'"),
    _case("grasp-check no strike after ramp", "grasp-check task=unimanual_exercise duration_s=1.2",
          "must leave a strike after the 1 s ramp"),
    _case("grasp-check unknown mode", "grasp-check mode=elbows", "grasp-check mode must be 'arm' or 'fingers'"),
    _case("grasp-check fingers 1000 Hz", "grasp-check mode=fingers rate_hz=1000", "rate_hz"),
    _case("grasp-check fingers 0 Hz", "grasp-check mode=fingers rate_hz=0", "rate_hz must be positive"),
    _case("grasp-check fingers one stroke", "grasp-check mode=fingers rate_hz=2 duration_s=0.1", "duration_s"),
    _case("grasp-check unknown grasp mode", "grasp-check grasp_mode=loose", "grasp_mode"),
    _case("grasp-synth n_starts 0", "grasp-synth n_starts=0 out={out}/g.yaml", "n_starts and top must be at least 1"),
    _case("grasp-synth n_starts abc", "grasp-synth n_starts=abc out={out}/g.yaml", "must be integers"),
    _case("grasp-synth out a folder", "grasp-synth out={tmp}", "is a directory"),
    _case("grasp-synth flex_margin abc", "grasp-synth flex_margin=abc out={out}/g.yaml", "flex_margin must be a number"),
    _case("bench unknown stage", "bench nosuch", "invalid choice"),
    _case("bench planner unknown key", "bench planner nosuch.key=1", "unknown key 'nosuch.key'"),
)


def write_fixtures(folder: Path) -> Path:
    """The files the cases name: broken MIDI files, a file of kick drums, damaged run folders."""
    import mido

    folder.mkdir(parents=True, exist_ok=True)
    (folder / "junk.mid").write_bytes(b"\x00\x01 not midi at all")
    (folder / "empty.mid").write_bytes(b"")
    for name, notes, tempo in (("kicks.mid", [36, 35, 36, 36], 500_000), ("zero_tempo.mid", [38, 38], 0)):
        track = mido.MidiTrack([mido.MetaMessage("set_tempo", tempo=tempo, time=0)])
        for i, note in enumerate(notes):
            track.append(mido.Message("note_on", channel=9, note=note, velocity=100, time=0 if i == 0 else 450))
            track.append(mido.Message("note_off", channel=9, note=note, velocity=0, time=30))
        mid = mido.MidiFile(type=0, ticks_per_beat=480)
        mid.tracks.append(track)
        mid.save(folder / name)
    for sweep, damage in (("bad_eval", ("eval/step_64.json", "{half a json")),
                          ("bad_config", ("config.yaml", bytes(range(256))))):
        run = folder / sweep / "a"
        (run / "eval").mkdir(parents=True)
        (run / "config.yaml").write_text("song: exercise_120\ngrasp: fixed\nseed: 0\ntask: {name: unimanual_exercise}\n")
        (run / "eval" / "step_64.json").write_text('{"frames": 64, "f1": 0.5, "stick_hold_ratio": 1.0}')
        (run / "DONE").write_text("{}")
        path, text = damage
        (run / path).write_bytes(text if isinstance(text, bytes) else text.encode())
    return folder


@dataclass
class Outcome:
    name: str
    args: list[str]
    seconds: float  # wall time
    cpu_s: float  # its CPU time (user + system): what the wall time is on a machine nobody else uses
    returncode: int | None  # None: still running at the timeout
    stderr: str
    wrote: list[str]  # what appeared in the working directory

    @property
    def error_lines(self) -> list[str]:
        return self.stderr.strip().splitlines()

    @property
    def line(self) -> str:
        lines = self.error_lines
        return lines[-1] if lines else ""

    def to_dict(self) -> dict:
        return {"name": self.name, "args": self.args, "seconds": round(self.seconds, 3),
                "cpu_s": round(self.cpu_s, 3), "over_limit": round(self.seconds / LIMIT_S, 3),
                "cpu_over_limit": round(self.cpu_s / LIMIT_S, 3), "returncode": self.returncode,
                "stderr_lines": len(self.error_lines), "line": self.line, "wrote": self.wrote}


def run_case(case: Case, fixtures: Path, timeout_s: float = 60.0) -> Outcome:
    """``case`` in a fresh ``python -m dexdrummer.cli`` in an empty working directory."""
    with tempfile.TemporaryDirectory(prefix="refusal-") as work:
        out = Path(work) / "out"
        args = [a.format(tmp=fixtures, out=out) for a in case.args]
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(Path(__file__).parents[2]),
                                                                         os.environ.get("PYTHONPATH")]))}
        t0, before = time.perf_counter(), resource.getrusage(resource.RUSAGE_CHILDREN)
        try:
            proc = subprocess.run([sys.executable, "-m", "dexdrummer.cli", *args], cwd=work, env=env,
                                  capture_output=True, text=True, timeout=timeout_s)
            rc, err = proc.returncode, proc.stderr
        except subprocess.TimeoutExpired as exc:
            rc, err = None, (exc.stderr or b"").decode(errors="replace") if isinstance(exc.stderr, bytes) else (exc.stderr or "")
        seconds, after = time.perf_counter() - t0, resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu_s = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
        wrote = sorted(str(p.relative_to(work)) for p in Path(work).rglob("*"))
    return Outcome(case.name, list(case.args), seconds, cpu_s, rc, err, wrote)


def select(names: str | None) -> list[Case]:
    if not names:
        return list(CASES)
    wanted = [n.strip() for n in names.split(",")]
    chosen = [c for c in CASES if any(w in c.name for w in wanted)]
    if not chosen:
        from dexdrummer.config import ConfigError

        raise ConfigError(f"no refusal case matches {names!r} (cases: {', '.join(c.name for c in CASES)})")
    return chosen


def run(overrides: list[str]) -> dict:
    from dexdrummer.config import ConfigError, split_own

    own, rest = split_own(overrides, ("cases", "timeout_s"))
    if rest:
        raise ConfigError(f"bench refusals takes cases= and timeout_s= only, not {rest[0]!r}")
    cases = select(own.get("cases"))
    try:
        timeout_s = float(own.get("timeout_s", 60))
    except ValueError:
        raise ConfigError(f"timeout_s must be a number of seconds, not {own['timeout_s']!r}") from None
    fixtures = Path(tempfile.mkdtemp(prefix="refusal-fixtures-"))
    try:
        write_fixtures(fixtures)
        outcomes = [run_case(c, fixtures, timeout_s).to_dict() for c in cases]
    finally:
        shutil.rmtree(fixtures, ignore_errors=True)
    times = [o["cpu_s"] for o in outcomes]
    return {"limit_s": LIMIT_S, "cases": outcomes, "n_cases": len(outcomes),
            "n_within_limit": sum(t <= LIMIT_S for t in times), "max_cpu_s": max(times),
            "n_refused": sum(o["returncode"] == EXIT_USAGE and o["stderr_lines"] == 1 and not o["wrote"]
                             for o in outcomes)}


def describe(r: dict) -> str:
    rows = [f"{'case':<36} {'wall_s':>6} {'cpu_s':>6} {'/limit':>6} {'exit':>4}  line"]
    for o in r["cases"]:
        rc = "-" if o["returncode"] is None else o["returncode"]
        note = f" [{o['stderr_lines']} lines]" if o["stderr_lines"] != 1 else ""
        note += f" [wrote {', '.join(o['wrote'][:3])}]" if o["wrote"] else ""
        rows.append(f"{o['name']:<36} {o['seconds']:6.2f} {o['cpu_s']:6.2f} {o['cpu_over_limit']:6.2f} {rc:>4}  {o['line'][:110]}{note}")
    rows.append(f"refusals: {r['n_within_limit']} of {r['n_cases']} within the {r['limit_s']:g} s limit in CPU time "
                f"(slowest {r['max_cpu_s']:.2f} s); {r['n_refused']} refused in one line with exit 2, nothing written")
    return "\n".join(rows)
