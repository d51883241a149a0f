"""What the stage plays and how the planner is asked: the target score and the stick plan.

``build_score`` turns a task config into the episode's target score. ``StagePlanMixin`` is the
part of ``SongTask`` that reads the stage's geometry into ``PlanInputs`` and asks
``dexdrummer.planning`` which hand plays each hit and where the sticks go at every control step.
"""

from __future__ import annotations

import logging
from collections import Counter
from dataclasses import dataclass

import numpy as np

from dexdrummer.envs.config import TaskConfig
from dexdrummer.envs.models import drumstick
from dexdrummer.kit import get_mapping
from dexdrummer.music.library import resolve_song
from dexdrummer.music.score import Hit, Score, ScoreError
from dexdrummer.planning.hands import HandAssignment, assign_hands, assign_one_hand
from dexdrummer.planning.primitives import kit_surfaces, move_climb, stick_plan, unshared_pieces
from dexdrummer.planning.types import StickPlan

log = logging.getLogger(__name__)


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


@dataclass(frozen=True)
class PlanInputs:
    """What the planner reads off the stage (``SongTask.plan_inputs``)."""

    points: dict  # piece -> where its strokes aim (world frame)
    start_tips: np.ndarray  # (n_hands, 3)
    surfaces: list  # the kit's playing surfaces (primitives.Surface)
    bases: np.ndarray  # (n_hands, 2): each arm's base in the horizontal plane


class StagePlanMixin:
    """The planner's inputs and its plans for this stage; a part of ``SongTask``."""

    def _make_plan(self, physics) -> StickPlan:
        """Hands for the hits, then stick tip and tail per control step (dexdrummer.planning)."""
        inputs = self.plan_inputs(physics)
        self.hands_of_hits = self.plan_hands(inputs)
        if self.hands_of_hits.n_dropped:
            log.warning("%d hits no hand can play are left out of the plan: %s", self.hands_of_hits.n_dropped,
                        self.hands_of_hits.dropped_by_piece)
        return self.plan_sticks(inputs, self.hands_of_hits)

    def plan_inputs(self, physics) -> PlanInputs:
        """What the planner's steps read off the stage: where strokes aim, where the tips start, the
        surfaces to clear and the arms' bases."""
        # The tip site is the bead's centre: aim it one bead radius above the strike point, less the
        # press-through that makes a stroke reverse on the head rather than above it.
        def aim(piece) -> float:
            press = self.cfg.strike_press
            if self.layout.pieces[piece].kind == "cymbal" and self.cfg.cymbal_strike_press is not None:
                press = self.cfg.cymbal_strike_press
            press = self.cfg.piece_strike_press.get(piece, press)
            return drumstick.BEAD_RADIUS - press

        points = {p: tuple(np.asarray(self.layout.pieces[p].strike_point) + aim(p) * np.asarray(self.layout.pieces[p].normal))
                  for p in self.layout.piece_names}
        bases = np.array([self.arm_base_xy(h) for h in range(self.n_hands)])
        return PlanInputs(points, physics.data.site_xpos[self._tip_site].copy(), kit_surfaces(self.layout), bases)

    def plan_hands(self, inputs: PlanInputs) -> HandAssignment:
        """Which hand plays which hit (``planning.hands``): moves over the kit count their climb, and
        two hands do not take turns where their grips would meet."""
        climb = move_climb(inputs.surfaces, self.cfg.primitives)
        if self.n_hands == 2:
            tips = inputs.start_tips
            return assign_hands(self.score, inputs.points, (tuple(tips[0]), tuple(tips[1])), self.cfg.hands,
                                climb=climb, unshared=unshared_pieces(inputs.points, inputs.bases, self.cfg.primitives))
        return assign_one_hand(self.score, self.cfg.hands, strike_points=inputs.points, climb=climb)

    def plan_sticks(self, inputs: PlanInputs, hands: HandAssignment) -> StickPlan:
        """Stick tips and tails per control step for an assignment (``planning.primitives``)."""
        return stick_plan(self.score, hands.hand_of_hit, inputs.points, inputs.start_tips, inputs.bases,
                          self.n_steps + self.cfg.lookahead + 1, self.cfg.control_timestep, self.cfg.primitives,
                          surfaces=inputs.surfaces)
