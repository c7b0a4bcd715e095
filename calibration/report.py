"""The calibration report: what the user can act on, and the refusal of a bad calibration.

A report holds, per camera, the reprojection RMS of the pose-only DLT and of
the refined cameras, the focal length and distortion found, the measured
segment lengths (body units, shoulder width 100), the angle check (the elbow
angles the refined cameras measure in the four held poses: 180, 180, 180
and 90 degrees when held as asked), and plain advice. :func:`check`
refuses a calibration that is degenerate or much worse than a previous one.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from .bundle_problem import SEGMENT_NAMES
from .dlt import CalibrationError
from .file import Calibration, camera_name
from .poses import MOTION_CONFIDENCE

#: The elbow angle (degrees) of each pose as asked: straight, straight, straight, bent 90.
POSE_ANGLES = (180.0, 180.0, 180.0, 90.0)
#: Reprojection RMS (px) above which a refined calibration is refused.
MAX_RMS_PX = 6.0
#: ... above which the report advises to look at the tracking.
NOISY_RMS_PX = 3.0
#: Fraction of dropped (mistracked) observations above which the report says so.
MANY_OUTLIERS = 0.1
#: Fewest frames the advice asks for.
FEW_FRAMES = 100
#: A pose's elbow angle this far (degrees) from the asked one is pointed out.
POSE_OFF_DEG = 12.0
#: Arm segments as a fraction of the shoulder width outside this range: refused.
SEGMENT_RANGE = (0.45, 1.1)
#: A new calibration whose worse camera's RMS exceeds the previous one's by this factor (and 0.5 px) is refused.
WORSE_FACTOR = 1.5


@dataclass
class CalibrationReport:
    """What a calibration measured (see the module docstring).

    Attributes:
        method: the calibration's method.
        rms_px: per camera, RMS reprojection error of the refined cameras (kept observations).
        rms_pose_dlt_px: per camera, the pose-only DLT's RMS on the pose points.
        outliers: per camera, the fraction of observations dropped as mistracked.
        focal_px, k1, k2: per camera.
        lengths: segment name -> length in body units (shoulders 100).
        pose_angles: per pose, the measured (right, left) elbow angles in degrees (nan = not seen).
        frames: motion frames adjusted.
        seconds: time the refinement took.
        advice: plain sentences, the most important first.
    """

    method: str
    rms_px: list[float]
    rms_pose_dlt_px: list[float]
    outliers: list[float]
    focal_px: list[float]
    k1: list[float]
    k2: list[float]
    lengths: dict[str, float]
    pose_angles: list[list[float]]
    frames: int
    seconds: float
    advice: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON (nan as None), for the calibration file's ``report``."""
        def clean(v: Any) -> Any:
            if isinstance(v, float):
                return None if not np.isfinite(v) else round(v, 4)
            if isinstance(v, list):
                return [clean(x) for x in v]
            if isinstance(v, dict):
                return {k: clean(x) for k, x in v.items()}
            return v
        return clean(asdict(self))

    def lines(self) -> list[str]:
        """The report as lines of text for the terminal."""
        out = []
        for k, rms in enumerate(self.rms_px):
            out.append(f"{camera_name(k)} camera: reprojection RMS {rms:.2f} px (pose-only DLT {self.rms_pose_dlt_px[k]:.2f} px), "
                       f"focal {self.focal_px[k]:.0f} px, k1 {self.k1[k]:+.3f}, k2 {self.k2[k]:+.3f}, "
                       f"{100 * self.outliers[k]:.1f}% observations dropped")
        out.append("segment lengths (shoulder width 100): "
                   + ", ".join(f"{name} {value:.1f}" for name, value in self.lengths.items()))
        angles = []
        for k, ((right, left), want) in enumerate(zip(self.pose_angles, POSE_ANGLES)):
            angles.append(f"pose {k + 1} {_deg(right)}/{_deg(left)} (asked {want:.0f})")
        out.append("angle check, elbow angles right/left: " + ", ".join(angles))
        out.append(f"refined from {self.frames} frames of free motion in {self.seconds:.1f} s")
        out.extend(self.advice)
        return out


def _deg(v: float) -> str:
    return "-" if not np.isfinite(v) else f"{v:.0f}"


def advise(report: CalibrationReport) -> list[str]:
    """Plain advice for a report: what to do when it is poor, or that it is good."""
    tips = []
    worst = max(report.rms_px)
    if worst > NOISY_RMS_PX:
        tips.append(f"advice: the markers are tracked with {worst:.1f} px of error; give the room even light, "
                    "keep the markers' colours away from the background, and calibrate again")
    if max(report.outliers) > MANY_OUTLIERS:
        tips.append("advice: many frames were mistracked; move the arms more slowly and keep them in both "
                    "cameras' view during the free motion")
    if report.frames < FEW_FRAMES:
        tips.append(f"advice: only {report.frames} frames of free motion were usable; move both arms through "
                    "the whole space in front of you for 10-20 seconds")
    lengths = report.lengths
    unmeasured = [name for name in SEGMENT_NAMES[1:] if name not in lengths]  # the shoulders are the gauge
    if unmeasured:
        their = "its" if len(unmeasured) == 1 else "their"
        tips.append(f"advice: the {' and '.join(unmeasured)} could not be measured: {their} markers were not "
                    f"both tracked surely (confidence {MOTION_CONFIDENCE} or more) in both cameras during the free motion; keep "
                    "both arms in both cameras' view, check the markers' colours and the light, and calibrate again")
    sides = [(lengths.get("right upper arm"), lengths.get("left upper arm")),
             (lengths.get("right forearm"), lengths.get("left forearm"))]
    if any(a and b and abs(a - b) > 0.1 * (a + b) / 2 for a, b in sides):
        tips.append("advice: the left and right arms measure differently by over 10%; check that each band "
                    "sits on its joint and calibrate again")
    for k, (angles, want) in enumerate(zip(report.pose_angles, POSE_ANGLES)):
        off = [abs(a - want) for a in angles if np.isfinite(a)]
        if off and max(off) > POSE_OFF_DEG:
            tips.append(f"advice: in pose {k + 1} the elbows were measured {max(off):.0f} degrees from the asked "
                        f"{want:.0f}; the body axes come from the poses: hold them as shown if the avatar leans")
    if not tips:
        tips.append("calibration is good: nothing to do")
    return tips


def check(calib: Calibration, report: CalibrationReport | None = None, previous: Calibration | None = None) -> None:
    """Refuse a degenerate calibration, or one much worse than ``previous``.

    Args:
        calib: the new calibration.
        report: its report (segment lengths are checked when given).
        previous: an earlier calibration of the same cameras, if any.

    Raises:
        CalibrationError: one line saying what is wrong and what to do.
    """
    for k, cam in enumerate(calib.cameras):
        name = f"{camera_name(k)} camera"
        w, h = cam.size
        model = cam.camera
        if model is not None:
            if not 0.25 * w <= model.f <= 4.0 * w:
                raise CalibrationError(f"refusing the calibration: the {name}'s focal length {model.f:.0f} px is "
                                       f"not a webcam's ({0.25 * w:.0f}-{4 * w:.0f} px); the motion did not fix it")
            if abs(model.cx - w / 2) > 0.25 * w or abs(model.cy - h / 2) > 0.25 * h:
                raise CalibrationError(f"refusing the calibration: the {name}'s principal point "
                                       f"({model.cx:.0f}, {model.cy:.0f}) is far from the image centre")
            if abs(model.k1) > 0.5 or abs(model.k2) > 0.5:
                raise CalibrationError(f"refusing the calibration: the {name}'s lens distortion "
                                       f"(k1 {model.k1:+.2f}, k2 {model.k2:+.2f}) is implausible")
            if model.centre[2] <= 0:
                raise CalibrationError(f"refusing the calibration: the {name} comes out behind the performer")
            if cam.rms_px > MAX_RMS_PX:
                raise CalibrationError(f"refusing the calibration: the {name}'s reprojection RMS is {cam.rms_px:.1f} px "
                                       f"(at most {MAX_RMS_PX:g}); check the tracking and calibrate again")
    if report is not None:
        lo, hi = SEGMENT_RANGE
        for seg, value in report.lengths.items():
            if seg != "shoulders" and not lo * 100 <= value <= hi * 100:
                raise CalibrationError(f"refusing the calibration: the {seg} measures {value:.0f} (shoulder width 100), "
                                       "not a human proportion; the markers were mistracked")
    if previous is not None and len(previous.cameras) == len(calib.cameras):
        new = max(cam.rms_px for cam in calib.cameras)
        old = max(cam.rms_px for cam in previous.cameras)
        if new > WORSE_FACTOR * old + 0.5:
            raise CalibrationError(f"refusing the calibration: its reprojection RMS {new:.2f} px is much worse than "
                                   f"the previous calibration's {old:.2f} px; keep the previous one or calibrate again")
