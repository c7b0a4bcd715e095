"""DLT camera calibration (eqs. 6-10): exact recovery, noise, degenerate input."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from armcap.calibration.dlt import (
    CalibrationError,
    camera_centre,
    check_spread,
    decompose,
    dlt_system,
    project,
    reprojection_errors,
    solve_dlt,
)
from armcap.errors import ArmcapError

K = np.array([[620.0, 0.0, 318.0], [0.0, 610.0, 245.0], [0.0, 0.0, 1.0]])
RVEC = np.array([0.15, -0.45, 0.05])
TVEC = np.array([20.0, -10.0, 420.0])


def _cv_project(world: np.ndarray, k: np.ndarray = K, rvec: np.ndarray = RVEC, tvec: np.ndarray = TVEC) -> np.ndarray:
    uv, _ = cv2.projectPoints(world.reshape(-1, 1, 3), rvec, tvec, k, np.zeros(5))
    return uv.reshape(-1, 2) + 0.5  # OpenCV centre-origin -> armcap corner-origin


def _cloud(rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.uniform(-150.0, 150.0, size=(n, 3))


def test_recovers_known_camera_exactly() -> None:
    rng = np.random.default_rng(1)
    world = _cloud(rng, 12)
    image = _cv_project(world)
    p = solve_dlt(world, image)
    assert p.shape == (11,)
    assert reprojection_errors(p, world, image).max() < 1e-9
    fresh = _cloud(rng, 50)
    assert np.abs(project(p, fresh) - _cv_project(fresh)).max() < 1e-8


def test_parameters_satisfy_the_papers_linear_system() -> None:
    rng = np.random.default_rng(2)
    world = _cloud(rng, 8)
    image = _cv_project(world)
    p = solve_dlt(world, image)
    b, x = dlt_system(world, image)
    assert b.shape == (16, 11)
    # Eq. 9-10: B p = x holds exactly for exact data.
    assert np.abs(b @ p - x).max() < 1e-8 * np.abs(x).max()


def test_decompose_recovers_intrinsics_and_pose() -> None:
    rng = np.random.default_rng(3)
    world = _cloud(rng, 10)
    p = solve_dlt(world, _cv_project(world))
    k, r, t = decompose(p)
    r_true, _ = cv2.Rodrigues(RVEC)
    k_corner = K.copy()
    k_corner[:2, 2] += 0.5
    np.testing.assert_allclose(k, k_corner, atol=1e-6)
    np.testing.assert_allclose(r, r_true, atol=1e-9)
    np.testing.assert_allclose(t, TVEC, atol=1e-6)
    np.testing.assert_allclose(camera_centre(p), -r_true.T @ TVEC, atol=1e-6)


def test_camera_behind_origin_sign_is_handled() -> None:
    # A camera looking along -Z of the world with the world origin in front of it.
    rng = np.random.default_rng(4)
    world = _cloud(rng, 9)
    rvec = np.array([0.0, np.pi, 0.0])
    image = _cv_project(world, rvec=rvec)
    p = solve_dlt(world, image)
    assert reprojection_errors(p, world, image).max() < 1e-9
    _, r, t = decompose(p)
    np.testing.assert_allclose(r, cv2.Rodrigues(rvec)[0], atol=1e-9)
    np.testing.assert_allclose(t, TVEC, atol=1e-6)


def test_noise_gives_proportionate_error() -> None:
    rng = np.random.default_rng(5)
    world = _cloud(rng, 30)
    image = _cv_project(world)
    noisy = image + rng.normal(0.0, 0.5, size=image.shape)
    p = solve_dlt(world, noisy)
    rms = np.sqrt(np.mean(reprojection_errors(p, world, noisy) ** 2))
    assert 0.2 < rms < 0.7  # a fit to the noise, not past it and not off it
    fresh = _cloud(rng, 100)
    assert np.abs(project(p, fresh) - _cv_project(fresh)).max() < 3.0


def test_large_coordinates_stay_accurate() -> None:
    # Millimetre-scale world far from the origin: normalisation keeps it exact.
    rng = np.random.default_rng(6)
    world = _cloud(rng, 10) * 10.0 + np.array([5000.0, -3000.0, 2000.0])
    k = K.copy()
    image = _cv_project(world, k=k, tvec=np.array([-5000.0, 1000.0, 9000.0]))
    p = solve_dlt(world, image)
    assert reprojection_errors(p, world, image).max() < 1e-7


def test_too_few_points() -> None:
    rng = np.random.default_rng(7)
    world = _cloud(rng, 5)
    with pytest.raises(CalibrationError, match="only 5 calibration points"):
        solve_dlt(world, _cv_project(world))


def test_coplanar_points() -> None:
    rng = np.random.default_rng(8)
    world = _cloud(rng, 20)
    world[:, 2] = 0.0
    with pytest.raises(CalibrationError, match="coplanar"):
        solve_dlt(world, _cv_project(world))


def test_nearly_coplanar_and_collinear_points() -> None:
    rng = np.random.default_rng(9)
    world = _cloud(rng, 20)
    world[:, 1] = 0.3 * world[:, 0] + rng.normal(0.0, 1e-3, 20)
    with pytest.raises(CalibrationError, match="coplanar"):
        solve_dlt(world, _cv_project(world))
    line = np.outer(np.linspace(-1, 1, 10), [100.0, 50.0, 20.0])
    with pytest.raises(CalibrationError):
        check_spread(line)
    assert check_spread(_cloud(rng, 20)) > 0.3


def test_rank_deficient_system() -> None:
    # Points on a plane plus points on a line through the camera centre: the
    # out-of-plane points all image to one pixel and do not fix the depth column.
    world = np.array([[0, 0, 0], [100, 0, 0], [0, 100, 0], [100, 100, 0], [50, 20, 0]], float)
    centre = -cv2.Rodrigues(RVEC)[0].T @ TVEC
    on_ray = world[0] + np.outer([0.2, 0.4, 0.6], centre - world[0])
    pts = np.vstack([world, on_ray])
    with pytest.raises(CalibrationError, match="rank-deficient"):
        solve_dlt(pts, _cv_project(pts))


def test_origin_on_principal_plane_is_at_infinity() -> None:
    # Camera centre at depth 0 of the world origin: P[2, 3] = 0, p12 = 1 is impossible.
    rng = np.random.default_rng(10)
    world = _cloud(rng, 12) + np.array([0.0, 0.0, 600.0])
    tvec = np.array([10.0, 5.0, 0.0])
    image = _cv_project(world, rvec=np.zeros(3), tvec=tvec)
    with pytest.raises(CalibrationError, match="infinity"):
        solve_dlt(world, image)


def test_bad_shapes_and_nan() -> None:
    with pytest.raises(ValueError):
        solve_dlt(np.zeros((8, 2)), np.zeros((8, 2)))
    with pytest.raises(ValueError):
        solve_dlt(np.zeros((8, 3)), np.zeros((7, 2)))
    world = np.random.default_rng(11).uniform(size=(8, 3))
    image = np.zeros((8, 2))
    image[3, 0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        solve_dlt(world, image)
    with pytest.raises(ValueError):
        project(np.zeros(12), world)


def test_error_is_an_armcap_error() -> None:
    assert issubclass(CalibrationError, ArmcapError)
