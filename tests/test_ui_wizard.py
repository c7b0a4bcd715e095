"""The calibration wizard driven from start to a saved calibration on the simulator (pytest-qt, offscreen).

Set ARMCAP_SCREENSHOTS to a folder to save a grab of every page there.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

pytest.importorskip("pytestqt")

from PySide6.QtCore import Qt  # noqa: E402
from PySide6.QtWidgets import QWizard  # noqa: E402

from armcap.engine import simulator_session  # noqa: E402
from armcap.markers import MARKERS, REFERENCE_COLOURS, parse_colour  # noqa: E402
from armcap.ui.wizard import CalibrationWizard, ColoursPage, PosePage, ResultPage, TPosePage  # noqa: E402

SHOTS = os.environ.get("ARMCAP_SCREENSHOTS")


def _shot(widget, name: str) -> None:
    if SHOTS:
        widget.grab().save(os.path.join(SHOTS, f"{name}.png"))


def _next(qtbot, wizard: QWizard) -> None:
    page = wizard.currentPage()
    qtbot.waitUntil(page.isComplete, timeout=30000)
    wizard.button(QWizard.WizardButton.NextButton).click()


def test_wizard_runs_to_a_saved_calibration_on_the_simulator(qtbot) -> None:
    saved = []
    wizard = CalibrationWizard(saved.append, countdown=0.0, particles=400, realtime=False)
    qtbot.addWidget(wizard)
    wizard.show()
    wizard.source_page.sim.setChecked(True)
    _shot(wizard, "wizard-1-cameras")
    _next(qtbot, wizard)  # -> framing
    qtbot.waitUntil(lambda: wizard.engine.latest() is not None, timeout=20000)
    qtbot.wait(100)
    _shot(wizard, "wizard-2-framing")
    _next(qtbot, wizard)  # -> colours
    page = wizard.currentPage()
    assert isinstance(page, ColoursPage)
    qtbot.waitUntil(lambda: page._snap is not None, timeout=10000)
    # Click the left hand in the left view: its colour is sampled (the simulator's glove, shaded).
    snap = page._snap
    page.list.setCurrentRow(MARKERS.index("left_hand"))
    session = simulator_session()
    x, y = session.truth.image[snap.frame, 0, MARKERS.index("left_hand")]
    view = page.views[0]
    qtbot.mouseClick(view, Qt.MouseButton.LeftButton, pos=view.to_widget(x, y).toPoint())
    got = np.array(wizard.state.colours["left_hand"], float)
    want = np.array(parse_colour(REFERENCE_COLOURS["left_hand"]), float)
    assert np.abs(got - want).max() < 70, (got, want)  # the blue glove, lit and shaded
    assert got[2] > got[0] + 60  # blue, not the red glove or the room
    page._reset()  # back to the reference colours for the poses
    _shot(wizard, "wizard-3-colours")
    _next(qtbot, wizard)  # -> T-pose (the simulator starts over in its T-pose)
    assert isinstance(wizard.currentPage(), TPosePage)
    qtbot.waitUntil(wizard.currentPage().isComplete, timeout=20000)
    first_engine = wizard.engine
    # Back and Next again redo the step: a new search for the T-pose, the simulator from its start.
    wizard.button(QWizard.WizardButton.BackButton).click()
    assert isinstance(wizard.currentPage(), ColoursPage)
    wizard.button(QWizard.WizardButton.NextButton).click()
    assert wizard.state.tpose is None and not wizard.currentPage().isComplete()
    assert wizard.engine is not first_engine and not first_engine.running
    qtbot.waitUntil(wizard.currentPage().isComplete, timeout=20000)
    qtbot.wait(60)
    _shot(wizard, "wizard-4-tpose")
    for k in range(4):
        _next(qtbot, wizard)
        page = wizard.currentPage()
        assert isinstance(page, PosePage) and page.pose == k
        qtbot.waitUntil(page.isComplete, timeout=40000)
        _shot(wizard, f"wizard-{5 + k}-pose{k + 1}")
    _next(qtbot, wizard)
    result = wizard.currentPage()
    assert isinstance(result, ResultPage)
    assert result.isComplete(), result.text.text()
    calib = wizard.state.calibration
    assert [cam.rms_px for cam in calib.cameras] == pytest.approx([0, 0], abs=4.0)
    assert wizard.state.check.angle_error < 15.0
    _shot(wizard, "wizard-9-result")
    wizard.button(QWizard.WizardButton.FinishButton).click()
    assert saved and saved[0].calibration is calib
    assert not wizard.engine.running
