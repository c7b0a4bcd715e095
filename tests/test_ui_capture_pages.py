"""The wizard's capture pages on their own (pytest-qt, offscreen): the T-pose found, a pose waiting, no calibration."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pytestqt")

from armcap.engine_status import Snapshot  # noqa: E402
from armcap.tracker import TrackState  # noqa: E402
from armcap.ui.capture_pages import PosePage, ResultPage, TPosePage  # noqa: E402
from armcap.ui.wizard import WizardState  # noqa: E402

IMAGE = np.zeros((48, 64, 3), np.uint8)


class StubWizard:
    """What a page asks of :class:`armcap.ui.wizard.CalibrationWizard`, without an engine."""

    def __init__(self, countdown: float = 0.0) -> None:
        self.state = WizardState()
        self.engine = None
        self.countdown = countdown
        self.started: list[bool] = []
        self.stopped = 0

    def start_engine(self, restart: bool = False) -> None:
        self.started.append(restart)

    def stop_engine(self) -> None:
        self.stopped += 1


def test_tpose_page_keeps_the_first_tracked_pose(qtbot) -> None:
    wiz = StubWizard()
    page = TPosePage(wiz)
    qtbot.addWidget(page)
    page.initializePage()
    assert wiz.started == [True] and not page.isComplete()
    page.on_snapshot(Snapshot(1, 0, 0, 0.0, [IMAGE, IMAGE]))
    assert "looking for a T-pose" in page.info.text() and not page.isComplete()
    points = np.full((2, 6, 2), 20.0)
    state = TrackState(points=points, confidence=np.ones((2, 6)), lost=np.zeros((2, 6), bool), shown=np.ones((2, 6)))
    page.on_snapshot(Snapshot(2, 0, 0, 0.0, [IMAGE, IMAGE], state=state))
    assert page.isComplete() and wiz.state.size == (64, 48)
    np.testing.assert_array_equal(wiz.state.tpose, points)
    assert wiz.state.tpose is not points


def test_pose_page_counts_down_then_waits_for_tracking(qtbot) -> None:
    wiz = StubWizard(countdown=5.0)
    page = PosePage(wiz, 1)
    qtbot.addWidget(page)
    page.initializePage()
    assert wiz.started == [False] and not page.isComplete()
    page.on_snapshot(None)
    assert page.info.text().startswith("Get into the pose")
    wiz.countdown = 0.0
    page.initializePage()
    page.on_snapshot(None)
    assert "Tracking is lost" in page.info.text()
    wiz.state.windows[1] = (np.zeros((3, 2, 6, 2)), np.ones((3, 2, 6)))
    assert page.isComplete()
    page.initializePage()  # "Capture again"
    assert wiz.state.windows[1] is None and not page.isComplete()


def test_result_page_without_the_poses_gives_no_calibration(qtbot) -> None:
    wiz = StubWizard()
    page = ResultPage(wiz)
    qtbot.addWidget(page)
    page.initializePage()
    assert wiz.stopped == 1 and not page.isComplete() and wiz.state.calibration is None
    assert "did not give a calibration" in page.subTitle() and "Go Back" in page.text.text()
