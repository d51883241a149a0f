"""Which hand plays which hit: an exact dynamic programme over the hit sequence.

Simultaneous hits go to different hands, no hand strikes again sooner than
``min_interval_s`` after its last stroke nor travels to its next strike point
faster than ``max_travel_speed`` (strike point to strike point, with the climb over
any surface in the way when the caller gives it),
the two hands do not take turns on a piece where their palms would meet (``unshared``)
and neither moves across the kit past the other while the other is still where it
just struck (``pass_window_s``),
and among the assignments that play the most hits the programme picks the one
with the least cost: the distance each stick travels between strike points,
plus a penalty for every hit played with the hands crossed (the right hand left
of the left hand) and a small one for a hand playing on the far side of the
kit. Between assignments whose costs agree to rounding (songs have exact ties:
which of two hits to drop, which hand takes a mirrored figure) it drops later hits
before earlier ones, then gives hits to the right hand before the left, so a plan
never goes with the last bit of a distance. Hits that no assignment can play (a
third hit at once, or hits faster than two hands allow) are dropped and reported
by piece.

The state after each hit is the last hit of each hand; a hand whose last stroke
is older than both ``min_interval_s`` and the time to cross the kit at
``max_travel_speed`` only matters through where it is, so such states are
merged, which keeps the programme small and exact (with which hand struck last, which
the ``unshared`` rule asks).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Callable, Collection, Mapping

import numpy as np

from dexdrummer.kit import PIECES
from dexdrummer.music.score import Score

RIGHT, LEFT = 0, 1
# Costs this close are a tie (a song's costs are sums of tens of metres: rounding is ~1e-14).
TIE_TOLERANCE = 1e-9


@dataclass(frozen=True)
class HandCosts:
    min_interval_s: float = 0.15  # a hand's fastest repeat after the tempo factor (about 6.7 strokes/s)
    # m/s, the fastest a hand's stick may travel from one strike point to its next (None: no
    # limit), its climb over the kit counted when the caller gives one (``_travel``). Without the
    # limit play-all's songs ask for at most 2.40 so (jazz_hard; latin_hard 1.68, rock_hard 1.55,
    # the rest below 1.4); a Groove pop file at its own tempo (142 BPM, tempo_scale=1) asked for
    # 2-5.4 m/s on 72 straight moves and lost both sticks to them, 4.5 s in, without touching
    # anything: its plan's tips then ran at 4-7 m/s.
    max_travel_speed: float | None = 1.75
    chord_window_s: float = 1e-6  # hits closer than this are simultaneous
    travel_per_m: float = 1.0
    crossing: float = 0.5  # per hit played with the hands crossed
    far_side: float = 0.05  # per hit a hand plays on the other side of the kit's centre line
    # s: no hand moves past the other (across the kit, left to right or back) sooner than this after
    # the other's last stroke, where the other still is. Without it a Groove funk file's right hand
    # went from the snare to the hi-hat while the left came from the crash to the snare, 0.3 s
    # apart: the arms met at 50 s and both sticks were lost.
    pass_window_s: float = 0.5

    def __post_init__(self) -> None:
        from dexdrummer.config import ConfigError

        problems = []
        if not self.min_interval_s > 0:
            problems.append(f"min_interval_s must be positive, not {self.min_interval_s}")
        if self.max_travel_speed is not None and not self.max_travel_speed > 0:
            problems.append(f"max_travel_speed must be positive or null (no limit), not {self.max_travel_speed}")
        problems += [f"{name} must not be negative, not {getattr(self, name)}"
                     for name in ("chord_window_s", "travel_per_m", "crossing", "far_side", "pass_window_s")
                     if not getattr(self, name) >= 0]
        if problems:
            raise ConfigError("planner.hands: " + "; ".join(problems))


@dataclass
class HandAssignment:
    hand_of_hit: np.ndarray  # (n_hits,), RIGHT, LEFT or -1 for dropped
    dropped_by_piece: dict[str, int] = field(default_factory=dict)
    cost: float = 0.0

    @property
    def n_dropped(self) -> int:
        return int(np.sum(self.hand_of_hit < 0))


def _can_travel(distance: float, seconds: float, speed: float | None) -> bool:
    """Whether a stick tip can go ``distance`` (straight) in ``seconds`` at ``speed`` (None: any)."""
    return speed is None or distance <= speed * seconds + 1e-9


def _events(times: np.ndarray, window: float) -> list[list[int]]:
    events: list[list[int]] = []
    for i, t in enumerate(times):
        if events and t - times[events[-1][0]] < window:
            events[-1].append(i)
        else:
            events.append([i])
    return events


Climb = Callable[[np.ndarray, np.ndarray], float]


def _travel(a: np.ndarray, b: np.ndarray, climb: Climb | None) -> float:
    """How far a move from strike point ``a`` to ``b`` goes for the travel limit: the straight line,
    or, where the move must lift ``climb(a, b)`` over the kit, its peak speed times its duration.
    The plan flies the line at a constant pace under a half-sine lift, so the tip is fastest as it
    leaves and lands, rising or falling at pi * lift / duration besides its pace along the line
    (a move from the ride to the floor tom beneath its rim lifts 0.3 m: counted as a straight one,
    its tip dived past the rim faster than the arm could follow and knocked the stick out)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    lift = float(climb(a, b)) if climb is not None else 0.0
    return float(np.hypot(np.linalg.norm(b - a), np.pi * lift))


def assign_hands(score: Score, strike_points: Mapping[str, tuple[float, float, float]],
                 start: tuple[tuple[float, float, float], tuple[float, float, float]],
                 costs: HandCosts = HandCosts(), climb: Climb | None = None,
                 unshared: Collection[str] = ()) -> HandAssignment:
    """Assigns each hit of ``score`` to the right (0) or left (1) hand, exactly.

    Args:
        strike_points: piece name to where its strokes land (world frame; +y is the robot's left).
        start: where the right and left stick tips start.
        climb: the lift (m) a move from one strike point to another needs to clear the kit
            (``primitives.clearance_lift``); the travel limit and cost then count it.
        unshared: pieces the hands may not take turns on (``primitives.unshared_pieces``: where two
            sticks on the strike point put the palms together). Once a hand has struck one, the
            other neither strikes it nor leaves it (if it was there too) until that other hand has
            struck elsewhere: it would be coming down where the first hand still is, or the first
            hand, waiting over the piece for its next stroke, would be where the other comes down.
    """
    times, pieces = score.times, [PIECES[k] for k in score.piece_indices]
    n = len(times)
    pos = np.array([strike_points[p] for p in pieces]) if n else np.zeros((0, 3))
    start_pos = np.asarray(start, dtype=np.float64)

    def where(last: int, hand: int) -> np.ndarray:
        return start_pos[hand] if last < 0 else pos[last]

    # Distances from piece to piece and from each hand's start to each piece, once: the programme
    # asks for them for every state of every event.
    kinds = sorted(set(pieces))
    kind_of = np.array([kinds.index(p) for p in pieces], dtype=np.int64)
    kind_pos = np.array([strike_points[p] for p in kinds]) if kinds else np.zeros((0, 3))
    between = np.array([[_travel(a, b, climb) for b in kind_pos] for a in kind_pos]).reshape(len(kinds), len(kinds))
    from_start = np.linalg.norm(kind_pos[None] - start_pos[:, None], axis=-1)

    def distance(last: int, hand: int, i: int) -> float:
        """From ``hand``'s last hit (or its start) to hit ``i``."""
        return float(from_start[hand, kind_of[i]] if last < 0 else between[kind_of[last], kind_of[i]])

    speed = costs.max_travel_speed
    # After this long a hand can reach any strike point in time: only where it is matters then.
    span = float(between.max()) if n else 0.0
    # (At least the pass window too: whether a hand may pass depends on the other's last stroke time.)
    settled_s = max(costs.min_interval_s, costs.pass_window_s, span / speed if speed else 0.0)

    unshared = frozenset(unshared)

    def at(last: int) -> float:
        return times[last] if last >= 0 else -np.inf

    def key(last_r: int, last_l: int, t_now: float) -> tuple:
        # A hand idle for longer than settled_s is only a position: merge such states. Where a
        # hand's last stroke was on an unshared piece, which hand struck last stays in the key: the
        # rule depends on it.
        def part(last: int) -> tuple:
            if last >= 0 and t_now - times[last] < settled_s:
                return ("busy", last)
            return ("idle", pieces[last] if last >= 0 else None)
        order = ()
        if any(last >= 0 and pieces[last] in unshared for last in (last_r, last_l)):
            order = (at(last_r) >= at(last_l), at(last_l) >= at(last_r))
        return part(last_r), part(last_l), order

    def crowded(mine: int, other: int, i: int) -> bool:
        """Whether a hand whose last stroke is ``mine`` must not play hit ``i``: the other hand's
        last stroke (``other``), on an unshared piece, came at or after its own, and hit ``i`` or
        its own last stroke is on that piece."""
        if other < 0 or pieces[other] not in unshared or at(other) < at(mine):
            return False
        return pieces[i] == pieces[other] or (mine >= 0 and pieces[mine] == pieces[other])

    def passes(mine: int, other: int, hand: int, i: int, t: float) -> bool:
        """Whether ``hand``'s move from its last stroke (``mine``, or its start) to hit ``i`` would
        pass the other hand, struck (``other``) less than ``pass_window_s`` ago and still there."""
        if other < 0 or t - times[other] >= costs.pass_window_s - 1e-9:
            return False
        y_from, y_to, y_other = where(mine, hand)[1], pos[i][1], pos[other][1]
        return min(y_from, y_to) + 1e-9 < y_other < max(y_from, y_to) - 1e-9

    def reachable(last: int, i: int, t: float) -> bool:
        # From the start the first stroke has the lead-in to get there: no travel limit.
        return last < 0 or _can_travel(float(between[kind_of[last], kind_of[i]]), t - times[last], speed)

    def better(a: tuple, b: tuple) -> bool:
        """Whether state value ``a`` beats ``b``: fewer dropped hits, then less cost, and between
        costs within rounding of each other the tie-break (so a tie does not go with the last bit
        of a distance, as it would with the first-found)."""
        if a[0] != b[0]:
            return a[0] < b[0]
        if abs(a[1] - b[1]) > TIE_TOLERANCE:
            return a[1] < b[1]
        return a[2] < b[2]

    # states: key -> (dropped, cost, tie-break, last_r, last_l, assignment as (hit, hand) pairs).
    # Tie-break: an exact integer over the choices made, later hits dropped before earlier ones,
    # then hits to the right hand before the left.
    drop_weight = n * (n + 1)
    states: dict[tuple, tuple] = {key(-1, -1, -np.inf): (0, 0.0, 0, -1, -1, ())}
    for event in _events(times, costs.chord_window_s):
        t = times[event[0]]
        new: dict[tuple, tuple] = {}

        def offer(value):
            k = key(value[3], value[4], t)
            if k not in new or better(value, new[k]):
                new[k] = value

        for dropped, cost, tie, last_r, last_l, assigned in states.values():
            ready = [last_r < 0 or t - times[last_r] >= costs.min_interval_s - 1e-9,
                     last_l < 0 or t - times[last_l] >= costs.min_interval_s - 1e-9]
            # Every way to give this event's hits to the hands: each hit to R, L or dropped,
            # no hand twice.
            for choice in _choices(len(event)):
                if any(h >= 0 and not (ready[h] and reachable(last_r if h == RIGHT else last_l, i, t))
                       for i, h in zip(event, choice)):
                    continue
                c, d, b = cost, dropped, tie
                lr, ll = last_r, last_l
                for i, h in zip(event, choice):
                    if h < 0:
                        d, b = d + 1, b + (n - i) * drop_weight
                        continue
                    mine, other = (lr, ll) if h == RIGHT else (ll, lr)
                    if (unshared and crowded(mine, other, i)) or passes(mine, other, h, i, t):
                        c = np.inf
                        break
                    c += costs.travel_per_m * distance(mine, h, i)
                    side = pos[i][1]
                    if (h == RIGHT and side > 0) or (h == LEFT and side < 0):
                        c += costs.far_side
                    if h == RIGHT:
                        lr = i
                    else:
                        ll, b = i, b + n - i
                if not np.isfinite(c):
                    continue
                if where(lr, RIGHT)[1] > where(ll, LEFT)[1] + 1e-9:
                    c += costs.crossing
                offer((d, c, b, lr, ll, assigned + tuple((i, h) for i, h in zip(event, choice))))
        states = new
    best = None
    for value in states.values():
        if best is None or better(value, best):
            best = value
    best_cost, assigned = best[1], best[5]
    hand_of_hit = np.full(n, -1, dtype=np.int64)
    for i, h in assigned:
        hand_of_hit[i] = h
    dropped = Counter(pieces[i] for i in range(n) if hand_of_hit[i] < 0)
    return HandAssignment(hand_of_hit, dict(dropped), float(best_cost))


def assign_one_hand(score: Score, costs: HandCosts = HandCosts(),
                    strike_points: Mapping[str, tuple[float, float, float]] | None = None,
                    climb: Climb | None = None) -> HandAssignment:
    """Every hit to the one hand, dropping those sooner than ``min_interval_s`` after the last kept
    and, with ``strike_points``, those it cannot reach from the last kept at ``max_travel_speed``
    (with ``climb``, over the kit as ``assign_hands`` counts it)."""
    hand_of_hit = np.full(len(score), -1, dtype=np.int64)
    last, last_point = -np.inf, None
    speed = costs.max_travel_speed if strike_points is not None else None
    for i, (t, hit) in enumerate(zip(score.times, score)):
        point = np.asarray(strike_points[hit.piece]) if strike_points is not None else None
        if t - last < costs.min_interval_s - 1e-9:
            continue
        if last_point is not None and not _can_travel(_travel(last_point, point, climb), t - last, speed):
            continue
        hand_of_hit[i], last, last_point = RIGHT, t, point
    dropped = Counter(h.piece for i, h in enumerate(score) if hand_of_hit[i] < 0)
    return HandAssignment(hand_of_hit, dict(dropped), 0.0)


def _choices(k: int) -> list[tuple[int, ...]]:
    """Assignments of ``k`` simultaneous hits to RIGHT, LEFT or dropped (-1), no hand twice."""
    out = []

    def rec(prefix):
        if len(prefix) == k:
            out.append(tuple(prefix))
            return
        for h in (RIGHT, LEFT, -1):
            if h >= 0 and h in prefix:
                continue
            rec(prefix + [h])
    rec([])
    return out
