"""The tray application (``armcap`` with no arguments).

A QSystemTrayIcon whose menu has Start/Stop streaming, Calibrate…,
Preview, Profiles (the active one checked), Settings… and Quit; its tooltip
and icon show the state. Where the desktop has no tray, the same actions
are buttons and a menu in a small main window. The controller keeps the
active profile (:mod:`armcap.profiles`) and one :class:`armcap.engine.Engine`.
"""

from __future__ import annotations

import sys
from typing import Any

from PySide6.QtCore import QObject, QPointF, Qt, QTimer
from PySide6.QtGui import QAction, QActionGroup, QColor, QIcon, QPainter, QPen, QPixmap
from PySide6.QtWidgets import (QApplication, QHBoxLayout, QInputDialog, QLabel, QMenu, QMessageBox,
                               QPushButton, QSystemTrayIcon, QVBoxLayout, QWidget)

from .. import profiles
from ..engine import Engine, EngineStats, source_opener
from ..errors import ArmcapError
from ..markers import REFERENCE_COLOURS, parse_colour
from .preview import PreviewWindow, stats_line

#: Milliseconds between two refreshes of the tooltip, icon and window.
REFRESH_MS = 500


def state_icon(stats: EngineStats | None, size: int = 64) -> QIcon:
    """The tray icon: a stick figure on a disc, green streaming, amber on a problem, grey idle."""
    pix = QPixmap(size, size)
    pix.fill(Qt.GlobalColor.transparent)
    p = QPainter(pix)
    p.setRenderHint(QPainter.RenderHint.Antialiasing, True)
    if stats is not None and stats.running and stats.error:
        disc = QColor(230, 150, 30)
    elif stats is not None and stats.sending:
        disc = QColor(40, 170, 90)
    elif stats is not None and stats.running:
        disc = QColor(60, 120, 200)
    else:
        disc = QColor(120, 124, 130)
    p.setPen(Qt.PenStyle.NoPen)
    p.setBrush(disc)
    p.drawEllipse(2, 2, size - 4, size - 4)
    ink = QPen(QColor(255, 255, 255), size / 12.0)
    ink.setCapStyle(Qt.PenCapStyle.RoundCap)
    p.setPen(ink)
    s = size / 64.0
    p.setBrush(QColor(255, 255, 255))
    p.drawEllipse(QPointF(32 * s, 18 * s), 6 * s, 6 * s)
    p.drawLine(QPointF(32 * s, 26 * s), QPointF(32 * s, 46 * s))
    up = stats is not None and stats.sending
    for sign in (-1, 1):  # arms: raised while streaming, out to the sides otherwise
        p.drawLine(QPointF(32 * s, 30 * s), QPointF((32 + sign * 11) * s, 30 * s))
        p.drawLine(QPointF((32 + sign * 11) * s, 30 * s), QPointF((32 + sign * 20) * s, (18 if up else 30) * s))
    p.end()
    return QIcon(pix)


class ControlWindow(QWidget):
    """The tray's controls as a small window, for desktops without a system tray."""

    def __init__(self, controller: "TrayController") -> None:
        super().__init__()
        self.setWindowTitle("armcap")
        layout = QVBoxLayout(self)
        self.status = QLabel("")
        self.status.setWordWrap(True)
        self.status.setMinimumHeight(3 * self.fontMetrics().height() + 6)
        self.status.setAlignment(Qt.AlignmentFlag.AlignTop | Qt.AlignmentFlag.AlignLeft)
        self.setMinimumWidth(600)
        layout.addWidget(self.status)
        row = QHBoxLayout()
        for action in (controller.start_action, controller.stop_action, controller.calibrate_action,
                       controller.preview_action, controller.settings_action):
            button = QPushButton(action.text())
            button.clicked.connect(action.trigger)
            action.changed.connect(lambda b=button, a=action: b.setEnabled(a.isEnabled()))
            row.addWidget(button)
        layout.addLayout(row)
        profiles_button = QPushButton("Profiles")
        profiles_button.setMenu(controller.profiles_menu)
        quit_button = QPushButton("Quit")
        quit_button.clicked.connect(controller.quit_action.trigger)
        bottom = QHBoxLayout()
        bottom.addWidget(profiles_button)
        bottom.addStretch(1)
        bottom.addWidget(quit_button)
        layout.addLayout(bottom)

    def closeEvent(self, event: Any) -> None:  # noqa: N802 (Qt): closing the window quits, as Quit does
        QApplication.instance().quit()
        super().closeEvent(event)


class TrayController(QObject):
    """The application: the menu's actions, the active profile, the engine.

    Args:
        use_tray: force the tray (True) or the window (False); default: the tray where the desktop has one.
        realtime: passed to the engine (None: pace files and the simulator at their rate).
    """

    def __init__(self, use_tray: bool | None = None, realtime: bool | None = None) -> None:
        super().__init__()
        self.realtime = realtime
        self.profile = profiles.active_profile()
        self.engine: Engine | None = None
        self.preview: PreviewWindow | None = None
        self.wizard: Any = None
        self.last_warning: str | None = None
        self.menu = QMenu()
        self.start_action = QAction("Start streaming", self)
        self.stop_action = QAction("Stop streaming", self)
        self.calibrate_action = QAction("Calibrate…", self)
        self.preview_action = QAction("Preview", self)
        self.settings_action = QAction("Settings…", self)
        self.quit_action = QAction("Quit", self)
        self.profiles_menu = QMenu("Profiles")
        self.profile_group = QActionGroup(self)
        self.start_action.triggered.connect(self.start_streaming)
        self.stop_action.triggered.connect(self.stop_streaming)
        self.calibrate_action.triggered.connect(self.calibrate)
        self.preview_action.triggered.connect(self.show_preview)
        self.settings_action.triggered.connect(self.edit_settings)
        self.quit_action.triggered.connect(self.quit)
        self.status_action = QAction("", self)
        self.status_action.setEnabled(False)
        for item in (self.status_action, None, self.start_action, self.stop_action, None, self.calibrate_action,
                     self.preview_action, self.profiles_menu, self.settings_action, None, self.quit_action):
            if item is None:
                self.menu.addSeparator()
            elif isinstance(item, QMenu):
                self.menu.addMenu(item)
            else:
                self.menu.addAction(item)
        self._fill_profiles()
        tray = QSystemTrayIcon.isSystemTrayAvailable() if use_tray is None else use_tray
        self.tray: QSystemTrayIcon | None = None
        self.window: ControlWindow | None = None
        if tray:
            self.tray = QSystemTrayIcon(state_icon(None))
            self.tray.setContextMenu(self.menu)
            self.tray.show()
        self.timer = QTimer(self)
        self.timer.setInterval(REFRESH_MS)
        self.timer.timeout.connect(self.refresh)
        if not tray:
            self.window = ControlWindow(self)
            self.window.destroyed.connect(self._window_gone)
            self.window.show()
        self.timer.start()
        self.refresh()

    # -- profiles ----------------------------------------------------------------------

    def _fill_profiles(self) -> None:
        self.profiles_menu.clear()
        for action in self.profile_group.actions():
            self.profile_group.removeAction(action)
        for name in profiles.list_profiles():
            action = QAction(name, self, checkable=True)
            action.setChecked(name == self.profile.name)
            action.triggered.connect(lambda _=False, n=name: self.use_profile(n))
            self.profile_group.addAction(action)
            self.profiles_menu.addAction(action)
        self.profiles_menu.addSeparator()
        new = QAction("New profile…", self)
        new.triggered.connect(self.new_profile)
        self.profiles_menu.addAction(new)

    def use_profile(self, name: str) -> None:
        """Make ``name`` the active profile (streaming restarts with it)."""
        was_sending = self.engine is not None and self.engine.sending
        self._stop_engine()
        profiles.set_active(name)
        self.profile = profiles.load_profile(name)
        self._fill_profiles()
        if was_sending:
            self.start_streaming()
        self.refresh()

    def new_profile(self) -> None:
        name, ok = QInputDialog.getText(None, "New profile", "Name of the new profile:")
        if not ok or not name.strip():
            return
        try:
            profiles.save_profile(profiles.Profile(profiles.check_name(name.strip()), cameras=self.profile.cameras,
                                                   colours=self.profile.colours))
        except ArmcapError as exc:
            self._warn(str(exc))
            return
        self.use_profile(name.strip())

    # -- the engine ----------------------------------------------------------------------

    def _colours(self) -> dict:
        return dict(self.profile.colours) if self.profile.colours else \
            {m: parse_colour(c) for m, c in REFERENCE_COLOURS.items()}

    def _sender_factory(self, destinations: list[tuple[str, int]]) -> Any:
        from ..protocol.presets import PresetError, get_preset
        from ..protocol.sender import open_stream
        try:
            preset = get_preset(self.profile.vmc.receiver)
        except PresetError:
            preset = get_preset("default")
        return open_stream(destinations, preset)

    def _engine(self) -> Engine | None:
        """The running engine for the active profile, started if needed (None without a calibration)."""
        if self.engine is not None and self.engine.running:
            return self.engine
        try:
            calib = self.profile.load_calibration()
        except ArmcapError as exc:
            self._warn(str(exc))
            return None
        from ..protocol.sender import parse_destination
        self.engine = Engine(
            source_opener(self.profile.cameras), self._colours(), calib,
            destinations=[parse_destination(d) for d in self.profile.vmc.destinations],
            pipeline_options=self.profile.pipeline_options(), sender_factory=self._sender_factory,
            realtime=self.realtime)
        self.engine.start()
        if self.preview is not None:
            self.preview.set_engine(self.engine)
        return self.engine

    def start_streaming(self) -> None:
        """Start tracking (if not yet) and send VMC."""
        if not self.profile.has_calibration:
            self._warn("This profile is not calibrated yet: choose Calibrate… first.")
            return
        engine = self._engine()
        if engine is not None:
            engine.set_sending(True)
        self.refresh()

    def stop_streaming(self) -> None:
        """Stop sending VMC (tracking goes on while the preview is open)."""
        if self.engine is not None:
            self.engine.set_sending(False)
            if self.preview is None or not self.preview.isVisible():
                self._stop_engine()
        self.refresh()

    def _stop_engine(self) -> None:
        if self.engine is not None:
            self.engine.stop()
            self.engine = None

    def show_preview(self) -> None:
        """Open the preview (tracking starts if it was not running)."""
        if not self.profile.has_calibration:
            self._warn("This profile is not calibrated yet: choose Calibrate… first.")
            return
        engine = self._engine()
        if engine is None:
            return
        if self.preview is None:
            self.preview = PreviewWindow(engine)
            self.preview.avatar_chosen = self._remember_avatar
            self.preview.closed.connect(self._preview_closed)
            try:
                saved = profiles.load_settings().get("avatar")
            except ArmcapError:
                saved = None
            if isinstance(saved, str):
                self.preview.load_avatar(saved)
        else:
            self.preview.set_engine(engine)
        self.preview.show()
        self.preview.raise_()

    def _preview_closed(self) -> None:
        if self.engine is not None and not self.engine.sending:
            self._stop_engine()  # it only tracked for the preview
        self.refresh()

    def _remember_avatar(self, path: str) -> None:
        try:
            settings = profiles.load_settings()
            settings["avatar"] = path
            profiles.save_settings(settings)
        except ArmcapError as exc:
            self._warn(str(exc))

    def calibrate(self) -> None:
        """Open the calibration wizard (streaming stops while it runs: it needs the cameras)."""
        from .wizard import CalibrationWizard
        self._stop_engine()
        self.wizard = CalibrationWizard(self.save_calibration, cameras=self.profile.cameras,
                                        colours=self.profile.colours, realtime=self.realtime)
        self.wizard.show()

    def save_calibration(self, state: Any) -> None:
        """Save what the wizard found (cameras, colours, calibration) into the active profile."""
        from dataclasses import replace
        self.profile = replace(self.profile, cameras=state.cameras, colours=dict(state.colours))
        try:
            profiles.save_profile(self.profile)
            self.profile.save_calibration(state.calibration)
        except ArmcapError as exc:
            self._warn(str(exc))
        self.refresh()

    def edit_settings(self) -> None:
        from .settings import SettingsDialog
        dialog = SettingsDialog(self.profile)
        if dialog.exec():
            self.profile = dialog.result_profile()
            try:
                profiles.save_profile(self.profile)
            except ArmcapError as exc:
                self._warn(str(exc))
            if self.engine is not None:
                was_sending = self.engine.sending
                self._stop_engine()
                if was_sending:
                    self.start_streaming()

    def _window_gone(self) -> None:
        self.timer.stop()
        self.window = None
        self._stop_engine()

    def quit(self) -> None:
        self.timer.stop()
        self._stop_engine()
        if self.tray is not None:
            self.tray.hide()
        QApplication.instance().quit()

    # -- state shown -----------------------------------------------------------------------

    def stats(self) -> EngineStats:
        return self.engine.stats() if self.engine is not None else EngineStats(
            destinations=list(self.profile.vmc.destinations))

    def tooltip(self) -> str:
        """What the tray's tooltip says: profile, streaming or not, fps, markers, where VMC goes."""
        stats = self.stats()
        head = f"armcap · {self.profile.name}"
        if not self.profile.has_calibration:
            return f"{head}\nnot calibrated: choose Calibrate…"
        if not stats.running:
            return f"{head}\nnot streaming (VMC → {', '.join(self.profile.vmc.destinations)})"
        return f"{head}\n{stats_line(stats)}"

    def refresh(self) -> None:
        stats = self.stats()
        sending = stats.sending
        self.start_action.setEnabled(not sending)
        self.stop_action.setEnabled(sending)
        text = self.tooltip()
        self.status_action.setText(text.split("\n")[1] if "\n" in text else text)
        if self.tray is not None:
            self.tray.setToolTip(text)
            self.tray.setIcon(state_icon(stats))
        if self.window is not None:
            self.window.status.setText(text)
            self.window.setWindowIcon(state_icon(stats))

    def _warn(self, message: str) -> None:
        """Tell the user (a tray balloon, a message box, or stderr offscreen); kept in :attr:`last_warning`."""
        self.last_warning = message
        if self.tray is not None:
            self.tray.showMessage("armcap", message, QSystemTrayIcon.MessageIcon.Warning)
        elif self.window is not None and QApplication.platformName() != "offscreen":
            QMessageBox.warning(self.window, "armcap", message)
        else:
            print(f"armcap: {message}", file=sys.stderr)


def run(argv: list[str] | None = None) -> int:
    """Run the tray application until Quit; returns the exit status."""
    app = QApplication.instance() or QApplication(argv or sys.argv[:1])
    app.setApplicationName("armcap")
    app.setQuitOnLastWindowClosed(False)
    controller = TrayController()
    app.aboutToQuit.connect(controller._stop_engine)
    return int(app.exec())


__all__ = ["ControlWindow", "TrayController", "run", "state_icon"]
