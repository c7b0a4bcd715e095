"""Each arm's three markers fitted together: a chain of two rigid segments.

Triangulating markers one by one (eqs. 11-13) lets each take its own error,
and a band's error is large: what a camera sees of an elbow band is the part
the bent arm leaves visible, whose centre can sit a few pixels off the
joint's, and the two cameras see different parts. The arm's structure
removes much of it: shoulder to elbow and elbow to hand keep their lengths
(:class:`armcap.chains.SegmentLengths` measures them), so an arm has seven
unknowns, not nine::

    S,   E = S + L1 u,   H = E + L2 v      (|u| = |v| = 1)

fitted to every view of its three markers by Gauss-Newton on the
reprojection errors (the DLT of eqs. 6-7), each weighted by how well its kind
of marker is measured (:data:`SIGMA`: a glove's centre far better than a
band's) and Huber-weighted against a view on the wrong spot. ``u`` and ``v``
move in the plane orthogonal to their last value, so no direction is
singular (arms hanging straight down included). The triangulated positions
start the fit; an arm with a marker that no camera sees is left as it is.

Pure numpy, vectorised over frames and arms.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .markers import CHAINS
from .types import FloatArray, check_shape

__all__ = ["SIGMA", "fit_chains"]

#: Image noise of each kind of marker, px, in chain order (shoulder band, elbow band, glove).
SIGMA: FloatArray = np.array([1.5, 1.5, 1.0])
SIGMA.setflags(write=False)
#: Residuals beyond this many sigmas are Huber-weighted down.
HUBER = 3.0
#: Gauss-Newton iterations.
ITERATIONS = 4
#: Levenberg damping, relative to the normal matrix's diagonal.
DAMPING = 1e-3


def _tangents(d: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Two unit vectors orthogonal to each unit vector of ``d`` (..., 3) and to each other."""
    helper = np.where((np.abs(d[..., 0]) < 0.9)[..., None], np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))
    e1 = np.cross(d, helper)
    e1 /= np.linalg.norm(e1, axis=-1, keepdims=True)
    return e1, np.cross(d, e1)


def _unit(v: FloatArray) -> FloatArray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def fit_chains(params: npt.ArrayLike, image: npt.ArrayLike, position: npt.ArrayLike,
               lengths: npt.ArrayLike, sigma: npt.ArrayLike = SIGMA) -> FloatArray:
    """Fit both arms of every frame as rigid two-segment chains.

    Args:
        params : (c, 11) float, each camera's DLT (of undistorted pixels).
        image : (n, c, 6, 2) float, undistorted image points, nan where a
            camera does not see a marker.
        position : (n, 6, 3) float, the markers' positions to start from
            (triangulated, or placed from one view), nan where unknown.
        lengths : (2, 2) float, ``[[upper arm, forearm]]`` of each chain of
            :data:`armcap.markers.CHAINS`, body units.
        sigma : (3,) float, image noise of shoulder, elbow and hand, px.

    Returns:
        (n, 6, 3) float: the fitted positions; unchanged for an arm with a
        marker that no camera sees or has no position to start from.

    Raises:
        ValueError: on arrays of the wrong shape.
    """
    p = np.asarray(params, dtype=np.float64)
    im = np.asarray(image, dtype=np.float64)
    x = np.array(position, dtype=np.float64)
    seg = np.asarray(lengths, dtype=np.float64)
    check_shape(p, (None, 11), "params")
    c = p.shape[0]
    check_shape(im, (None, c, 6, 2), "image")
    check_shape(x, (im.shape[0], 6, 3), "position")
    check_shape(seg, (len(CHAINS), 2), "lengths")
    w_sigma = 1.0 / np.asarray(sigma, dtype=np.float64)
    chains = np.asarray(CHAINS)  # (2, 3) marker indices: shoulder, elbow, hand
    n = x.shape[0]
    pts = x[:, chains].reshape(n * len(CHAINS), 3, 3)  # (a, 3 markers, 3)
    obs = im[:, :, chains].transpose(0, 2, 3, 1, 4).reshape(n * len(CHAINS), 3, c, 2)  # (a, marker, camera, 2)
    length = np.tile(seg, (n, 1))  # (a, 2)
    views = np.isfinite(obs).all(axis=3)  # (a, 3, c)
    ok = np.isfinite(pts).all(axis=(1, 2)) & views.any(axis=2).all(axis=1) & (views.sum(axis=(1, 2)) >= 4)
    if not ok.any():
        return x
    pts, obs, length = pts[ok], obs[ok], length[ok]
    seen = np.isfinite(obs).all(axis=3)  # (a, 3, c)
    obs = np.where(seen[..., None], obs, 0.0)
    s = pts[:, 0].copy()
    u, v = _unit(pts[:, 1] - pts[:, 0]), _unit(pts[:, 2] - pts[:, 1])
    rows_a, rows_r, offset = p[:, [0, 1, 2]], p[:, [4, 5, 6]], p[:, [3, 7]]  # (c, 3), (c, 3), (c, 2)
    depth = p[:, 8:11]  # (c, 3)
    k = len(s)
    for _ in range(ITERATIONS):
        e1, e2 = _tangents(u)
        f1, f2 = _tangents(v)
        joints = np.stack([s, s + length[:, :1] * u, s + length[:, :1] * u + length[:, 1:] * v], axis=1)  # (k, 3, 3)
        wz = joints @ depth.T + 1.0  # (k, 3, c)
        num = np.stack([joints @ rows_a.T, joints @ rows_r.T], axis=-1) + offset  # (k, 3, c, 2)
        proj = num / wz[..., None]
        # d proj / d joint: (row - proj * depth) / w  -> (k, 3, c, 2, 3)
        rows = np.stack([rows_a, rows_r], axis=1)  # (c, 2, 3)
        dproj = (rows[None, None] - proj[..., None] * depth[None, None, :, None, :]) / wz[..., None, None]
        weight = np.where(seen, 1.0, 0.0)[..., None] * w_sigma[None, :, None, None]  # (k, 3, c, 1)
        r = (proj - obs) * weight
        big = np.abs(r) > HUBER
        huber = np.where(big, HUBER / np.maximum(np.abs(r), 1e-12), 1.0)
        sw = np.sqrt(huber)
        r = r * sw
        jac_joint = dproj * (weight * sw)[..., None]  # (k, 3, c, 2, 3)
        # joint -> parameter (dS 3, da1 db1 2, da2 db2 2): (k, 3, 3, 7)
        dj = np.zeros((k, 3, 3, 7))
        dj[:, :, :, :3] = np.eye(3)
        t1 = np.stack([e1, e2], axis=-1) * length[:, :1, None]  # (k, 3, 2)
        t2 = np.stack([f1, f2], axis=-1) * length[:, 1:, None]
        dj[:, 1:, :, 3:5] = t1[:, None]
        dj[:, 2, :, 5:7] = t2
        jac = np.einsum("kmcij,kmjp->kmcip", jac_joint, dj).reshape(k, -1, 7)
        res = r.reshape(k, -1)
        normal = np.einsum("kri,krj->kij", jac, jac)
        grad = np.einsum("kri,kr->ki", jac, res)
        normal += DAMPING * np.einsum("kii->ki", normal)[..., None] * np.eye(7) + 1e-9 * np.eye(7)
        step = -np.linalg.solve(normal, grad[..., None])[..., 0]
        s = s + step[:, :3]
        u = _unit(u + e1 * step[:, 3:4] + e2 * step[:, 4:5])
        v = _unit(v + f1 * step[:, 5:6] + f2 * step[:, 6:7])
    fitted = np.stack([s, s + length[:, :1] * u, s + length[:, :1] * u + length[:, 1:] * v], axis=1)
    out = x[:, chains].reshape(n * len(CHAINS), 3, 3)
    out[ok] = fitted
    x[:, chains] = out.reshape(n, len(CHAINS), 3, 3)
    return x
