"""Arm rotations from the six 3D markers (paper sec. 5, eqs. 14-19).

Output is what VMC streams (interface page, motion file ``bones``): local
rotations in Unity's convention, relative to the torso. Applied to a T-pose
humanoid whose other bones are at rest (rest = identity, the left arm along
Unity -X, the right arm along Unity +X), they put each arm segment along the
direction the markers give, seen in the torso frame.

Per arm, with every vector in the torso frame and in Unity coordinates:

- upper arm: ``a`` = the T-pose rest direction, ``b = X_e - X_s`` (eq. 14);
  the rotation about ``r_u = a x b`` (eq. 15) by ``alpha = arccos(a.b /
  |a||b|)`` (eq. 16), i.e. the smallest rotation taking a onto b;
- forearm: ``c = X_h - X_e`` (eq. 17); the rotation ``R(b->c)`` about
  ``r_f = b x c`` (eq. 18) by ``beta`` (eq. 19). The forearm is parented to
  the upper arm, so the streamed ``LowerArm`` rotation is local to it:
  ``L_lower = R_upper^-1 R(b->c) R_upper``.

The axis-angle pairs are turned into quaternions by the half-vector form
``q ~ (a x b, |a||b| + a.b)``, which is the same rotation as eqs. 15-16 but
stays accurate near 0 degrees where arccos does not. Two segments pointing
exactly opposite (180 degrees, where ``a x b`` vanishes) are turned about
Unity's up axis of the parent (upper arm: the torso's up, a horizontal sweep;
forearm: the upper arm's own up, the elbow's hinge in the T-pose).

Missing data: a bone whose markers (or either shoulder, which the torso
frame needs) are nan, or whose segment has zero length, gets a nan
quaternion; ``LowerArm`` is nan whenever its ``UpperArm`` is. The pipeline
holds the last good rotation of such a bone.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from armcap.markers import LEFT_ELBOW, LEFT_HAND, LEFT_SHOULDER, RIGHT_ELBOW, RIGHT_HAND, RIGHT_SHOULDER
from armcap.protocol.unity import rotate, vector_to_unity
from armcap.types import FloatArray, Quaternion

#: The bones solved, in the order of the batch arrays.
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

_UP = np.array([0.0, 1.0, 0.0])
_IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])
#: Segments shorter than this (body units; the shoulder width is 100) count as missing.
MIN_SEGMENT = 1e-6
#: |q| of the unnormalised half-vector quaternion below which two unit
#: vectors count as exactly opposite (2 (1 + cos) < 1e-16: within ~1e-8 rad).
_OPPOSITE = 1e-8


def _points(points: npt.ArrayLike) -> FloatArray:
    arr = np.asarray(points, dtype=np.float64)
    if arr.ndim < 2 or arr.shape[-2:] != (6, 3):
        raise ValueError(f"points must have shape (..., 6, 3), got {arr.shape}")
    return arr


def _unit(v: FloatArray, min_norm: float = MIN_SEGMENT) -> FloatArray:
    """Normalise the last axis; nan where the norm is below ``min_norm`` or nan."""
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n >= min_norm, v / n, np.nan)


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """Cross product over the last axis (np.cross costs more than the arithmetic here)."""
    a, b = np.broadcast_arrays(a, b)
    return np.stack(
        [
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ],
        axis=-1,
    )


def quaternion_multiply(q1: npt.ArrayLike, q2: npt.ArrayLike) -> FloatArray:
    """Hamilton product ``q1 q2`` of ``(..., 4)`` ``(x, y, z, w)`` quaternions (rotate by q2, then q1)."""
    a = np.asarray(q1, dtype=np.float64)
    b = np.asarray(q2, dtype=np.float64)
    av, aw = a[..., :3], a[..., 3:]
    bv, bw = b[..., :3], b[..., 3:]
    vec = aw * bv + bw * av + _cross(av, bv)
    w = aw * bw - np.sum(av * bv, axis=-1, keepdims=True)
    return np.concatenate([vec, w], axis=-1)


def quaternion_conjugate(q: npt.ArrayLike) -> FloatArray:
    """The inverse of unit quaternions ``(..., 4)``."""
    return np.asarray(q, dtype=np.float64) * np.array([-1.0, -1.0, -1.0, 1.0])


def rotation_between(a: npt.ArrayLike, b: npt.ArrayLike, opposite_axis: npt.ArrayLike = _UP) -> FloatArray:
    """Smallest rotation taking direction a onto direction b (eqs. 15-16 / 18-19).

    Args:
        a: (..., 3) float, nonzero.
        b: (..., 3) float, nonzero.
        opposite_axis: (..., 3) float perpendicular to a, the axis used
            when b is exactly opposite to a.

    Returns:
        (..., 4) unit quaternion ``(x, y, z, w)`` with ``w >= 0``; nan where a
        or b is nan or zero.
    """
    ua, ub = _unit(np.asarray(a, dtype=np.float64)), _unit(np.asarray(b, dtype=np.float64))
    q = np.concatenate([_cross(ua, ub), 1.0 + np.sum(ua * ub, axis=-1, keepdims=True)], axis=-1)
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    axis = _unit(np.broadcast_to(np.asarray(opposite_axis, dtype=np.float64), q[..., :3].shape), 0.0)
    flipped = np.concatenate([axis, np.zeros(axis.shape[:-1] + (1,))], axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(norm < _OPPOSITE, flipped, q / norm)


def torso_frame(points: npt.ArrayLike) -> FloatArray:
    """The torso axes in the body frame (interface page, motion file ``bones``).

    +X from the right to the left shoulder marker, +Y the body frame's up made
    perpendicular to X, +Z = X x Y.

    Args:
        points: (..., 6, 3) float, body-frame markers in MARKERS order.

    Returns:
        (..., 3, 3) rotation whose columns are the torso's X, Y, Z; nan when a
        shoulder is nan, the shoulders coincide or the shoulder line is vertical.
    """
    p = _points(points)
    x = _unit(p[..., LEFT_SHOULDER, :] - p[..., RIGHT_SHOULDER, :])
    y = _unit(_UP - np.sum(x * _UP, axis=-1, keepdims=True) * x)
    frame = np.stack([x, y, _cross(x, y)], axis=-1)
    return np.where(np.isfinite(frame).all(axis=(-2, -1), keepdims=True), frame, np.nan)


def segment_directions(points: npt.ArrayLike) -> FloatArray:
    """Unit direction of each arm segment in the torso frame, Unity coordinates.

    Args:
        points: (..., 6, 3) float, body-frame markers in MARKERS order.

    Returns:
        (..., 4, 3) float in ARM_BONES order (segments of :data:`SEGMENTS`);
        nan where a marker or shoulder is missing or a segment has no length.
    """
    p = _points(points)
    frame = torso_frame(p)  # (..., 3, 3)
    seg = np.stack([p[..., j, :] - p[..., i, :] for i, j in SEGMENTS], axis=-2)  # eqs. 14, 17
    in_torso = np.einsum("...ji,...bj->...bi", frame, seg)  # R^T d per bone
    return vector_to_unity(_unit(in_torso))


def bone_directions(quats: npt.ArrayLike) -> FloatArray:
    """Where solved rotations put each segment (forward kinematics on the T-pose rig).

    Args:
        quats: (..., 4, 4) float, ARM_BONES order, local rotations as solved.

    Returns:
        (..., 4, 3) float unit directions in the torso frame, Unity coordinates.
    """
    q = np.asarray(quats, dtype=np.float64)
    if q.shape[-2:] != (4, 4):
        raise ValueError(f"quats must have shape (..., 4, 4), got {q.shape}")
    upper = q[..., 0::2, :]
    lower_global = quaternion_multiply(upper, q[..., 1::2, :])
    glob = np.stack([upper[..., 0, :], lower_global[..., 0, :], upper[..., 1, :], lower_global[..., 1, :]], axis=-2)
    return rotate(glob, REST_DIRECTIONS)


def _positive_w(q: FloatArray) -> FloatArray:
    return np.where(q[..., 3:] < 0, -q, q)


def solve_arms_batch(points: npt.ArrayLike) -> FloatArray:
    """Arm rotations of many frames (eqs. 14-19).

    Args:
        points: (n, 6, 3) float (or any (..., 6, 3)), body-frame markers in
            MARKERS order, nan = missing.

    Returns:
        (n, 4, 4) float: one ``(x, y, z, w)`` quaternion (``w >= 0``) per bone
        in ARM_BONES order, Unity convention, relative to the torso;
        ``LowerArm`` local to its ``UpperArm``; nan where not solvable.
    """
    d = segment_directions(points)  # (..., 4, 3): a->b for upper arms, b->c for forearms
    b, c = d[..., 0::2, :], d[..., 1::2, :]  # (..., 2, 3): left arm, right arm
    a = np.broadcast_to(REST_DIRECTIONS[0::2], b.shape)
    q_u = rotation_between(a, b, _UP)  # eqs. 14-16
    safe_u = np.where(np.isfinite(q_u).all(axis=-1, keepdims=True), q_u, _IDENTITY)
    hinge = rotate(safe_u, _UP)  # the upper arm's up: perpendicular to b
    q_bc = rotation_between(b, c, hinge)  # eqs. 17-19, in the torso frame
    q_l = quaternion_multiply(quaternion_multiply(quaternion_conjugate(q_u), q_bc), q_u)
    q_l = q_l / np.linalg.norm(q_l, axis=-1, keepdims=True)
    q = np.empty(d.shape[:-1] + (4,))
    q[..., 0::2, :] = _positive_w(q_u)
    q[..., 1::2, :] = _positive_w(q_l)
    return q


def solve_arms(points: npt.ArrayLike) -> dict[str, Quaternion]:
    """Arm rotations of one frame (eqs. 14-19), as VMC streams them.

    Args:
        points: (6, 3) float, body-frame markers in MARKERS order, nan = missing.

    Returns:
        bone name -> (4,) quaternion ``(x, y, z, w)`` for the four ARM_BONES;
        nan quaternions for a bone that cannot be solved (see the module
        docstring: the pipeline holds the last good value).

    Raises:
        ValueError: when points is not (6, 3).
    """
    p = np.asarray(points, dtype=np.float64)
    if p.shape != (6, 3):
        raise ValueError(f"points must have shape (6, 3), got {p.shape}")
    q = solve_arms_batch(p[None])[0]
    return {name: q[i].copy() for i, name in enumerate(ARM_BONES)}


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
    """
    p = _points(points)
    out = []
    for s, e, h in ((RIGHT_SHOULDER, RIGHT_ELBOW, RIGHT_HAND), (LEFT_SHOULDER, LEFT_ELBOW, LEFT_HAND)):
        u = _unit(p[..., s, :] - p[..., e, :])
        v = _unit(p[..., h, :] - p[..., e, :])
        out.append(np.degrees(np.arctan2(np.linalg.norm(_cross(u, v), axis=-1), np.sum(u * v, axis=-1))))
    return np.stack(out, axis=-1)
