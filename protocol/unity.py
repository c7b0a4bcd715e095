"""The body frame and Unity's frame, and rotations between them.

The body frame (interface page) is right-handed: +X toward the performer's
left, +Y up, +Z forward. The VMC protocol speaks Unity's frame: left-handed,
+X right, +Y up, +Z forward, the avatar facing +Z with its right hand on +X.
The two differ by the sign of X, so a vector maps as ``(-x, y, z)`` and a
rotation ``R`` as ``F R F`` with ``F = diag(-1, 1, 1)``; the quaternion
``(x, y, z, w)`` becomes ``(x, -y, -z, w)``. Unity's quaternion arithmetic is
the ordinary one applied to Unity coordinates, so the standard formulas below
hold in either frame.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from armcap.types import FloatArray

_FLIP = np.array([-1.0, 1.0, 1.0])


def vector_to_unity(vectors: npt.ArrayLike) -> FloatArray:
    """Body-frame vectors ``(..., 3)`` to Unity's frame ``(..., 3)``."""
    return np.asarray(vectors, dtype=np.float64) * _FLIP


def vector_from_unity(vectors: npt.ArrayLike) -> FloatArray:
    """Unity-frame vectors ``(..., 3)`` to the body frame ``(..., 3)``."""
    return np.asarray(vectors, dtype=np.float64) * _FLIP


def quaternion_to_unity(quats: npt.ArrayLike) -> FloatArray:
    """Body-frame quaternions ``(..., 4)`` as ``(x, y, z, w)`` to Unity's frame."""
    return np.asarray(quats, dtype=np.float64) * np.array([1.0, -1.0, -1.0, 1.0])


def matrix_to_quaternion(matrices: npt.ArrayLike) -> FloatArray:
    """Rotation matrices ``(..., 3, 3)`` to unit quaternions ``(..., 4)`` ``(x, y, z, w)``.

    Shepperd's method: the largest of the four candidate pivots is used, so
    the result is accurate for every rotation. ``w >= 0`` in the output.

    Raises:
        ValueError: when the input is not ``(..., 3, 3)``.
    """
    m = np.asarray(matrices, dtype=np.float64)
    if m.shape[-2:] != (3, 3):
        raise ValueError(f"matrices must have shape (..., 3, 3), got {m.shape}")
    flat = m.reshape(-1, 3, 3)
    tr = np.trace(flat, axis1=1, axis2=2)
    diag = np.diagonal(flat, axis1=1, axis2=2)
    pivots = np.column_stack([diag, tr])  # choose the largest of x, y, z, w
    choice = np.argmax(pivots, axis=1)
    q = np.empty((len(flat), 4))
    for k in range(4):
        sel = choice == k
        if not sel.any():
            continue
        r = flat[sel]
        if k == 3:
            s = 2.0 * np.sqrt(1.0 + tr[sel])
            q[sel] = np.column_stack([
                (r[:, 2, 1] - r[:, 1, 2]) / s,
                (r[:, 0, 2] - r[:, 2, 0]) / s,
                (r[:, 1, 0] - r[:, 0, 1]) / s,
                s / 4.0,
            ])
        else:
            i, j, l = k, (k + 1) % 3, (k + 2) % 3
            s = 2.0 * np.sqrt(np.maximum(1.0 + r[:, i, i] - r[:, j, j] - r[:, l, l], 1e-300))
            out = np.empty((len(r), 4))
            out[:, i] = s / 4.0
            out[:, j] = (r[:, j, i] + r[:, i, j]) / s
            out[:, l] = (r[:, l, i] + r[:, i, l]) / s
            out[:, 3] = (r[:, l, j] - r[:, j, l]) / s
            q[sel] = out
    q *= np.where(q[:, 3:4] < 0, -1.0, 1.0)
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return q.reshape(m.shape[:-2] + (4,))


def quaternion_to_matrix(quats: npt.ArrayLike) -> FloatArray:
    """Quaternions ``(..., 4)`` ``(x, y, z, w)`` to rotation matrices ``(..., 3, 3)``."""
    q = np.asarray(quats, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    x, y, z, w = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def rotate(quats: npt.ArrayLike, vectors: npt.ArrayLike) -> FloatArray:
    """Rotate vectors ``(..., 3)`` by quaternions ``(..., 4)`` (broadcasting)."""
    return np.einsum("...ij,...j->...i", quaternion_to_matrix(quats), np.asarray(vectors, dtype=np.float64))
