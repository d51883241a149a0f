"""The hands the stage can mount, by name (``task.hand``): each hand's ``HandModel`` and its MJCF entity.

A hand is a ``HandModel`` (plain data, ``dexdrummer.description.hand``) and a factory of its
composer entity, ``factory(side, name=..., model=...)``, whose entity has ``joints`` and
``actuators`` in the model's joint order, ``palm``, ``palm_site``, ``tip_site(finger)``,
``body(joint_name)`` (the link a joint moves), ``link_geoms(finger)``, ``mjcf_model`` and
``soften_back_fingers(physics, timeconst)`` (as ``envs.models.dg5f.DG5F``). Adding a hand is
one module beside ``dg5f`` and one line in ``HANDS``; nothing outside ``envs.models`` names one.
"""

from __future__ import annotations

from typing import Callable

from dexdrummer.config import ConfigError
from dexdrummer.description.hand import HandModel
from dexdrummer.envs.models import dg5f

HANDS: dict[str, tuple[HandModel, Callable]] = {
    "dg5f": (dg5f.DG5F_MODEL, dg5f.DG5F),
    "dg5f_no_little": (dg5f.DG5F_NO_LITTLE_MODEL, dg5f.DG5F),
}
DEFAULT_HAND = "dg5f"  # conf/task/common/stage.yaml's hand


def check_hand_name(name: str) -> None:
    """A ``ConfigError`` (one line) unless ``name`` is a hand of ``HANDS``."""
    if name not in HANDS:
        raise ConfigError(f"task.hand: unknown hand {name!r} (hands: {', '.join(HANDS)})")


def hand_model(name: str = DEFAULT_HAND) -> HandModel:
    """The ``HandModel`` of the hand called ``name``."""
    check_hand_name(name)
    return HANDS[name][0]


def default_hand_model() -> HandModel:
    return HANDS[DEFAULT_HAND][0]


def build_hand(hand: str, side: str, **kwargs):
    """The composer entity of the hand called ``hand`` for ``side`` ("right" or "left"), built from
    its model (``kwargs``: the factory's, e.g. the entity's ``name``)."""
    check_hand_name(hand)
    model, factory = HANDS[hand]
    return factory(side, model=model, **kwargs)
