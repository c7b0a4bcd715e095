"""The tray application: Start and Stop in its menu start and stop VMC at a real UDP receiver (offscreen)."""

from __future__ import annotations

import os
import socket
import time
from pathlib import Path

import pytest

pytest.importorskip("pytestqt")

from armcap import profiles  # noqa: E402
from armcap.engine import simulator_session  # noqa: E402
from armcap.live import CameraConfig  # noqa: E402
from armcap.markers import REFERENCE_COLOURS, parse_colour  # noqa: E402

SHOTS = os.environ.get("ARMCAP_SCREENSHOTS")



@pytest.fixture
def receiver():
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(0.05)
    yield sock
    sock.close()


@pytest.fixture
def sim_profile(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, receiver: socket.socket) -> profiles.Profile:
    monkeypatch.setenv("ARMCAP_CONFIG_DIR", str(tmp_path / "config"))
    port = receiver.getsockname()[1]
    profile = profiles.Profile("Simulator", cameras=(CameraConfig("sim"), CameraConfig("sim")),
                               colours={m: parse_colour(c) for m, c in REFERENCE_COLOURS.items()},
                               vmc=profiles.VmcSettings([f"127.0.0.1:{port}"], "default"),
                               particles=profiles.ParticleSettings(400, 30.0))
    profiles.save_profile(profile)
    profile.save_calibration(simulator_session().true_calibration())
    profiles.save_profile(profiles.Profile("Other"))
    profiles.set_active("Simulator")
    return profile


def _count(sock: socket.socket, seconds: float, qtbot) -> int:
    n, end = 0, time.perf_counter() + seconds
    while time.perf_counter() < end:
        qtbot.wait(10)
        while True:
            try:
                sock.recv(65536)
                n += 1
            except (socket.timeout, BlockingIOError):
                break
    return n


def test_start_and_stop_in_the_menu_start_and_stop_vmc(qtbot, sim_profile, receiver) -> None:
    from armcap.ui.tray import TrayController
    controller = TrayController(use_tray=False)
    qtbot.addWidget(controller.window)
    names = [a.text() for a in controller.menu.actions() if a.text()]
    for want in ("Start streaming", "Stop streaming", "Calibrate…", "Preview", "Profiles", "Settings…", "Quit"):
        assert want in names
    checked = [a.text() for a in controller.profiles_menu.actions() if a.isChecked()]
    assert checked == ["Simulator"]
    assert _count(receiver, 0.3, qtbot) == 0
    assert "not streaming" in controller.tooltip()

    controller.start_action.trigger()
    qtbot.waitUntil(lambda: controller.stats().sent > 0, timeout=20000)
    assert _count(receiver, 1.0, qtbot) > 5
    controller.refresh()
    tip = controller.tooltip()
    assert "VMC → 127.0.0.1:" in tip and "fps" in tip and "/6 markers" in tip
    assert not controller.start_action.isEnabled() and controller.stop_action.isEnabled()
    if SHOTS:
        controller.menu.adjustSize()
        controller.menu.grab().save(os.path.join(SHOTS, "tray-menu.png"))
        controller.window.grab().save(os.path.join(SHOTS, "tray-window.png"))

    controller.preview_action.trigger()  # the preview shows the running engine
    assert controller.preview.isVisible() and controller.preview.engine is controller.engine
    qtbot.waitUntil(lambda: controller.preview.frames_drawn > 0, timeout=10000)
    controller.stop_action.trigger()  # streaming stops; tracking goes on for the open preview
    _count(receiver, 0.3, qtbot)  # what was in flight
    assert _count(receiver, 0.5, qtbot) == 0 and controller.engine is not None and controller.engine.running
    controller.preview.close()  # ... and stops with it
    assert controller.engine is None
    assert _count(receiver, 0.8, qtbot) == 0
    assert controller.engine is None and "not streaming" in controller.tooltip()
    assert controller.start_action.isEnabled()
    controller.quit_action.trigger()


def test_profiles_menu_switches_the_active_profile(qtbot, sim_profile) -> None:
    from armcap.ui.tray import TrayController
    controller = TrayController(use_tray=False)
    qtbot.addWidget(controller.window)
    other = next(a for a in controller.profiles_menu.actions() if a.text() == "Other")
    other.trigger()
    assert profiles.active_name() == "Other" and controller.profile.name == "Other"
    assert [a.text() for a in controller.profiles_menu.actions() if a.isChecked()] == ["Other"]
    controller.start_action.trigger()  # not calibrated: a warning, no engine
    assert controller.engine is None and "Calibrate" in controller.last_warning
    assert "not calibrated" in controller.tooltip()
    controller.quit_action.trigger()
    assert not controller.timer.isActive()


def test_armcap_alone_without_a_display_says_so_in_one_line(monkeypatch, capsys) -> None:
    from armcap.cli import main
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM"):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    assert main([]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("armcap: error: no display found")
