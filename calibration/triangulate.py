"""3D points from their images in two or more DLT cameras (paper sec. 4.2).

Eqs. 11-13 stack, for each camera k that sees the point at ``(x_k, y_k)``,
the two rows obtained by multiplying out eqs. 6-7::

    (p9 x - p1) X + (p10 x - p2) Y + (p11 x - p3) Z = p4 - x
    (p9 y - p5) X + (p10 y - p6) Y + (p11 y - p7) Z = p8 - y

and solve ``S X = q`` in the least-squares sense. Here the same system is
built for any number of cameras, unseen cameras' rows weighted to zero, all
points solved at once: each point's three unknowns from its 3x3 normal
equations, solved (not inverted) in one batched call, which in double
precision loses nothing here (the test against exact projections holds to
1e-6) and costs a third of a batched QR on the few points of a frame.
The residual of a row is the reprojection error times that
camera's ``p9 X + p10 Y + p11 Z + 1`` (the point's depth relative to the
world origin's); a few re-weighting passes divide it out (iterative linear
triangulation), so cameras at different distances count by their pixel
error. On exact data every pass gives the exact point.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from armcap.types import FloatArray

#: Re-weighting passes after the first solve (0 = eqs. 11-13 as printed). One
#: pass takes out the cameras' depth difference; a second left the median and
#: 95th percentile error of 2000 noisy points through a refined simulator
#: calibration unchanged to 0.001 body units, so it is not made.
REFINE_PASSES = 1

#: Reprojection error (px) at which :func:`confidence_from_error` gives
#: exp(-1/2) ~ 0.61: a few pixels is ordinary tracking noise; a marker
#: tracked onto the wrong blob in one camera misses by tens of pixels.
ERROR_SCALE_PX = 4.0

#: Smallest |R_ii| / max |R_jj| of the QR factor accepted as a solvable
#: system (rays that are parallel, e.g. a point on the camera baseline).
_SINGULAR = 1e-10
_TINY = np.finfo(float).tiny


def _check(params: npt.ArrayLike, image: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
    p = np.asarray(params, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 11:
        raise ValueError(f"params must have shape (c, 11), got {p.shape}")
    im = np.asarray(image, dtype=np.float64)
    if im.ndim != 3 or im.shape[0] != p.shape[0] or im.shape[2] != 2:
        raise ValueError(f"image must have shape ({p.shape[0]}, m, 2), got {im.shape}")
    if not np.isfinite(p).all():
        raise ValueError("params must be finite")
    return p, im


def projection_matrices(params: npt.ArrayLike) -> FloatArray:
    """The 3x4 matrices of a stack of DLT cameras.

    Args:
        params: (c, 11) float.

    Returns:
        (c, 3, 4) float with ``P[k, 2, 3] = 1`` (eqs. 6-7).
    """
    p = np.asarray(params, dtype=np.float64)
    return np.concatenate([p, np.ones((len(p), 1))], axis=1).reshape(-1, 3, 4)


def project_all(params: npt.ArrayLike, points: npt.ArrayLike) -> FloatArray:
    """Project 3D points into every camera.

    Args:
        params: (c, 11) float, DLT parameters.
        points: (m, 3) float; nan rows give nan.

    Returns:
        (c, m, 2) float image points.
    """
    return _project(projection_matrices(params), np.asarray(points, dtype=np.float64))


def _project(pm: FloatArray, x: FloatArray) -> FloatArray:
    """:func:`project_all` with the (c, 3, 4) matrices already made."""
    h = np.einsum("cij,mj->cmi", pm[:, :, :3], x) + pm[:, None, :, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        return h[..., :2] / h[..., 2:]


def depth_all(params: npt.ArrayLike, points: npt.ArrayLike) -> FloatArray:
    """How far 3D points are from every camera, each camera at its own scale.

    The third homogeneous coordinate of eq. 6 (``P[2] . (X, 1)``, with
    ``P[2, 3] = 1``): proportional to the depth along the camera's axis, by
    a positive scale when the body frame's origin is in front of the camera.
    It orders points by nearness to one camera, not across cameras.

    Args:
        params: (c, 11) float, DLT parameters.
        points: (m, 3) float; nan rows give nan.

    Returns:
        (c, m) float.
    """
    row = projection_matrices(params)[:, 2]  # (c, 4)
    return np.einsum("cj,mj->cm", row[:, :3], np.asarray(points, dtype=np.float64)) + row[:, 3:]


def triangulate(
    params: npt.ArrayLike, image: npt.ArrayLike, refine: int = REFINE_PASSES
) -> tuple[FloatArray, FloatArray, npt.NDArray[np.int64]]:
    """Triangulate points seen by two or more cameras (eqs. 11-13).

    Args:
        params: (c, 11) float, DLT parameters of each camera.
        image: (c, m, 2) float, each point's pixel coordinates in each
            camera, nan where that camera does not see it.
        refine: re-weighting passes (see the module docstring).

    Returns:
        points: (m, 3) float, nan where fewer than two cameras see the
            point or the rays are parallel;
        rms_error: (m,) float, RMS reprojection error over the cameras
            that see the point, pixels (nan where points is nan);
        views: (m,) int, how many cameras see the point.

    Raises:
        ValueError: on bad shapes or non-finite parameters.
    """
    p, im = _check(params, image)
    c, m = im.shape[:2]
    seen = np.isfinite(im).all(axis=2)  # (c, m)
    views = seen.sum(axis=0).astype(np.int64)
    out = np.full((m, 3), np.nan)
    err = np.full(m, np.nan)
    ok = views >= 2
    if not ok.any():
        return out, err, views
    pm = projection_matrices(p)
    xy = np.where(seen[..., None], im, 0.0)[:, ok]  # (c, k, 2)
    k = xy.shape[1]
    # Eq. 12: rows (p9 x - p1, p10 x - p2, p11 x - p3) and the y analogue.
    s = (xy[..., :, None] * pm[:, None, 2:3, :3] - pm[:, None, :2, :3]).transpose(1, 0, 2, 3).reshape(k, 2 * c, 3)
    # Eq. 13: p4 - x, p8 - y (p12 = 1 in general form).
    q = (pm[:, None, :2, 3] - xy * pm[:, None, 2:3, 3]).transpose(1, 0, 2).reshape(k, 2 * c, 1)
    w_seen = seen[:, ok].T.astype(np.float64)  # (k, c)
    weight = w_seen
    for _ in range(max(int(refine), 0) + 1):
        rows = np.repeat(weight, 2, axis=1)[..., None]  # each camera's two rows weighted
        sw = s * rows
        st = sw.transpose(0, 2, 1)
        a = st @ sw  # (k, 3, 3): the weighted system's normal matrix
        # Parallel rays (a point on the baseline) leave it singular: eigenvalue ratio ~ below 1e-20.
        scale = np.trace(a, axis1=1, axis2=2) / 3.0
        solvable = np.linalg.det(a) > _SINGULAR**2 * np.maximum(scale, _TINY) ** 3
        singular = not solvable.all()
        if singular:
            a[~solvable] = np.eye(3)
        x = np.linalg.solve(a, st @ (q * rows))[..., 0]
        if singular:
            x[~solvable] = np.nan
        depth = x @ pm[:, 2, :3].T + pm[:, 2, 3]  # (k, c): p9 X + p10 Y + p11 Z + 1
        with np.errstate(divide="ignore", invalid="ignore"):
            weight = np.where(np.isfinite(depth), w_seen / np.maximum(np.abs(depth), 1e-12), w_seen)
    w_seen = w_seen.T  # (c, k)
    out[ok] = x
    with np.errstate(invalid="ignore"):
        d2 = np.sum((_project(pm, x) - xy) ** 2, axis=2)  # (c, k)
        err[ok] = np.sqrt(np.sum(d2 * w_seen, axis=0) / w_seen.sum(axis=0))
    return out, err, views


def confidence_from_error(err: npt.ArrayLike, scale_px: float = ERROR_SCALE_PX) -> FloatArray:
    """Map reprojection error to a confidence in [0, 1].

    ``exp(-(err / scale_px)^2 / 2)``: 1 for a perfect fit, ~0.61 at
    ``scale_px``, ~0.14 at twice it; nan (untriangulated) gives 0. The
    pipeline multiplies this into the tracker's marker confidence.

    Args:
        err: (...) float, pixels (``rms_error`` from :func:`triangulate`).
        scale_px: the error that counts as one standard deviation.

    Returns:
        (...) float in [0, 1].

    Raises:
        ValueError: when ``scale_px`` is not positive.
    """
    if not scale_px > 0:
        raise ValueError(f"scale_px must be positive, got {scale_px}")
    e = np.asarray(err, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        conf = np.exp(-0.5 * (e / scale_px) ** 2)
    return np.where(np.isfinite(conf), conf, 0.0)
