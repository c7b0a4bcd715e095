"""Triangulation (eqs. 11-13) over two or more DLT cameras."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from armcap.calibration.dlt import project, solve_dlt
from armcap.calibration.triangulate import confidence_from_error, depth_all, project_all, triangulate

K = np.array([[600.0, 0.0, 320.0], [0.0, 600.0, 240.0], [0.0, 0.0, 1.0]])


def _camera(yaw: float, distance: float = 450.0) -> tuple[np.ndarray, np.ndarray]:
    """rvec, tvec of a camera at ``distance`` looking at the origin from yaw (rad)."""
    # Camera looks along -Z_world when yaw = 0 (faces the performer who faces +Z).
    r = cv2.Rodrigues(np.array([0.0, np.pi + yaw, 0.0]))[0]
    return cv2.Rodrigues(r)[0].ravel(), np.array([0.0, 0.0, distance])


def _cv_project(world: np.ndarray, rvec: np.ndarray, tvec: np.ndarray) -> np.ndarray:
    uv, _ = cv2.projectPoints(world.reshape(-1, 1, 3), rvec, tvec, K, np.zeros(5))
    return uv.reshape(-1, 2) + 0.5


def _rig(yaws: list[float], seed: int = 0) -> tuple[np.ndarray, list[tuple[np.ndarray, np.ndarray]]]:
    rng = np.random.default_rng(seed)
    cal = rng.uniform(-120.0, 120.0, size=(15, 3))
    cams = [_camera(y, 450.0 + 40.0 * i) for i, y in enumerate(yaws)]
    params = np.stack([solve_dlt(cal, _cv_project(cal, *cam)) for cam in cams])
    return params, cams


@pytest.mark.parametrize("yaws", [[-0.4, 0.4], [-0.5, 0.1, 0.6]])
def test_exact_projections_triangulate_exactly(yaws: list[float]) -> None:
    params, cams = _rig(yaws)
    pts = np.random.default_rng(5).uniform(-150.0, 150.0, size=(40, 3))
    image = np.stack([_cv_project(pts, *cam) for cam in cams])
    x, err, views = triangulate(params, image)
    assert np.abs(x - pts).max() < 1e-6
    assert err.max() < 1e-6
    assert (views == len(yaws)).all()
    x0, _, _ = triangulate(params, image, refine=0)  # eqs. 11-13 as printed
    assert np.abs(x0 - pts).max() < 1e-6


def test_unseen_views_and_single_view() -> None:
    params, cams = _rig([-0.5, 0.0, 0.5])
    pts = np.random.default_rng(6).uniform(-100.0, 100.0, size=(6, 3))
    image = np.stack([_cv_project(pts, *cam) for cam in cams])
    image[0, 1] = np.nan  # point 1: cameras 1, 2
    image[[0, 2], 2] = np.nan  # point 2: camera 1 only
    image[:, 3] = np.nan  # point 3: nobody
    image[1, 4, 0] = np.nan  # point 4: a half-nan counts as unseen -> cameras 0, 2
    x, err, views = triangulate(params, image)
    np.testing.assert_array_equal(views, [3, 2, 1, 0, 2, 3])
    good = [0, 1, 4, 5]
    assert np.abs(x[good] - pts[good]).max() < 1e-6
    assert np.isnan(x[[2, 3]]).all() and np.isnan(err[[2, 3]]).all()
    assert np.isfinite(err[good]).all()


def test_rms_error_measures_pixels() -> None:
    params, cams = _rig([-0.5, 0.5])
    pts = np.array([[10.0, 20.0, 30.0]])
    image = np.stack([_cv_project(pts, *cam) for cam in cams])
    # Move camera 0's observation along its image y by 6 px: with two views
    # the fit can only absorb part of it; the residual is reported in pixels.
    image[0, 0, 1] += 6.0
    x, err, _ = triangulate(params, image)
    proj = project_all(params, x)
    direct = np.sqrt(np.mean(np.sum((proj[:, 0] - image[:, 0]) ** 2, axis=1)))
    assert err[0] == pytest.approx(direct, rel=1e-9)
    assert 0.5 < err[0] < 6.0
    np.testing.assert_allclose(proj[1], project(params[1], x), atol=1e-12)


def test_noise_and_reweighting() -> None:
    params, cams = _rig([-0.6, 0.6])
    rng = np.random.default_rng(7)
    pts = rng.uniform(-150.0, 150.0, size=(200, 3))
    image = np.stack([_cv_project(pts, *cam) for cam in cams]) + rng.normal(0.0, 0.5, size=(2, 200, 2))
    x, err, _ = triangulate(params, image)
    assert np.sqrt(np.mean(np.sum((x - pts) ** 2, axis=1))) < 2.0
    assert np.median(err) < 0.6


def test_parallel_rays_give_nan_not_an_error() -> None:
    params, cams = _rig([-0.4, 0.4])
    image = np.zeros((2, 1, 2))
    image[:] = 320.0  # same pixel in a camera duplicated below -> parallel rays
    x, err, views = triangulate(np.stack([params[0], params[0]]), image)
    assert views[0] == 2 and np.isnan(x).all() and np.isnan(err).all()


def test_shapes() -> None:
    with pytest.raises(ValueError):
        triangulate(np.zeros((2, 10)), np.zeros((2, 3, 2)))
    with pytest.raises(ValueError):
        triangulate(np.zeros((2, 11)), np.zeros((3, 3, 2)))
    x, err, views = triangulate(np.ones((2, 11)), np.zeros((2, 0, 2)))
    assert x.shape == (0, 3) and err.shape == (0,) and views.shape == (0,)


def test_confidence_from_error() -> None:
    conf = confidence_from_error(np.array([0.0, 4.0, 8.0, np.nan, 1e6]), scale_px=4.0)
    np.testing.assert_allclose(conf, [1.0, np.exp(-0.5), np.exp(-2.0), 0.0, 0.0])
    assert confidence_from_error(2.0).shape == ()
    with pytest.raises(ValueError):
        confidence_from_error(1.0, scale_px=0.0)


def test_depth_is_proportional_to_each_cameras_own_depth() -> None:
    params, cams = _rig([-0.5, 0.5])
    pts = np.random.default_rng(7).uniform(-150.0, 150.0, size=(20, 3))
    pts[3] = np.nan
    d = depth_all(params, pts)
    assert d.shape == (2, 20) and np.isnan(d[:, 3]).all()
    for c, (rvec, tvec) in enumerate(cams):
        z = (pts @ cv2.Rodrigues(rvec)[0].T + tvec)[:, 2]  # the camera's own depth
        ratio = np.delete(d[c] / z, 3)
        assert ratio.min() > 0 and np.ptp(ratio) < 1e-9 * ratio.mean()
