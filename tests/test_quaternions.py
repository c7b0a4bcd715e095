"""Quaternion arithmetic: the smallest rotation (eqs. 15-16), composition, inverse, the hinge part."""

from __future__ import annotations

import numpy as np

from armcap.protocol.unity import rotate
from armcap.quaternions import (IDENTITY, cross, hinge_rotation, positive_w, quaternion_conjugate, quaternion_multiply,
                                rotation_between, unit)

I = [0.0, 0.0, 0.0, 1.0]


def _random_rotations(rng: np.random.Generator, n: int) -> np.ndarray:
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def test_rotation_between_is_eqs_15_16() -> None:
    rng = np.random.default_rng(2)
    a, b = rng.normal(size=(2, 200, 3))
    q = rotation_between(a, b)
    axis = np.cross(a, b)
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    alpha = np.arccos(np.sum(a * b, 1) / np.linalg.norm(a, axis=1) / np.linalg.norm(b, axis=1))
    expected = np.column_stack([axis * np.sin(alpha / 2)[:, None], np.cos(alpha / 2)])
    np.testing.assert_allclose(q, expected, atol=1e-12)
    # Tiny angles stay accurate where arccos would lose half the digits.
    tiny = rotation_between([1.0, 0, 0], [1.0, 1e-9, 0])
    np.testing.assert_allclose(tiny, [0, 0, 5e-10, 1.0], rtol=1e-6, atol=1e-15)


def test_rotation_between_opposite_and_missing_directions() -> None:
    np.testing.assert_allclose(rotation_between([1.0, 0, 0], [-2.0, 0, 0]), [0, 1, 0, 0])  # 180 about up
    np.testing.assert_allclose(rotation_between([0, 1.0, 0], [0, -1.0, 0], [0, 0, 3.0]), [0, 0, 1, 0])
    assert np.isnan(rotation_between([1.0, 0, 0], [0, 0, 0])).all()
    assert np.isnan(rotation_between([np.nan, 0, 0], [1.0, 0, 0])).all()


def test_quaternion_multiply_composes_rotations() -> None:
    rng = np.random.default_rng(4)
    q1, q2 = _random_rotations(rng, 10), _random_rotations(rng, 10)
    v = rng.normal(size=(10, 3))
    np.testing.assert_allclose(rotate(quaternion_multiply(q1, q2), v), rotate(q1, rotate(q2, v)), atol=1e-12)


def test_conjugate_inverts_and_positive_w_keeps_the_rotation() -> None:
    rng = np.random.default_rng(5)
    q = _random_rotations(rng, 10)
    np.testing.assert_allclose(quaternion_multiply(q, quaternion_conjugate(q)), np.tile(IDENTITY, (10, 1)), atol=1e-12)
    p = positive_w(q)
    assert (p[:, 3] >= 0).all()
    v = rng.normal(size=(10, 3))
    np.testing.assert_allclose(rotate(p, v), rotate(q, v), atol=1e-12)


def test_hinge_rotation_is_the_twist_part() -> None:
    twist = np.array([0, np.sin(np.radians(15)), 0, np.cos(np.radians(15))])  # 30 degrees about +Y
    swing = np.array([np.sin(np.radians(10)) * 0.6, 0, np.sin(np.radians(10)) * 0.8, np.cos(np.radians(10))])
    np.testing.assert_allclose(hinge_rotation(quaternion_multiply(swing, twist), [0, 1, 0]), twist, atol=1e-12)
    np.testing.assert_allclose(hinge_rotation([1.0, 0, 0, 0], [0, 1, 0]), I)  # 180 about X: no part about Y


def test_unit_and_cross() -> None:
    rng = np.random.default_rng(6)
    a, b = rng.normal(size=(2, 20, 3))
    np.testing.assert_allclose(cross(a, b), np.cross(a, b), atol=1e-12)
    np.testing.assert_allclose(cross(a, [0, 0, 1.0]), np.cross(a, [0, 0, 1.0]), atol=1e-12)  # broadcast
    np.testing.assert_allclose(np.linalg.norm(unit(a), axis=1), 1.0)
    assert np.isnan(unit(np.array([1e-7, 0, 0]))).all() and np.isfinite(unit(np.array([1e-7, 0, 0]), 0.0)).all()
