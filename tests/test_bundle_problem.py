"""The bundle adjustment's problem: packing, zero residuals at the truth, the Jacobian against finite differences."""

from __future__ import annotations

import numpy as np

from armcap.calibration.bundle_problem import NOMINAL_LENGTHS, OFFSET_MARKERS, BundleProblem
from armcap.calibration.camera import Camera, rodrigues
from armcap.markers import CHAINS

SIZE = (640, 480)


def _scene(frames: int = 12) -> tuple[list[Camera], np.ndarray]:
    """Two distorting cameras and arms of the nominal lengths moving in front of them, body units."""
    rng = np.random.default_rng(0)
    points = np.zeros((frames, 6, 3))
    (rs, re, rh), (ls, le, lh) = CHAINS
    points[:, rs] = [-50.0, 0.0, 0.0]
    points[:, ls] = [50.0, 0.0, 0.0]
    for s, e, h, side in ((rs, re, rh, -1.0), (ls, le, lh, 1.0)):
        for i in range(frames):
            upper = rng.normal([side, -0.5, 0.5], 0.3)
            fore = rng.normal([side, 0.5, 0.5], 0.3)
            points[i, e] = points[i, s] + 75.0 * upper / np.linalg.norm(upper)
            points[i, h] = points[i, e] + 75.0 * fore / np.linalg.norm(fore)
    left = Camera(520.0, 322.0, 238.0, -0.06, 0.01, np.eye(3), np.array([0.0, 0.0, 450.0]))
    turn = rodrigues(np.array([0.0, -0.3, 0.02]))
    right = Camera(540.0, 318.0, 243.0, -0.04, 0.0, turn, turn @ np.array([-120.0, 0.0, 0.0]) + [0.0, 0.0, 450.0])
    return [left, right], points


def _images(cams: list[Camera], points: np.ndarray) -> np.ndarray:
    return np.stack([c.project(points.reshape(-1, 3)).reshape(-1, 6, 2) for c in cams], axis=1)


def test_packing_and_the_truth() -> None:
    cams, points = _scene()
    image = _images(cams, points)
    image[3, 1, 4] = np.nan  # one marker seen by one camera only: no unknown point, no observation
    prob = BundleProblem(cams, image, [SIZE, SIZE], [True, True], radial=2, shoulder_width=100.0)
    assert prob.n_points == 12 * 6 - 1 and prob.n_obs == 2 * prob.n_points
    assert prob.point_id.reshape(12, 6)[3, 4] == -1
    assert prob.n_cam_free == 2 * 11 - 6  # camera 0's pose is the gauge
    assert prob.n_cam_free < prob.o0 < prob.p0 == prob.o0 + 3 * len(OFFSET_MARKERS)  # cameras, lengths, offsets
    assert prob.n_cols == prob.p0 + 3 * prob.n_points
    lengths = prob.initial_lengths()
    np.testing.assert_allclose(lengths, NOMINAL_LENGTHS, atol=0.01)  # triangulated from exact projections
    x = prob.pack(lengths)
    vec, got_lengths, pts = prob.unpack(x)
    np.testing.assert_array_equal(vec, prob.vectors)
    np.testing.assert_allclose(got_lengths, lengths, atol=1e-3)  # the arms are alike here
    np.testing.assert_array_equal(pts, prob.x_points)
    r = prob.residuals(x)
    assert r.shape == (prob.n_rows,)
    assert np.abs(r[:2 * prob.n_obs]).max() < 0.01  # pixels
    assert np.abs(r[2 * prob.n_obs:2 * prob.n_obs + prob.n_len]).max() < 0.1


def test_jacobian_matches_finite_differences() -> None:
    cams, points = _scene(frames=4)
    rng = np.random.default_rng(1)
    image = _images(cams, points) + rng.normal(0.0, 0.5, (4, 2, 6, 2))
    prob = BundleProblem(cams, image, [SIZE, SIZE], [True, True], radial=2, shoulder_width=100.0)
    x = prob.pack(prob.initial_lengths())
    x[prob.o0:prob.p0] = rng.normal(0.0, 2.0, prob.p0 - prob.o0)  # offsets away from zero
    jac = prob.jacobian(x).toarray()
    assert jac.shape == (prob.n_rows, prob.n_cols)
    numeric = np.empty_like(jac)
    for j in range(prob.n_cols):
        h = 1e-6 * max(1.0, abs(x[j]))
        hi, lo = x.copy(), x.copy()
        hi[j] += h
        lo[j] -= h
        numeric[:, j] = (prob.residuals(hi) - prob.residuals(lo)) / (2 * h)
    np.testing.assert_allclose(jac, numeric, rtol=1e-4, atol=1e-4 * np.abs(numeric).max())
