"""The public API: ``import dexdrummer`` is cheap, the jobs take the CLI's overrides and defaults,
bad input is a DexDrummerError, and the README's example runs."""

import importlib
import re
import subprocess
import sys
from pathlib import Path

import pytest

import dexdrummer
from dexdrummer import api
from dexdrummer.errors import DexDrummerError

REPO = Path(__file__).resolve().parents[1]
HEAVY = ("torch", "torchrl", "mujoco", "dm_control", "scipy")


def test_import_and_load_song_import_nothing_heavy():
    code = ("import sys, dexdrummer; dexdrummer.load_song; dexdrummer.load_song('rock_easy'); "
            f"sys.stderr.write(repr([m for m in {HEAVY!r} if m in sys.modules]))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and proc.stderr.strip() == "[]", proc.stderr


def test_the_api_names_are_the_functions_and_no_submodule_hides_them():
    for name in ("load_song", "make_env", "play", "train", "evaluate"):
        # Importing a submodule of the same name would replace the package's attribute with it.
        package = Path(dexdrummer.__file__).parent
        assert not (package / f"{name}.py").exists() and not (package / name).exists(), name
        assert getattr(dexdrummer, name) is getattr(api, name) and name in dir(dexdrummer)
    importlib.import_module("dexdrummer.play_song")  # the job play() runs
    assert dexdrummer.play is api.play
    with pytest.raises(AttributeError):
        dexdrummer.no_such_name


def test_load_song_gives_the_score_song_info_reads():
    song = dexdrummer.load_song("exercise_120")
    assert song.name == "exercise_120" and len(song.hits) == 10 and {h.piece for h in song.hits} == {"snare"}
    with pytest.raises(DexDrummerError, match="unknown song 'exercise_12'"):
        dexdrummer.load_song("exercise_12")


def test_training_randomises_the_stage_unless_told_otherwise_from_python_as_from_the_cli():
    assert api.with_defaults(["song=rock_easy"], api.TRAIN_DEFAULTS) == ["randomization=paper", "song=rock_easy"]
    for chosen in ("randomization=none", "+randomization=none", "~randomization"):
        assert api.with_defaults([chosen], api.TRAIN_DEFAULTS) == [chosen]


def test_overrides_are_key_value_strings_or_a_mapping():
    assert api.override_list({"song": "rock_easy", "video": False, "out": None, "video.cameras": ["a", "b"]}) == [
        "song=rock_easy", "video=false", "out=null", "video.cameras=[a,b]"]
    with pytest.raises(DexDrummerError, match="a list of KEY=VALUE strings"):
        dexdrummer.play("song=rock_easy")
    with pytest.raises(DexDrummerError, match="expected KEY=VALUE"):
        dexdrummer.evaluate(["checkpoint"])
    with pytest.raises(DexDrummerError, match="unknown key"):
        dexdrummer.make_env(["task.no_such_key=1"])


def test_make_env_is_the_env_env_info_describes(capsys):
    from dexdrummer.cli import main

    overrides = ["task=unimanual_exercise", "song=exercise_60"]
    env = dexdrummer.make_env(overrides)
    assert main(["env-info", *overrides, "--json"]) == 0
    import json

    info = json.loads(capsys.readouterr().out)
    assert info["observation_dim"] == env.observation_spec["observation"].shape[-1]
    assert info["action_dim"] == env.action_spec.shape[-1] and env.base_env.cfg.song == "exercise_60"


def readme_example() -> str:
    """The first ```python block of README.md."""
    blocks = re.findall(r"^```python\n(.*?)^```", (REPO / "README.md").read_text(), re.S | re.M)
    assert blocks, "README.md has no ```python block (the API example)"
    return blocks[0]


@pytest.mark.slow
def test_the_readme_example_runs(tmp_path):
    proc = subprocess.run([sys.executable, "-c", readme_example()], cwd=tmp_path, capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert re.search(r"^F1 \d\.\d\d, stick held \d\.\d\d$", proc.stdout, re.M), proc.stdout
