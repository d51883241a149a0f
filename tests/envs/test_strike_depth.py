"""The planned stroke bottoms: each piece's strike press, and bad press config."""

from dataclasses import replace

import numpy as np
import pytest

from dexdrummer.config import ConfigError
from dexdrummer.envs.models import drumstick


def _planned_depth_per_piece(task) -> dict[str, float]:
    """How far below each piece's surface (along its normal) the plan puts the tip at its hits."""
    plan, depth = task.plan, {}
    for i, hit in enumerate(task.score):
        hand = task.hands_of_hits.hand_of_hit[i]
        if hand < 0:
            continue
        piece = task.layout.pieces[hit.piece]
        k = int(round(hit.time_s / plan.dt))
        height = (plan.tip[hand, k] - np.asarray(piece.strike_point)) @ np.asarray(piece.normal)
        depth.setdefault(hit.piece, drumstick.BEAD_RADIUS - height)
    return depth


def test_each_piece_is_struck_to_its_configured_press(bimanual_cfg):
    from dexdrummer.envs.composer_env import make_composer_env

    # rock_hard has every piece but the ride: drums and cymbals at their defaults, the snare overridden.
    cfg = replace(bimanual_cfg, song="rock_hard", strike_press=0.04, cymbal_strike_press=0.03,
                  piece_strike_press={"snare": 0.05, "ride": 0.01})
    env = make_composer_env(cfg, seed=0)
    env.reset()
    depth = _planned_depth_per_piece(env.task)
    assert depth == pytest.approx({"snare": 0.05, "tom_high": 0.04, "tom_mid": 0.04, "tom_floor": 0.04,
                                   "hihat": 0.03, "crash": 0.03}, abs=1e-6)


def test_unknown_piece_in_the_press_table_is_a_config_error(bimanual_cfg):
    with pytest.raises(ConfigError, match="piece_strike_press: unknown pieces \\['cowbell'\\]"):
        replace(bimanual_cfg, piece_strike_press={"cowbell": 0.04})
