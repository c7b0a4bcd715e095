"""Shared type aliases and shape checks.

Shapes are written in the docstrings as ``points : (n, 3) float``. Missing
values (a marker a camera lost, a point that could not be triangulated) are
``nan``.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import numpy.typing as npt

#: Any float array; the docstring names the shape.
FloatArray = npt.NDArray[np.float64]
#: Any boolean array.
BoolArray = npt.NDArray[np.bool_]
#: An 8-bit BGR image, ``(h, w, 3) uint8``, as OpenCV reads it.
Image = npt.NDArray[np.uint8]
#: A quaternion ``(x, y, z, w)``.
Quaternion = FloatArray


def as_points(values: npt.ArrayLike, dim: int, name: str = "points") -> FloatArray:
    """Return ``values`` as an ``(n, dim)`` float array.

    Args:
        values: anything numpy turns into a 2D array of ``dim`` columns.
        dim: the number of columns expected (2 or 3).
        name: how the error message names the argument.

    Raises:
        ValueError: when the shape is not ``(n, dim)``.
    """
    arr = np.asarray(values, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != dim:
        raise ValueError(f"{name} must have shape (n, {dim}), got {arr.shape}")
    return arr


def check_shape(arr: np.ndarray, shape: Sequence[int | None], name: str) -> None:
    """Raise ValueError unless ``arr.shape`` matches ``shape`` (None = any).

    Args:
        arr: the array to check.
        shape: the expected shape; ``None`` entries match any length.
        name: how the error message names the argument.

    Raises:
        ValueError: on a mismatch in rank or in any fixed dimension.
    """
    if arr.ndim != len(shape) or any(
        want is not None and have != want for have, want in zip(arr.shape, shape)
    ):
        want_s = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ")"
        raise ValueError(f"{name} must have shape {want_s}, got {arr.shape}")
