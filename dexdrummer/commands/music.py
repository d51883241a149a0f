"""The music subcommands: ``songs``, ``song-info``, ``score-hits``, ``export``.

They import only the music layer (and the kit's note tables), so they start in a fraction of a
second and can be scripted over folders of MIDI files.
"""

from __future__ import annotations

import argparse
import json


def cmd_songs(args: argparse.Namespace) -> int:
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


def _song_summary(source: str, mapping: str | None, with_hits: bool, repeat: int = 1) -> dict:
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
    # The bar repeat rounds to, and (with --repeat) the repeated song's length and hits.
    info.update(beats_per_bar=score.beats_per_bar, bar_s=score.bar_s, repeat=repeat,
                repeat_period_s=score.repeat_period_s)
    score = score.repeat(repeat)
    info["end_s"] = score.end_s
    info["dropped"] = {c: n * repeat for c, n in info["dropped"].items()}  # each pass drops the same notes
    info.update(first_hit_s=score.first_hit_s, n_hits=len(score), hits_per_piece=score.hits_per_piece())
    if with_hits:
        info["hits"] = [[h.time_s, h.piece, h.velocity] for h in score.hits]
    return info


def cmd_song_info(args: argparse.Namespace) -> int:
    info = _song_summary(args.song, args.mapping, args.hits, getattr(args, "repeat", 1))
    if args.json:
        print(json.dumps(info))
        return 0
    times = f" x{info['repeat']}" if info["repeat"] > 1 else ""
    print(f"{info['name']}{times}: {info['n_hits']} hits, {info['end_s']:.3f} s, {info['tempo_bpm']:.1f} BPM at the start")
    print(f"  bar:       {info['beats_per_bar']:g} beats, {info['bar_s']:.3f} s; a repeat every "
          f"{info['repeat_period_s']:.3f} s ({round(info['repeat_period_s'] / info['bar_s'])} bars)")
    print("  per piece: " + ", ".join(f"{p} {n}" for p, n in info["hits_per_piece"].items()))
    print("  dropped:   " + ", ".join(f"{c} {n}" for c, n in info["dropped"].items()))
    for t, piece, vel in info.get("hits", []):
        print(f"  {t:9.4f}  {piece:<9} {vel:>3}")
    return 0


def cmd_score_hits(args: argparse.Namespace) -> int:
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


def cmd_export(args: argparse.Namespace) -> int:
    from dexdrummer.music.library import get_song
    from dexdrummer.music.midi import save_midi

    spec = get_song(args.name)
    score = spec.render() if args.tempo_factor is None else spec.performance(args.tempo_factor)
    path = save_midi(score, args.out, args.mapping)
    print(f"wrote {path} ({len(score)} hits, {score.end_s:.2f} s at {score.tempo_bpm:.1f} BPM)")
    return 0
