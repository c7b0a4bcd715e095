"""The arms' geometry: the torso frame, segment directions, forward kinematics, elbow angles."""

from __future__ import annotations

import numpy as np
import pytest

from armcap.calibration.poses import POSE_TARGETS
from armcap.kinematics import (ARM_BONES, REST_DIRECTIONS, as_markers, bone_directions, elbow_angle,
                               segment_directions, torso_frame)
from armcap.markers import LEFT_ELBOW, LEFT_HAND, LEFT_SHOULDER, RIGHT_ELBOW, RIGHT_HAND, RIGHT_SHOULDER


def test_torso_frame_definition() -> None:
    p = POSE_TARGETS[0].copy()
    np.testing.assert_allclose(torso_frame(p), np.eye(3), atol=1e-15)
    # Shoulders turned 30 degrees about up and tilted: X follows the shoulders,
    # Y is up made perpendicular, Z = X x Y, a proper rotation.
    p[LEFT_SHOULDER] = [40, 10, -25]
    p[RIGHT_SHOULDER] = [-45, -5, 20]
    f = torso_frame(p)
    x = p[LEFT_SHOULDER] - p[RIGHT_SHOULDER]
    np.testing.assert_allclose(f[:, 0], x / np.linalg.norm(x), atol=1e-15)
    assert abs(f[:, 1] @ x) < 1e-12 and f[1, 1] > 0 and f[0, 1] * x[0] <= 0
    np.testing.assert_allclose(f.T @ f, np.eye(3), atol=1e-15)
    assert np.linalg.det(f) == pytest.approx(1.0)
    np.testing.assert_allclose(f[:, 2], np.cross(f[:, 0], f[:, 1]), atol=1e-15)


def test_t_pose_segments_lie_along_the_rest_directions() -> None:
    d = segment_directions(POSE_TARGETS[0])
    assert d.shape == (len(ARM_BONES), 3)
    np.testing.assert_allclose(d, REST_DIRECTIONS, atol=1e-12)
    identity = np.tile([0.0, 0.0, 0.0, 1.0], (len(ARM_BONES), 1))
    np.testing.assert_allclose(bone_directions(identity), REST_DIRECTIONS, atol=1e-15)
    p = POSE_TARGETS[0].copy()
    p[LEFT_HAND] = p[LEFT_ELBOW]  # a forearm of no length
    assert np.isnan(segment_directions(p)[1]).all() and np.isfinite(segment_directions(p)[0]).all()


def test_elbow_angle() -> None:
    np.testing.assert_allclose(elbow_angle(POSE_TARGETS[0]), [180, 180], atol=1e-12)
    np.testing.assert_allclose(elbow_angle(POSE_TARGETS[3]), [90, 90], atol=1e-12)
    p = POSE_TARGETS[0].copy()  # the T-pose: elbows at x = +-125
    p[LEFT_HAND] = [125 + 75 * np.cos(np.radians(60)), 75 * np.sin(np.radians(60)), 0]
    p[RIGHT_HAND] = p[RIGHT_ELBOW]
    a = elbow_angle(p)
    assert a[1] == pytest.approx(120.0)  # forearm raised 60 degrees from straight
    assert np.isnan(a[0])  # right hand on the elbow: no forearm
    assert elbow_angle(np.stack([POSE_TARGETS[0], POSE_TARGETS[3]])).shape == (2, 2)


def test_shapes() -> None:
    with pytest.raises(ValueError):
        as_markers(np.zeros((5, 3)))
    with pytest.raises(ValueError):
        torso_frame(np.zeros((3, 6, 2)))
    with pytest.raises(ValueError):
        bone_directions(np.zeros((3, 4)))
    with pytest.raises(ValueError):
        bone_directions(np.zeros((5, 4)))
    assert bone_directions(np.tile([0.0, 0.0, 0.0, 1.0], (2, 6, 1))).shape == (2, 4, 3)
