"""The body frame from the poses: a similarity fixes origin, axes and scale, not the cameras."""

from __future__ import annotations

import numpy as np
import pytest

from armcap.calibration.camera import Camera, rodrigues
from armcap.calibration.dlt import CalibrationError
from armcap.calibration.poses import POSE_TARGETS
from armcap.calibration.similarity import apply, body_similarity, to_body


def _world(scale: float = 0.37, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The pose targets moved by a known similarity: X = Q^T X_body / s + o."""
    rot = rodrigues(np.random.default_rng(seed).normal(0, 0.5, 3))
    origin = np.array([12.0, -40.0, 300.0])
    world = POSE_TARGETS @ rot / scale + origin
    return world, rot, origin


def test_similarity_is_recovered_exactly() -> None:
    world, rot, origin = _world()
    s, q, o = body_similarity(world, POSE_TARGETS)
    assert s == pytest.approx(0.37)
    assert np.allclose(q, rot, atol=1e-9) and np.allclose(o, origin)
    assert np.allclose(apply(world, s, q, o), POSE_TARGETS, atol=1e-9)


def test_shoulder_line_is_the_x_axis_and_a_bad_pose_moves_little() -> None:
    world, rot, origin = _world()
    held = world.copy()
    held[1, 5] += np.array([0.0, 8.0, 0.0])  # a forward-pointing hand held a few degrees high
    s, q, o = body_similarity(held, POSE_TARGETS)
    across = apply(world[0, 3], s, q, o) - apply(world[0, 2], s, q, o)
    assert across[1:] == pytest.approx([0.0, 0.0], abs=1e-9)  # +X exactly along the shoulders
    angle = np.degrees(np.arccos(np.clip((np.trace(q @ rot.T) - 1) / 2, -1, 1)))
    assert angle < 1.0


def test_given_shoulder_width_sets_the_scale() -> None:
    world, _, _ = _world()
    s, _, _ = body_similarity(world, POSE_TARGETS, shoulder_width=200.0)
    assert s == pytest.approx(0.5)


def test_cameras_move_into_the_body_frame() -> None:
    world, rot, origin = _world()
    cam = Camera(430.0, 320.0, 240.0, -0.05, 0.0, rodrigues(np.array([0.1, 2.9, 0.0])), np.array([5.0, 1.0, 900.0]))
    s, q, o = body_similarity(world, POSE_TARGETS)
    moved = to_body([cam], s, q, o)[0]
    assert np.allclose(moved.project(POSE_TARGETS.reshape(-1, 3)), cam.project(world.reshape(-1, 3)), atol=1e-9)


def test_no_shoulders_no_frame() -> None:
    world, _, _ = _world()
    world[:, 2] = np.nan
    with pytest.raises(CalibrationError, match="shoulders"):
        body_similarity(world, POSE_TARGETS)
