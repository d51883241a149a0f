import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before anything imports dm_control

from pathlib import Path

import pytest  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
GROOVE_DIR = REPO.parent / "shared" / "data" / "groove_midi_dev"


# The table of shared/reference/midi_drums.md, written out independently of kit.py.
REFERENCE_TABLE = {
    "snare": [37, 38, 39, 40], "tom_high": [48, 50], "tom_mid": [45, 47], "tom_floor": [41, 43, 58],
    "hihat": [22, 26, 42, 46], "crash": [49, 52, 55, 57], "ride": [51, 53, 59],
}
NOTE_TO_PIECE = {n: p for p, notes in REFERENCE_TABLE.items() for n in notes}


@pytest.fixture(scope="session")
def groove_files() -> list[Path]:
    files = sorted(GROOVE_DIR.glob("*.mid"))
    assert len(files) == 12, f"expected the twelve Groove MIDI files in {GROOVE_DIR}"
    return files
