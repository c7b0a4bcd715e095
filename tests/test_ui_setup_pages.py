"""The wizard's first pages on their own (pytest-qt, offscreen): choosing the cameras, sampling colours, the views."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pytestqt")


from armcap.engine_status import Snapshot  # noqa: E402
from armcap.live import CameraConfig  # noqa: E402
from armcap.markers import MARKERS  # noqa: E402
from armcap.ui.setup_pages import ColoursPage, SourcePage, ViewsPage, show_snapshot  # noqa: E402
from armcap.ui.wizard import WizardState  # noqa: E402


class StubWizard:
    """What a page asks of :class:`armcap.ui.wizard.CalibrationWizard`, without an engine."""

    def __init__(self) -> None:
        self.state = WizardState()
        self.engine = None
        self.countdown = 0.0
        self.started: list[bool] = []

    def start_engine(self, restart: bool = False) -> None:
        self.started.append(restart)

    def stop_engine(self) -> None:
        pass


def test_source_page_gives_the_chosen_pair(qtbot) -> None:
    state = WizardState()
    page = SourcePage(state)
    qtbot.addWidget(page)
    assert page.sim.isChecked() and page.cameras() == (CameraConfig("sim"), CameraConfig("sim"))
    page.files.setChecked(True)
    assert not page.validatePage() and "video file" in page.error.text()
    page.left_file.setText(" left.mp4 ")
    page.right_file.setText("right.mp4")
    assert page.validatePage() and page.error.text() == ""
    assert state.cameras == (CameraConfig("left.mp4"), CameraConfig("right.mp4"))
    page.webcam.setChecked(True)
    assert page.cameras() == (CameraConfig(0), CameraConfig(1))


def test_source_page_preselects_the_profile_cameras(qtbot) -> None:
    page = SourcePage(WizardState(cameras=(CameraConfig(2), CameraConfig(3))))
    qtbot.addWidget(page)
    assert page.webcam.isChecked() and page.cameras() == (CameraConfig(2), CameraConfig(3))
    page = SourcePage(WizardState(cameras=(CameraConfig("a.mp4"), CameraConfig("b.mp4"))))
    qtbot.addWidget(page)
    assert page.files.isChecked() and (page.left_file.text(), page.right_file.text()) == ("a.mp4", "b.mp4")


def test_colours_page_samples_a_clicked_colour(qtbot) -> None:
    wiz = StubWizard()
    page = ColoursPage(wiz)
    qtbot.addWidget(page)
    page.initializePage()
    assert wiz.started == [False]
    page.sample(0, 30, 20)  # no picture yet: nothing to sample
    assert wiz.state.colours == WizardState().colours
    image = np.zeros((48, 64, 3), np.uint8)
    image[10:30, 20:40] = (30, 200, 90)  # BGR
    page.on_snapshot(Snapshot(1, 0, 0, 0.0, [image, image]))
    page.list.setCurrentRow(2)
    page.sample(1, 30, 20)
    assert wiz.state.colours[MARKERS[2]] == (90, 200, 30)
    assert page.list.currentRow() == 3 and "right view" in page.info.text()
    page.reset.click()
    assert wiz.state.colours == WizardState().colours


def test_show_snapshot_draws_each_snapshot_once(qtbot, monkeypatch) -> None:
    page = ViewsPage(None, "views", "")  # type: ignore[arg-type]  # no wizard needed to show snapshots
    qtbot.addWidget(page)
    left, right = page.views
    drawn: list[tuple] = []
    for view in (left, right):
        qtbot.addWidget(view)
        monkeypatch.setattr(view, "set_frame", lambda *args, **kw: drawn.append(args))
    image = np.zeros((48, 64, 3), np.uint8)
    snap = Snapshot(1, 0, 0, 0.0, [image, image])
    colours = WizardState().colours
    show_snapshot((left, right), snap, colours)
    show_snapshot((left, right), snap, colours)  # on screen already
    assert len(drawn) == 2 and drawn[0][0] is image
    show_snapshot((left, right), None, colours)
    assert drawn[2:] == [(None,), (None,)]


def test_show_snapshot_rings_a_sliver_view_as_the_preview_does(qtbot) -> None:
    from armcap.fit import view_confidence
    from armcap.tracker import TrackState

    page = ViewsPage(None, "views", "")  # type: ignore[arg-type]
    qtbot.addWidget(page)
    image = np.zeros((48, 64, 3), np.uint8)
    points = np.tile(np.array([[10.0, 10.0]]), (2, 6, 1))
    confidence = np.full((2, 6), 0.8)
    shown = np.ones((2, 6))
    shown[1, 4] = 0.07  # the right camera sees a sliver of the left elbow
    state = TrackState(points=points, confidence=confidence, lost=np.zeros((2, 6), bool), shown=shown)
    show_snapshot(page.views, Snapshot(1, 0, 0, 0.0, [image, image], state=state), WizardState().colours)
    np.testing.assert_allclose(page.views[0]._confidence, 0.8)
    np.testing.assert_allclose(page.views[1]._confidence, view_confidence(confidence[1], shown[1]))
    assert page.views[1]._confidence[4] < 0.1 and page.views[1]._confidence[3] == pytest.approx(0.8)
