"""What the stage plays and how the planner is asked: the target score and the stick plan.

``build_score`` (``envs.episode_score``) turns a task config into the episode's target score.
``StagePlanMixin`` is the part of ``SongTask`` that reads the stage's geometry into ``PlanInputs``
and asks ``dexdrummer.planning`` which hand plays each hit and where the sticks go at every
control step.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from dexdrummer.envs.episode_score import build_score  # noqa: F401 (read from here too)
from dexdrummer.envs.models import drumstick
from dexdrummer.planning.hands import HandAssignment, assign_hands, assign_one_hand
from dexdrummer.planning.primitives import kit_surfaces, move_climb, stick_plan, unshared_pieces
from dexdrummer.planning.types import StickPlan

log = logging.getLogger(__name__)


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
