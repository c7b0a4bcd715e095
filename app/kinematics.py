"""The arms' geometry in the torso frame (interface page, motion file ``bones``).

The torso frame of the six body-frame markers, each arm segment's direction
in it (Unity coordinates), where solved rotations put the segments on the
T-pose rig (forward kinematics: the check of :mod:`armcap.solve`), and the
angle at each elbow.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from armcap.markers import LEFT_ELBOW, LEFT_HAND, LEFT_SHOULDER, RIGHT_ELBOW, RIGHT_HAND, RIGHT_SHOULDER
from armcap.protocol.unity import rotate, vector_to_unity
from armcap.quaternions import MIN_NORM, cross, quaternion_multiply, unit
from armcap.types import FloatArray

#: The arm bones, in the order of the solved batch arrays.
ARM_BONES: tuple[str, ...] = ("LeftUpperArm", "LeftLowerArm", "RightUpperArm", "RightLowerArm")

#: (from, to) marker of each bone's segment, ARM_BONES order.
SEGMENTS: tuple[tuple[int, int], ...] = (
    (LEFT_SHOULDER, LEFT_ELBOW),
    (LEFT_ELBOW, LEFT_HAND),
    (RIGHT_SHOULDER, RIGHT_ELBOW),
    (RIGHT_ELBOW, RIGHT_HAND),
)

#: (4, 3) float: each bone's T-pose direction in Unity coordinates.
REST_DIRECTIONS: FloatArray = np.array([[-1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
REST_DIRECTIONS.setflags(write=False)
#: Body units the shoulder markers may be apart for a torso frame (calibrated: 100). Further
#: off, one of them is on the wrong blob, and every arm rotation would be wrong with it.
SHOULDER_WIDTHS = (60.0, 140.0)
#: Segments shorter than this (body units; the shoulder width is 100) count as missing.
MIN_SEGMENT = MIN_NORM
#: (3,) float: the body frame's up, +Y (Unity's too).
UP: FloatArray = np.array([0.0, 1.0, 0.0])
UP.setflags(write=False)


def as_markers(points: npt.ArrayLike) -> FloatArray:
    """``points`` as a float array of six markers ``(..., 6, 3)``.

    Raises:
        ValueError: for any other shape.
    """
    arr = np.asarray(points, dtype=np.float64)
    if arr.ndim < 2 or arr.shape[-2:] != (6, 3):
        raise ValueError(f"points must have shape (..., 6, 3), got {arr.shape}")
    return arr


def torso_frame(points: npt.ArrayLike) -> FloatArray:
    """The torso axes in the body frame (interface page, motion file ``bones``).

    +X from the right to the left shoulder marker, +Y the body frame's up made
    perpendicular to X, +Z = X x Y.

    Args:
        points: (..., 6, 3) float, body-frame markers in MARKERS order.

    Returns:
        (..., 3, 3) rotation whose columns are the torso's X, Y, Z; nan when a
        shoulder is nan, the shoulder line is vertical, or the shoulders are
        not :data:`SHOULDER_WIDTHS` apart (a marker on the wrong blob: the
        calibrated width is 100).

    Raises:
        ValueError: when points is not (..., 6, 3).
    """
    p = as_markers(points)
    line = p[..., LEFT_SHOULDER, :] - p[..., RIGHT_SHOULDER, :]
    width = np.linalg.norm(line, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore"):
        line = np.where((width >= SHOULDER_WIDTHS[0]) & (width <= SHOULDER_WIDTHS[1]), line, np.nan)
    x = unit(line, MIN_SEGMENT)
    y = unit(UP - np.sum(x * UP, axis=-1, keepdims=True) * x, MIN_SEGMENT)
    frame = np.stack([x, y, cross(x, y)], axis=-1)
    return np.where(np.isfinite(frame).all(axis=(-2, -1), keepdims=True), frame, np.nan)


def segment_directions(points: npt.ArrayLike) -> FloatArray:
    """Unit direction of each arm segment in the torso frame, Unity coordinates.

    Args:
        points: (..., 6, 3) float, body-frame markers in MARKERS order.

    Returns:
        (..., 4, 3) float in ARM_BONES order (segments of :data:`SEGMENTS`);
        nan where a marker or shoulder is missing or a segment has no length.

    Raises:
        ValueError: when points is not (..., 6, 3).
    """
    p = as_markers(points)
    frame = torso_frame(p)  # (..., 3, 3)
    seg = np.stack([p[..., j, :] - p[..., i, :] for i, j in SEGMENTS], axis=-2)  # eqs. 14, 17
    in_torso = np.einsum("...ji,...bj->...bi", frame, seg)  # R^T d per bone
    return vector_to_unity(unit(in_torso, MIN_SEGMENT))


def bone_directions(quats: npt.ArrayLike) -> FloatArray:
    """Where solved rotations put each segment (forward kinematics on the T-pose rig).

    Args:
        quats: (..., 4, 4) float in ARM_BONES order, or (..., 6, 4) with the
            shoulder bones after them, local rotations as solved.

    Returns:
        (..., 4, 3) float unit directions in the torso frame, Unity coordinates.

    Raises:
        ValueError: for any other shape.
    """
    q = np.asarray(quats, dtype=np.float64)
    if q.shape[-1] != 4 or q.ndim < 2 or q.shape[-2] not in (4, 6):
        raise ValueError(f"quats must have shape (..., 4, 4) or (..., 6, 4), got {q.shape}")
    upper = q[..., 0:4:2, :]
    if q.shape[-2] == 6:
        upper = quaternion_multiply(q[..., 4:6, :], upper)
    lower_global = quaternion_multiply(upper, q[..., 1:4:2, :])
    glob = np.stack([upper[..., 0, :], lower_global[..., 0, :], upper[..., 1, :], lower_global[..., 1, :]], axis=-2)
    return rotate(glob, REST_DIRECTIONS)


def elbow_angle(points: npt.ArrayLike) -> FloatArray:
    """Angle at each elbow, degrees: 180 = straight arm, 90 = bent square.

    The angle between elbow->shoulder and elbow->hand, the measure of the
    paper's sec. 6.2 accuracy check (three reconstructed points, ideal 90 and
    180 degrees).

    Args:
        points: (..., 6, 3) float, body-frame markers in MARKERS order.

    Returns:
        (..., 2) float in CHAINS order (right arm, left arm); nan where a
        marker is missing or a segment has no length.

    Raises:
        ValueError: when points is not (..., 6, 3).
    """
    p = as_markers(points)
    out = []
    for s, e, h in ((RIGHT_SHOULDER, RIGHT_ELBOW, RIGHT_HAND), (LEFT_SHOULDER, LEFT_ELBOW, LEFT_HAND)):
        u = unit(p[..., s, :] - p[..., e, :], MIN_SEGMENT)
        v = unit(p[..., h, :] - p[..., e, :], MIN_SEGMENT)
        out.append(np.degrees(np.arctan2(np.linalg.norm(cross(u, v), axis=-1), np.sum(u * v, axis=-1))))
    return np.stack(out, axis=-1)
