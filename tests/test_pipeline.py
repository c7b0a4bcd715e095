"""The pipeline's 3D stage on exact views: markers placed from one view, frame after frame."""

from __future__ import annotations

import numpy as np

from armcap.calibration.file import Calibration, CameraCalibration, now_iso
from armcap.calibration.triangulate import project_all
from armcap.markers import MARKERS, REFERENCE_COLOURS, parse_colour
from armcap.pipeline import RECENT, Pipeline
from armcap.tracker import TrackState

COLOURS = {name: parse_colour(REFERENCE_COLOURS[name]) for name in MARKERS}
#: Both arms held out and bent: right_hand .. left_hand, body units, the nominal segment lengths.
BODY = np.array([[-125.0, -50.0, 40.0], [-110.0, 0.0, 40.0], [-50.0, 0.0, 0.0],
                 [50.0, 0.0, 0.0], [110.0, 0.0, 40.0], [125.0, -50.0, 40.0]])


def _state(params: np.ndarray, hide: tuple[int, int] | None = None) -> TrackState:
    """Exact views of BODY, with one (camera, marker) lost."""
    points = project_all(params, BODY)
    lost = np.zeros((2, 6), bool)
    if hide is not None:
        points[hide], lost[hide] = np.nan, True
    return TrackState(points=points, confidence=np.where(lost, 0.0, 1.0), lost=lost,
                      shown=np.where(lost, np.nan, 1.0))


def test_a_marker_one_camera_lost_long_ago_is_still_placed_from_the_other(stereo_dlt: np.ndarray) -> None:
    """Each frame's one-view position leads to the next frame's: the left shoulder, lost by camera 1
    for three times RECENT frames, stays on its ray at shoulder width from the right shoulder, and
    camera 1 is told where to look for it."""
    calibration = Calibration([CameraCalibration(p, (640, 480), 0.0, 20) for p in stereo_dlt], now_iso())
    pipeline = Pipeline(COLOURS, calibration)
    for _ in range(5):
        pipeline.solve([_state(stereo_dlt)], [0], [0.0])
    pipeline.tracker.hint(np.full((2, 6, 2), np.nan))
    for i in range(3 * RECENT):
        state = _state(stereo_dlt, hide=(1, 3))
        pipeline.solve([state], [5 + i], [(5 + i) / 30.0])
        assert state.position is not None
        np.testing.assert_allclose(state.position[3], BODY[3], atol=1e-6, err_msg=f"frame {i}")
        np.testing.assert_allclose(pipeline.tracker.hints[1 * 6 + 3], project_all(stereo_dlt, BODY)[1, 3],
                                   atol=1e-6)


def test_a_view_of_a_band_behind_its_twin_is_reported_but_not_triangulated(stereo_dlt: np.ndarray) -> None:
    """Camera 1's view of the left shoulder is what shows beside the right elbow in front
    (:attr:`TrackState.behind`), 6 px off its centre: the shoulder is placed from camera 0
    alone, exactly, and the view stays in the frame's points."""
    calibration = Calibration([CameraCalibration(p, (640, 480), 0.0, 20) for p in stereo_dlt], now_iso())
    pipeline = Pipeline(COLOURS, calibration)
    for i in range(5):
        pipeline.solve([_state(stereo_dlt)], [i], [i / 30.0])
    state = _state(stereo_dlt)
    state.points[1, 3] += (6.0, 0.0)
    state.shown[1, 3] = 0.0
    state.behind = np.zeros((2, 6), bool)
    state.behind[1, 3] = True
    result = pipeline.solve([state], [5], [5 / 30.0])[0]
    np.testing.assert_allclose(state.position[3], BODY[3], atol=1e-6)
    np.testing.assert_allclose(result.image[1, 3], project_all(stereo_dlt, BODY)[1, 3] + (6.0, 0.0))
    assert np.isnan(state.error[3])  # one view: no reprojection error


def test_views_that_meet_a_segment_length_from_where_the_elbow_was_are_not_the_elbow(stereo_dlt: np.ndarray) -> None:
    """Camera 1 sees neither the right hand nor the right shoulder, and its right elbow filter moves
    onto something on camera 0's ray through the elbow, 150 units nearer camera 0: the two views
    meet exactly, and no triangulated neighbour tells (:func:`armcap.chains.implausible`). The
    elbow cannot have moved that far in a frame (:data:`armcap.pipeline.STEP`): camera 1's view
    is dropped, and the elbow is not reported there."""
    from armcap.chains import rays

    calibration = Calibration([CameraCalibration(p, (640, 480), 0.0, 20) for p in stereo_dlt], now_iso())
    pipeline = Pipeline(COLOURS, calibration)
    for i in range(5):
        pipeline.solve([_state(stereo_dlt)], [i], [i / 30.0])
    centres, _ = rays(stereo_dlt, project_all(stereo_dlt, BODY))
    toward = centres[0] - BODY[1]
    wrong = BODY[1] + 150.0 * toward / np.linalg.norm(toward)
    state = _state(stereo_dlt)
    for m in (0, 2):  # the hand and the shoulder: camera 0 only
        state.points[1, m], state.lost[1, m], state.shown[1, m] = np.nan, True, np.nan
    state.points[1, 1] = project_all(stereo_dlt, wrong[None])[1, 0]
    pipeline.solve([state], [5], [5 / 30.0])
    assert state.lost[1, 1] and np.isnan(state.points[1, 1]).all()
    assert not np.linalg.norm(state.position[1] - wrong) < 100.0  # nan (not placed) passes
