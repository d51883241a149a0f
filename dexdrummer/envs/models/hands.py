"""The hands the stage can mount, by name (``task.hand``): each hand's ``HandModel`` and its MJCF entity.

A hand is a ``HandModel`` (plain data, ``dexdrummer.description.hand``) and the class of its
composer entity, ``Class(side, name=..., model=...)``, whose entity has ``joints`` and
``actuators`` in the model's joint order, ``palm``, ``palm_site``, ``tip_site(finger)``,
``body(joint_name)`` (the link a joint moves), ``link_geoms(finger)``, ``mjcf_model`` and
``soften_back_fingers(physics, timeconst)`` (as ``envs.models.dg5f.DG5F``). Adding a hand is
a model module and an entity module beside ``dg5f_spec`` and ``dg5f``, and one line in ``HANDS``;
nothing outside ``envs.models`` names one.
"""

from __future__ import annotations

import importlib

from dexdrummer.config import ConfigError
from dexdrummer.description.hand import HandModel
from dexdrummer.envs.models import dg5f_spec

# Each hand's model and where its entity class is ("module:Class"), imported only to build one: a
# config's hand is checked, and its model read, without importing dm_control.
HANDS: dict[str, tuple[HandModel, str]] = {
    "dg5f": (dg5f_spec.DG5F_MODEL, "dexdrummer.envs.models.dg5f:DG5F"),
    "dg5f_no_little": (dg5f_spec.DG5F_NO_LITTLE_MODEL, "dexdrummer.envs.models.dg5f:DG5F"),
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
    model, entity = HANDS[hand]
    module, name = entity.split(":")
    return getattr(importlib.import_module(module), name)(side, model=model, **kwargs)
