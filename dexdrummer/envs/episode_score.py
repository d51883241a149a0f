"""The score an episode plays: the task's song slowed, cut, mapped onto the kit, after a lead-in.

Apart from the stage (it reads only the task config, the music layer and the kit's piece names), so
that a job can check its song before it imports the simulator: an unknown song, a file without
playable drums or a segment past the song's end is refused at once.
"""

from __future__ import annotations

import logging
from collections import Counter

from dexdrummer.envs.config import TaskConfig
from dexdrummer.kit import get_mapping
from dexdrummer.music.library import resolve_song
from dexdrummer.music.score import Hit, Score, ScoreError

log = logging.getLogger("dexdrummer.envs.stage_plan")  # where its warnings have always come from


def build_score(cfg: TaskConfig, piece_names: tuple[str, ...]) -> tuple[Score, dict[str, int]]:
    """The target score of an episode: the song repeated, slowed, cut, mapped, merged, after a lead-in.
    A repeated song plays whole unless a segment of it is asked for (the segment is cut from the
    repeated song, so ``segment.start_s`` can start in a later pass)."""
    mapping = get_mapping(cfg.mapping)
    score = resolve_song(cfg.song, mapping).repeat(cfg.repeat).stretch(cfg.tempo_factor)
    if not len(score):
        # A file of kick drums (or of notes the mapping does not know) would otherwise play
        # nothing and score F1 1.0 against its empty score.
        raise ScoreError(f"{cfg.song}: no playable drums (kick and hi-hat pedal are not played; the mapping "
                         f"{cfg.mapping!r} maps none of its notes to a piece)")
    score = score.segment(cfg.segment_start_s, cfg.segment_duration_s)
    score = score.merge_flams(cfg.flam_window_s)
    kept = [h for h in score if h.piece in piece_names]
    dropped = dict(Counter(h.piece for h in score if h.piece not in piece_names))
    if dropped and not kept:
        raise ScoreError(f"{cfg.song}: the kit {cfg.kit!r} has none of its pieces ({', '.join(dropped)})")
    if dropped:
        log.warning("kit %s has no %s: %d hits dropped", cfg.kit, ", ".join(dropped), sum(dropped.values()))
    elif not kept:
        log.warning("%s: no hits between %g s and the segment's end: nothing to play", cfg.song,
                    cfg.segment_start_s)
    shifted = tuple(Hit(h.time_s + cfg.lead_in_s, h.piece, h.velocity) for h in kept)
    return Score(shifted, score.name, score.tempo_bpm, score.end_s + cfg.lead_in_s), dropped


def target_score(cfg: TaskConfig) -> Score:
    """The score the task's episode plays, from its config alone (a bad song, file or segment is
    refused here, before the simulator is imported)."""
    from dexdrummer.kit import load_kit_layout

    return build_score(cfg, load_kit_layout(cfg.kit).piece_names)[0]
