"""Quaternion and 3-vector arithmetic over the last axis of numpy arrays.

Quaternions are ``(x, y, z, w)`` (as everywhere in armcap); every function
takes any leading shape and broadcasts. The arm solver (:mod:`armcap.solve`)
and the arms' geometry (:mod:`armcap.kinematics`) are built from these;
converting to and from Unity's frame and matrices is
:mod:`armcap.protocol.unity`.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from armcap.types import FloatArray

#: Vectors shorter than this have no direction: :func:`unit` gives nan for them.
MIN_NORM = 1e-6
#: (4,) float: the rotation that does nothing.
IDENTITY: FloatArray = np.array([0.0, 0.0, 0.0, 1.0])
IDENTITY.setflags(write=False)
#: |q| of the unnormalised half-vector quaternion below which two unit
#: vectors count as exactly opposite (2 (1 + cos) < 1e-16: within ~1e-8 rad).
_OPPOSITE = 1e-8
_Y = np.array([0.0, 1.0, 0.0])


def unit(v: FloatArray, min_norm: float = MIN_NORM) -> FloatArray:
    """Normalise the last axis; nan where the norm is below ``min_norm`` or nan."""
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n >= min_norm, v / n, np.nan)


def cross(a: FloatArray, b: FloatArray) -> FloatArray:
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
    vec = aw * bv + bw * av + cross(av, bv)
    w = aw * bw - np.sum(av * bv, axis=-1, keepdims=True)
    return np.concatenate([vec, w], axis=-1)


def quaternion_conjugate(q: npt.ArrayLike) -> FloatArray:
    """The inverse of unit quaternions ``(..., 4)``."""
    return np.asarray(q, dtype=np.float64) * np.array([-1.0, -1.0, -1.0, 1.0])


def positive_w(q: FloatArray) -> FloatArray:
    """The same rotations ``(..., 4)`` with ``w >= 0`` (``q`` and ``-q`` are one rotation)."""
    return np.where(q[..., 3:] < 0, -q, q)


def rotation_between(a: npt.ArrayLike, b: npt.ArrayLike, opposite_axis: npt.ArrayLike = _Y) -> FloatArray:
    """Smallest rotation taking direction a onto direction b (paper eqs. 15-16 / 18-19).

    Args:
        a: (..., 3) float, nonzero.
        b: (..., 3) float, nonzero.
        opposite_axis: (..., 3) float perpendicular to a, the axis used
            when b is exactly opposite to a (default +Y, up).

    Returns:
        (..., 4) unit quaternion ``(x, y, z, w)`` with ``w >= 0``; nan where a
        or b is nan or zero.
    """
    ua, ub = unit(np.asarray(a, dtype=np.float64)), unit(np.asarray(b, dtype=np.float64))
    q = np.concatenate([cross(ua, ub), 1.0 + np.sum(ua * ub, axis=-1, keepdims=True)], axis=-1)
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    axis = unit(np.broadcast_to(np.asarray(opposite_axis, dtype=np.float64), q[..., :3].shape), 0.0)
    flipped = np.concatenate([axis, np.zeros(axis.shape[:-1] + (1,))], axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(norm < _OPPOSITE, flipped, q / norm)


def hinge_rotation(quats: npt.ArrayLike, axis: npt.ArrayLike) -> FloatArray:
    """The part of rotations that turns about ``axis`` (swing-twist decomposition).

    ``q = q_swing q_twist`` with ``q_twist`` about ``axis``: what a rig keeps
    of a streamed forearm rotation when its elbow bends only about its hinge
    (the rest, swing about any other axis, is dropped).

    Args:
        quats: (..., 4) float ``(x, y, z, w)`` unit quaternions.
        axis: (..., 3) float unit axis (broadcast).

    Returns:
        (..., 4) float unit quaternion about ``axis`` with ``w >= 0``; the
        identity where ``q`` has no part about ``axis`` (a 180-degree swing).
    """
    q = np.asarray(quats, dtype=np.float64)
    ax = np.broadcast_to(np.asarray(axis, dtype=np.float64), q[..., :3].shape)
    proj = np.sum(q[..., :3] * ax, axis=-1, keepdims=True)
    t = np.concatenate([proj * ax, q[..., 3:]], axis=-1)
    norm = np.linalg.norm(t, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(norm > 1e-12, t / norm, IDENTITY)
    return positive_w(out)
