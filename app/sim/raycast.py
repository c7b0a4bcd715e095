"""Vectorised ray casting of capsules, capped cylinders and ellipsoids.

Rays start at the camera centre (the origin of camera coordinates) with unit
directions given as three planes ``d = (dx, dy, dz)``, each ``(h, w)
float32``. Each function returns the distance ``t`` along each ray to the
solid's first surface point (``inf`` where the ray misses) and the cosine
``n . L`` between that point's outward normal and the light direction ``L``
(unit, camera coordinates). Formulas after Inigo Quilez's ray-primitive
intersections. The functions leave nan/inf warnings to the caller (run them
under ``np.errstate(invalid="ignore", divide="ignore")``).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

F32 = npt.NDArray[np.float32]
Rays = tuple[F32, F32, F32]
INF = np.float32(np.inf)


def dot(d: Rays, v: np.ndarray) -> F32:
    """``d . v`` for each ray, (h, w) float32; v (3,)."""
    return d[0] * np.float32(v[0]) + d[1] * np.float32(v[1]) + d[2] * np.float32(v[2])


def _tube(d: Rays, pa: np.ndarray, pb: np.ndarray, r: float) -> tuple[F32, F32, F32, F32, float]:
    """First hit on the tube of radius r round segment pa-pb, within the segment.

    Returns t (inf on a miss), the axial coordinate y (in units of |ba|^2),
    d . ba, d . (-pa), and |ba|^2.
    """
    ba = pb - pa
    baba = float(ba @ ba)
    baoa = -float(ba @ pa)
    bard = dot(d, ba)
    rdoa = -dot(d, pa)
    a = baba - bard * bard
    b = baba * rdoa - baoa * bard
    c = baba * float(pa @ pa) - baoa * baoa - r * r * baba
    h = b * b - a * c
    t = (-b - np.sqrt(h)) / a
    y = baoa + t * bard
    ok = (h >= 0) & (y > 0) & (y < baba) & (t > 0)
    return np.where(ok, t, INF), y, bard, rdoa, baba


def capsule(d: Rays, pa: np.ndarray, pb: np.ndarray, r: float, light: np.ndarray) -> tuple[F32, F32]:
    """Capsule (segment pa-pb (3,), radius r) along rays ``d``: t, n.L (h, w).

    Where the ray meets the infinite tube beyond an end (or misses it, and
    so both end spheres), the end sphere on that side decides.
    """
    t_body, y, bard, rdoa, baba = _tube(d, pa, pb, r)
    first = np.nan_to_num(y, nan=0.0) <= 0.5 * baba
    bc = np.where(first, rdoa, rdoa - bard)  # d . oc with oc = -pa or -pb
    cc = np.where(first, np.float32(pa @ pa - r * r), np.float32(pb @ pb - r * r))
    h = bc * bc - cc
    t_cap = -bc - np.sqrt(h)
    t = np.where(np.isfinite(t_body), t_body, np.where((h > 0) & (t_cap > 0), t_cap, INF))
    ba = pb - pa
    s = np.clip((t * bard - np.float32(pa @ ba)) / np.float32(baba), 0.0, 1.0)
    ndl = (t * dot(d, light) - np.float32(pa @ light) - s * np.float32(ba @ light)) / np.float32(r)
    return t, ndl


def cylinder(d: Rays, pa: np.ndarray, pb: np.ndarray, r: float, light: np.ndarray) -> tuple[F32, F32]:
    """Capped cylinder (axis pa-pb (3,), radius r) along rays ``d``: t, n.L (h, w)."""
    t, _, card, _, caca = _tube(d, pa, pb, r)
    ca = pb - pa
    axis = ca / np.sqrt(caca)
    dl = dot(d, light)
    s = (t * card - np.float32(pa @ ca)) / np.float32(caca)
    ndl = (t * dl - np.float32(pa @ light) - s * np.float32(ca @ light)) / np.float32(r)
    for p, sign in ((pa, -1.0), (pb, 1.0)):
        tc = np.float32(p @ ca) / card
        inside = tc * tc - 2.0 * tc * dot(d, p) + np.float32(p @ p) <= r * r
        nearer = inside & (tc > 0) & (tc < t)
        t = np.where(nearer, tc, t)
        ndl = np.where(nearer, np.float32(sign * float(axis @ light)), ndl)
    return t, ndl


def ellipsoid(d: Rays, centre: np.ndarray, axes: np.ndarray, light: np.ndarray) -> tuple[F32, F32]:
    """Ellipsoid (centre (3,), semi-axis vectors as rows of axes (3, 3)) along rays ``d``: t, n.L (h, w)."""
    B = np.linalg.inv(axes.T)  # offsets -> unit-sphere coordinates
    o = -B @ centre
    q = [dot(d, B[i]) for i in range(3)]  # the ray direction in unit-sphere coordinates
    a = q[0] * q[0] + q[1] * q[1] + q[2] * q[2]
    b = q[0] * np.float32(o[0]) + q[1] * np.float32(o[1]) + q[2] * np.float32(o[2])
    h = b * b - a * np.float32(o @ o - 1.0)
    t = (-b - np.sqrt(h)) / a
    t = np.where((h >= 0) & (t > 0), t, INF)
    tf = np.where(np.isfinite(t), t, np.float32(0.0))
    p = [np.float32(o[i]) + tf * q[i] for i in range(3)]  # the hit point on the unit sphere
    n = [p[0] * np.float32(B[0, j]) + p[1] * np.float32(B[1, j]) + p[2] * np.float32(B[2, j]) for j in range(3)]
    norm = np.sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) + np.float32(1e-9)
    ndl = (n[0] * np.float32(light[0]) + n[1] * np.float32(light[1]) + n[2] * np.float32(light[2])) / norm
    return t, ndl
