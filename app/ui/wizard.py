"""The calibration wizard: cameras -> framing -> colours -> T-pose -> four poses -> result -> save.

Tracking runs in an :class:`armcap.engine.Engine` (no calibration yet: it
only tracks); the pages poll its newest snapshot with a timer and only
draw. Going Back and Next again re-runs a page (a pose is captured again).
The calibration itself is :func:`armcap.calibration.poses.calibrate_poses`
of :func:`armcap.calibration.poses.average_pose_points` over the captured
windows, as ``armcap calibrate`` does from videos.

The pages are in :mod:`.setup_pages` (cameras, framing, colours) and
:mod:`.capture_pages` (T-pose, poses, result); this module holds what they
gather and the wizard that runs them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QWidget, QWizard

from ..calibration.file import Calibration
from ..engine import Engine, source_opener
from ..live import CameraConfig
from ..markers import REFERENCE_COLOURS, RGB, parse_colour
from .capture_pages import PosePage, ResultPage, TPosePage
from .setup_pages import ColoursPage, FramingPage, SourcePage
from .steps import CalibrationCheck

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


__all__ = ["POLL_MS", "CalibrationWizard", "ColoursPage", "FramingPage", "PosePage", "ResultPage", "SourcePage",
           "TPosePage", "WizardState"]
