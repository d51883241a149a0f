"""Building a reward from config (``conf/reward/*.yaml``)."""

from __future__ import annotations

from typing import Any, Mapping

from torchrl.envs import Compose

from dexdrummer.config import ConfigError
from dexdrummer.rewards.terms import TERMS


def make_reward(cfg: Mapping[str, Any]) -> Compose:
    """The terms of ``cfg["terms"]`` (name to keyword arguments), in the order given.

    A term set to ``null`` is left out, so a variant can drop one term of a base set.
    """
    terms = cfg.get("terms") or {}
    built = []
    for name, kwargs in terms.items():
        if kwargs is None:
            continue
        if name not in TERMS:
            raise ConfigError(f"reward: unknown term {name!r} (terms: {', '.join(TERMS)})")
        try:
            built.append(TERMS[name](**dict(kwargs)))
        except TypeError as exc:
            raise ConfigError(f"reward.terms.{name}: {exc}") from None
    if not built:
        raise ConfigError("reward: no terms")
    return Compose(*built)
