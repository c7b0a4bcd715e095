import cv2
import numpy as np
import pytest

from armcap.sources import SourceError, VideoPair, open_video, parse_spec


def write_video(path, n, size=(160, 120), fps=30.0):
    """A real mp4v video whose frame i shows a bright square at x = 4 * i."""
    w, h = size
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, (w, h))
    assert writer.isOpened()
    for i in range(n):
        frame = np.full((h, w, 3), 40, np.uint8)
        cv2.rectangle(frame, (4 * i, 40), (4 * i + 15, 55), (255, 255, 255), -1)
        writer.write(frame)
    writer.release()
    return str(path)


def square_x(frame):
    cols = np.nonzero(frame[47, :, 0] > 150)[0]
    return int(cols[0])


def test_pair_reads_frame_aligned(tmp_path):
    left = write_video(tmp_path / "l.mp4", 20)
    right = write_video(tmp_path / "r.mp4", 20)
    with VideoPair([left, right]) as pair:
        assert pair.size == (160, 120) and pair.n_frames == 20 and pair.fps == pytest.approx(30.0)
        frames = list(pair)
    assert len(frames) == 20
    for i, (a, b) in enumerate(frames):
        assert abs(square_x(a) - 4 * i) <= 1 and abs(square_x(b) - 4 * i) <= 1


def test_start_skips_frames(tmp_path):
    left = write_video(tmp_path / "l.mp4", 20)
    right = write_video(tmp_path / "r.mp4", 20)
    with VideoPair([left, right], start=7) as pair:
        first = pair.read()
        assert abs(square_x(first[0]) - 28) <= 1
        assert len(list(pair)) == 12


def test_missing_file(tmp_path):
    right = write_video(tmp_path / "r.mp4", 5)
    with pytest.raises(SourceError, match="does not exist"):
        VideoPair([str(tmp_path / "nope.mp4"), right])


def test_open_video(tmp_path):
    cap = open_video(tmp_path / write_video(tmp_path / "v.mp4", 3))
    try:
        assert int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)) == 160
    finally:
        cap.release()
    with pytest.raises(SourceError, match="^video '.*none.mp4' does not exist$"):
        open_video(tmp_path / "none.mp4")
    with pytest.raises(SourceError, match="is not a file"):
        open_video(tmp_path)
    (tmp_path / "junk.mp4").write_text("not a video")
    with pytest.raises(SourceError, match="^video '.*junk.mp4' cannot be opened$"):
        open_video(str(tmp_path / "junk.mp4"))


def test_unreadable_file(tmp_path):
    bad = tmp_path / "bad.mp4"
    bad.write_text("this is not a video")
    right = write_video(tmp_path / "r.mp4", 5)
    with pytest.raises(SourceError, match="cannot be opened|no readable frames|no frames"):
        VideoPair([str(bad), right])


def test_different_sizes(tmp_path):
    left = write_video(tmp_path / "l.mp4", 5, size=(160, 120))
    right = write_video(tmp_path / "r.mp4", 5, size=(320, 240))
    with pytest.raises(SourceError, match="differ in frame size"):
        VideoPair([left, right])


def test_different_lengths(tmp_path):
    left = write_video(tmp_path / "l.mp4", 10)
    right = write_video(tmp_path / "r.mp4", 8)
    with pytest.raises(SourceError, match=r"differ in length \(10, 8 frames\)"):
        VideoPair([left, right])


def test_parse_spec():
    assert parse_spec("0") == 0 and parse_spec("12") == 12
    assert parse_spec("video.mp4") == "video.mp4"
