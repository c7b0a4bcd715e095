"""The body frame from the held poses: a similarity, not the cameras.

Once the cameras are calibrated in some world frame of their own (the
bundle adjustment's), the four poses only say where the body frame is
(interface page): origin midway between the shoulder markers, +X toward the
performer's left, +Y up, +Z forward, shoulder width 100. That is seven
numbers, a similarity ``X_body = s Q (X - o)``:

- ``o``: the midpoint of the two shoulder markers, averaged over the poses
  (the shoulders do not move between them);
- ``s``: 100 over the shoulder width (the adjustment's length if given, else
  the poses');
- ``Q``: the rotation that best takes the poses' arm segment *directions*
  onto the targets' (Kabsch on unit vectors: a performer whose upper arm is
  8% shorter than nominal does not tilt the frame, as fitting the points
  would in pose 4), turned about the origin so that +X is exactly the
  measured right-to-left shoulder direction; a pose held a few degrees off
  turns one direction of sixteen and the frame by a fraction of that.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from armcap.markers import CHAINS
from armcap.types import FloatArray, check_shape

from .camera import Camera
from .dlt import CalibrationError

#: The shoulder markers (right, left).
_SHOULDERS = (CHAINS[0][0], CHAINS[1][0])


def kabsch(source: FloatArray, target: FloatArray) -> FloatArray:
    """The rotation ``Q`` (3, 3) minimising ``sum |Q source_i - target_i|^2`` of centred points ``(n, 3)``."""
    h = source.T @ target
    u, _, vt = np.linalg.svd(h)
    d = np.sign(np.linalg.det(vt.T @ u.T))
    return vt.T @ np.diag([1.0, 1.0, d]) @ u.T


def _directions(points: FloatArray) -> FloatArray:
    """(4 * 6, 3) float: the unit vectors of each arm's upper arm, forearm and shoulder-to-hand line in each pose.

    The shoulder-to-hand line needs no elbow: an elbow hidden behind the
    hand (arms forward) still leaves the arm's direction.
    """
    out = []
    for shoulder, elbow, hand in CHAINS:
        for a, b in ((shoulder, elbow), (elbow, hand), (shoulder, hand)):
            v = points[:, b] - points[:, a]
            with np.errstate(invalid="ignore", divide="ignore"):
                out.append(v / np.linalg.norm(v, axis=1, keepdims=True))
    return np.concatenate(out)


def body_similarity(
    points: npt.ArrayLike, targets: npt.ArrayLike, shoulder_width: float | None = None
) -> tuple[float, FloatArray, FloatArray]:
    """The similarity that puts the poses' reconstructed markers into the body frame.

    Args:
        points : (4, 6, 3) float, each pose's markers in the cameras' world
            frame, nan where not reconstructed.
        targets : (4, 6, 3) float, their body-frame targets.
        shoulder_width: the shoulder width in world units, if known better
            than from the poses (the bundle adjustment's).

    Returns:
        ``(s, Q, o)``: scale, (3, 3) rotation, (3,) origin with
        ``X_body = s Q (X - o)``.

    Raises:
        CalibrationError: when the shoulders or too few points were reconstructed.
    """
    pts = np.asarray(points, dtype=np.float64)
    tgt = np.asarray(targets, dtype=np.float64)
    check_shape(pts, (4, 6, 3), "points")
    check_shape(tgt, (4, 6, 3), "targets")
    right, left = pts[:, _SHOULDERS[0]], pts[:, _SHOULDERS[1]]
    both = np.isfinite(right).all(axis=1) & np.isfinite(left).all(axis=1)
    if not both.any():
        raise CalibrationError("neither camera pair saw both shoulders in any pose: the body frame has no origin")
    origin = 0.5 * (right[both] + left[both]).mean(axis=0)
    across = (left[both] - right[both]).mean(axis=0)
    width = float(np.linalg.norm(across)) if shoulder_width is None else float(shoulder_width)
    if not width > 0:
        raise CalibrationError("the shoulders coincide: the body frame has no scale")
    scale = 100.0 / width
    src, dst = _directions(pts), _directions(tgt)
    ok = np.isfinite(src).all(axis=1) & np.isfinite(dst).all(axis=1)
    if ok.sum() < 2:
        raise CalibrationError(f"only {int(ok.sum())} arm segments reconstructed in the poses: the body frame has no axes")
    if np.linalg.svd(dst[ok], compute_uv=False)[1] < 0.3 * np.sqrt(ok.sum()):
        raise CalibrationError("only the T-pose's arms were reconstructed in the poses: the body frame has no up "
                               "direction; hold the forward, up and elbows-in poses in both cameras' view")
    q = kabsch(src[ok], dst[ok])
    # Keep the fit's up direction, but make +X exactly the shoulder line.
    x = across / np.linalg.norm(across)
    y = q.T @ np.array([0.0, 1.0, 0.0])  # the fit's body +Y in world coordinates
    y = y - x * (x @ y)
    if np.linalg.norm(y) < 1e-6:
        raise CalibrationError("the poses do not fix the up direction")
    y /= np.linalg.norm(y)
    z = np.cross(x, y)
    return scale, np.stack([x, y, z]), origin


def to_body(cameras: list[Camera], scale: float, rotation: FloatArray, origin: FloatArray) -> list[Camera]:
    """Cameras moved into the body frame of :func:`body_similarity`.

    A camera ``x_c = R X + t`` sees ``X = Q^T X_body / s + o``; its camera
    coordinates times ``s`` (same pixels) are ``R Q^T X_body + s (R o + t)``.
    """
    return [cam.with_pose(cam.R @ rotation.T, scale * (cam.R @ origin + cam.t)) for cam in cameras]


def apply(points: npt.ArrayLike, scale: float, rotation: FloatArray, origin: FloatArray) -> FloatArray:
    """Points ``(..., 3)`` in the body frame: ``s Q (X - o)``."""
    return scale * (np.asarray(points, dtype=np.float64) - origin) @ rotation.T
