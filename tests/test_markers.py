import json

import pytest

from armcap.markers import (CHAINS, INDEX, MARKERS, REFERENCE_COLOURS, ColoursError, format_colour,
                            load_colours, parse_colour, save_colours)


def test_marker_order_is_the_tpose_image_order():
    assert MARKERS == ("right_hand", "right_elbow", "right_shoulder", "left_shoulder", "left_elbow", "left_hand")
    assert [MARKERS[i] for i in CHAINS[0]] == ["right_shoulder", "right_elbow", "right_hand"]
    assert [MARKERS[i] for i in CHAINS[1]] == ["left_shoulder", "left_elbow", "left_hand"]
    assert INDEX["left_hand"] == 5


def test_parse_and_format_round_trip():
    assert parse_colour("#c8282d") == (200, 40, 45)
    assert parse_colour("#A8D040") == (168, 208, 64)
    assert format_colour((200, 40, 45)) == "#c8282d"


@pytest.mark.parametrize("bad", ["c8282d", "#c8282", "#gg0000", "red", 12, None, "#c8282d00"])
def test_malformed_colour_is_refused(bad):
    with pytest.raises(ColoursError, match="#rrggbb"):
        parse_colour(bad, "right_hand")


def test_load_reference_colours(tmp_path):
    path = tmp_path / "colors.json"
    path.write_text(json.dumps(REFERENCE_COLOURS))
    colours = load_colours(path)
    assert list(colours) == list(MARKERS)
    assert colours["left_hand"] == (40, 70, 200)


def test_missing_marker_is_named(tmp_path):
    data = dict(REFERENCE_COLOURS)
    del data["left_elbow"]
    path = tmp_path / "colors.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ColoursError, match="lacks left_elbow"):
        load_colours(path)


@pytest.mark.parametrize("content, message", [("{not json", "not valid JSON"), ("[1, 2]", "JSON object")])
def test_bad_files(tmp_path, content, message):
    path = tmp_path / "colors.json"
    path.write_text(content)
    with pytest.raises(ColoursError, match=message):
        load_colours(path)


def test_missing_file(tmp_path):
    with pytest.raises(ColoursError, match="does not exist"):
        load_colours(tmp_path / "nope.json")


def test_save_round_trip(tmp_path):
    path = tmp_path / "c.json"
    save_colours(path, load_colours_from(REFERENCE_COLOURS))
    assert json.loads(path.read_text()) == REFERENCE_COLOURS


def load_colours_from(mapping):
    return {name: parse_colour(value) for name, value in mapping.items()}
