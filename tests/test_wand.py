"""Calibration refined from free motion: pose DLT start, bundle adjustment, body frame from the poses."""

from __future__ import annotations

import numpy as np
import pytest

from armcap.calibration.camera import Camera
from armcap.calibration.dlt import CalibrationError
from armcap.calibration.poses import calibrate_poses
from armcap.calibration.wand import METHOD, refine_calibration, report_of
from armcap.evaluate import angle_between, segments
from armcap.sim import Session

SIZE = (640, 480)


def _session() -> tuple[Session, list[Camera]]:
    s = Session("slow", seed=4, proportion=0.08, pose_jitter=5)
    cams = [Camera(c.K[0, 0], SIZE[0] / 2, SIZE[1] / 2, c.dist[0], 0.0, c.R, c.t / s.unit) for c in s.cameras]
    return s, cams


def _project(cams: list[Camera], points: np.ndarray) -> np.ndarray:
    return np.stack([c.project(points.reshape(-1, 3)).reshape(points.shape[:-1] + (2,)) for c in cams], axis=-3)


def test_refined_calibration_beats_the_pose_dlt() -> None:
    s, cams = _session()
    truth = s.truth.points3d
    pose_image = _project(cams, truth[s.pose_frames])  # (4, 2, 6, 2): the poses as held (off the targets)
    initial = calibrate_poses(pose_image, SIZE)
    a, b = s.motion_range
    motion = truth[a:b:4]
    refined = refine_calibration(initial, pose_image, _project(cams, motion), max_frames=40)
    assert refined.method == METHOD and refined.report is not None
    for got, want in zip(refined.cameras, cams):
        assert got.camera is not None and got.camera.f == pytest.approx(want.f, rel=0.02)

    def direction_errors(calib) -> np.ndarray:  # type: ignore[no-untyped-def]
        from armcap.calibration.triangulate import triangulate
        image = _project(cams, motion).transpose(1, 0, 2, 3).reshape(2, -1, 2)
        x, _, _ = triangulate(calib.params, calib.undistort(image))
        return angle_between(segments(x.reshape(-1, 6, 3)), segments(motion))

    before, after = np.nanmedian(direction_errors(initial)), np.nanmedian(direction_errors(refined))
    assert after < 1.5 and after < before  # the poses held 5 degrees off only tilt the body frame a little
    report = report_of(refined)
    assert report is not None and report.frames == 40 and max(report.rms_px) < 0.1
    upper = s.performer.upper_arm / s.unit
    assert report.lengths["left upper arm"] == pytest.approx(upper, abs=1.0)
    assert any("pose" in line for line in report.lines())


def test_no_motion_is_refused() -> None:
    s, cams = _session()
    pose_image = _project(cams, s.truth.points3d[s.pose_frames])
    initial = calibrate_poses(pose_image, SIZE)
    still = np.repeat(pose_image[:1], 10, axis=0)
    with pytest.raises(CalibrationError, match="too little free motion"):
        refine_calibration(initial, pose_image, still)
    with pytest.raises(ValueError, match="motion_image"):
        refine_calibration(initial, pose_image, np.zeros((5, 2, 6)))


def test_measured_lengths_are_the_markers_and_leave_out_what_was_never_kept() -> None:
    from armcap.calibration.wand import measured_lengths

    points = np.zeros((3, 6, 3))
    points[:, 1] = [0.0, 70.0, 0.0]  # right elbow 70 from the right shoulder (marker 2, at the origin) ...
    points[:, 0] = [0.0, 70.0, 72.0]  # ... and the right hand 72 from it
    points[:, 2] = 0.0
    points[:, 3] = [100.0, 0.0, 0.0]
    points[:, 4] = np.nan  # the left elbow never kept
    points[1, 1] = np.nan  # nor the right elbow in one frame
    got = measured_lengths(points, 100.0)
    assert got == pytest.approx({"shoulders": 100.0, "right upper arm": 70.0, "right forearm": 72.0})
    assert measured_lengths(points, 50.0)["right upper arm"] == pytest.approx(140.0)
