import numpy as np
import pytest

from armcap.calibration.poses import POSE_TARGETS
from armcap.evaluate import angle_between, elbow_angles, pose_errors, segments, tracking_errors


def test_pose_table_elbow_angles():
    # T-pose, forward and up are straight arms; "elbows in" bends both elbows 90 degrees.
    np.testing.assert_allclose(elbow_angles(POSE_TARGETS), [[180, 180], [180, 180], [180, 180], [90, 90]], atol=1e-9)


def test_segments_order():
    seg = segments(POSE_TARGETS[3])
    np.testing.assert_allclose(seg, [[0, -75, 0], [0, 0, 75], [0, -75, 0], [0, 0, 75]])


def test_angle_between_handles_missing():
    a = np.array([[1.0, 0, 0], [np.nan, 0, 0], [0, 0, 0]])
    b = np.array([[0.0, 1, 0], [1, 0, 0], [1, 0, 0]])
    out = angle_between(a, b)
    assert out[0] == pytest.approx(90.0) and np.isnan(out[1]) and np.isnan(out[2])


def test_pose_errors_of_a_rotated_forearm():
    truth = POSE_TARGETS[:1].copy()
    est = truth.copy()
    est[0, 5] = est[0, 4] + 75 * np.array([np.cos(np.radians(10)), np.sin(np.radians(10)), 0])
    err = pose_errors(est, truth)
    np.testing.assert_allclose(err.direction[0], [0, 0, 0, 10], atol=1e-9)
    np.testing.assert_allclose(err.elbow[0], [0, 10], atol=1e-9)


def test_tracking_errors_count_lost_as_failures():
    truth = np.zeros((4, 2, 6, 2))
    est = truth + 1.0
    est[0, 0, 0] = np.nan  # lost while visible: a failure
    est[1, 0, 0] = 100.0   # far off: a failure
    visible = np.ones((4, 2, 6), bool)
    visible[2, 0, 0] = False  # not visible: not counted
    frac = tracking_errors(est, truth, visible).within(15)
    assert frac[0, 0] == pytest.approx(1 / 3)
    assert frac[1, 5] == 1.0
