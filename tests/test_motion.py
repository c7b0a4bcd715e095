import json

import numpy as np
import pytest

from armcap.markers import MARKERS
from armcap.motion import MotionError, MotionWriter, frame_record, read_motion, record_arrays


def _record(frame=3):
    image = np.arange(24, dtype=float).reshape(2, 6, 2)
    image[1, 4] = np.nan
    position = np.arange(18, dtype=float).reshape(6, 3)
    position[2] = np.nan
    conf = np.linspace(0, 1, 6)
    bones = {"LeftUpperArm": np.array([0, 0, 0.7071068, 0.7071068])}
    return frame_record(frame, frame / 30, image, position, conf, bones), image, position, conf


def test_record_follows_the_interface():
    rec, image, position, conf = _record()
    assert rec["frame"] == 3 and rec["time"] == pytest.approx(0.1)
    assert list(rec["markers"]) == list(MARKERS)
    assert rec["markers"]["right_hand"]["image"] == [[0.0, 1.0], [12.0, 13.0]]
    assert rec["markers"]["left_elbow"]["image"][1] is None
    assert rec["markers"]["right_shoulder"]["position"] is None
    assert rec["markers"]["left_hand"]["confidence"] == 1.0
    assert rec["bones"]["LeftUpperArm"] == pytest.approx([0, 0, 0.7071068, 0.7071068])
    json.dumps(rec, allow_nan=False)  # no NaN may reach the file


def test_writer_round_trip(tmp_path):
    path = tmp_path / "motion.jsonl"
    rec, image, position, conf = _record()
    with MotionWriter(path) as writer:
        writer.write(rec)
        writer.write(rec)
    records = list(read_motion(path))
    assert len(records) == 2
    img, pos, c = record_arrays(records[0])
    np.testing.assert_array_equal(img, image)
    np.testing.assert_array_equal(pos, position)
    np.testing.assert_allclose(c, conf, atol=1e-3)


def test_writer_leaves_nothing_on_failure(tmp_path):
    path = tmp_path / "motion.jsonl"
    with pytest.raises(KeyError):
        with MotionWriter(path) as writer:
            writer.write(_record()[0])
            raise KeyError
    assert list(tmp_path.iterdir()) == []


def test_shape_checks():
    with pytest.raises(ValueError, match=r"position must have shape \(6, 3\)"):
        frame_record(0, 0.0, np.zeros((2, 6, 2)), np.zeros((5, 3)), np.zeros(6), {})


def test_read_errors(tmp_path):
    with pytest.raises(MotionError, match="does not exist"):
        list(read_motion(tmp_path / "none.jsonl"))
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"frame": 0}\n{oops\n')
    with pytest.raises(MotionError, match="bad.jsonl:2"):
        list(read_motion(bad))
