"""The calibration report: advice, and refusal of degenerate or much worse calibrations."""

from __future__ import annotations

import numpy as np
import pytest

from armcap.calibration.camera import Camera, rodrigues
from armcap.calibration.dlt import CalibrationError
from armcap.calibration.file import Calibration, CameraCalibration
from armcap.calibration.report import CalibrationReport, advise, check


def _calib(f: float = 430.0, rms: float = 0.8, z: float = 380.0, cx: float = 320.0) -> Calibration:
    cams = []
    for sign in (1.0, -1.0):
        # A camera in front of the performer (+Z), looking back at them.
        rot = rodrigues(np.array([0.0, np.pi + sign * 0.15, 0.0]))
        centre = np.array([sign * 55.0, 5.0, z])
        model = Camera(f, cx, 240.0, -0.03, 0.0, rot, -rot @ centre)
        cams.append(CameraCalibration(model.dlt(), (640, 480), rms, 1000, 3, camera=model))
    return Calibration(cameras=cams, created="2024-05-01T12:00:00+00:00", method="poses-motion-bundle")


def _report(**changes: object) -> CalibrationReport:
    fields: dict = dict(method="poses-motion-bundle", rms_px=[0.8, 0.9], rms_pose_dlt_px=[4.0, 5.0],
                        outliers=[0.0, 0.01], focal_px=[430.0, 431.0], k1=[-0.03, -0.04], k2=[0.0, 0.0],
                        lengths={"shoulders": 100.0, "right upper arm": 70.0, "right forearm": 72.0,
                                 "left upper arm": 69.0, "left forearm": 73.0},
                        pose_angles=[[178.0, 177.0], [176.0, 179.0], [175.0, np.nan], [92.0, 89.0]],
                        frames=160, seconds=2.0)
    fields.update(changes)
    return CalibrationReport(**fields)


def test_good_calibration_passes_and_says_so() -> None:
    report = _report()
    report.advice = advise(report)
    check(_calib(), report)
    assert report.advice == ["calibration is good: nothing to do"]
    text = "\n".join(report.lines())
    assert "left camera: reprojection RMS 0.80 px (pose-only DLT 4.00 px)" in text
    assert "pose 3 175/- (asked 180)" in text
    assert report.to_dict()["pose_angles"][2][1] is None  # nan is not JSON


def test_advice_names_what_to_do() -> None:
    report = _report(rms_px=[4.0, 0.9], outliers=[0.3, 0.0], frames=40,
                     lengths={"shoulders": 100.0, "right upper arm": 60.0, "right forearm": 72.0,
                              "left upper arm": 75.0, "left forearm": 73.0},
                     pose_angles=[[150.0, 178.0], [176.0, 179.0], [175.0, 178.0], [92.0, 89.0]])
    text = " ".join(advise(report))
    for words in ("even light", "more slowly", "only 40 frames", "measure differently", "pose 1"):
        assert words in text
    unmeasured = _report(lengths={"shoulders": 100.0, "right upper arm": 70.0, "right forearm": 72.0,
                                  "left forearm": 73.0})
    assert any("left upper arm could not be measured" in tip for tip in advise(unmeasured))
    check(_calib(), unmeasured)  # not refused: the cameras may still be good


@pytest.mark.parametrize("calib, match", [
    (_calib(f=60.0), "focal length 60 px"),
    (_calib(cx=560.0), "principal point"),
    (_calib(z=-380.0), "behind the performer"),
    (_calib(rms=9.0), "reprojection RMS is 9.0 px"),
])
def test_degenerate_calibrations_are_refused(calib: Calibration, match: str) -> None:
    with pytest.raises(CalibrationError, match=match):
        check(calib, _report())


def test_inhuman_lengths_and_much_worse_than_previous_are_refused() -> None:
    with pytest.raises(CalibrationError, match="right forearm measures 20"):
        check(_calib(), _report(lengths={"shoulders": 100.0, "right forearm": 20.0}))
    with pytest.raises(CalibrationError, match="much worse than the previous"):
        check(_calib(rms=3.0), _report(), previous=_calib(rms=0.8))
    check(_calib(rms=1.0), _report(), previous=_calib(rms=0.8))  # a little worse is fine
