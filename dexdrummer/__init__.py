"""DexDrummer: simulated robots that learn to drum.

The public API (``dexdrummer/api.py``): ``load_song``, ``make_env``, ``play``, ``train`` and
``evaluate``, each taking the ``key=value`` overrides of its ``dexdrummer`` subcommand::

    import dexdrummer
    metrics = dexdrummer.play(["song=rock_easy", "video=false"])

Importing the package is cheap: the API module is imported on the first use of one of its names,
and the music layer needs neither torch nor MuJoCo, so heavy modules are imported only by the
subpackages that use them.

MuJoCo renders offscreen through EGL unless ``MUJOCO_GL`` says otherwise. That is set here, on the
package's first import: MuJoCo chooses its GL backend when it is imported, and several modules
import it before ``dexdrummer.envs`` (a training run's last evaluation video once failed that way,
MuJoCo having fallen back to GLFW with no display).
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from dexdrummer.version import __version__  # noqa: E402  (after MUJOCO_GL, as the docstring says)

__all__ = ["load_song", "make_env", "play", "train", "evaluate", "DexDrummerError"]

_API = ("load_song", "make_env", "play", "train", "evaluate")


def __getattr__(name: str):
    # PEP 562: the API's names resolve on first use, so `import dexdrummer` imports no job's modules.
    if name in _API:
        from dexdrummer import api

        return getattr(api, name)
    if name == "DexDrummerError":
        from dexdrummer.errors import DexDrummerError

        return DexDrummerError
    raise AttributeError(f"module 'dexdrummer' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
