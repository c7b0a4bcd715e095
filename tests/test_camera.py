"""The webcam camera model: projection with distortion, undistortion, DLT and packing."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from armcap.calibration.camera import Camera, distort_points, from_dlt, rodrigues, undistort_points
from armcap.calibration.dlt import solve_dlt


def _camera(k1: float = -0.06, k2: float = 0.01) -> Camera:
    rot = rodrigues(np.array([0.05, -0.2, 0.02]))
    return Camera(430.0, 322.0, 236.0, k1, k2, rot, np.array([20.0, -10.0, 380.0]))


def _points(n: int = 50, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform([-150, -100, -60], [150, 150, 100], (n, 3))


def test_rodrigues_matches_opencv() -> None:
    r = np.random.default_rng(1).normal(0, 1, (6, 3))
    for v, m in zip(r, rodrigues(r)):
        assert np.allclose(m, cv2.Rodrigues(v)[0], atol=1e-12)
    assert np.allclose(rodrigues(np.zeros(3)), np.eye(3))


def test_projection_matches_opencv_with_corner_origin() -> None:
    cam = _camera()
    x = _points()
    k = cam.K.copy()
    k[:2, 2] -= 0.5  # OpenCV's pixel centres are at integers
    uv, _ = cv2.projectPoints(x, cv2.Rodrigues(cam.R)[0], cam.t, k, np.array([cam.k1, cam.k2, 0, 0, 0]))
    assert np.allclose(cam.project(x), uv.reshape(-1, 2) + 0.5, atol=1e-9)


def test_undistort_inverts_distortion_and_keeps_nan() -> None:
    cam = _camera(k1=-0.08, k2=0.02)
    x = _points()
    distorted = cam.project(x)
    pinhole = Camera(cam.f, cam.cx, cam.cy, 0.0, 0.0, cam.R, cam.t).project(x)
    assert np.abs(distorted - pinhole).max() > 1.0  # the lens matters here
    back = cam.undistort(distorted)
    assert np.abs(back - pinhole).max() < 1e-3
    intr = np.array([[cam.f, cam.cx, cam.cy, cam.k1, cam.k2]] * 2)
    both = np.stack([distorted, distorted])
    both[1, 3] = np.nan
    und = undistort_points(both, intr)
    assert np.isnan(und[1, 3]).all() and np.allclose(und[0], back)
    assert np.allclose(distort_points(und[:1], intr[:1]), distorted[None], atol=1e-6)


def test_dlt_projects_undistorted_pixels() -> None:
    cam = _camera()
    x = _points()
    p = cam.dlt()
    h = np.c_[x, np.ones(len(x))] @ np.append(p, 1.0).reshape(3, 4).T
    assert np.allclose(h[:, :2] / h[:, 2:], cam.undistort(cam.project(x)), atol=1e-3)


def test_vector_round_trip() -> None:
    cam = _camera()
    back = Camera.from_vector(cam.vector())
    assert np.allclose(back.R, cam.R) and np.allclose(back.t, cam.t) and back.f == pytest.approx(cam.f)
    with pytest.raises(ValueError, match="11 values"):
        Camera.from_vector(np.zeros(5))


def test_from_dlt_recovers_a_pinhole_camera() -> None:
    cam = _camera(0.0, 0.0)
    x = _points()
    start = from_dlt(solve_dlt(x, cam.project(x)), (640, 480))
    assert start.f == pytest.approx(cam.f, rel=1e-6)
    assert (start.cx, start.cy) == pytest.approx((cam.cx, cam.cy), abs=1e-4)
    assert np.allclose(start.centre, cam.centre, atol=1e-6)


def test_bad_cameras_are_refused() -> None:
    with pytest.raises(ValueError, match="positive"):
        Camera(0.0, 320, 240, 0, 0, np.eye(3), np.zeros(3))
    with pytest.raises(ValueError, match="rotation"):
        Camera(400.0, 320, 240, 0, 0, 2 * np.eye(3), np.zeros(3))
