"""Vectorised ray casting of capsules, capped cylinders and ellipsoids.

Rays start at the camera centre (the origin of camera coordinates) with unit
directions ``d : (..., 3) float32``. Each function returns the distance
``t`` along each ray to the solid's first surface point (``inf`` where the
ray misses) and the cosine ``n . L`` between that point's outward normal and
the light direction ``L`` (unit, camera coordinates). Formulas after
Inigo Quilez's ray-primitive intersections; a capsule is the union of a
clamped cylinder and two end spheres, so its first hit is the nearest of
their first hits.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

F32 = npt.NDArray[np.float32]
INF = np.float32(np.inf)


def _sphere_t(d: F32, c: np.ndarray, r: float) -> F32:
    """First hit of unit rays ``d`` (..., 3) on the sphere (centre c, radius r): (...) float32."""
    b = d @ c.astype(np.float32)
    h = b * b - np.float32(c @ c - r * r)
    with np.errstate(invalid="ignore"):
        t = b - np.sqrt(h)
    return np.where((h >= 0) & (t > 0), t, INF)


def _tube(d: F32, pa: np.ndarray, pb: np.ndarray, r: float) -> tuple[F32, F32, F32, float]:
    """First hit on the open tube of radius r round segment pa-pb, within the segment.

    Returns t (inf on a miss), the axial coordinate y (in units of |ba|^2),
    d . ba, and |ba|^2.
    """
    ba = (pb - pa).astype(np.float32)
    oa = (-pa).astype(np.float32)
    baba = float(ba @ ba)
    bard = d @ ba
    rdoa = d @ oa
    baoa = float(ba @ oa)
    a = baba - bard * bard
    b = baba * rdoa - baoa * bard
    c = baba * float(oa @ oa) - baoa * baoa - r * r * baba
    h = b * b - a * c
    with np.errstate(invalid="ignore", divide="ignore"):
        t = (-b - np.sqrt(h)) / a
    y = baoa + t * bard
    ok = (h >= 0) & (a > 1e-12) & (y > 0) & (y < baba) & (t > 0)
    return np.where(ok, t, INF), y, bard, baba


def capsule(d: F32, pa: np.ndarray, pb: np.ndarray, r: float, light: np.ndarray) -> tuple[F32, F32]:
    """Capsule (segment pa-pb (3,), radius r) seen along rays ``d`` (..., 3): t, n.L (...)."""
    t_body, _, bard, baba = _tube(d, pa, pb, r)
    t = np.minimum(t_body, np.minimum(_sphere_t(d, pa, r), _sphere_t(d, pb, r)))
    ba = pb - pa
    dl = d @ light.astype(np.float32)
    with np.errstate(invalid="ignore"):
        s = np.clip((t * bard - float(pa @ ba)) / baba, 0.0, 1.0)
        ndl = (t * dl - float(pa @ light) - s * float(ba @ light)) / r
    return t, ndl


def cylinder(d: F32, pa: np.ndarray, pb: np.ndarray, r: float, light: np.ndarray) -> tuple[F32, F32]:
    """Capped cylinder (axis pa-pb (3,), radius r) seen along rays ``d`` (..., 3): t, n.L (...)."""
    t_body, _, card, caca = _tube(d, pa, pb, r)
    ca = pb - pa
    axis = ca / np.sqrt(caca)
    t = t_body
    dl = d @ light.astype(np.float32)
    ndl = np.zeros_like(t)
    with np.errstate(invalid="ignore", divide="ignore"):
        s = (t * card - float(pa @ ca)) / caca
        ndl = (t * dl - float(pa @ light) - s * float(ca @ light)) / r
        for p, sign in ((pa, -1.0), (pb, 1.0)):
            tc = np.float32(p @ ca) / card
            dp = d @ p.astype(np.float32)
            inside = tc * tc - 2.0 * tc * dp + np.float32(p @ p) <= r * r
            tc = np.where(inside & (tc > 0), tc, INF)
            nearer = tc < t
            t = np.where(nearer, tc, t)
            ndl = np.where(nearer, np.float32(sign * float(axis @ light)), ndl)
    return t, ndl


def ellipsoid(d: F32, centre: np.ndarray, axes: np.ndarray, light: np.ndarray) -> tuple[F32, F32]:
    """Ellipsoid (centre (3,), semi-axis vectors as rows of axes (3, 3)) along rays ``d``: t, n.L (...)."""
    B = np.linalg.inv(axes.T)  # world offset -> unit-sphere coordinates
    o = (-B @ centre).astype(np.float32)
    dq = d @ B.T.astype(np.float32)
    a = np.einsum("...i,...i->...", dq, dq)
    b = dq @ o
    h = b * b - a * np.float32(o @ o - 1.0)
    with np.errstate(invalid="ignore"):
        t = (-b - np.sqrt(h)) / a
    t = np.where((h >= 0) & (t > 0), t, INF)
    q = o + np.where(np.isfinite(t), t, 0.0)[..., None] * dq
    n = q @ B.astype(np.float32)  # B^T q, the (unnormalised) world normal
    norm = np.sqrt(np.einsum("...i,...i->...", n, n)) + np.float32(1e-9)
    ndl = (n @ light.astype(np.float32)) / norm
    return t, ndl
