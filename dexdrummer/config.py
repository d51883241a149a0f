"""Hydra config composition for the jobs the CLI runs.

The configs live in ``conf/`` at the repository root (``DEXDRUMMER_CONF``
overrides where). Jobs compose them with overrides from the command line; a bad
override or an impossible value is a ``ConfigError``: one line, exit 2.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Sequence

from dexdrummer.errors import DexDrummerError


class ConfigError(DexDrummerError):
    """An override or config value that cannot be used."""


def config_dir() -> Path:
    path = Path(os.environ.get("DEXDRUMMER_CONF", Path(__file__).resolve().parents[1] / "conf"))
    if not (path / "config.yaml").is_file():
        raise ConfigError(f"{path}: no config.yaml here (set DEXDRUMMER_CONF to the conf/ folder)")
    return path


def compose(overrides: Sequence[str] = (), config_name: str = "config"):
    """The composed config (an OmegaConf ``DictConfig``) for ``overrides``."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    try:
        with initialize_config_dir(str(config_dir()), version_base="1.3", job_name="dexdrummer"):
            return hydra_compose(config_name, overrides=list(overrides))
    except (HydraException, OmegaConfBaseException) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ConfigError(f"bad config: {first}") from None


def to_yaml(cfg) -> str:
    from omegaconf import OmegaConf

    return OmegaConf.to_yaml(cfg, resolve=True)
