"""Camera settings, the default opener on real video files and on absent cameras, probing for cameras."""

from __future__ import annotations

import os
import sys
import time

import cv2
import numpy as np
import pytest

from armcap.cameras import CameraConfig, list_cameras, open_camera
from armcap.sources import SourceError


def test_camera_config_checks_its_fields():
    with pytest.raises(ValueError, match="index"):
        CameraConfig(-1)
    with pytest.raises(ValueError, match="width"):
        CameraConfig(0, width=0)
    with pytest.raises(ValueError, match="fps"):
        CameraConfig(0, fps=-5)
    assert CameraConfig("a.mp4").is_file and CameraConfig("sim").is_simulator and not CameraConfig(0).is_file
    assert CameraConfig(3).describe() == "camera 3"


def test_list_cameras_finds_none_here_quickly():
    if sys.platform.startswith("linux") and any(os.path.exists(f"/dev/video{i}") for i in range(4)):
        pytest.skip("this machine has a camera device")
    start = time.monotonic()
    assert list_cameras(limit=4) == []
    assert time.monotonic() - start < 5.0


def test_open_camera_on_files_and_absent_devices(tmp_path):
    path = tmp_path / "v.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (32, 24))
    for i in range(3):
        writer.write(np.full((24, 32, 3), 10 * i, np.uint8))
    writer.release()
    cap = open_camera(CameraConfig(str(path)))
    try:
        assert cap.isOpened() and int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)) == 32
    finally:
        cap.release()
    with pytest.raises(SourceError, match="does not exist"):
        open_camera(CameraConfig(str(tmp_path / "none.avi")))
    (tmp_path / "junk.avi").write_text("not a video")
    with pytest.raises(SourceError, match="cannot be opened"):
        open_camera(CameraConfig(str(tmp_path / "junk.avi")))
    with pytest.raises(SourceError, match="is not a file"):
        open_camera(CameraConfig(str(tmp_path)))
    with pytest.raises(SourceError, match="simulator"):
        open_camera(CameraConfig("sim"))
    if not (sys.platform.startswith("linux") and os.path.exists("/dev/video9")):
        with pytest.raises(SourceError, match="^camera 9 could not be opened$"):
            open_camera(CameraConfig(9))


def test_fourcc_text():
    from armcap.cameras import fourcc_text

    assert fourcc_text(cv2.VideoWriter_fourcc(*"MJPG")) == "MJPG"
    assert fourcc_text(0) == "" and fourcc_text(-1.0) == ""
