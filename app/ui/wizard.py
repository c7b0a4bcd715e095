"""The calibration wizard: cameras -> framing -> colours -> T-pose -> four poses -> result -> save.

Tracking runs in an :class:`armcap.engine.Engine` (no calibration yet: it
only tracks); the pages poll its newest snapshot with a timer and only
draw. Going Back and Next again re-runs a page (a pose is captured again).
The calibration itself is :func:`armcap.calibration.poses.calibrate_poses`
of :func:`armcap.calibration.poses.average_pose_points` over the captured
windows, as ``armcap calibrate`` does from videos.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from PySide6.QtCore import Qt, QTimer
from PySide6.QtGui import QColor, QPixmap
from PySide6.QtWidgets import (QButtonGroup, QFileDialog, QGridLayout, QHBoxLayout, QLabel,
                               QLineEdit, QListWidget, QListWidgetItem, QPushButton, QRadioButton, QSpinBox,
                               QVBoxLayout, QWidget, QWizard, QWizardPage)

from ..calibration.dlt import CalibrationError
from ..calibration.file import Calibration
from ..calibration.poses import POSE_WINDOW, average_pose_points, calibrate_poses
from ..colour import ColourModel
from ..detect import TrackingError, detect_tpose
from ..engine import Engine, Snapshot, source_opener
from ..live import CameraConfig
from ..markers import MARKERS, REFERENCE_COLOURS, RGB, format_colour, parse_colour
from .figures import PoseFigure
from .steps import POSES, CalibrationCheck, check_calibration, classify_pose, held_position, held_still, learn_colours, \
    pose_track, sample_colour
from .views import CameraView

#: Milliseconds between two polls of the engine.
POLL_MS = 30


@dataclass
class WizardState:
    """What the pages gather, shared by them."""

    cameras: tuple[CameraConfig, CameraConfig] = (CameraConfig("sim"), CameraConfig("sim"))
    colours: dict[str, RGB] = field(default_factory=lambda: {m: parse_colour(c) for m, c in REFERENCE_COLOURS.items()})
    tpose: np.ndarray | None = None  # (2, 6, 2)
    windows: list[tuple[np.ndarray, np.ndarray] | None] = field(default_factory=lambda: [None] * 4)
    size: tuple[int, int] | None = None
    calibration: Calibration | None = None
    image_points: np.ndarray | None = None
    check: CalibrationCheck | None = None


def _views(page: QWizardPage) -> tuple[CameraView, CameraView, QHBoxLayout]:
    row = QHBoxLayout()
    left, right = CameraView("left camera"), CameraView("right camera")
    row.addWidget(left)
    row.addWidget(right)
    return left, right, row


def _show(views: tuple[CameraView, CameraView], snap: Snapshot | None, colours: dict[str, RGB],
          labels: bool = False, overlay: bool = True) -> None:
    for c, view in enumerate(views):
        key = (None if snap is None else snap.seq, overlay, labels, tuple(colours.values()))
        if getattr(view, "shown_key", None) == key:
            continue  # this snapshot is on screen already
        view.shown_key = key  # type: ignore[attr-defined]
        view.set_colours(colours)
        if snap is None or c >= len(snap.images):
            view.set_frame(None)
        elif snap.state is None or not overlay:
            view.set_frame(snap.images[c])
        else:
            view.set_frame(snap.images[c], snap.state.points[c], snap.state.confidence[c], labels=labels)


class SourcePage(QWizardPage):
    """Step 1: which cameras (webcam indices, two video files, or the simulator)."""

    def __init__(self, state: WizardState) -> None:
        super().__init__()
        self.state = state
        self.setTitle("Choose the cameras")
        self.setSubTitle("Two webcams facing you from about a metre, a little apart; or two videos; "
                         "or the built-in simulated performer to try everything without cameras.")
        self.kinds = QButtonGroup(self)
        grid = QGridLayout(self)
        self.webcam, self.files, self.sim = (QRadioButton(t) for t in ("Webcams", "Video files", "Simulator"))
        self.left_index, self.right_index = QSpinBox(), QSpinBox()
        self.right_index.setValue(1)
        for box in (self.left_index, self.right_index):
            box.setMaximumWidth(90)
        self.left_file, self.right_file = QLineEdit(), QLineEdit()
        for i, (radio, a, b) in enumerate(((self.webcam, self.left_index, self.right_index),
                                           (self.files, self.left_file, self.right_file))):
            self.kinds.addButton(radio, i)
            grid.addWidget(radio, 2 * i, 0)
            for j, (label, w) in enumerate((("left", a), ("right", b))):
                grid.addWidget(QLabel(label), 2 * i + j, 1)
                grid.addWidget(w, 2 * i + j, 2)
                if isinstance(w, QLineEdit):
                    browse = QPushButton("Browse…")
                    browse.clicked.connect(lambda _=False, e=w: self._browse(e))
                    grid.addWidget(browse, 2 * i + j, 3)
        self.kinds.addButton(self.sim, 2)
        grid.addWidget(self.sim, 4, 0, 1, 3)
        self.error = QLabel("")
        self.error.setStyleSheet("color: #b00020")
        grid.addWidget(self.error, 5, 0, 1, 4)
        grid.setRowStretch(6, 1)
        grid.setColumnStretch(2, 1)
        cams = state.cameras
        (self.sim if cams[0].is_simulator else self.files if cams[0].is_file else self.webcam).setChecked(True)
        if isinstance(cams[0].source, int):
            self.left_index.setValue(cams[0].source)
            self.right_index.setValue(int(cams[1].source))
        elif cams[0].is_file:
            self.left_file.setText(str(cams[0].source))
            self.right_file.setText(str(cams[1].source))

    def _browse(self, edit: QLineEdit) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Choose a video", "", "Videos (*.mp4 *.avi *.mkv *.mov);;All files (*)")
        if path:
            edit.setText(path)

    def cameras(self) -> tuple[CameraConfig, CameraConfig]:
        """The chosen pair (raises ValueError on an empty file name)."""
        if self.sim.isChecked():
            return CameraConfig("sim"), CameraConfig("sim")
        if self.files.isChecked():
            paths = self.left_file.text().strip(), self.right_file.text().strip()
            if not all(paths):
                raise ValueError("choose a video file for each camera")
            return CameraConfig(paths[0]), CameraConfig(paths[1])
        return CameraConfig(self.left_index.value()), CameraConfig(self.right_index.value())

    def validatePage(self) -> bool:  # noqa: N802 (Qt)
        try:
            self.state.cameras = self.cameras()
        except ValueError as exc:
            self.error.setText(str(exc))
            return False
        self.error.setText("")
        return True


class FramingPage(QWizardPage):
    """Step 2: both views must frame the upper body."""

    def __init__(self, wizard: "CalibrationWizard") -> None:
        super().__init__()
        self.wiz = wizard
        self.setTitle("Frame your upper body")
        self.setSubTitle("Sit as you will sit. Both views should show your head, both shoulders, and both hands "
                         "with your arms out to the sides and straight up. Move a camera until they do.")
        self.views_ = _views(self)
        self.views = self.views_[:2]
        layout = QVBoxLayout(self)
        layout.addLayout(self.views_[2])
        self.info = QLabel("opening the cameras …")
        layout.addWidget(self.info)

    def initializePage(self) -> None:  # noqa: N802 (Qt)
        self.wiz.start_engine()

    def on_snapshot(self, snap: Snapshot | None) -> None:
        _show(self.views, snap, self.wiz.state.colours, overlay=False)
        stats = self.wiz.engine.stats() if self.wiz.engine else None
        if snap is not None:
            w, h = snap.images[0].shape[1], snap.images[0].shape[0]
            self.info.setText(f"{w}x{h} · {stats.fps:.0f} fps" if stats else "")
        elif stats is not None and stats.error:
            self.info.setText(stats.error)
        self.completeChanged.emit()

    def isComplete(self) -> bool:  # noqa: N802 (Qt)
        return self.wiz.engine is not None and self.wiz.engine.latest() is not None


class ColoursPage(QWizardPage):
    """Step 3: the markers' colours: click each in a view, or learn all six from a T-pose."""

    def __init__(self, wizard: "CalibrationWizard") -> None:
        super().__init__()
        self.wiz = wizard
        self.setTitle("Marker colours")
        self.setSubTitle("Pick a marker in the list, then click it in a view to sample its colour; or stand in a "
                         "T-pose and press “Learn all six”.")
        self.views_ = _views(self)
        self.views = self.views_[:2]
        self.list = QListWidget()
        self.list.setMaximumWidth(210)
        for name in MARKERS:
            self.list.addItem(QListWidgetItem(name.replace("_", " ")))
        self.list.setCurrentRow(0)
        self.learn = QPushButton("Learn all six from the T-pose")
        self.learn.clicked.connect(self.learn_from_tpose)
        self.reset = QPushButton("Reference colours")
        self.reset.clicked.connect(self._reset)
        side = QVBoxLayout()
        side.addWidget(self.list)
        side.addWidget(self.learn)
        side.addWidget(self.reset)
        row = QHBoxLayout()
        row.addLayout(self.views_[2], 1)
        row.addLayout(side)
        layout = QVBoxLayout(self)
        layout.addLayout(row)
        self.info = QLabel("")
        self.info.setWordWrap(True)
        layout.addWidget(self.info)
        for c, view in enumerate(self.views):
            view.clicked.connect(lambda x, y, c=c: self.sample(c, x, y))
        self._snap: Snapshot | None = None

    def initializePage(self) -> None:  # noqa: N802 (Qt)
        self.wiz.start_engine()
        self._swatches()

    def _swatches(self) -> None:
        for i, name in enumerate(MARKERS):
            pix = QPixmap(18, 18)
            pix.fill(QColor(*self.wiz.state.colours[name]))
            item = self.list.item(i)
            item.setIcon(pix)
            item.setText(f"{name.replace('_', ' ')}  {format_colour(self.wiz.state.colours[name])}")

    def _reset(self) -> None:
        self.wiz.state.colours = {m: parse_colour(c) for m, c in REFERENCE_COLOURS.items()}
        self._swatches()
        self.info.setText("Reference colours set.")

    def on_snapshot(self, snap: Snapshot | None) -> None:
        self._snap = snap
        _show(self.views, snap, self.wiz.state.colours, overlay=False)

    def sample(self, camera: int, x: float, y: float) -> None:
        """Take the colour at image pixel (x, y) of ``camera`` for the selected marker."""
        if self._snap is None:
            return
        row = max(self.list.currentRow(), 0)
        name = MARKERS[row]
        colour = sample_colour(self._snap.images[camera], x, y)
        self.wiz.state.colours[name] = colour
        self._swatches()
        self.info.setText(f"{name.replace('_', ' ')}: {format_colour(colour)} from the {('left', 'right')[camera]} view.")
        self.list.setCurrentRow((row + 1) % len(MARKERS))

    def learn_from_tpose(self) -> None:
        """Find the six markers in a T-pose with the current colours and take the colours seen there."""
        if self._snap is None:
            self.info.setText("No picture yet.")
            return
        model = ColourModel(self.wiz.state.colours)
        try:
            points = np.stack([detect_tpose(img, model, camera=c) for c, img in enumerate(self._snap.images)])
        except TrackingError as exc:
            self.info.setText(f"{exc}. Stand in a T-pose (or click each marker) and try again.")
            return
        self.wiz.state.colours = learn_colours(self._snap.images, points)
        self._swatches()
        self.info.setText("Learnt all six colours from the T-pose.")


class TPosePage(QWizardPage):
    """Step 4: tracking starts from a T-pose; the user checks the labels."""

    def __init__(self, wizard: "CalibrationWizard") -> None:
        super().__init__()
        self.wiz = wizard
        self.setTitle("T-pose")
        self.setSubTitle("Stand in a T-pose: both arms straight out to the sides. Check that each marker is "
                         "labelled right in both views, then press Next.")
        self.views_ = _views(self)
        self.views = self.views_[:2]
        layout = QVBoxLayout(self)
        layout.addLayout(self.views_[2])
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
        _show(self.views, snap, self.wiz.state.colours, labels=True)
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


class PosePage(QWizardPage):
    """Steps 5-8: one calibration pose: its picture, a countdown, capture once held still."""

    def __init__(self, wizard: "CalibrationWizard", pose: int) -> None:
        super().__init__()
        self.wiz, self.pose = wizard, pose
        name, how = POSES[pose]
        self.setTitle(f"Pose {pose + 1} of 4: {name}")
        self.setSubTitle(f"Hold {how}. Stay still when the countdown ends; it captures by itself.")
        self.views_ = _views(self)
        self.views = self.views_[:2]
        self.figure = PoseFigure(pose)
        self.figure.setFixedWidth(300)
        top = QHBoxLayout()
        top.addLayout(self.views_[2], 1)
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

    def initializePage(self) -> None:  # noqa: N802 (Qt)
        self.wiz.start_engine()  # running on; started again when coming back from the result
        self.wiz.state.windows[self.pose] = None
        self._ready_at = time.perf_counter() + self.wiz.countdown
        self.completeChanged.emit()

    def on_snapshot(self, snap: Snapshot | None) -> None:
        _show(self.views, snap, self.wiz.state.colours)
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
        pose = classify_pose(held_position(points), st.tpose) if len(points) else None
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
        st.check = check = check_calibration(st.calibration, seen)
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


class CalibrationWizard(QWizard):
    """The wizard; :attr:`saved` is called with the state on Finish.

    Args:
        save: called with the finished :class:`WizardState` (the tray saves it to the profile).
        cameras: the profile's cameras, preselected.
        colours: the profile's colours, preselected.
        countdown: seconds to get into each pose before capture is tried.
        particles: particles per marker per camera while tracking here.
        realtime: pace files and the simulator at their frame rate (default); False plays them
            as fast as tracking goes (tests).
    """

    def __init__(self, save: Callable[[WizardState], None] | None = None, *,
                 cameras: tuple[CameraConfig, CameraConfig] | None = None, colours: dict[str, RGB] | None = None,
                 countdown: float = 3.0, particles: int = 1000, realtime: bool | None = None,
                 parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("armcap: calibrate the cameras")
        self.setWizardStyle(QWizard.WizardStyle.ClassicStyle)
        self.state = WizardState()
        if cameras is not None:
            self.state.cameras = cameras
        if colours is not None:
            self.state.colours = dict(colours)
        self.save, self.countdown, self.particles, self.realtime = save, float(countdown), int(particles), realtime
        self.engine: Engine | None = None
        self._engine_key: tuple | None = None
        self.source_page = SourcePage(self.state)
        self.pose_pages = [PosePage(self, k) for k in range(4)]
        for page in (self.source_page, FramingPage(self), ColoursPage(self), TPosePage(self), *self.pose_pages,
                     ResultPage(self)):
            self.addPage(page)
        self.resize(980, 620)
        self.timer = QTimer(self)
        self.timer.setInterval(POLL_MS)
        self.timer.timeout.connect(self._poll)
        self.timer.start()

    def start_engine(self, restart: bool = False) -> Engine:
        """The tracking engine for the chosen cameras and colours (a new one when they changed)."""
        key = (self.state.cameras, tuple(sorted(self.state.colours.items())))
        if self.engine is not None and not restart and key == self._engine_key and self.engine.running:
            return self.engine
        self.stop_engine()
        self.engine = Engine(source_opener(self.state.cameras), self.state.colours, particles=self.particles,
                             realtime=self.realtime)
        self._engine_key = key
        self.engine.start()
        return self.engine

    def stop_engine(self) -> None:
        if self.engine is not None:
            self.engine.stop()

    def _poll(self) -> None:
        page = self.currentPage()
        handler = getattr(page, "on_snapshot", None)
        if handler is not None and self.engine is not None:
            handler(self.engine.latest())

    def accept(self) -> None:
        if self.save is not None and self.state.calibration is not None:
            self.save(self.state)
        self.done_cleanup()
        super().accept()

    def reject(self) -> None:
        self.done_cleanup()
        super().reject()

    def done_cleanup(self) -> None:
        self.timer.stop()
        self.stop_engine()
