"""The calibration wizard's first pages: the cameras, framing the upper body, the marker colours.

Also what every page with pictures shares: :class:`ViewsPage`, the pair of
camera views, and :func:`show_snapshot`. The pages are driven by
:class:`armcap.ui.wizard.CalibrationWizard`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from PySide6.QtGui import QColor, QPixmap
from PySide6.QtWidgets import (QButtonGroup, QFileDialog, QGridLayout, QHBoxLayout, QLabel, QLineEdit, QListWidget,
                               QListWidgetItem, QPushButton, QRadioButton, QSpinBox, QVBoxLayout, QWizardPage)

from ..colour import ColourModel
from ..detect import TrackingError, detect_tpose
from ..engine_status import Snapshot
from ..fit import view_confidence
from ..live import CameraConfig
from ..markers import MARKERS, REFERENCE_COLOURS, RGB, format_colour, parse_colour
from .steps import learn_colours, sample_colour
from .views import CameraView

if TYPE_CHECKING:
    from .wizard import CalibrationWizard, WizardState


class ViewsPage(QWizardPage):
    """A wizard step that shows both cameras: :attr:`views` (left, right), side by side in :attr:`view_row`
    for the page to lay out.

    Args:
        wizard: the wizard the page belongs to (:attr:`wiz`).
        title, subtitle: what the page says at its top.
    """

    def __init__(self, wizard: "CalibrationWizard", title: str, subtitle: str) -> None:
        super().__init__()
        self.wiz = wizard
        self.setTitle(title)
        self.setSubTitle(subtitle)
        self.views = (CameraView("left camera"), CameraView("right camera"))
        self.view_row = QHBoxLayout()
        for view in self.views:
            self.view_row.addWidget(view)


def show_snapshot(views: tuple[CameraView, CameraView], snap: Snapshot | None, colours: dict[str, RGB],
                  labels: bool = False, overlay: bool = True) -> None:
    """Show ``snap``'s images (tracked markers over them, with ``overlay``) unless they are on screen already."""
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
            # The same rings as the preview's: less sure where a view shows a sliver of its marker.
            view.set_frame(snap.images[c], snap.state.points[c],
                           view_confidence(snap.state.confidence[c], snap.state.shown[c]), labels=labels)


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


class FramingPage(ViewsPage):
    """Step 2: both views must frame the upper body."""

    def __init__(self, wizard: "CalibrationWizard") -> None:
        super().__init__(wizard, "Frame your upper body",
                         "Sit as you will sit. Both views should show your head, both shoulders, and both hands "
                         "with your arms out to the sides and straight up. Move a camera until they do.")
        layout = QVBoxLayout(self)
        layout.addLayout(self.view_row)
        self.info = QLabel("opening the cameras …")
        layout.addWidget(self.info)

    def initializePage(self) -> None:  # noqa: N802 (Qt)
        self.wiz.start_engine()

    def on_snapshot(self, snap: Snapshot | None) -> None:
        show_snapshot(self.views, snap, self.wiz.state.colours, overlay=False)
        stats = self.wiz.engine.stats() if self.wiz.engine else None
        if snap is not None:
            w, h = snap.images[0].shape[1], snap.images[0].shape[0]
            self.info.setText(f"{w}x{h} · {stats.fps:.0f} fps" if stats else "")
        elif stats is not None and stats.error:
            self.info.setText(stats.error)
        self.completeChanged.emit()

    def isComplete(self) -> bool:  # noqa: N802 (Qt)
        return self.wiz.engine is not None and self.wiz.engine.latest() is not None


class ColoursPage(ViewsPage):
    """Step 3: the markers' colours: click each in a view, or learn all six from a T-pose."""

    def __init__(self, wizard: "CalibrationWizard") -> None:
        super().__init__(wizard, "Marker colours",
                         "Pick a marker in the list, then click it in a view to sample its colour; or stand in a "
                         "T-pose and press “Learn all six”.")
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
        row.addLayout(self.view_row, 1)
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
        show_snapshot(self.views, snap, self.wiz.state.colours, overlay=False)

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
