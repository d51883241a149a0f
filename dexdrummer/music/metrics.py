"""Hit F1: how well a played score matches a reference score.

A played hit matches a reference hit on the same piece within a tolerance
window, one-to-one (mir_eval's maximum bipartite event matching, the Music
Information Retrieval convention for onsets). Figures are pooled over all
pieces and also given per piece.

Empty sets have defined values: with nothing to play, recall is 1.0 (nothing
was missed); with nothing played, precision is 1.0 (nothing was wrong); F1 is
their harmonic mean, and 0.0 when both are 0. So two empty scores give 1.0, and
a silent performance of a real song gives F1 0.0. The mean timing error is
``None`` when no hit matched.
"""

from __future__ import annotations

import importlib.util
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from dexdrummer.kit import PIECES
from dexdrummer.music.score import Score

DEFAULT_WINDOW_S = 0.05


@dataclass(frozen=True)
class PieceResult:
    precision: float
    recall: float
    f1: float
    n_reference: int
    n_played: int
    n_matched: int


@dataclass(frozen=True)
class HitMatch:
    """The outcome of matching a played score against a reference.

    Attributes:
        matches: ``(reference index, played index)`` pairs, indices into the scores' hits.
    """

    precision: float
    recall: float
    f1: float
    per_piece: dict[str, PieceResult]
    mean_abs_timing_error_s: float | None
    n_reference: int
    n_played: int
    window_s: float
    matches: list[tuple[int, int]] = field(default_factory=list)

    def to_dict(self) -> dict:
        d = asdict(self)
        d.pop("matches")
        return d


def _mir_eval_match_events():
    """mir_eval's ``util.match_events``, without importing the whole of mir_eval.

    mir_eval's package ``__init__`` imports every evaluator and with them scipy.stats
    (about 0.9 s here), while the event matcher lives in ``mir_eval/util.py``, which
    needs only numpy. The music commands are scripted over folders of files, so they
    load that one module from the installed package; if mir_eval is already imported,
    its own module is used.
    """
    global _MATCH_EVENTS
    if _MATCH_EVENTS is None:
        if "mir_eval.util" in sys.modules:
            _MATCH_EVENTS = sys.modules["mir_eval.util"].match_events
        else:
            spec = importlib.util.find_spec("mir_eval")
            if spec is None or not spec.submodule_search_locations:
                raise ImportError("mir_eval is not installed")
            util_path = Path(next(iter(spec.submodule_search_locations))) / "util.py"
            util_spec = importlib.util.spec_from_file_location("_dexdrummer_mir_eval_util", util_path)
            module = importlib.util.module_from_spec(util_spec)
            util_spec.loader.exec_module(module)
            _MATCH_EVENTS = module.match_events
    return _MATCH_EVENTS


_MATCH_EVENTS = None


def _prf(n_ref: int, n_played: int, n_matched: int) -> tuple[float, float, float]:
    precision = n_matched / n_played if n_played else 1.0
    recall = n_matched / n_ref if n_ref else 1.0
    f1 = 2 * precision * recall / (precision + recall) if precision + recall > 0 else 0.0
    return precision, recall, f1


def match_hits(reference: Score, played: Score, window_s: float = DEFAULT_WINDOW_S) -> HitMatch:
    """Matches played hits to reference hits, piece by piece, one to one within ``window_s``."""
    match_events = _mir_eval_match_events()
    if not window_s > 0:
        raise ValueError(f"matching window {window_s} must be positive")
    ref_t, ref_p = reference.times, reference.piece_indices
    est_t, est_p = played.times, played.piece_indices
    matches: list[tuple[int, int]] = []
    per_piece: dict[str, PieceResult] = {}
    for k, piece in enumerate(PIECES):
        ri, ei = np.flatnonzero(ref_p == k), np.flatnonzero(est_p == k)
        pairs = match_events(ref_t[ri], est_t[ei], window_s) if len(ri) and len(ei) else []
        matches.extend((int(ri[a]), int(ei[b])) for a, b in pairs)
        if len(ri) or len(ei):
            p, r, f = _prf(len(ri), len(ei), len(pairs))
            per_piece[piece] = PieceResult(p, r, f, len(ri), len(ei), len(pairs))
    matches.sort()
    p, r, f = _prf(len(ref_t), len(est_t), len(matches))
    err = (float(np.mean([abs(ref_t[a] - est_t[b]) for a, b in matches])) if matches else None)
    return HitMatch(p, r, f, per_piece, err, len(ref_t), len(est_t), window_s, matches)
