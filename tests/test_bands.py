"""Where a camera sees an elbow band: the model against the simulator's marker ID buffer, and its shapes."""

from __future__ import annotations

import numpy as np
import pytest

from armcap.calibration.bands import ELBOW, band_shift, seen_points
from armcap.calibration.camera import Camera, rodrigues
from armcap.markers import CHAINS
from armcap.sim import Session

#: right_hand .. left_hand, body units: the right elbow bent 90 degrees, the left arm straight out.
BODY = np.array([[-125.0, 75.0, 0.0], [-125.0, 0.0, 0.0], [-50.0, 0.0, 0.0],
                 [50.0, 0.0, 0.0], [125.0, 0.0, 0.0], [200.0, 0.0, 0.0]])
CENTRES = np.array([[-60.0, 0.0, 400.0], [60.0, 0.0, 400.0]])


def test_a_bent_elbow_is_seen_toward_the_outside_of_its_bend() -> None:
    chain = BODY[list(CHAINS[0])][None]  # the right arm: shoulder, elbow, hand
    shift = band_shift(chain, CENTRES)
    assert shift.shape == (1, 3, 2, 3)
    np.testing.assert_array_equal(shift[0, [0, 2]], 0.0)  # shoulder and hand at their joints
    outside = np.array([-1.0, -1.0, 0.0]) / np.sqrt(2.0)  # away from the shoulder and the hand
    for s, centre in zip(shift[0, 1], CENTRES):  # a right angle: g = 1
        view = (centre - BODY[1]) / np.linalg.norm(centre - BODY[1])
        np.testing.assert_allclose(s, (ELBOW[0] + ELBOW[1] * outside @ view) * outside, atol=1e-9)


def test_a_straight_arm_is_seen_at_its_joints() -> None:
    chain = BODY[list(CHAINS[1])][None]
    np.testing.assert_allclose(band_shift(chain, CENTRES), 0.0, atol=1e-9)


def test_the_shift_turns_with_the_world() -> None:
    chain = BODY[list(CHAINS[0])][None]
    turn = rodrigues(np.array([0.3, -0.5, 0.2]))
    moved = band_shift(chain @ turn.T + 7.0, CENTRES @ turn.T + 7.0)
    np.testing.assert_allclose(moved, band_shift(chain, CENTRES) @ turn.T, atol=1e-9)


def test_an_arm_with_an_unknown_joint_is_seen_at_its_joints() -> None:
    points = np.stack([BODY, BODY])
    points[1, 0] = np.nan  # frame 1: the right hand unknown
    seen = seen_points(points, CENTRES)
    assert seen.shape == (2, 2, 6, 3)
    elbow = CHAINS[0][1]
    np.testing.assert_array_equal(seen[1, :, elbow], np.repeat(BODY[elbow][None], 2, axis=0))
    assert np.abs(seen[0, :, elbow] - BODY[elbow]).max() > 0.5
    np.testing.assert_allclose(seen[1, :, list(CHAINS[1])], seen[0, :, list(CHAINS[1])])  # the left arm as before


def test_bad_shapes_raise() -> None:
    with pytest.raises(ValueError, match="centres"):
        band_shift(BODY[:3][None], np.zeros((2, 2)))
    with pytest.raises(ValueError, match="points"):
        seen_points(BODY, CENTRES)


def test_the_model_moves_bent_elbows_toward_what_the_cameras_show() -> None:
    """Against the simulator's ID buffer: the pixels each elbow band shows, arms held at 90 degrees."""
    session = Session("angle-check", seed=3)
    held = np.flatnonzero(np.isclose(session.truth.held_angle, 90.0))
    frames = held[np.linspace(0, len(held) - 1, 6).astype(int)]
    cams = [Camera(c.K[0, 0], c.K[0, 2] + 0.5, c.K[1, 2] + 0.5, c.dist[0], c.dist[1], c.R, c.t / session.unit)
            for c in session.cameras]
    shown = session.marker_centres(frames)  # (f, 2, 6, 2)
    seen = seen_points(session.truth.points3d[frames], np.stack([cam.centre for cam in cams]))  # (f, 2, 6, 3)
    modelled = np.stack([cam.project(seen[:, k].reshape(-1, 3)).reshape(-1, 6, 2) for k, cam in enumerate(cams)], 1)
    elbows = [chain[1] for chain in CHAINS]
    held_arms = session.truth.held_arms[frames][:, None, :]  # (f, 1, 2)
    at_joint = np.linalg.norm(shown - session.truth.image[frames], axis=-1)[..., elbows]
    at_model = np.linalg.norm(shown - modelled, axis=-1)[..., elbows]
    ok = np.isfinite(at_joint) & (at_joint < 15.0) & held_arms
    assert ok.sum() >= 10
    rms = lambda e: float(np.sqrt(np.mean(e[ok] ** 2)))  # noqa: E731
    assert rms(at_model) < 0.6 * rms(at_joint)
