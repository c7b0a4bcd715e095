"""The two simulated webcams: intrinsics, lens distortion, placement, projection.

World frame: metres with the body frame's axes (+X the performer's left, +Y
up, +Z toward the cameras), origin midway between the shoulder markers at
calibration (see :mod:`armcap.sim.body`). A camera maps a world point X to
OpenCV camera coordinates ``x_c = R @ X + t`` (x right, y down, z along the
optical axis); ``K`` and ``dist`` are OpenCV's (pixel centres at integers).
:meth:`SimCamera.project` returns armcap's corner-origin pixels (+0.5).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ..types import FloatArray

SIZE = (640, 480)


@dataclass(frozen=True)
class SimCamera:
    """One pinhole camera with radial distortion.

    Attributes:
        K : (3, 3) float, OpenCV intrinsics.
        dist : (5,) float, OpenCV (k1, k2, p1, p2, k3).
        R : (3, 3) float, world -> camera rotation.
        t : (3,) float, world -> camera translation, metres.
        size: (w, h) pixels.
    """

    K: FloatArray
    dist: FloatArray
    R: FloatArray
    t: FloatArray
    size: tuple[int, int] = SIZE

    @property
    def centre(self) -> FloatArray:
        """The camera's optical centre in the world, (3,) metres."""
        return -self.R.T @ self.t

    def project(self, points: FloatArray) -> FloatArray:
        """Distorted corner-origin pixels of world points.

        Args:
            points : (..., 3) float, metres.

        Returns:
            (..., 2) float pixels.
        """
        pts = np.asarray(points, float)
        flat = pts.reshape(-1, 3)
        rvec, _ = cv2.Rodrigues(self.R)
        uv, _ = cv2.projectPoints(flat, rvec, self.t, self.K, self.dist)
        return uv.reshape(pts.shape[:-1] + (2,)) + 0.5

    def to_camera(self, points: FloatArray) -> FloatArray:
        """Camera coordinates of world points, (..., 3) -> (..., 3) metres."""
        return np.asarray(points, float) @ self.R.T + self.t

    def projection_matrix(self, unit: float) -> FloatArray:
        """The undistorted 3x4 projection of body-frame points to corner-origin pixels.

        Args:
            unit: metres per body-frame unit (the performer's shoulder width / 100).

        Returns:
            (3, 4) float P with ``[u w, v w, w] = P @ [X, Y, Z, 1]``.
        """
        shift = np.array([[1.0, 0.0, 0.5], [0.0, 1.0, 0.5], [0.0, 0.0, 1.0]])
        return shift @ self.K @ np.hstack([self.R, self.t[:, None] / unit])

    def to_json(self, unit: float) -> dict:
        """The camera as plain lists for session.json (see :mod:`armcap.sim.session`)."""
        rvec, _ = cv2.Rodrigues(self.R)
        return {
            "K": self.K.tolist(), "dist": self.dist.tolist(), "R": self.R.tolist(), "t": self.t.tolist(),
            "rvec": rvec.ravel().tolist(), "centre": self.centre.tolist(),
            "P_body": self.projection_matrix(unit).tolist(),
        }


def look_at(centre: FloatArray, target: FloatArray, roll_deg: float = 0.0) -> tuple[FloatArray, FloatArray]:
    """R, t of a camera at ``centre`` (3,) looking at ``target`` (3,), world +Y up, rolled by ``roll_deg``."""
    z = target - centre
    z = z / np.linalg.norm(z)
    x = np.cross(z, np.array([0.0, 1.0, 0.0]))
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    r = np.radians(roll_deg)
    x, y = np.cos(r) * x + np.sin(r) * y, -np.sin(r) * x + np.cos(r) * y
    R = np.stack([x, y, z])
    return R, -R @ centre


def place_cameras(rng: np.random.Generator, size: tuple[int, int] = SIZE) -> list[SimCamera]:
    """Two webcams as a desk user sets them up, seeded.

    1.4-1.5 m in front of the performer, 0.4-0.5 m apart (so each stands near the line of one forward-pointing arm), 0.02-0.08 m
    above the shoulders, each aimed at the upper chest with a little random
    roll and tilt; f 415-450 px (horizontal FOV about 71-75 degrees),
    principal point within 8 px of the centre, small barrel distortion.
    Camera 0 stands on the performer's left (+X), camera 1 on the right.

    Returns:
        [left, right] cameras.
    """
    w, h = size
    distance = rng.uniform(1.38, 1.5)
    baseline = rng.uniform(0.4, 0.5)
    height = rng.uniform(0.02, 0.08)
    cams = []
    for sign in (1.0, -1.0):
        f = rng.uniform(415.0, 450.0) * w / 640.0
        K = np.array([[f, 0.0, (w - 1) / 2.0 + rng.uniform(-8, 8)],
                      [0.0, f, (h - 1) / 2.0 + rng.uniform(-8, 8)],
                      [0.0, 0.0, 1.0]])
        dist = np.array([rng.uniform(-0.08, 0.0), rng.uniform(-0.02, 0.02), 0.0, 0.0, 0.0])
        centre = np.array([sign * baseline / 2.0 + rng.uniform(-0.015, 0.015), height + rng.uniform(-0.02, 0.02),
                           distance + rng.uniform(-0.04, 0.04)])
        target = np.array([rng.uniform(-0.03, 0.03), rng.uniform(0.02, 0.06), 0.0])
        R, t = look_at(centre, target, rng.uniform(-3.0, 3.0))
        cams.append(SimCamera(K, dist, R, t, size))
    return cams
