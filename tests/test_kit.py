import json

import pytest

from dexdrummer.kit import (DEFAULT_MAPPING, PIECES, TWO_DRUM_MAPPING, MappingError, get_mapping,
                            load_mapping)

from tests.conftest import REFERENCE_TABLE, REPO


def test_seven_pieces_in_order():
    assert PIECES == ("snare", "tom_high", "tom_mid", "tom_floor", "hihat", "crash", "ride")


def test_default_mapping_is_the_reference_table():
    for piece, notes in REFERENCE_TABLE.items():
        for n in notes:
            assert DEFAULT_MAPPING.piece(n) == piece
    played = {n for notes in REFERENCE_TABLE.values() for n in notes}
    for note in range(128):
        if note in played:
            continue
        assert DEFAULT_MAPPING.piece(note) is None
        expected = "kick" if note in (35, 36) else "hihat_pedal" if note == 44 else "unmapped"
        assert DEFAULT_MAPPING.drop_category(note) == expected


def test_two_drum_mapping_sends_cymbals_to_hihat_and_toms_to_snare():
    for note, piece in DEFAULT_MAPPING.notes.items():
        expected = "hihat" if piece in ("hihat", "crash", "ride") else "snare"
        assert TWO_DRUM_MAPPING.piece(note) == expected
    assert get_mapping("two_drum") is TWO_DRUM_MAPPING


def test_user_mapping_file_replaces_the_default(tmp_path):
    path = tmp_path / "mine.json"
    path.write_text(json.dumps({"pieces": {"snare": [38], "ride": [51, 42]}, "dropped": {"kick": [36]}}))
    mapping = get_mapping(str(path))
    assert mapping.piece(42) == "ride" and mapping.piece(40) is None
    assert mapping.drop_category(36) == "kick" and mapping.drop_category(40) == "unmapped"


def test_shipped_default_yaml_matches_the_builtin(tmp_path):
    loaded = load_mapping(REPO / "conf" / "mappings" / "default.yaml")
    assert dict(loaded.notes) == dict(DEFAULT_MAPPING.notes)
    assert dict(loaded.dropped) == dict(DEFAULT_MAPPING.dropped)


@pytest.mark.parametrize("content", ["pieces: [1, 2", "{}", "pieces:\n  gong: [1]", "pieces:\n  snare: [38]\n  ride: [38]"])
def test_bad_mapping_files_raise_mapping_error(tmp_path, content):
    path = tmp_path / "bad.yaml"
    path.write_text(content)
    with pytest.raises(MappingError):
        load_mapping(path)


def test_unknown_mapping_name():
    with pytest.raises(MappingError, match="unknown mapping"):
        get_mapping("jazz_kit")


def test_a_named_mapping_is_a_root_override_not_a_config_group():
    """``mapping=two_drum`` on the command line: a folder of conf/ named like a root key would make
    hydra read it as a group (it was conf/mapping/, and the override failed)."""
    from dexdrummer.config import compose
    from dexdrummer.envs.torchrl_env import task_config_from

    cfg = compose(["mapping=two_drum", "task=unimanual_two_drum"])
    assert cfg.mapping == "two_drum" and task_config_from(cfg).mapping == "two_drum"
