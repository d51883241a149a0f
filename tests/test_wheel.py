"""An installed wheel, outside the checkout, finds its configs and plays a song."""

import json
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
# What the wheel is built from (a copy, so that the build leaves no build/ or egg-info here).
SOURCES = ("dexdrummer", "hydra_plugins", "conf", "sweeps", "setup.py", "pyproject.toml", "README.md")


def _run(args, **kw) -> subprocess.CompletedProcess:
    proc = subprocess.run(args, capture_output=True, text=True, timeout=600, **kw)
    assert proc.returncode == 0, f"{args[:4]} failed:\n{proc.stdout[-2000:]}\n{proc.stderr[-3000:]}"
    return proc


@pytest.mark.slow
def test_wheel_in_a_fresh_venv_plays_a_song(tmp_path):
    source = tmp_path / "source"
    source.mkdir()
    for name in SOURCES:
        (shutil.copytree if (REPO / name).is_dir() else shutil.copy)(
            REPO / name, source / name, **({"ignore": shutil.ignore_patterns("__pycache__")}
                                           if (REPO / name).is_dir() else {}))
    wheels = tmp_path / "wheels"
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--no-index", "-q",
          "-w", str(wheels), str(source)])
    (wheel,) = wheels.glob("dexdrummer-*.whl")

    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", str(venv)])
    python = venv / "bin" / "python"
    site = Path(_run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"]).stdout.strip())
    # The heavy dependencies from the running interpreter's environment. A path line in a .pth file
    # adds the folder without processing that folder's own .pth files, so its editable install of
    # this checkout stays out of sight.
    (site / "dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    _run([str(python), "-m", "pip", "install", "--no-deps", "--no-index", "-q", str(wheel)])

    cwd = tmp_path / "elsewhere"
    cwd.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "DEXDRUMMER_CONF")}
    where = _run([str(python), "-c", "import dexdrummer; print(dexdrummer.__file__)"], cwd=cwd, env=env)
    assert Path(where.stdout.strip()).is_relative_to(venv)
    out = cwd / "played"
    _run([str(python), "-m", "dexdrummer.cli", "play", "task=unimanual_exercise", "song=exercise_60", "video=false",
          "progress=false", f"out={out}"], cwd=cwd, env=env)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["song"] == "exercise_60" and metrics["n_reference"] > 0
    # The sweep files too: composing one reads sweeps/ and conf/ from the installed package.
    proc = subprocess.run([str(python), "-m", "dexdrummer.cli", "sweep", "no_such_sweep"], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "fixed_vs_reactive" in proc.stderr
    # The sweeps' SLURM launcher is a hydra plugin of the wheel: hydra finds it.
    found = _run([str(python), "-c", "from hydra.core.plugins import Plugins; from hydra.plugins.launcher import "
                  "Launcher; print([c.__module__ for c in Plugins.instance().discover(Launcher)])"], cwd=cwd, env=env)
    assert "hydra_plugins.dexdrummer_slurm" in found.stdout
