"""The wizard's decisions on the simulator's truth: holding still, which pose, colours, the angle check."""

from __future__ import annotations

import numpy as np
import pytest

from armcap.calibration.dlt import project
from armcap.engine import simulator_session
from armcap.markers import MARKERS, REFERENCE_COLOURS, parse_colour
from armcap.ui.steps import check_calibration, classify_pose, held_still, learn_colours, pose_track, sample_colour



@pytest.fixture(scope="module")
def session():
    return simulator_session()


def test_held_still_in_each_pose_hold_and_not_while_moving(session) -> None:
    image = session.truth.image  # (n, 2, 6, 2)
    for a, b in session.script.pose_holds:
        end = int(b * session.fps)
        assert held_still(image[end - 30:end], session.fps)
    assert not held_still(image[40:70], session.fps)  # moving from pose 1 to pose 2
    assert not held_still(image[:10], session.fps)  # too short a hold
    lost = image[:30].copy()
    lost[5, 0, MARKERS.index("left_hand")] = np.nan
    assert not held_still(lost, session.fps)  # a hand lost
    jumpy = image[:30].copy()
    jumpy[::6, 0, MARKERS.index("right_shoulder")] += 25.0  # a hidden shoulder's estimate strays now and then
    assert held_still(jumpy, session.fps)
    jumpy[::2, 0, MARKERS.index("right_shoulder")] += 25.0  # ... but not most of the time
    assert not held_still(jumpy, session.fps)
    with pytest.raises(ValueError):
        held_still(image[:30, 0], session.fps)


def test_classify_pose_at_the_four_holds(session) -> None:
    image = session.truth.image
    tpose = image[0]
    for k, frame in enumerate(session.pose_frames):
        assert classify_pose(image[frame], tpose) == k
    assert classify_pose(image[0] + [0.0, 250.0], tpose) is None  # nowhere near any pose
    one_camera = image[int(session.pose_frames[2])].copy()
    one_camera[1] = image[0, 1]  # the cameras disagree (one sees arms up, one a T-pose)
    assert classify_pose(one_camera, tpose) is None


def test_classify_pose_with_same_coloured_markers_traded_in_one_camera(session) -> None:
    """The wizard tracks without the 3D checks: the pink right shoulder and left elbow may trade places."""
    image = session.truth.image
    tpose = image[0]
    pink = (MARKERS.index("right_shoulder"), MARKERS.index("left_elbow"))
    for k, frame in enumerate(session.pose_frames):
        traded = image[frame].copy()
        traded[0, list(pink)] = traded[0, list(pink[::-1])]
        assert classify_pose(traded, tpose, [pink]) == k
    up = image[session.pose_frames[2]].copy()
    up[0, list(pink)] = up[0, list(pink[::-1])]
    assert classify_pose(up, tpose) is None  # without the pairs, the traded arms up is no pose


def test_colours_from_a_click_and_from_the_tpose(session) -> None:
    images = session.render(0)
    points = session.truth.image[0]
    learnt = learn_colours(images, points)
    for name in MARKERS:
        want = np.array(parse_colour(REFERENCE_COLOURS[name]), float)
        assert np.abs(np.array(learnt[name], float) - want).max() < 70, name
    x, y = points[0, MARKERS.index("right_hand")]
    r, g, b = sample_colour(images[0], x, y)
    assert r > g + 60 and r > b + 60  # the red glove
    with pytest.raises(ValueError, match="outside"):
        sample_colour(images[0], -5.0, 10.0)


def test_check_calibration_on_exact_and_on_poor_pose_points(session) -> None:
    calib = session.true_calibration()
    track = np.concatenate([session.truth.image[f - 5:f + 6] for f in session.pose_frames])
    conf = np.ones(track.shape[:3])
    tr, cf, frames = pose_track([(track[11 * k:11 * k + 11], conf[11 * k:11 * k + 11]) for k in range(4)])
    assert frames == [5, 16, 27, 38] and tr.shape == (44, 2, 6, 2)
    points = session.truth.image[session.pose_frames]  # (4, 2, 6, 2)
    good = check_calibration(calib, points)
    assert good.good and good.angle_error < 8.0  # poses held a few degrees off, bodies not nominal
    for k in range(2):  # shoulders hidden in a pose are taken from the others
        points_hidden = points.copy()
        points_hidden[1, k, MARKERS.index("left_shoulder")] = np.nan
        assert np.isfinite(check_calibration(calib, points_hidden).angles[1]).all()
    bent = points.copy()
    bent[:, 1] += np.random.default_rng(0).normal(0.0, 25.0, bent[:, 1].shape)  # a camera that does not agree
    poor = check_calibration(calib, bent)
    assert not poor.good and any("elbows" in a or "camera" in a for a in poor.advice)
    assert project(calib.params[0], np.zeros((1, 3))).shape == (1, 2)


def test_check_calibration_puts_same_coloured_markers_back_first(session) -> None:
    calib = session.true_calibration()
    points = session.truth.image[session.pose_frames].copy()  # (4, 2, 6, 2)
    pink = (MARKERS.index("right_shoulder"), MARKERS.index("left_elbow"))
    points[2, 0, list(pink)] = points[2, 0, list(pink[::-1])]  # traded in the left camera, arms up
    assert check_calibration(calib, points).angle_error > 15.0
    fixed = check_calibration(calib, points, [pink])
    assert fixed.good and fixed.angle_error < 8.0
