"""Where the configs are: the one place that finds ``conf/`` and ``sweeps/``.

Both folders stay at the top of the repository. A wheel carries them inside the package, as
``dexdrummer/_conf`` and ``dexdrummer/_sweeps`` (``setup.py`` maps them there), so an installed
copy finds them from any working directory; a source checkout or an editable install has no such
folders and reads the repository's own. ``DEXDRUMMER_CONF`` names another ``conf/`` folder (the
kit layouts, grasps and mappings under it included).

The folders must be real directories, not inside a zip: hydra composes from a directory path.
"""

from __future__ import annotations

import os
from importlib.resources import files
from pathlib import Path

CHECKOUT = Path(__file__).resolve().parents[1]  # the repository root, when running from one


def _shipped(name: str) -> Path:
    """The top-level folder ``name`` as the installed package carries it, else the checkout's."""
    packaged = files("dexdrummer") / f"_{name}"
    if isinstance(packaged, Path) and packaged.is_dir():
        return packaged
    return CHECKOUT / name


def conf_dir() -> Path:
    """The hydra config folder (``config.yaml`` and its groups): ``DEXDRUMMER_CONF`` if set."""
    chosen = os.environ.get("DEXDRUMMER_CONF")
    return Path(chosen) if chosen else _shipped("conf")


def conf_path(*parts: str) -> Path:
    """A file or folder under the config folder, e.g. ``conf_path("kit", "full.yaml")``."""
    return conf_dir().joinpath(*parts)


def sweeps_dir() -> Path:
    """The sweep files (``sweeps/NAME.yaml`` and ``sweeps/scale/NAME/*.yaml``)."""
    return _shipped("sweeps")
