"""Direct Linear Transform camera model and its solution (paper sec. 4.1.1).

A camera is the eleven parameters ``p = (p1, ..., p11)`` of eqs. 6-7::

    x = (p1 X + p2 Y + p3 Z + p4) / (p9 X + p10 Y + p11 Z + 1)
    y = (p5 X + p6 Y + p7 Z + p8) / (p9 X + p10 Y + p11 Z + 1)

i.e. the 3x4 projection matrix ``P = [[p1..p4], [p5..p8], [p9, p10, p11, 1]]``
scaled so that ``p12 = 1``. The paper solves the linear system of eqs. 9-10
through the normal equations (eq. 8). That squares the condition number of a
system whose columns differ by the square of the pixel scale, so here the
same equations are solved the well-conditioned way (Hartley normalisation,
homogeneous form, SVD) and the result is scaled back to ``p12 = 1``. On
exact data both give the same ``p``.

Pixel coordinates are whatever convention the caller's image points use;
armcap's is corner-origin (docs/design.md).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from armcap.errors import ArmcapError
from armcap.types import FloatArray, as_points

#: Fewest points a DLT needs: 11 unknowns, two equations per point.
MIN_POINTS = 6

#: Coplanarity threshold: the RMS out-of-plane thickness of the calibration
#: points relative to their largest RMS in-plane extent (the smallest over the
#: largest singular value of the centred, normalised 3D points). The depth
#: column of P is only measured through the out-of-plane structure; below
#: this ratio that structure projects to well under a pixel across a point
#: spread of several hundred pixels, so the tracking noise (a pixel or more)
#: rather than the geometry would decide it.
MIN_THICKNESS = 1e-3

#: A second-smallest singular value of the normalised 2n x 12 system below
#: this fraction of the largest means a null space of two or more
#: dimensions: the points do not fix the camera (rank-deficient system).
RANK_TOLERANCE = 1e-9

#: ``|P[2, 3]|`` below this fraction of the point set's scale times
#: ``|P[2, :3]|`` puts the world origin on the camera's principal plane, where
#: ``p12 = 1`` cannot be reached (the parameters would be at infinity).
INFINITY_TOLERANCE = 1e-9


class CalibrationError(ArmcapError):
    """Calibration data that cannot determine a camera, or a bad calibration file."""


def _similarity(points: FloatArray) -> tuple[FloatArray, float]:
    """Centroid and isotropic scale that take ``points`` to mean distance sqrt(dim).

    Args:
        points: (n, d) float.

    Returns:
        (centroid (d,), scale) with ``(points - centroid) * scale`` normalised.
    """
    centroid = points.mean(axis=0)
    mean_dist = np.linalg.norm(points - centroid, axis=1).mean()
    if not np.isfinite(mean_dist) or mean_dist <= 0.0:
        return centroid, 0.0
    return centroid, float(np.sqrt(points.shape[1]) / mean_dist)


def _check_pair(world: npt.ArrayLike, image: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Shape and finiteness checks shared by the functions taking point pairs."""
    w = as_points(world, 3, "world")
    i = as_points(image, 2, "image")
    if len(w) != len(i):
        raise ValueError(f"world has {len(w)} points but image has {len(i)}")
    if not (np.isfinite(w).all() and np.isfinite(i).all()):
        raise ValueError("world and image points must be finite (drop unseen points first)")
    return w, i


def as_params(p: npt.ArrayLike) -> FloatArray:
    """Return DLT parameters as an ``(11,)`` float array.

    Raises:
        ValueError: for any other shape.
    """
    arr = np.asarray(p, dtype=np.float64)
    if arr.shape != (11,):
        raise ValueError(f"DLT parameters must have shape (11,), got {arr.shape}")
    return arr


def params_to_matrix(p: npt.ArrayLike) -> FloatArray:
    """The 3x4 projection matrix of eqs. 6-7, ``p12 = 1``.

    Args:
        p: (11,) float, p1..p11.

    Returns:
        (3, 4) float.
    """
    return np.append(as_params(p), 1.0).reshape(3, 4)


def dlt_system(world: npt.ArrayLike, image: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
    """The paper's linear system ``B p = x`` (eqs. 9-10), unnormalised.

    Kept for reference and tests; :func:`solve_dlt` solves the same
    equations in normalised homogeneous form.

    Args:
        world: (n, 3) float, 3D points (X, Y, Z).
        image: (n, 2) float, their image points (u, v).

    Returns:
        B (2n, 11) float and x (2n,) float.
    """
    w, i = _check_pair(world, image)
    n = len(w)
    b = np.zeros((2 * n, 11))
    b[0::2, 0:3] = w
    b[0::2, 3] = 1.0
    b[1::2, 4:7] = w
    b[1::2, 7] = 1.0
    b[0::2, 8:11] = -i[:, :1] * w
    b[1::2, 8:11] = -i[:, 1:] * w
    return b, i.reshape(-1)


def check_spread(world: npt.ArrayLike, min_thickness: float = MIN_THICKNESS) -> float:
    """Check that 3D calibration points are not (nearly) coplanar.

    Args:
        world: (n, 3) float.
        min_thickness: the smallest allowed ratio of the smallest to the
            largest singular value of the centred, normalised points.

    Returns:
        That ratio (0 = coplanar or collinear, 1 = isotropic).

    Raises:
        CalibrationError: when the ratio is below ``min_thickness``.
    """
    w = as_points(world, 3, "world")
    centroid, scale = _similarity(w)
    if scale == 0.0:
        raise CalibrationError("the calibration points all coincide")
    s = np.linalg.svd((w - centroid) * scale, compute_uv=False)
    ratio = float(s[-1] / s[0])
    if ratio < min_thickness:
        raise CalibrationError(
            f"the calibration points are (nearly) coplanar (thickness ratio {ratio:.2g} "
            f"< {min_thickness:g}); a DLT needs points off one plane"
        )
    return ratio


def solve_dlt(world: npt.ArrayLike, image: npt.ArrayLike, min_thickness: float = MIN_THICKNESS) -> FloatArray:
    """Solve the DLT parameters of one camera (eqs. 6-10).

    Both point sets are Hartley-normalised (centroid to the origin, mean
    distance sqrt(3) resp. sqrt(2)); the 2n x 12 homogeneous form of eq. 9
    is solved by SVD (right singular vector of the smallest singular value),
    denormalised, and scaled so that ``p12 = 1``.

    Args:
        world: (n, 3) float, 3D points, n >= 6, not coplanar.
        image: (n, 2) float, their image points in pixels.
        min_thickness: coplanarity threshold, see :data:`MIN_THICKNESS`.

    Returns:
        p: (11,) float, p1..p11 of eqs. 6-7.

    Raises:
        ValueError: on bad shapes or non-finite values.
        CalibrationError: for fewer than 6 points, coplanar points, a
            rank-deficient system, points on both sides of the camera, or
            parameters at infinity (world origin on the camera's
            principal plane).
    """
    w, i = _check_pair(world, image)
    n = len(w)
    if n < MIN_POINTS:
        raise CalibrationError(f"only {n} calibration points, {MIN_POINTS} or more are needed")
    check_spread(w, min_thickness)
    cw, sw = _similarity(w)
    ci, si = _similarity(i)
    if si == 0.0:
        raise CalibrationError("the calibration image points all coincide")
    wn = np.column_stack([(w - cw) * sw, np.ones(n)])  # (n, 4)
    un = (i - ci) * si  # (n, 2)
    a = np.zeros((2 * n, 12))
    a[0::2, 0:4] = wn
    a[1::2, 4:8] = wn
    a[0::2, 8:12] = -un[:, :1] * wn
    a[1::2, 8:12] = -un[:, 1:] * wn
    _, s, vt = np.linalg.svd(a, full_matrices=False)
    if s[-2] < RANK_TOLERANCE * s[0]:
        raise CalibrationError("the calibration points do not determine the camera (rank-deficient DLT system)")
    pn = vt[-1].reshape(3, 4)
    # Undo the normalisations: P = T_image^-1 Pn T_world, both similarities.
    t_world = np.diag([sw, sw, sw, 1.0])
    t_world[:3, 3] = -sw * cw
    t_image_inv = np.diag([1.0 / si, 1.0 / si, 1.0])
    t_image_inv[:2, 2] = ci
    pm = t_image_inv @ pn @ t_world
    depth_scale = np.linalg.norm(pm[2, :3]) * np.abs(w - cw).max()
    if abs(pm[2, 3]) <= INFINITY_TOLERANCE * max(depth_scale, np.finfo(float).tiny):
        raise CalibrationError(
            "the world origin lies on the camera's principal plane; the DLT parameters are at infinity"
        )
    pm = pm / pm[2, 3]
    depths = w @ pm[2, :3] + 1.0
    if depths.min() <= 0.0 < depths.max():
        raise CalibrationError("the calibration points fit no camera that sees them all (points on both sides)")
    return pm.reshape(-1)[:11].copy()


def project(p: npt.ArrayLike, world: npt.ArrayLike) -> FloatArray:
    """Project 3D points through a DLT camera (eqs. 6-7).

    Args:
        p: (11,) float, DLT parameters.
        world: (n, 3) float; nan rows give nan.

    Returns:
        (n, 2) float image points.
    """
    pm = params_to_matrix(p)
    w = as_points(world, 3, "world")
    h = w @ pm[:, :3].T + pm[:, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        return h[:, :2] / h[:, 2:]


def reprojection_errors(p: npt.ArrayLike, world: npt.ArrayLike, image: npt.ArrayLike) -> FloatArray:
    """Pixel distance between each image point and its projected 3D point.

    Args:
        p: (11,) float, DLT parameters.
        world: (n, 3) float.
        image: (n, 2) float.

    Returns:
        (n,) float, pixels.
    """
    i = as_points(image, 2, "image")
    uv = project(p, world)
    if uv.shape != i.shape:
        raise ValueError(f"world has {len(uv)} points but image has {len(i)}")
    return np.linalg.norm(uv - i, axis=1)


def decompose(p: npt.ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Split a DLT camera into intrinsics and pose, ``P ~ K [R | t]``.

    RQ decomposition of the left 3x3 block (sign fixed so that ``det > 0``
    and K has a positive diagonal).

    Args:
        p: (11,) float, DLT parameters.

    Returns:
        K (3, 3) upper triangular with ``K[2, 2] = 1`` (focal lengths in
        pixels on the diagonal, principal point in the last column), R (3, 3)
        rotation world -> camera, t (3,) so that a world point X is at
        ``R X + t`` in camera coordinates (z forward).

    Raises:
        CalibrationError: when the left 3x3 block is singular.
    """
    pm = params_to_matrix(p)
    m = pm[:, :3]
    det = np.linalg.det(m)
    if not np.isfinite(det) or abs(det) < 1e-300:
        raise CalibrationError("the DLT parameters describe no camera (singular 3x3 block)")
    if det < 0:
        pm = -pm
        m = pm[:, :3]
    # RQ of m via QR of the row-and-column-reversed transpose.
    flip = np.eye(3)[::-1]
    q, r = np.linalg.qr((flip @ m).T)
    k = flip @ r.T @ flip
    rot = flip @ q.T
    signs = np.diag(np.sign(np.diag(k)))
    k = k @ signs
    rot = signs @ rot
    t = np.linalg.solve(k, pm[:, 3])
    return k / k[2, 2], rot, t


def camera_centre(p: npt.ArrayLike) -> FloatArray:
    """The camera's optical centre in world coordinates, ``(3,)`` float.

    Args:
        p: (11,) float, DLT parameters.
    """
    pm = params_to_matrix(p)
    return np.linalg.solve(pm[:, :3], -pm[:, 3])
