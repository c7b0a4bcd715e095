"""Status snapshots: the one-line summary a tooltip shows, and the all-open check."""

from __future__ import annotations

import dataclasses

import pytest

from armcap.live_status import CameraState, CameraStatus, LiveStatus


def test_summary_and_all_open():
    left = CameraStatus(0, "camera 0", CameraState.OPEN, 640, 480, 30.0, "MJPG", 29.6, 300, 290, 4, 6)
    right = CameraStatus(1, "camera 1", CameraState.FAILED, last_error="camera 1 could not be opened")
    status = LiveStatus((left, right), pairs=290, tolerance=1 / 60)
    assert left.ok and not right.ok and not status.all_open
    assert str(status) == status.summary() == (
        "camera 0 open 30 fps, 4 dropped, 6 unpaired; camera 1 failed 0 fps, 0 dropped, 0 unpaired")
    assert LiveStatus((left, left), 1, 0.01).all_open
    with pytest.raises(dataclasses.FrozenInstanceError):
        left.dropped = 0  # type: ignore[misc]
    assert CameraState("reopening") is CameraState.REOPENING and CameraState.OPEN == "open"
