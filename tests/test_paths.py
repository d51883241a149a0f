"""One module finds every config folder: the checkout's, a wheel's, or DEXDRUMMER_CONF's."""

from pathlib import Path

from dexdrummer import paths

REPO = Path(__file__).resolve().parents[1]


def test_a_checkout_reads_its_own_folders(monkeypatch):
    monkeypatch.delenv("DEXDRUMMER_CONF", raising=False)
    assert paths.conf_dir() == REPO / "conf" and paths.sweeps_dir() == REPO / "sweeps"
    assert paths.conf_path("kit", "full.yaml").is_file()


def test_dexdrummer_conf_moves_every_config_path(monkeypatch, tmp_path):
    from dexdrummer.kit import MappingError, load_kit_layout

    (tmp_path / "kit").mkdir()
    (tmp_path / "kit" / "mine.yaml").write_text("pieces:\n  snare: {position: [0.5, 0.0, 0.6], radius: 0.18}\n")
    monkeypatch.setenv("DEXDRUMMER_CONF", str(tmp_path))
    assert paths.conf_path("grasps") == tmp_path / "grasps"
    assert list(load_kit_layout("mine").pieces) == ["snare"]
    try:
        load_kit_layout("full")  # not under this conf folder
    except MappingError as exc:
        assert str(tmp_path) in str(exc)
    else:
        raise AssertionError("the checkout's kit/full.yaml was read despite DEXDRUMMER_CONF")


def test_a_wheel_reads_the_folders_it_carries(monkeypatch, tmp_path):
    package = tmp_path / "dexdrummer"
    (package / "_conf").mkdir(parents=True)
    (package / "_sweeps").mkdir()
    monkeypatch.delenv("DEXDRUMMER_CONF", raising=False)
    monkeypatch.setattr(paths, "files", lambda name: package)
    assert paths.conf_dir() == package / "_conf" and paths.sweeps_dir() == package / "_sweeps"
