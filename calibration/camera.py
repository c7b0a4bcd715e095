"""A webcam's camera model: one focal length, principal point, radial distortion, pose.

Webcams have square pixels and no skew, so a camera is eleven numbers with a
meaning each, instead of the DLT's free projective matrix (eqs. 6-7)::

    x_c = R X + t                                   (camera coordinates, z forward)
    (x, y) = (x_c / z_c, y_c / z_c),  r^2 = x^2 + y^2
    (u, v) = f (x, y) (1 + k1 r^2 + k2 r^4) + (cx, cy)

Pixels are armcap's corner-origin ones (docs/design.md). The *pinhole
pixels* of a point are the same without the distortion factor:
:meth:`Camera.undistort` maps tracked pixels to them, and
:meth:`Camera.dlt` is the DLT (p12 = 1) that projects body-frame points to
them, so triangulation (eqs. 11-13) runs unchanged on undistorted points.

The packed form (:meth:`Camera.vector`) is ``(rx, ry, rz, tx, ty, tz, f, cx,
cy, k1, k2)`` with ``(rx, ry, rz)`` the Rodrigues rotation vector.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import numpy.typing as npt

from armcap.types import FloatArray, as_points

from .dlt import CalibrationError, decompose

#: Length of :meth:`Camera.vector`.
N_PARAMS = 11
#: A DLT principal point farther than this fraction of the image size from the
#: centre is not believed (eight noisy points fix it poorly); the centre is used.
PRINCIPAL_TRUST = 0.15


def rodrigues(rvec: npt.ArrayLike) -> FloatArray:
    """Rotation matrices of rotation vectors.

    Args:
        rvec : (..., 3) float, axis times angle in radians.

    Returns:
        (..., 3, 3) float.
    """
    r = np.asarray(rvec, dtype=np.float64)
    theta = np.linalg.norm(r, axis=-1)[..., None, None]
    small = theta < 1e-12
    safe = np.where(small, 1.0, theta)
    k = r[..., None, :] / safe  # (..., 1, 3)
    kx = np.zeros(r.shape[:-1] + (3, 3))
    kx[..., 0, 1], kx[..., 0, 2] = -k[..., 0, 2], k[..., 0, 1]
    kx[..., 1, 0], kx[..., 1, 2] = k[..., 0, 2], -k[..., 0, 0]
    kx[..., 2, 0], kx[..., 2, 1] = -k[..., 0, 1], k[..., 0, 0]
    eye = np.eye(3)
    rot = eye + np.sin(safe) * kx + (1.0 - np.cos(safe)) * (kx @ kx)
    # First order for tiny angles: I + [r]x.
    rx = np.zeros_like(kx)
    rx[..., 0, 1], rx[..., 0, 2], rx[..., 1, 2] = -r[..., 2], r[..., 1], -r[..., 0]
    rx[..., 1, 0], rx[..., 2, 0], rx[..., 2, 1] = r[..., 2], -r[..., 1], r[..., 0]
    return np.where(small, eye + rx, rot)


def rotation_vector(rot: npt.ArrayLike) -> FloatArray:
    """The rotation vector ``(3,)`` of a rotation matrix ``(3, 3)`` (inverse of :func:`rodrigues`)."""
    import cv2  # only here: the model itself is pure numpy

    vec, _ = cv2.Rodrigues(np.asarray(rot, dtype=np.float64))
    return vec.reshape(3)


@dataclass(frozen=True)
class Camera:
    """One camera: focal length, principal point, two radial terms, pose.

    Attributes:
        f: focal length in pixels (square pixels, no skew).
        cx, cy: principal point, corner-origin pixels.
        k1, k2: radial distortion (the factor ``1 + k1 r^2 + k2 r^4``).
        R : (3, 3) float, world -> camera rotation.
        t : (3,) float, world -> camera translation (world units).

    Raises:
        ValueError: (on construction) for a non-positive focal length,
            non-finite values or a matrix that is not a rotation.
    """

    f: float
    cx: float
    cy: float
    k1: float
    k2: float
    R: FloatArray
    t: FloatArray

    def __post_init__(self) -> None:
        rot = np.array(self.R, dtype=np.float64)
        t = np.array(self.t, dtype=np.float64).reshape(-1)
        if rot.shape != (3, 3) or t.shape != (3,):
            raise ValueError(f"R must be (3, 3) and t (3,), got {rot.shape} and {t.shape}")
        scalars = (self.f, self.cx, self.cy, self.k1, self.k2)
        if not (np.isfinite(rot).all() and np.isfinite(t).all() and np.isfinite(scalars).all()):
            raise ValueError("camera parameters must be finite")
        if not self.f > 0:
            raise ValueError(f"focal length must be positive, got {self.f}")
        if not np.allclose(rot @ rot.T, np.eye(3), atol=1e-6) or np.linalg.det(rot) < 0:
            raise ValueError("R must be a rotation matrix")
        for name in ("f", "cx", "cy", "k1", "k2"):
            object.__setattr__(self, name, float(getattr(self, name)))
        object.__setattr__(self, "R", rot)
        object.__setattr__(self, "t", t)

    @property
    def K(self) -> FloatArray:
        """(3, 3) float intrinsic matrix (corner-origin pixels)."""
        return np.array([[self.f, 0.0, self.cx], [0.0, self.f, self.cy], [0.0, 0.0, 1.0]])

    @property
    def dist(self) -> FloatArray:
        """(2,) float, ``(k1, k2)``."""
        return np.array([self.k1, self.k2])

    @property
    def centre(self) -> FloatArray:
        """The optical centre in world coordinates, (3,) float."""
        return -self.R.T @ self.t

    def matrix(self) -> FloatArray:
        """(3, 4) float ``K [R | t]``: world points to pinhole pixels."""
        return self.K @ np.hstack([self.R, self.t[:, None]])

    def dlt(self) -> FloatArray:
        """(11,) float, the DLT parameters (eqs. 6-7) of :meth:`matrix`, scaled to ``p12 = 1``.

        Raises:
            CalibrationError: when the world origin is on the principal plane.
        """
        pm = self.matrix()
        if abs(pm[2, 3]) < 1e-12 * np.abs(pm).max():
            raise CalibrationError("the world origin lies on the camera's principal plane")
        return (pm / pm[2, 3]).reshape(-1)[:11].copy()

    def vector(self) -> FloatArray:
        """(11,) float packed parameters (module docstring)."""
        return np.concatenate([rotation_vector(self.R), self.t, [self.f, self.cx, self.cy, self.k1, self.k2]])

    @classmethod
    def from_vector(cls, v: npt.ArrayLike) -> "Camera":
        """The camera of packed parameters ``(11,)``."""
        v = np.asarray(v, dtype=np.float64)
        if v.shape != (N_PARAMS,):
            raise ValueError(f"a camera vector has {N_PARAMS} values, got shape {v.shape}")
        return cls(v[6], v[7], v[8], v[9], v[10], rodrigues(v[:3]), v[3:6])

    def project(self, points: npt.ArrayLike) -> FloatArray:
        """Distorted pixels of world points.

        Args:
            points : (n, 3) float; nan rows give nan.

        Returns:
            (n, 2) float.
        """
        return project_vectors(self.vector()[None], as_points(points, 3)[None])[0]

    def undistort(self, image: npt.ArrayLike) -> FloatArray:
        """Pinhole pixels of tracked (distorted) pixels.

        Args:
            image : (..., 2) float; nan stays nan.

        Returns:
            (..., 2) float.
        """
        return undistort_points(np.asarray(image, dtype=np.float64)[None],
                                np.array([[self.f, self.cx, self.cy, self.k1, self.k2]]))[0]

    def with_pose(self, R: npt.ArrayLike, t: npt.ArrayLike) -> "Camera":
        """The same intrinsics at another pose."""
        return Camera(self.f, self.cx, self.cy, self.k1, self.k2, np.asarray(R, float), np.asarray(t, float))


def project_vectors(vectors: FloatArray, points: FloatArray) -> FloatArray:
    """Project points through packed cameras, vectorised (the bundle adjustment's inner loop).

    Args:
        vectors : (k, 11) float packed cameras.
        points : (k, m, 3) float, the points each camera sees.

    Returns:
        (k, m, 2) float distorted pixels.
    """
    rot = rodrigues(vectors[:, :3])  # (k, 3, 3)
    xc = np.einsum("kij,kmj->kmi", rot, points) + vectors[:, None, 3:6]
    with np.errstate(divide="ignore", invalid="ignore"):
        xy = xc[..., :2] / xc[..., 2:]
    r2 = np.sum(xy * xy, axis=-1, keepdims=True)
    k1, k2 = vectors[:, None, 9:10], vectors[:, None, 10:11]
    factor = 1.0 + r2 * (k1 + k2 * r2)
    return vectors[:, None, 6:7] * xy * factor + vectors[:, None, 7:9]


def _per_camera(image: npt.ArrayLike, intrinsics: FloatArray) -> FloatArray:
    """``image`` as floats, checked to be ``(c, ..., 2)``: pixels of each of the ``c`` cameras of ``intrinsics``."""
    im = np.asarray(image, dtype=np.float64)
    if im.ndim < 2 or im.shape[-1] != 2 or len(intrinsics) != im.shape[0]:
        raise ValueError(f"image must have shape ({len(intrinsics)}, ..., 2), got {im.shape}")
    return im


def _k_dist(row: FloatArray) -> tuple[FloatArray, FloatArray]:
    f, cx, cy, k1, k2 = row
    return np.array([[f, 0.0, cx], [0.0, f, cy], [0.0, 0.0, 1.0]]), np.array([k1, k2, 0.0, 0.0, 0.0])


def undistort_points(image: FloatArray, intrinsics: FloatArray) -> FloatArray:
    """Remove radial distortion from pixels of several cameras at once.

    OpenCV's ``undistortPoints`` (its fixed-point iteration; ~1e-4 px) per
    camera, into the same K: a few microseconds for a frame's markers, where
    the same iteration in numpy costs a hundred.

    Args:
        image : (c, ..., 2) float, distorted pixels of camera c; nan stays nan.
        intrinsics : (c, 5) float, ``(f, cx, cy, k1, k2)`` per camera.

    Returns:
        (c, ..., 2) float pinhole pixels.

    Raises:
        ValueError: when image is not (c, ..., 2).
    """
    import cv2

    im = _per_camera(image, intrinsics)
    out = np.empty_like(im)
    for k, row in enumerate(np.asarray(intrinsics, dtype=np.float64)):
        pts = np.ascontiguousarray(im[k].reshape(-1, 1, 2))
        if pts.shape[0] == 0:
            continue
        kk, dist = _k_dist(row)
        out[k] = cv2.undistortPoints(pts, kk, dist, P=kk).reshape(im[k].shape)
    return out


def distort_points(image: FloatArray, intrinsics: FloatArray) -> FloatArray:
    """Add radial distortion to pinhole pixels of several cameras (inverse of :func:`undistort_points`).

    Args:
        image : (c, ..., 2) float pinhole pixels; nan stays nan.
        intrinsics : (c, 5) float, ``(f, cx, cy, k1, k2)`` per camera.

    Returns:
        (c, ..., 2) float distorted pixels.

    Raises:
        ValueError: when image is not (c, ..., 2).
    """
    im = _per_camera(image, intrinsics)
    shape = (im.shape[0],) + (1,) * (im.ndim - 1)
    f = intrinsics[:, 0].reshape(shape)
    c = intrinsics[:, 1:3].reshape(shape[:-1] + (2,))
    x = (im - c) / f
    r2 = np.sum(x * x, axis=-1, keepdims=True)
    return x * (1.0 + r2 * (intrinsics[:, 3].reshape(shape) + intrinsics[:, 4].reshape(shape) * r2)) * f + c


def from_dlt(p: npt.ArrayLike, size: Sequence[int]) -> Camera:
    """The nearest webcam model to a DLT camera: its starting point (no distortion).

    The DLT's two focal lengths are averaged, its skew dropped; a principal
    point more than :data:`PRINCIPAL_TRUST` of the image size from the centre
    is replaced by the centre. The pose is the DLT's.

    Args:
        p : (11,) float DLT parameters.
        size: (w, h) of the images.

    Raises:
        CalibrationError: when the DLT describes no camera.
    """
    k, rot, t = decompose(p)
    w, h = size
    f = float(np.sqrt(abs(k[0, 0] * k[1, 1])))
    cx, cy = float(k[0, 2]), float(k[1, 2])
    if abs(cx - w / 2.0) > PRINCIPAL_TRUST * w or abs(cy - h / 2.0) > PRINCIPAL_TRUST * h:
        cx, cy = w / 2.0, h / 2.0
    if not np.isfinite(f) or f <= 0:
        raise CalibrationError("the DLT gives no focal length")
    return Camera(f, cx, cy, 0.0, 0.0, rot, t)
