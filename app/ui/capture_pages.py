"""The calibration wizard's capture pages: the T-pose, the four calibration poses, the result.

Each pose page captures by itself once the pose is held still; the result
page calibrates from the captured windows (as ``armcap calibrate`` does from
videos) and shows the check. The pages are driven by
:class:`armcap.ui.wizard.CalibrationWizard`.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QHBoxLayout, QLabel, QPushButton, QVBoxLayout, QWizardPage

from ..calibration.dlt import CalibrationError
from ..calibration.poses import POSE_WINDOW, average_pose_points, calibrate_poses
from ..colour import ColourModel
from ..engine_status import Snapshot
from .figures import PoseFigure
from .setup_pages import ViewsPage, show_snapshot
from .steps import POSES, check_calibration, classify_pose, held_position, held_still, pose_track

if TYPE_CHECKING:
    from .wizard import CalibrationWizard


class TPosePage(ViewsPage):
    """Step 4: tracking starts from a T-pose; the user checks the labels."""

    def __init__(self, wizard: "CalibrationWizard") -> None:
        super().__init__(wizard, "T-pose",
                         "Stand in a T-pose: both arms straight out to the sides. Check that each marker is "
                         "labelled right in both views, then press Next.")
        layout = QVBoxLayout(self)
        layout.addLayout(self.view_row)
        row = QHBoxLayout()
        self.info = QLabel("looking for a T-pose …")
        again = QPushButton("Search again")
        again.clicked.connect(self._again)
        row.addWidget(self.info, 1)
        row.addWidget(again)
        layout.addLayout(row)

    def initializePage(self) -> None:  # noqa: N802 (Qt)
        self.wiz.state.tpose = None
        self.wiz.start_engine(restart=True)  # the new colours; the simulator starts over in its T-pose

    def _again(self) -> None:
        self.wiz.state.tpose = None
        if self.wiz.engine is not None:
            self.wiz.engine.restart_tracking()
        self.completeChanged.emit()

    def on_snapshot(self, snap: Snapshot | None) -> None:
        show_snapshot(self.views, snap, self.wiz.state.colours, labels=True)
        if snap is not None and snap.state is not None and self.wiz.state.tpose is None:
            self.wiz.state.tpose = snap.state.points.copy()
            self.wiz.state.size = (snap.images[0].shape[1], snap.images[0].shape[0])
            self.info.setText("Found all six markers in both views. If a label is wrong, press Search again.")
            self.completeChanged.emit()
        elif snap is not None and snap.state is None:
            err = self.wiz.engine.stats().error if self.wiz.engine else None
            self.info.setText(f"looking for a T-pose … {err or ''}")

    def isComplete(self) -> bool:  # noqa: N802 (Qt)
        return self.wiz.state.tpose is not None


class PosePage(ViewsPage):
    """Steps 5-8: one calibration pose: its picture, a countdown, capture once held still."""

    def __init__(self, wizard: "CalibrationWizard", pose: int) -> None:
        name, how = POSES[pose]
        super().__init__(wizard, f"Pose {pose + 1} of 4: {name}",
                         f"Hold {how}. Stay still when the countdown ends; it captures by itself.")
        self.pose = pose
        self.figure = PoseFigure(pose)
        self.figure.setFixedWidth(300)
        top = QHBoxLayout()
        top.addLayout(self.view_row, 1)
        top.addWidget(self.figure)
        layout = QVBoxLayout(self)
        layout.addLayout(top)
        row = QHBoxLayout()
        self.info = QLabel("")
        self.info.setStyleSheet("font-size: 15px")
        redo = QPushButton("Capture again")
        redo.clicked.connect(self.initializePage)
        row.addWidget(self.info, 1)
        row.addWidget(redo)
        layout.addLayout(row)
        self._ready_at = 0.0
        self._shared: list[tuple[int, int]] = []

    def initializePage(self) -> None:  # noqa: N802 (Qt)
        self.wiz.start_engine()  # running on; started again when coming back from the result
        self.wiz.state.windows[self.pose] = None
        self._shared = ColourModel(self.wiz.state.colours).shared_pairs()  # the colours are set by now
        self._ready_at = time.perf_counter() + self.wiz.countdown
        self.completeChanged.emit()

    def on_snapshot(self, snap: Snapshot | None) -> None:
        show_snapshot(self.views, snap, self.wiz.state.colours)
        st = self.wiz.state
        if st.windows[self.pose] is not None:
            return
        left = self._ready_at - time.perf_counter()
        if left > 0:
            self.info.setText(f"Get into the pose … {int(np.ceil(left))}")
            return
        engine = self.wiz.engine
        if engine is None or snap is None or snap.state is None or st.tpose is None:
            self.info.setText("Tracking is lost: stand in a T-pose for a moment to find the markers again.")
            return
        fps = engine.fps or 30.0
        _, points, conf = engine.recent(int(round(fps)))
        pose = classify_pose(held_position(points), st.tpose, self._shared) if len(points) else None
        if pose != self.pose:
            self.info.setText(f"Waiting for the {POSES[self.pose][0].lower()} …")
            return
        if not held_still(points, fps):
            self.info.setText("Hold still …")
            return
        _, points, conf = engine.recent(2 * POSE_WINDOW + 1)
        st.windows[self.pose] = (points, conf)
        self.info.setText("Captured ✓  Press Next.")
        self.completeChanged.emit()

    def isComplete(self) -> bool:  # noqa: N802 (Qt)
        return self.wiz.state.windows[self.pose] is not None


def _angle(value: float) -> str:
    return f"{value:.0f}°" if np.isfinite(value) else "not seen"


class ResultPage(QWizardPage):
    """Step 9: each camera's reprojection error, the angle check, advice; Finish saves."""

    def __init__(self, wizard: "CalibrationWizard") -> None:
        super().__init__()
        self.wiz = wizard
        self.setTitle("Result")
        self.setFinalPage(True)
        layout = QVBoxLayout(self)
        self.text = QLabel("")
        self.text.setWordWrap(True)
        self.text.setTextFormat(Qt.TextFormat.RichText)
        self.text.setAlignment(Qt.AlignmentFlag.AlignTop)
        layout.addWidget(self.text, 1)

    def initializePage(self) -> None:  # noqa: N802 (Qt)
        st = self.wiz.state
        st.calibration = st.check = None
        self.wiz.stop_engine()
        try:
            track, conf, frames = pose_track([w for w in st.windows if w is not None])
            st.image_points = average_pose_points(track, conf, frames, window=POSE_WINDOW)
            shared = ColourModel(st.colours).shared_pairs()
            st.calibration = calibrate_poses(st.image_points, st.size or (640, 480), shared=shared)
        except (CalibrationError, ValueError) as exc:
            self.setSubTitle("The poses did not give a calibration.")
            self.text.setText(f"<p>{exc}</p><p>Go Back and hold the poses again; both cameras must see both arms "
                              "in every pose.</p>")
            self.completeChanged.emit()
            return
        # The check rebuilds every tracked marker, the faint ones too (calibration kept the confident ones only).
        seen = average_pose_points(track, None, frames, window=POSE_WINDOW)
        st.check = check = check_calibration(st.calibration, seen, shared)
        rows = "".join(f"<tr><td>{name} camera</td><td>{cam.rms_px:.2f} px</td><td>{cam.n_points} points</td></tr>"
                       for name, cam in zip(("left", "right"), st.calibration.cameras))
        angles = "".join(
            f"<tr><td>{POSES[k][0]}</td><td>{_angle(a[0])}</td><td>{_angle(a[1])}</td><td>{ideal:.0f}°</td></tr>"
            for k, (a, ideal) in enumerate(zip(check.angles, (180, 180, 180, 90))))
        advice = "".join(f"<li>{a}</li>" for a in check.advice) or "<li>Looks good: press Finish to save it.</li>"
        self.setSubTitle("Reprojection error per camera, and the elbow angles of the four poses rebuilt in 3D.")
        self.text.setText(
            f"<table cellpadding='4'><tr><th align='left'>camera</th><th>RMS</th><th></th></tr>{rows}</table>"
            f"<p><table cellpadding='4'><tr><th align='left'>pose</th><th>right elbow</th><th>left elbow</th>"
            f"<th>should be</th></tr>{angles}</table></p>"
            f"<p>Mean elbow angle error {check.angle_error:.1f}°.</p><ul>{advice}</ul>")
        self.completeChanged.emit()

    def isComplete(self) -> bool:  # noqa: N802 (Qt)
        return self.wiz.state.calibration is not None
