"""The preview window: both camera views with the tracking, the avatar, fps and latency.

It only draws: the engine tells it (through a queued Qt signal, from the
engine thread) when a new frame is ready, and it draws the newest; a slow
timer keeps the status line current while no frames come.
:attr:`PreviewWindow.shown_fps` is how many new frames per second it actually drew.
"""

from __future__ import annotations

import time
from collections import deque
from typing import Callable

from PySide6.QtCore import QTimer, Signal
from PySide6.QtWidgets import QFileDialog, QHBoxLayout, QLabel, QPushButton, QVBoxLayout, QWidget

from ..engine import Engine, EngineStats, Snapshot
from ..fit import view_confidence
from .avatar import Avatar, AvatarError
from .avatar_view import AvatarView
from .views import CameraView

#: Milliseconds between two refreshes of the status line while no frame comes.
STATUS_MS = 250


def stats_line(stats: EngineStats, shown_fps: float | None = None) -> str:
    """One line of what the engine does, for the preview and the tray tooltip."""
    parts = [stats.status]
    if stats.running:
        parts.append(f"{stats.fps:.0f} fps")
        if shown_fps is not None:
            parts.append(f"preview {shown_fps:.0f} fps")
        parts.append(f"{stats.tracked}/6 markers")
        if stats.latency_ms == stats.latency_ms:  # not nan
            parts.append(f"latency {stats.latency_ms:.0f} ms (p99 {stats.latency_p99_ms:.0f})")
        if stats.dropped:
            parts.append(f"{stats.dropped} dropped")
        if stats.reopens:
            parts.append(f"reopened {stats.reopens}x")
    parts.append(("VMC → " + ", ".join(stats.destinations)) if stats.sending and stats.destinations else "not streaming")
    if stats.source_status:
        parts.append(stats.source_status)
    line = " · ".join(parts)
    return f"{line}\n⚠ {stats.error}" if stats.error else line


class PreviewWindow(QWidget):
    """Two camera views above the avatar, fed by an :class:`Engine`.

    Signals:
        closed(): the window was closed (the tray stops tracking that only the preview needed).

    Args:
        engine: the running (or later started) engine to show.
        avatar: the model to move (the built-in humanoid by default).
    """

    closed = Signal()
    _frame_ready = Signal()

    def __init__(self, engine: Engine, avatar: Avatar | None = None, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("armcap preview")
        self.engine = engine
        self.left, self.right = CameraView("left camera"), CameraView("right camera")
        for view in (self.left, self.right):
            view.set_colours(engine.colours)
        self.avatar_view = AvatarView(avatar)
        self.status = QLabel("starting …")
        self.status.setWordWrap(True)
        cams = QHBoxLayout()
        cams.addWidget(self.left)
        cams.addWidget(self.right)
        bottom = QHBoxLayout()
        bottom.addWidget(self.avatar_view, 1)
        row = QHBoxLayout()
        row.addWidget(self.status, 1)
        self.load_button = QPushButton("Avatar model…")
        self.load_button.setToolTip("Show your own GLB or VRM humanoid (standing in a T-pose) instead of the built-in one")
        self.load_button.clicked.connect(self.choose_avatar)
        row.addWidget(self.load_button)
        layout = QVBoxLayout(self)
        layout.addLayout(cams, 3)
        layout.addLayout(bottom, 3)
        layout.addLayout(row)
        self.resize(1000, 760)
        self.avatar_error: str | None = None
        #: Called with the path of a model loaded by the user (the tray remembers it).
        self.avatar_chosen: Callable[[str], None] | None = None
        self._seq = -1
        self._shown: deque[float] = deque(maxlen=120)
        self.frames_drawn = 0
        self._frame_ready.connect(self.poll)  # emitted in the engine thread: queued to this one
        self.engine.add_listener(self._wake)
        self.timer = QTimer(self)
        self.timer.setInterval(STATUS_MS)
        self.timer.timeout.connect(self.poll)
        self.timer.start()

    def choose_avatar(self) -> None:
        """Ask for a GLB/VRM file and show it (the built-in humanoid stays when it cannot be loaded)."""
        path, _ = QFileDialog.getOpenFileName(self, "Avatar model", "", "Humanoids (*.vrm *.glb *.gltf);;All files (*)")
        if path:
            self.load_avatar(path)

    def load_avatar(self, path: str) -> bool:
        """Show the model at ``path``; on failure keep the current one and say why in the status line."""
        try:
            self.avatar_view.avatar = Avatar.load(path)
        except AvatarError as exc:
            self.avatar_error = str(exc)
            return False
        self.avatar_error = None
        self.avatar_view.update()
        if self.avatar_chosen is not None:
            self.avatar_chosen(path)
        return True

    def _wake(self) -> None:
        """The engine's listener (engine thread): hand over to the GUI thread."""
        try:
            self._frame_ready.emit()
        except RuntimeError:  # this window's Qt object is gone: stop listening
            self.engine.remove_listener(self._wake)

    def set_engine(self, engine: Engine) -> None:
        """Show another engine (after a profile or calibration change)."""
        self.engine.remove_listener(self._wake)
        self.engine = engine
        engine.add_listener(self._wake)
        self._seq = -1
        for view in (self.left, self.right):
            view.set_colours(engine.colours)

    @property
    def shown_fps(self) -> float:
        """New frames drawn per second over the last second."""
        now = time.perf_counter()
        recent = [t for t in self._shown if t > now - 1.0]
        return (len(recent) - 1) / (recent[-1] - recent[0]) if len(recent) > 1 and recent[-1] > recent[0] else 0.0

    def poll(self) -> None:
        """Redraw when the engine has a new frame; refresh the status line."""
        snap = self.engine.latest()
        if snap is not None and snap.seq != self._seq:
            self._seq = snap.seq
            self.show_snapshot(snap)
            self._shown.append(time.perf_counter())
            self.frames_drawn += 1
        line = stats_line(self.engine.stats(), self.shown_fps)
        self.status.setText(f"{line}\n⚠ {self.avatar_error}" if self.avatar_error else line)

    def show_snapshot(self, snap: Snapshot) -> None:
        """Draw one snapshot in the views and pose the avatar."""
        state = snap.state
        for c, view in enumerate((self.left, self.right)):
            if c >= len(snap.images):
                view.set_frame(None)
                continue
            if state is None:
                view.message = "waiting for a T-pose"
                view.set_frame(snap.images[c])
                continue
            view.message = ""
            parts = snap.particles[c] if snap.particles is not None else None
            # The ring says how sure the view is, less where it shows a sliver of its marker.
            view.set_frame(snap.images[c], state.points[c], view_confidence(state.confidence[c], state.shown[c]), parts)
        if snap.result is not None:
            self.avatar_view.set_bones(snap.result.bones)
            self.avatar_view.caption = f"{snap.result.tracked}/6 markers in 3D"

    def closeEvent(self, event) -> None:  # noqa: N802 (Qt)
        self.timer.stop()
        super().closeEvent(event)
        self.closed.emit()

    def showEvent(self, event) -> None:  # noqa: N802 (Qt)
        self.timer.start()
        super().showEvent(event)
